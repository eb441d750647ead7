// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraSpatialImportanceLogic.h"
#include "obscuraError.h"
#include "itkSpatialImportanceImageFilter.h"
#include <algorithm>
#include <cmath>
#include <map>

namespace obscura
{
SpatialImportanceOutputs
ComputeSpatialImportance(const VolumeType * volume, unsigned int radius, double radiusMm, const DeviceChoice & device)
{
  auto filter = itk::SpatialImportanceImageFilter<VolumeType>::New();
  filter->SetInput(volume);
  filter->SetRadius(radius);
  filter->SetRadiusInMillimetres(radiusMm);
  filter->SetDevice(device);
  filter->Update();
  SpatialImportanceOutputs out;
  out.delta = filter->GetOutput();
  const std::size_t n = out.delta->GetBufferedRegion().GetNumberOfPixels();
  const auto [lo, hi] = std::minmax_element(out.delta->GetBufferPointer(), out.delta->GetBufferPointer() + n);
  out.results = { { "radiusVoxels", FormatRadius(filter->GetEffectiveRadius(volume)) },
                  { "minimum", FormatNumber(*lo) },
                  { "maximum", FormatNumber(*hi) } };
  return out;
}
} // namespace obscura
