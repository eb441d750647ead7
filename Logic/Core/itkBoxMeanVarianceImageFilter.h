// SPDX-License-Identifier: BSD-3-Clause
#ifndef itkBoxMeanVarianceImageFilter_h
#define itkBoxMeanVarianceImageFilter_h
#include "itkSeparableNeighborhoodImageFilter.h"

namespace itk
{
/** \class BoxMeanVarianceImageFilter
 * \brief Mean E[v] and variance E[v^2] - E[v]^2 over the (2R+1)^3 box around every voxel (box truncated to the
 * volume), in O(1) per voxel whatever R, computed without cancellation.
 *
 * The moments of the CDF reconstruction and of the Gaussian CDF (thesis eqs. 6.7-6.9) and of the variance
 * opacity modulation (eq. 6.13). E[v^2] - E[v]^2 in float loses everything on CT: at 1000 HU E[v^2] is 10^6 and
 * float keeps 0.06 of it, far more than the variance of a flat region. Here:
 * - x and y run per slice in double on v - r, r the slice mean (a shift by a reference value), with block sums
 *   (obscura::kernels::WindowReduceLanes) so no sum runs over more than two blocks of 2R+1 terms;
 * - between the passes a voxel keeps its xy-box mean as the deviation from its own value, m - v (float, exact
 *   where the neighbourhood is flat and relative to the local spread elsewhere), and the xy-box variance (float,
 *   positive: no cancellation);
 * - z combines the slices in double, again shifted (by the column mean), as mean of variances plus variance of
 *   means (the xy-boxes of one column hold the same number of voxels).
 * Output 0 is the mean, output 1 the variance (population, divided by the voxel count; >= 0). With
 * ComputeVariance off only the mean is computed and output 1 stays empty. Bit-identical for any thread count.
 * \ingroup Obscura
 */
template <typename TInputImage, typename TOutputImage = Image<float, 3>>
class ITK_TEMPLATE_EXPORT BoxMeanVarianceImageFilter
  : public SeparableNeighborhoodImageFilter<TInputImage, TOutputImage>
{
public:
  ITK_DISALLOW_COPY_AND_MOVE(BoxMeanVarianceImageFilter);

  using Self = BoxMeanVarianceImageFilter;
  using Superclass = SeparableNeighborhoodImageFilter<TInputImage, TOutputImage>;
  using Pointer = SmartPointer<Self>;
  using ConstPointer = SmartPointer<const Self>;
  using typename Superclass::RadiusType;

  static_assert(std::is_same<typename TOutputImage::PixelType, float>::value, "the outputs are float");

  itkNewMacro(Self);
  itkTypeMacro(BoxMeanVarianceImageFilter, SeparableNeighborhoodImageFilter);

  itkSetMacro(ComputeVariance, bool);
  itkGetConstMacro(ComputeVariance, bool);
  itkBooleanMacro(ComputeVariance);

  TOutputImage *
  GetMeanOutput()
  {
    return this->GetOutput(0);
  }
  TOutputImage *
  GetVarianceOutput()
  {
    return this->GetOutput(1);
  }

protected:
  BoxMeanVarianceImageFilter()
  {
    this->SetNumberOfRequiredOutputs(2);
    this->SetNthOutput(1, this->MakeOutput(1));
  }
  ~BoxMeanVarianceImageFilter() override = default;
  void
  PrintSelf(std::ostream & os, Indent indent) const override
  {
    Superclass::PrintSelf(os, indent);
    os << indent << "ComputeVariance: " << m_ComputeVariance << std::endl;
  }
  void
  GenerateData() override;

private:
  bool m_ComputeVariance{ true };
};
} // namespace itk

#ifndef ITK_MANUAL_INSTANTIATION
#  include "itkBoxMeanVarianceImageFilter.hxx"
#endif
#endif
