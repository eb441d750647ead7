/** \file
 * \brief ObscuraVolumetricAO: volumetric ambient occlusion of a volume (thesis ch. 6) by the CDF reconstruction,
 * the Gaussian CDF, Penner's Chebyshev estimate or the exact count, and optionally the box variance or the
 * variance opacity factor of eq. 6.13, and optionally the AO gradient for the opacity modulation of sec. 6.4.2. */
#include "ObscuraVolumetricAODescription.h"
#include "obscuraVolumetricAOLogic.h"
#include "obscuraModule.h"

#include <map>

int
main(int argc, char ** argv)
{
  obscura::Module module("ObscuraVolumetricAO", kModuleDescription);
  std::string input, output, variancePath, gradientPath, seriesUID, method = "cdf", erf = "approx", ties = "background";
  unsigned int radius = 10;
  double radiusMm = 0.0, sigmaMax2 = 0.0;
  CLI::App & app = module.App();
  app.add_option("inputVolume", input, "Volume file or DICOM study directory")->required();
  app.add_option("outputVolume", output, "Ambient occlusion (.nrrd, .nii, .nii.gz, .mha)")->required();
  app.add_option("--variance", variancePath, "Also write the box variance (or the eq. 6.13 factor)");
  app.add_option("--aoGradient", gradientPath, "Also write |grad AO| scaled to [0,1] (sec. 6.4.2)");
  app.add_option("--seriesUID", seriesUID, "DICOM series to read from a study");
  app.add_option("--method", method, "cdf|gaussian|chebyshev|exact")
    ->check(CLI::IsMember({ "cdf", "gaussian", "chebyshev", "exact" }));
  app.add_option("--radius", radius, "Sphere radius in voxels")->check(CLI::Range(0, 200));
  app.add_option("--radiusMm", radiusMm, "Sphere radius in mm (> 0 replaces --radius)")->check(CLI::NonNegativeNumber);
  app.add_option("--erf", erf, "approx|exact")->check(CLI::IsMember({ "approx", "exact" }));
  app.add_option("--ties", ties, "background|none")->check(CLI::IsMember({ "background", "none" }));
  app.add_option("--sigmaMax2", sigmaMax2, "sigma^2_max of eq. 6.13")->check(CLI::NonNegativeNumber);

  return module.Run(argc, argv, [&](obscura::Module & m) {
    obscura::EnsureNotAnInput(output, { input });
    m.RegisterOutput(output);
    if (!variancePath.empty())
    {
      obscura::EnsureNotAnInput(variancePath, { input });
      m.RegisterOutput(variancePath);
    }
    if (!gradientPath.empty())
    {
      obscura::EnsureNotAnInput(gradientPath, { input });
      m.RegisterOutput(gradientPath);
    }
    m.Progress().Start("Reading", input);
    const obscura::VolumeType::Pointer volume = obscura::ReadVolume(input, seriesUID);
    obscura::VolumetricAOSettings settings;
    settings.method = obscura::ParseVolumetricAOMethod(method, "--method");
    settings.radius = radius;
    settings.radiusMm = radiusMm;
    settings.approximateErf = erf == "approx";
    settings.tieCorrection = ties == "background";
    settings.variance = !variancePath.empty();
    settings.sigmaMax2 = sigmaMax2;
    settings.aoGradient = !gradientPath.empty();
    const obscura::VolumetricAOOutputs out = obscura::ComputeVolumetricAO(volume, settings, [&](const std::string & stage, double) {
      m.Progress().Start(stage == "variance" && sigmaMax2 > 0 ? "opacity factor (eq. 6.13)" : stage, stage == "ambient occlusion" ? method : "");
    });
    m.Progress().Start("Writing", output);
    obscura::WriteImage(out.ambientOcclusion.GetPointer(), output);
    if (out.variance)
      obscura::WriteImage(out.variance.GetPointer(), variancePath);
    if (out.aoGradient)
      obscura::WriteImage(out.aoGradient.GetPointer(), gradientPath);
    m.Progress().End();
    for (const auto & [name, value] : out.results)
      m.Results().Set(name, value);
  });
}
