// SPDX-License-Identifier: BSD-3-Clause
#ifndef itkBoxMeanVarianceImageFilter_hxx
#define itkBoxMeanVarianceImageFilter_hxx
#include "itkBoxMeanVarianceImageFilter.h"
#include "obscuraSeparable.h"
#include "obscuraSeparableFilterPasses.h"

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
  if (this->UseKernels())
  {
    std::vector<float> copy;
    int                radius[3];
    this->KernelRadius(this->GetEffectiveRadius(input), radius);
    obscura::kernels::BoxMeanVariance(obscura::KernelBackendOf(this->GetDevice()),
                                      this->KernelExtent(input),
                                      this->KernelInput(input, copy),
                                      radius,
                                      meanOut,
                                      varOut);
    return;
  }
  const auto * in = input->GetBufferPointer();
  obscura::separable::BoxMomentPasses([in](std::size_t i) { return static_cast<double>(in[i]); },
                                      input->GetLargestPossibleRegion().GetSize(),
                                      this->GetEffectiveRadius(input),
                                      meanOut,
                                      varOut,
                                      this);
}
} // namespace itk
#endif
