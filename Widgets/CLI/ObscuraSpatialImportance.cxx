/** \file
 * \brief ObscuraSpatialImportance: the spatial importance map Delta D = G*V - V (thesis eq. 7.1) of a volume. */
#include "ObscuraSpatialImportanceDescription.h"
#include "obscuraSpatialImportanceLogic.h"
#include "obscuraModule.h"

#include <algorithm>

int
main(int argc, char ** argv)
{
  obscura::Module module("ObscuraSpatialImportance", kModuleDescription);
  std::string input, output, seriesUID;
  unsigned int radius = 10;
  double radiusMm = 0.0;
  CLI::App & app = module.App();
  app.add_option("inputVolume", input, "Volume file or DICOM study directory")->required();
  app.add_option("outputVolume", output, "Delta D (.nrrd, .nii, .nii.gz, .mha)")->required();
  app.add_option("--seriesUID", seriesUID, "DICOM series to read from a study");
  app.add_option("--radius", radius, "Kernel radius in voxels (sigma = R/3)")->check(CLI::Range(0, 200));
  app.add_option("--radiusMm", radiusMm, "Kernel radius in mm (> 0 replaces --radius)")->check(CLI::NonNegativeNumber);

  return module.Run(argc, argv, [&](obscura::Module & m) {
    obscura::EnsureNotAnInput(output, { input });
    m.RegisterOutput(output);
    m.Progress().Start("Reading", input);
    const obscura::VolumeType::Pointer volume = obscura::ReadVolume(input, seriesUID);
    m.Progress().Start("Spatial importance", "G*V - V");
    const obscura::SpatialImportanceOutputs out = obscura::ComputeSpatialImportance(volume, radius, radiusMm);
    m.Progress().Start("Writing", output);
    obscura::WriteImage(out.delta.GetPointer(), output);
    m.Progress().End();
    for (const auto & [name, value] : out.results)
      m.Results().Set(name, value);
  });
}
