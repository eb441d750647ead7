// SPDX-License-Identifier: BSD-3-Clause
#ifndef itkClampedGaussianImageFilter_hxx
#define itkClampedGaussianImageFilter_hxx
#include "itkClampedGaussianImageFilter.h"
#include "obscuraSeparable.h"
#include "obscuraSeparableFilterPasses.h"

namespace itk
{
template <typename TInputImage, typename TOutputImage>
void
ClampedGaussianImageFilter<TInputImage, TOutputImage>::GenerateData()
{
  const TInputImage * input = this->GetInput();
  TOutputImage *      output = this->AllocateOutput(0);
  const RadiusType    r = this->GetEffectiveRadius(input);
  using obscura::separable::GaussianHalfKernel;
  const std::vector<float> kx = GaussianHalfKernel(r[0]), ky = GaussianHalfKernel(r[1]), kz = GaussianHalfKernel(r[2]);
  if (this->UseKernels())
  {
    std::vector<float> copy;
    int                radius[3];
    this->KernelRadius(r, radius);
    const float * const half[3] = { kx.data(), ky.data(), kz.data() };
    obscura::kernels::ClampedGaussian(obscura::KernelBackendOf(this->GetDevice()),
                                      this->KernelExtent(input),
                                      this->KernelInput(input, copy),
                                      half,
                                      radius,
                                      m_SubtractInput,
                                      output->GetBufferPointer());
    return;
  }
  obscura::separable::ClampedGaussianPasses(input->GetBufferPointer(),
                                            input->GetLargestPossibleRegion().GetSize(),
                                            kx,
                                            ky,
                                            kz,
                                            output->GetBufferPointer(),
                                            this,
                                            m_SubtractInput);
}

template <typename TInputImage, typename TOutputImage>
void
ClampedGaussianImageFilter<TInputImage, TOutputImage>::PrintSelf(std::ostream & os, Indent indent) const
{
  Superclass::PrintSelf(os, indent);
  os << indent << "SubtractInput: " << m_SubtractInput << std::endl;
}
} // namespace itk
#endif
