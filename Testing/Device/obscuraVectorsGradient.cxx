// SPDX-License-Identifier: BSD-3-Clause
/** \file
 * \brief Vectors of the gradient kernel: 16 slices of CT_AVM at half resolution and the renderer's gradient
 * filter's output on them. */
#include "itkCentralDifferenceGradientImageFilter.h"
#include "obscuraDeviceVectors.h"

namespace obscura::device
{
namespace
{
void
MakeGradientVectors(VectorSources & sources, VectorWriter & out)
{
  const VolumeType::Pointer ct = sources.CtHalf();
  auto                      region = ct->GetLargestPossibleRegion();
  region.SetIndex(2, 30);
  region.SetSize(2, 16);
  const VolumeType::Pointer input = Crop(ct, region);
  using Gradient = itk::CentralDifferenceGradientImageFilter<VolumeType>;
  Gradient::OutputImageType::Pointer gradient;
  const double                       ms = MedianMilliseconds([&] {
    auto filter = Gradient::New();
    filter->SetInput(input);
    filter->Update();
    gradient = filter->GetOutput();
  });
  out.Volume("gradient-input", input);
  out.Floats("gradient-reference",
             gradient->GetBufferPointer()->GetDataPointer(),
             3 * gradient->GetLargestPossibleRegion().GetNumberOfPixels());
  out.Case("gradient",
           { { "input", "gradient-input" }, { "reference", "gradient-reference" }, { "cpu_ms", Exact(ms) } });
}
} // namespace
OBSCURA_DEVICE_VECTORS("gradient", MakeGradientVectors);
} // namespace obscura::device
