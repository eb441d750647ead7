// SPDX-License-Identifier: BSD-3-Clause
#ifndef itkBoxMeanVarianceImageFilter_hxx
#define itkBoxMeanVarianceImageFilter_hxx
#include "itkBoxMeanVarianceImageFilter.h"
#include "obscuraSeparable.h"
#include "obscuraThreaderExecutor.h"

namespace itk
{
template <typename TInputImage, typename TOutputImage>
void
BoxMeanVarianceImageFilter<TInputImage, TOutputImage>::GenerateData()
{
  const TInputImage * input = this->GetInput();
  float *             meanOut = this->AllocateOutput(0)->GetBufferPointer();
  float *             varOut = nullptr;
  if (m_ComputeVariance)
    varOut = this->AllocateOutput(1)->GetBufferPointer();
  else // an empty output rather than a stale one
  {
    this->GetOutput(1)->SetBufferedRegion(typename TOutputImage::RegionType());
    this->GetOutput(1)->Allocate();
  }
  int radius[3];
  this->KernelRadius(this->GetEffectiveRadius(input), radius);
  const auto         extent = this->KernelExtent(input);
  std::vector<float> copy;
  auto               onKernels = [&] {
    obscura::kernels::BoxMeanVariance(
      obscura::KernelBackendOf(this->GetDevice()), extent, this->KernelInput(input, copy), radius, meanOut, varOut);
  };
  this->RunOnDevice("box mean and variance", onKernels, [&] {
    obscura::ThreaderExecutor ex(this);
    ex.ShareProgress(0.0f, 1.0f, obscura::kernels::kBoxMomentsLaunches);
    obscura::kernels::RunBoxMeanVariance(ex, extent, input->GetBufferPointer(), radius, meanOut, varOut);
  });
}
} // namespace itk
#endif
