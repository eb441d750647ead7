#ifndef itkBoxMinimumMaximumImageFilter_hxx
#define itkBoxMinimumMaximumImageFilter_hxx
#include "itkBoxMinimumMaximumImageFilter.h"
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
  obscura::separable::BoxMinimumMaximumPasses(input->GetBufferPointer(),
                                              input->GetLargestPossibleRegion().GetSize(),
                                              this->GetEffectiveRadius(input),
                                              lo,
                                              hi,
                                              this);
}
} // namespace itk
#endif
