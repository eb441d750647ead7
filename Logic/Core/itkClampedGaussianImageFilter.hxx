#ifndef itkClampedGaussianImageFilter_hxx
#define itkClampedGaussianImageFilter_hxx
#include "itkClampedGaussianImageFilter.h"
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
  obscura::separable::ClampedGaussianPasses(input->GetBufferPointer(),
                                            input->GetLargestPossibleRegion().GetSize(),
                                            GaussianHalfKernel(r[0]),
                                            GaussianHalfKernel(r[1]),
                                            GaussianHalfKernel(r[2]),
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
