// SPDX-License-Identifier: BSD-3-Clause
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
  std::string     input, output, seriesUID;
  unsigned int    radius{};
  double          radiusMm{};
  module.Bind("inputVolume", input);
  module.Bind("outputVolume", output);
  module.Bind("seriesUID", seriesUID);
  module.Bind("radius", radius);
  module.Bind("radiusMm", radiusMm)->check(CLI::NonNegativeNumber);

  bool compress = false;
  module.Bind("compress", compress);

  obscura::ComputeDevice device{};
  module.Bind("device", device);

  return module.Run(argc, argv, [&](obscura::Module & m) {
    // The run's device: a one-line notice when auto falls back; cuda without a GPU fails here, before any work.
    const obscura::DeviceChoice deviceChoice = m.Device(device);
    obscura::SetDefaultWriteCompression(compress ? obscura::WriteCompression::Gzip : obscura::WriteCompression::Raw);
    obscura::EnsureNotAnInput(output, { input });
    m.RegisterOutput(output);
    m.Progress().Start("Reading", input);
    const obscura::VolumeType::Pointer volume = obscura::ReadVolume(input, seriesUID);
    m.Progress().Start("Spatial importance", "G*V - V");
    const obscura::SpatialImportanceOutputs out =
      obscura::ComputeSpatialImportance(volume, radius, radiusMm, deviceChoice);
    m.Progress().Start("Writing", output);
    obscura::WriteImage(out.delta.GetPointer(), output);
    m.Progress().End();
    for (const auto & [name, value] : out.results)
      m.Results().Set(name, value);
  });
}
