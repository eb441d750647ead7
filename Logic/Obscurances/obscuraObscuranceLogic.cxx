// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraObscuranceLogic.h"
#include "obscuraError.h"
#include "itkObscuranceSaliencyImageFilter.h"
#include "itkVolumetricObscuranceImageFilter.h"
#include <algorithm>
#include <cmath>

namespace obscura
{
itk::ObscuranceEnums::Rho
ParseRho(const std::string & text, const std::string & origin)
{
  return ParseEnum<itk::ObscuranceEnums::Rho>(text, origin, "rho");
}

std::string
RhoName(itk::ObscuranceEnums::Rho rho)
{
  return NameOf(rho);
}

ObscuranceOutputs
ComputeObscurances(const VolumeType * volume, const Classification & classification, const ObscuranceSettings & s,
                   const StageProgress & progress)
{
  using Filter = itk::VolumetricObscuranceImageFilter<VolumeType>;
  if (s.saliencyViewpoints > 0 && !s.saliency)
    throw Error("viewpoint saliency", "needs the voxel saliency");
  auto filter = Filter::New();
  filter->SetInput(volume);
  filter->SetNumberOfDirections(s.directions);
  filter->SetMaximumDistance(s.dmax);
  filter->SetRho(s.rho);
  filter->SetDensity(s.density);
  filter->SetDomain(s.domain);
  filter->SetClassification(classification);
  filter->SetColorBleeding(s.colorBleeding);
  Filter::ColorType ambient;
  for (int c = 0; c < 3; ++c)
    ambient[c] = static_cast<float>(s.ambientColor[c]);
  filter->SetAmbientColor(ambient);
  filter->SetDevice(s.device);
  Observe(filter, progress, "obscurances");
  filter->Update();

  ObscuranceOutputs out;
  out.obscurance = filter->GetOutput();
  if (s.colorBleeding)
    out.colorBleeding = filter->GetColorOutput();
  const float *     o = out.obscurance->GetBufferPointer();
  const std::size_t voxels = out.obscurance->GetBufferedRegion().GetNumberOfPixels();
  double            minimum = 1.0, mean = 0.0;
  for (std::size_t i = 0; i < voxels; ++i)
  {
    minimum = std::min(minimum, double(o[i]));
    mean += o[i];
  }
  out.results = { { "obscuranceMinimum", FormatNumber(minimum) },
                  { "obscuranceMean", FormatNumber(mean / double(voxels)) },
                  { "directions", std::to_string(s.directions) } };
  if (s.saliency)
  {
    auto saliency = itk::ObscuranceSaliencyImageFilter<>::New();
    saliency->SetInput(out.obscurance);
    saliency->SetDevice(s.device);
    Observe(saliency, progress, "saliency");
    saliency->Update();
    out.saliency = saliency->GetOutput();
    out.results.emplace_back("maximumObscuranceGradient", FormatNumber(saliency->GetMaximumGradient()));
  }
  if (s.saliencyViewpoints > 0)
  {
    const ViewpointSphere sphere(s.saliencyViewpoints);
    out.viewpointSaliency =
      ComputeViewpointSaliency(volume, classification, out.saliency, sphere, nullptr, [&](int done, int total) {
        Report(progress, "viewpoint saliency", double(done) / total);
      });
    out.results.emplace_back("mostSalientViewpoint", std::to_string(out.viewpointSaliency.mostSalient));
    out.results.emplace_back("leastSalientViewpoint", std::to_string(out.viewpointSaliency.leastSalient));
    out.results.emplace_back("mostSalientPerAreaViewpoint", std::to_string(out.viewpointSaliency.mostSalientPerArea));
  }
  return out;
}

} // namespace obscura
