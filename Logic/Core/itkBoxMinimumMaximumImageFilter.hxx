// SPDX-License-Identifier: BSD-3-Clause
#ifndef itkBoxMinimumMaximumImageFilter_hxx
#define itkBoxMinimumMaximumImageFilter_hxx
#include "itkBoxMinimumMaximumImageFilter.h"
#include "obscuraSeparable.h"
#include "obscuraSeparableFilterPasses.h"

namespace itk
{
template <typename TInputImage, typename TOutputImage>
void
BoxMinimumMaximumImageFilter<TInputImage, TOutputImage>::GenerateData()
{
  const TInputImage * input = this->GetInput();
  float *             lo = this->AllocateOutput(0)->GetBufferPointer();
  float *             hi = this->AllocateOutput(1)->GetBufferPointer();
  if (this->UseKernels())
  {
    std::vector<float> copy;
    int                radius[3];
    this->KernelRadius(this->GetEffectiveRadius(input), radius);
    obscura::kernels::BoxMinimumMaximum(obscura::KernelBackendOf(this->GetDevice()),
                                        this->KernelExtent(input),
                                        this->KernelInput(input, copy),
                                        radius,
                                        lo,
                                        hi);
    return;
  }
  obscura::separable::BoxMinimumMaximumPasses(input->GetBufferPointer(),
                                              input->GetLargestPossibleRegion().GetSize(),
                                              this->GetEffectiveRadius(input),
                                              lo,
                                              hi,
                                              this);
}
} // namespace itk
#endif
