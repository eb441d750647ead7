/** \file
 * \brief ObscuraVolumetricAO: volumetric ambient occlusion of a volume (thesis ch. 6) by the CDF reconstruction,
 * the Gaussian CDF, Penner's Chebyshev estimate or the exact count, and optionally the box variance or the
 * variance opacity factor of eq. 6.13, and optionally the AO gradient for the opacity modulation of sec. 6.4.2. */
#include "ObscuraVolumetricAODescription.h"
#include "itkBoxMeanVarianceImageFilter.h"
#include "itkObscuranceSaliencyImageFilter.h"
#include "itkVolumetricAmbientOcclusionImageFilter.h"
#include "obscuraModule.h"

#include <map>

int
main(int argc, char ** argv)
{
  using AO = itk::VolumetricAmbientOcclusionImageFilter<obscura::VolumeType>;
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
    const std::map<std::string, AO::Method> methods = { { "cdf", AO::Method::CDFReconstruction },
                                                        { "gaussian", AO::Method::GaussianCDF },
                                                        { "chebyshev", AO::Method::Chebyshev },
                                                        { "exact", AO::Method::Exact } };
    m.Progress().Start("Ambient occlusion", method);
    auto ao = AO::New();
    ao->SetInput(volume);
    ao->SetRadius(radius);
    ao->SetRadiusInMillimetres(radiusMm);
    ao->SetMethod(methods.at(method));
    ao->SetApproximateErf(erf == "approx");
    ao->SetTieCorrection(ties == "background");
    ao->Update();
    const obscura::VolumeType * out = ao->GetOutput();
    const std::size_t n = out->GetBufferedRegion().GetNumberOfPixels();
    double sum = 0.0;
    for (std::size_t i = 0; i < n; ++i)
      sum += out->GetBufferPointer()[i];
    m.Progress().Start("Writing", output);
    obscura::WriteImage(out, output);
    if (!variancePath.empty())
    {
      m.Progress().Start("Variance", sigmaMax2 > 0 ? "opacity factor (eq. 6.13)" : "box variance");
      auto moments = itk::BoxMeanVarianceImageFilter<obscura::VolumeType>::New();
      moments->SetInput(volume);
      moments->SetRadius(ao->GetEffectiveRadius(volume));
      moments->Update();
      obscura::VolumeType * variance = moments->GetVarianceOutput();
      if (sigmaMax2 > 0)
        for (std::size_t i = 0; i < n; ++i)
          variance->GetBufferPointer()[i] =
            static_cast<float>(obscura::VarianceOpacityFactor(variance->GetBufferPointer()[i], sigmaMax2));
      m.Progress().Start("Writing", variancePath);
      obscura::WriteImage(static_cast<const obscura::VolumeType *>(variance), variancePath);
    }
    if (!gradientPath.empty())
    {
      // Sec. 6.4.2: the AO gradient marks salient regions; the same 4D regression as the obscurance saliency.
      m.Progress().Start("AO gradient", "4D linear regression, 5x5x5");
      auto gradient = itk::ObscuranceSaliencyImageFilter<>::New();
      gradient->SetInput(out);
      gradient->Update();
      m.Progress().Start("Writing", gradientPath);
      obscura::WriteImage(gradient->GetOutput(), gradientPath);
    }
    m.Progress().End();
    m.Results().Set("radiusVoxels", ao->GetEffectiveRadius(volume));
    m.Results().Set("meanOcclusion", n ? sum / static_cast<double>(n) : 0.0);
    if (std::isnan(ao->GetTieValueUsed()))
      m.Results().Set("tieValue", std::string("none"));
    else
      m.Results().Set("tieValue", ao->GetTieValueUsed());
  });
}
