// SPDX-License-Identifier: BSD-3-Clause
#ifndef itkBoxMinimumMaximumImageFilter_h
#define itkBoxMinimumMaximumImageFilter_h
#include "itkSeparableNeighborhoodImageFilter.h"

namespace itk
{
/** \class BoxMinimumMaximumImageFilter
 * \brief Minimum and maximum over the (2R+1)^3 box around every voxel, in O(1) per voxel whatever R.
 *
 * v_min and v_max of the CDF reconstruction (thesis eq. 6.5). Three separable passes of the van Herk /
 * Gil-Werman algorithm (obscura::kernels::WindowReduceLanes): about three comparisons per voxel and axis. The box
 * is truncated to the volume. Output 0 is the minimum (GetMinimumOutput()), output 1 the maximum; both are float
 * and exact (min and max do not round), hence identical for any thread count. Unlike ITK's grayscale erosion and
 * dilation by a box, the cost does not grow with R.
 * \ingroup Obscura
 */
template <typename TInputImage, typename TOutputImage = Image<float, 3>>
class ITK_TEMPLATE_EXPORT BoxMinimumMaximumImageFilter
  : public SeparableNeighborhoodImageFilter<TInputImage, TOutputImage>
{
public:
  ITK_DISALLOW_COPY_AND_MOVE(BoxMinimumMaximumImageFilter);

  using Self = BoxMinimumMaximumImageFilter;
  using Superclass = SeparableNeighborhoodImageFilter<TInputImage, TOutputImage>;
  using Pointer = SmartPointer<Self>;
  using ConstPointer = SmartPointer<const Self>;
  using typename Superclass::RadiusType;

  static_assert(std::is_same<typename TOutputImage::PixelType, float>::value, "the outputs are float");

  itkNewMacro(Self);
  itkTypeMacro(BoxMinimumMaximumImageFilter, SeparableNeighborhoodImageFilter);

  TOutputImage *
  GetMinimumOutput()
  {
    return this->GetOutput(0);
  }
  TOutputImage *
  GetMaximumOutput()
  {
    return this->GetOutput(1);
  }

protected:
  BoxMinimumMaximumImageFilter()
  {
    this->SetNumberOfRequiredOutputs(2);
    this->SetNthOutput(1, this->MakeOutput(1));
  }
  ~BoxMinimumMaximumImageFilter() override = default;
  void
  GenerateData() override;
};
} // namespace itk

#ifndef ITK_MANUAL_INSTANTIATION
#  include "itkBoxMinimumMaximumImageFilter.hxx"
#endif
#endif
