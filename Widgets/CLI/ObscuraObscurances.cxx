// SPDX-License-Identifier: BSD-3-Clause
/** \file
 * \brief ObscuraObscurances: volumetric obscurances, colour bleeding, obscurance saliency and viewpoint saliency
 * of a volume or DICOM study (thesis chapter 5).
 *
 * A front end over obscura::ComputeObscurances (the logic a host calls): it reads, computes only the outputs whose
 * paths are given, and writes. */
#include "ObscuraObscurancesDescription.h"
#include "obscuraError.h"
#include "obscuraObscuranceLogic.h"
#include "obscuraInputs.h"
#include "obscuraModule.h"

#include <fstream>
#include <iomanip>

int
main(int argc, char ** argv)
{
  obscura::Module             module("ObscuraObscurances", kModuleDescription);
  std::string                 input, output, seriesUID, tfName, colorPath, saliencyPath, tablePath;
  obscura::ObscuranceSettings settings;
  int                         viewpoints{};
  std::vector<double>         ambient;
  module.Bind("inputVolume", input);
  module.Bind("outputVolume", output);
  module.Bind("seriesUID", seriesUID);
  module.Bind("directions", settings.directions);
  module.Bind("dmax", settings.dmax)->check(CLI::PositiveNumber);
  module.Bind("rho", settings.rho);
  module.Bind("density", settings.density);
  module.Bind("domain", settings.domain);
  module.Bind("transferFunction", tfName);
  module.Bind("ambientColor", ambient);
  module.Bind("colorBleeding", colorPath);
  module.Bind("saliency", saliencyPath);
  module.Bind("viewpointTable", tablePath);
  module.Bind("viewpoints", viewpoints);

  bool compress = false;
  module.Bind("compress", compress);

  obscura::ComputeDevice device{};
  module.Bind("device", device);

  return module.Run(argc, argv, [&](obscura::Module & m) {
    // The run's device: a one-line notice when auto falls back; cuda without a GPU fails here, before any work.
    const obscura::DeviceChoice deviceChoice = m.Device(device);
    obscura::SetDefaultWriteCompression(compress ? obscura::WriteCompression::Gzip : obscura::WriteCompression::Raw);
    const bool needClassification =
      settings.density == itk::ObscuranceEnums::Density::Opacity || !colorPath.empty() || !tablePath.empty();
    if (needClassification && tfName.empty())
      throw obscura::Error("--transferFunction",
                           "is needed for opacity density, colour bleeding and the viewpoint table");
    for (double c : ambient)
      if (!(c >= 0.0 && c <= 1.0))
        throw obscura::Error("--ambientColor", "components must lie in [0,1]");
    std::vector<std::string> inputs{ input };
    if (!tfName.empty())
      inputs.push_back(tfName);
    for (const std::string * out : { &output, &colorPath, &saliencyPath, &tablePath })
      if (!out->empty())
      {
        obscura::EnsureNotAnInput(*out, inputs);
        m.RegisterOutput(*out);
      }

    m.Progress().Start("read volume", input);
    const obscura::VolumeType::Pointer volume = obscura::ReadVolume(input, seriesUID);
    obscura::Classification            classification;
    if (!tfName.empty())
      classification = obscura::ClassifyVolume(obscura::LoadTransferFunction(tfName), volume, tfName, input);

    settings.colorBleeding = !colorPath.empty();
    settings.ambientColor = { ambient[0], ambient[1], ambient[2] };
    settings.saliency = !saliencyPath.empty() || !tablePath.empty();
    settings.saliencyViewpoints = tablePath.empty() ? 0 : viewpoints;
    settings.device = deviceChoice;
    const obscura::ObscuranceOutputs out =
      obscura::ComputeObscurances(volume, classification, settings, m.StageProgress());
    for (const auto & [name, value] : out.results)
      m.Results().Set(name, value);
    if (!tablePath.empty())
    {
      const obscura::ViewpointSphere     sphere(viewpoints);
      const obscura::ViewpointSaliency & vs = out.viewpointSaliency;
      obscura::WriteFileAtomically(tablePath, [&](const std::string & temporary) {
        std::ofstream csv(temporary);
        csv << "viewpoint,x,y,z,saliency,projectedArea,saliencyPerArea\n" << std::setprecision(17);
        for (int v = 0; v < sphere.Size(); ++v)
          csv << v << ',' << sphere.Direction(v).x << ',' << sphere.Direction(v).y << ',' << sphere.Direction(v).z
              << ',' << vs.saliency[v] << ',' << vs.projectedArea[v] << ',' << vs.saliencyPerArea[v] << '\n';
        return bool(csv.flush());
      });
    }
    m.Progress().Start("write");
    obscura::WriteImage(out.obscurance.GetPointer(), output);
    if (!colorPath.empty())
      obscura::WriteImage(out.colorBleeding.GetPointer(), colorPath);
    if (!saliencyPath.empty())
      obscura::WriteImage(out.saliency.GetPointer(), saliencyPath);
    m.Progress().End();
  });
}
