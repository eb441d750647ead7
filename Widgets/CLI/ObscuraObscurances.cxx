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

int main(int argc, char ** argv)
{
  obscura::Module module("ObscuraObscurances", kModuleDescription);
  std::string input, output, seriesUID, rho = "sqrt", density = "intensity", tfName, colorPath, saliencyPath, tablePath;
  int directions = 162, viewpoints = 42;
  double dmax = 64.0;
  std::vector<double> ambient{ 1.0, 1.0, 1.0 };
  CLI::App & app = module.App();
  app.add_option("inputVolume", input, "Volume file or DICOM study directory")->required();
  app.add_option("outputVolume", output, "Obscurance volume")->required();
  app.add_option("--seriesUID", seriesUID, "DICOM series UID");
  app.add_option("--directions", directions, "Directions of the viewpoint sphere")
    ->check(CLI::IsMember({ 12, 42, 162, 642, 2562 }));
  app.add_option("--dmax", dmax, "Maximum occluder distance (voxels)")->check(CLI::PositiveNumber);
  app.add_option("--rho", rho, "sqrt|linear|exponential|all-or-nothing")
    ->check(CLI::IsMember({ "sqrt", "linear", "exponential", "all-or-nothing" }));
  app.add_option("--density", density, "intensity|opacity")->check(CLI::IsMember({ "intensity", "opacity" }));
  app.add_option("--transferFunction", tfName, "Slicer volume property (.vp.json) or preset name");
  app.add_option("--ambientColor", ambient, "r,g,b of unoccluded directions")->delimiter(',')->expected(3);
  app.add_option("--colorBleeding", colorPath, "RGB colour-bleeding volume");
  app.add_option("--saliency", saliencyPath, "Saliency volume");
  app.add_option("--viewpointTable", tablePath, "CSV of viewpoint saliency");
  app.add_option("--viewpoints", viewpoints, "Viewpoints of the saliency table")
    ->check(CLI::IsMember({ 12, 42, 162, 642, 2562 }));

  return module.Run(argc, argv, [&](obscura::Module & m) {
    const bool needClassification = density == "opacity" || !colorPath.empty() || !tablePath.empty();
    if (needClassification && tfName.empty())
      throw obscura::Error("--transferFunction", "is needed for opacity density, colour bleeding and the viewpoint table");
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
    obscura::Classification classification;
    if (!tfName.empty())
      classification = obscura::ClassifyVolume(obscura::LoadTransferFunction(tfName), volume, tfName, input);

    obscura::ObscuranceSettings settings;
    settings.directions = directions;
    settings.dmax = dmax;
    settings.rho = obscura::ParseRho(rho, "--rho");
    settings.density = obscura::ParseDensity(density, "--density");
    settings.colorBleeding = !colorPath.empty();
    settings.ambientColor = { ambient[0], ambient[1], ambient[2] };
    settings.saliency = !saliencyPath.empty() || !tablePath.empty();
    settings.saliencyViewpoints = tablePath.empty() ? 0 : viewpoints;
    std::string running;
    const obscura::ObscuranceOutputs out =
      obscura::ComputeObscurances(volume, classification, settings, [&](const std::string & stage, double f) {
        if (stage != running)
          m.Progress().Start(running = stage);
        m.Progress().Update(f);
      });
    for (const auto & [name, value] : out.results)
      m.Results().Set(name, value);
    if (!tablePath.empty())
    {
      const obscura::ViewpointSphere sphere(viewpoints);
      const obscura::ViewpointSaliency & vs = out.viewpointSaliency;
      obscura::WriteFileAtomically(tablePath, [&](const std::string & temporary) {
        std::ofstream csv(temporary);
        csv << "viewpoint,x,y,z,saliency,projectedArea,saliencyPerArea\n" << std::setprecision(17);
        for (int v = 0; v < sphere.Size(); ++v)
          csv << v << ',' << sphere.Direction(v).x << ',' << sphere.Direction(v).y << ',' << sphere.Direction(v).z << ','
              << vs.saliency[v] << ',' << vs.projectedArea[v] << ',' << vs.saliencyPerArea[v] << '\n';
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
