// SPDX-License-Identifier: BSD-3-Clause
#ifndef itkBoxMinimumMaximumImageFilter_hxx
#define itkBoxMinimumMaximumImageFilter_hxx
#include "itkBoxMinimumMaximumImageFilter.h"
#include "obscuraSeparable.h"
#include "obscuraThreaderExecutor.h"

namespace itk
{
template <typename TInputImage, typename TOutputImage>
void
BoxMinimumMaximumImageFilter<TInputImage, TOutputImage>::GenerateData()
{
  const TInputImage * input = this->GetInput();
  float *             lo = this->AllocateOutput(0)->GetBufferPointer();
  float *             hi = this->AllocateOutput(1)->GetBufferPointer();
  int                 radius[3];
  this->KernelRadius(this->GetEffectiveRadius(input), radius);
  const auto         extent = this->KernelExtent(input);
  std::vector<float> copy;
  auto               onKernels = [&] {
    obscura::kernels::BoxMinimumMaximum(
      obscura::KernelBackendOf(this->GetDevice()), extent, this->KernelInput(input, copy), radius, lo, hi);
  };
  this->RunOnDevice("box minimum and maximum", onKernels, [&] {
    obscura::ThreaderExecutor ex(this);
    ex.ShareProgress(0.0f, 1.0f, obscura::kernels::BoxMinimumMaximumLaunches(radius));
    obscura::kernels::RunBoxMinimumMaximum(ex, extent, input->GetBufferPointer(), radius, lo, hi);
  });
}
} // namespace itk
#endif
