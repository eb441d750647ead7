/** \file
 * \brief ObscuraObscurances: volumetric obscurances, colour bleeding, obscurance saliency and viewpoint saliency
 * of a volume or DICOM study (thesis chapter 5).
 *
 * A front end over itk::VolumetricObscuranceImageFilter, itk::ObscuranceSaliencyImageFilter and
 * obscura::ComputeViewpointSaliency: each optional output is computed only when its path is given. */
#include "ObscuraObscurancesDescription.h"
#include "itkMinimumMaximumImageCalculator.h"
#include "itkObscuranceSaliencyImageFilter.h"
#include "itkVolumetricObscuranceImageFilter.h"
#include "obscuraError.h"
#include "obscuraModule.h"
#include "obscuraTransferFunction.h"
#include "obscuraViewpointSaliency.h"

#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>

namespace
{
using ObscuranceFilter = itk::VolumetricObscuranceImageFilter<>;

obscura::TransferFunction LoadTransferFunction(const std::string & name)
{
  const auto presets = obscura::TransferFunction::PresetNames();
  if (!std::filesystem::exists(name) && std::find(presets.begin(), presets.end(), name) != presets.end())
    return obscura::TransferFunction::Preset(name);
  return obscura::TransferFunction::ReadVolumePropertyJson(name);
}
} // namespace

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
    {
      const obscura::TransferFunction tf = LoadTransferFunction(tfName);
      auto mm = itk::MinimumMaximumImageCalculator<obscura::VolumeType>::New();
      mm->SetImage(volume);
      mm->Compute();
      const double lo = mm->GetMinimum(), hi = mm->GetMaximum() > lo ? mm->GetMaximum() : lo + 1.0;
      classification = tf.BuildClassification(lo, hi);
    }

    m.Progress().Start("obscurances", std::to_string(directions) + " directions");
    auto filter = ObscuranceFilter::New();
    filter->SetInput(volume);
    filter->SetNumberOfDirections(directions);
    filter->SetMaximumDistance(dmax);
    const std::map<std::string, itk::ObscuranceEnums::Rho> rhos{
      { "sqrt", itk::ObscuranceEnums::Rho::SquareRoot },
      { "linear", itk::ObscuranceEnums::Rho::Linear },
      { "exponential", itk::ObscuranceEnums::Rho::Exponential },
      { "all-or-nothing", itk::ObscuranceEnums::Rho::AllOrNothing }
    };
    filter->SetRho(rhos.at(rho));
    filter->SetDensity(density == "opacity" ? itk::ObscuranceEnums::Density::Opacity
                                            : itk::ObscuranceEnums::Density::Intensity);
    filter->SetClassification(classification);
    filter->SetColorBleeding(!colorPath.empty());
    ObscuranceFilter::ColorType ambientColor;
    for (int c = 0; c < 3; ++c)
      ambientColor[c] = float(ambient[c]);
    filter->SetAmbientColor(ambientColor);
    obscura::ObserveProgress(filter, m.Progress());
    filter->Update();
    const obscura::VolumeType * obscurance = filter->GetOutput();
    double minimum = 1.0, mean = 0.0;
    const std::size_t voxels = obscurance->GetBufferedRegion().GetNumberOfPixels();
    for (std::size_t i = 0; i < voxels; ++i)
    {
      minimum = std::min(minimum, double(obscurance->GetBufferPointer()[i]));
      mean += obscurance->GetBufferPointer()[i];
    }
    m.Results().Set("obscuranceMinimum", minimum);
    m.Results().Set("obscuranceMean", mean / double(voxels));
    m.Results().Set("directions", directions);

    obscura::VolumeType::Pointer saliency;
    if (!saliencyPath.empty() || !tablePath.empty())
    {
      m.Progress().Start("saliency");
      auto s = itk::ObscuranceSaliencyImageFilter<>::New();
      s->SetInput(obscurance);
      obscura::ObserveProgress(s, m.Progress());
      s->Update();
      saliency = s->GetOutput();
      m.Results().Set("maximumObscuranceGradient", s->GetMaximumGradient());
    }
    if (!tablePath.empty())
    {
      m.Progress().Start("viewpoint saliency", std::to_string(viewpoints) + " viewpoints");
      const obscura::ViewpointSphere sphere(viewpoints);
      const obscura::ViewpointSaliency vs = obscura::ComputeViewpointSaliency(
        volume, classification, saliency, sphere, nullptr, [&](int done, int total) { m.Progress().Update(double(done) / total); });
      obscura::WriteFileAtomically(tablePath, [&](const std::string & temporary) {
        std::ofstream csv(temporary);
        csv << "viewpoint,x,y,z,saliency,projectedArea,saliencyPerArea\n" << std::setprecision(17);
        for (int v = 0; v < sphere.Size(); ++v)
          csv << v << ',' << sphere.Direction(v).x << ',' << sphere.Direction(v).y << ',' << sphere.Direction(v).z << ','
              << vs.saliency[v] << ',' << vs.projectedArea[v] << ',' << vs.saliencyPerArea[v] << '\n';
        return bool(csv.flush());
      });
      m.Results().Set("mostSalientViewpoint", vs.mostSalient);
      m.Results().Set("leastSalientViewpoint", vs.leastSalient);
      m.Results().Set("mostSalientPerAreaViewpoint", vs.mostSalientPerArea);
    }

    m.Progress().Start("write");
    obscura::WriteImage(obscurance, output);
    if (!colorPath.empty())
      obscura::WriteImage(filter->GetColorOutput(), colorPath);
    if (!saliencyPath.empty())
      obscura::WriteImage(saliency.GetPointer(), saliencyPath);
    m.Progress().End();
  });
}
