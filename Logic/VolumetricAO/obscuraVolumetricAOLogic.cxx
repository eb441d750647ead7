// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraVolumetricAOLogic.h"
#include "obscuraError.h"
#include "obscuraAmbientOcclusionEstimators.h"
#include "itkBoxMeanVarianceImageFilter.h"
#include "itkObscuranceSaliencyImageFilter.h"
#include "itkVolumetricAmbientOcclusionImageFilter.h"
#include <algorithm>
#include <cmath>

namespace obscura
{
itk::VolumetricAmbientOcclusionEnums::Method
ParseVolumetricAOMethod(const std::string & text, const std::string & origin)
{
  return ParseEnum<itk::VolumetricAmbientOcclusionEnums::Method>(text, origin, "method");
}

std::string
VolumetricAOMethodName(itk::VolumetricAmbientOcclusionEnums::Method method)
{
  return NameOf(method);
}

VolumetricAOOutputs
ComputeVolumetricAO(const VolumeType * volume, const VolumetricAOSettings & s, const StageProgress & progress)
{
  using AO = itk::VolumetricAmbientOcclusionImageFilter<VolumeType>;
  Report(progress, "ambient occlusion", 0.0);
  auto ao = AO::New();
  ao->SetInput(volume);
  ao->SetRadius(s.radius);
  ao->SetRadiusInMillimetres(s.radiusMm);
  ao->SetMethod(s.method);
  ao->SetApproximateErf(s.approximateErf);
  ao->SetTieCorrection(s.tieCorrection);
  ao->SetNeighbourhood(s.neighbourhood);
  ao->SetDevice(s.device);
  ao->Update();
  VolumetricAOOutputs out;
  out.ambientOcclusion = ao->GetOutput();
  const std::size_t n = out.ambientOcclusion->GetBufferedRegion().GetNumberOfPixels();
  double            sum = 0.0;
  for (std::size_t i = 0; i < n; ++i)
    sum += out.ambientOcclusion->GetBufferPointer()[i];
  const auto radius = ao->GetEffectiveRadius(volume);
  out.results = { { "radiusVoxels", FormatRadius(radius) },
                  { "meanOcclusion", FormatNumber(n ? sum / double(n) : 0.0) },
                  { "tieValue",
                    std::isnan(ao->GetTieValueUsed()) ? std::string("none") : FormatNumber(ao->GetTieValueUsed()) } };
  if (s.variance)
  {
    Report(progress, "variance", 0.0);
    auto moments = itk::BoxMeanVarianceImageFilter<VolumeType>::New();
    moments->SetInput(volume);
    moments->SetRadius(radius);
    moments->SetDevice(s.device);
    moments->Update();
    out.variance = moments->GetVarianceOutput();
    if (s.sigmaMax2 > 0)
    {
      float * v = out.variance->GetBufferPointer();
      for (std::size_t i = 0; i < n; ++i)
        v[i] = static_cast<float>(VarianceOpacityFactor(v[i], s.sigmaMax2));
    }
  }
  if (s.aoGradient)
  {
    // Sec. 6.4.2: the AO gradient marks salient regions; the same 4D regression as the obscurance saliency.
    Report(progress, "AO gradient", 0.0);
    auto gradient = itk::ObscuranceSaliencyImageFilter<>::New();
    gradient->SetInput(out.ambientOcclusion);
    gradient->Update();
    out.aoGradient = gradient->GetOutput();
  }
  return out;
}

} // namespace obscura
