// SPDX-License-Identifier: BSD-3-Clause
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
  obscura::Module               module("ObscuraVolumetricAO", kModuleDescription);
  std::string                   input, output, variancePath, gradientPath, seriesUID;
  obscura::VolumetricAOSettings settings;
  obscura::ErfEvaluation        erf{};
  obscura::TieTreatment         ties{};
  module.Bind("inputVolume", input);
  module.Bind("outputVolume", output);
  module.Bind("variance", variancePath);
  module.Bind("aoGradient", gradientPath);
  module.Bind("seriesUID", seriesUID);
  module.Bind("method", settings.method);
  module.Bind("radius", settings.radius);
  module.Bind("radiusMm", settings.radiusMm)->check(CLI::NonNegativeNumber);
  module.Bind("erf", erf);
  module.Bind("ties", ties);
  module.Bind("neighbourhood", settings.neighbourhood);
  module.Bind("sigmaMax2", settings.sigmaMax2)->check(CLI::NonNegativeNumber);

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
    settings.approximateErf = erf == obscura::ErfEvaluation::Approximate;
    settings.tieCorrection = ties == obscura::TieTreatment::Background;
    settings.variance = !variancePath.empty();
    settings.aoGradient = !gradientPath.empty();
    settings.device = deviceChoice;
    const obscura::VolumetricAOOutputs out =
      obscura::ComputeVolumetricAO(volume, settings, [&](const std::string & stage, double) {
        m.Progress().Start(stage == "variance" && settings.sigmaMax2 > 0 ? "opacity factor (eq. 6.13)" : stage,
                           stage == "ambient occlusion" ? obscura::NameOf(settings.method) : "");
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
