// SPDX-License-Identifier: BSD-3-Clause
#ifndef itkClampedGaussianImageFilter_h
#define itkClampedGaussianImageFilter_h
#include "itkSeparableNeighborhoodImageFilter.h"

namespace itk
{
/** \class ClampedGaussianImageFilter
 * \brief Gaussian blur G*V with a kernel of radius R voxels, sigma = R/3, as the thesis defines it (sec. 7.3.2).
 *
 * The 1D kernel is sampled at voxel centres over [-R, R] and normalised to sum 1; borders are clamped (the edge
 * voxel is replicated, like CUDA's clamp address mode the thesis uses). Three separable passes, x, y, z
 * (obscura::kernels::ClampedGaussianOn), through one scratch volume. A radius of 0 on an axis leaves that axis
 * unfiltered. Accumulation is in float (weights sum to 1: no cancellation).
 *
 * Compared with ITK: DiscreteGaussianImageFilter with variance (R/3)^2 and maximum kernel width 2R+1 computes the
 * same blur with a kernel normalised after truncation but with zero-flux Neumann borders; the recursive Gaussian
 * is untruncated. Threaded with ITK's multi-threader (the filter's number of work units, its progress and abort);
 * bit-identical for any number of work units.
 *
 * SpatialImportanceImageFilter is this filter with SubtractInput on (G*V - V, subtracted as the last pass writes
 * each voxel); the flag is protected so that a ClampedGaussianImageFilter is always a blur.
 * \ingroup Obscura
 */
template <typename TInputImage, typename TOutputImage = Image<float, 3>>
class ITK_TEMPLATE_EXPORT ClampedGaussianImageFilter
  : public SeparableNeighborhoodImageFilter<TInputImage, TOutputImage>
{
public:
  ITK_DISALLOW_COPY_AND_MOVE(ClampedGaussianImageFilter);

  using Self = ClampedGaussianImageFilter;
  using Superclass = SeparableNeighborhoodImageFilter<TInputImage, TOutputImage>;
  using Pointer = SmartPointer<Self>;
  using ConstPointer = SmartPointer<const Self>;
  using typename Superclass::RadiusType;

  static_assert(std::is_same<typename TOutputImage::PixelType, float>::value, "the output is float");

  itkNewMacro(Self);
  itkTypeMacro(ClampedGaussianImageFilter, SeparableNeighborhoodImageFilter);

protected:
  ClampedGaussianImageFilter() = default;
  ~ClampedGaussianImageFilter() override = default;
  void
  PrintSelf(std::ostream & os, Indent indent) const override;
  void
  GenerateData() override;

  /** Output G*V - V instead of G*V (SpatialImportanceImageFilter). */
  itkSetMacro(SubtractInput, bool);
  itkGetConstMacro(SubtractInput, bool);

private:
  bool m_SubtractInput{ false };
};
} // namespace itk

#ifndef ITK_MANUAL_INSTANTIATION
#  include "itkClampedGaussianImageFilter.hxx"
#endif
#endif
