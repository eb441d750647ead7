// SPDX-License-Identifier: BSD-3-Clause
#ifndef itkSpatialImportanceImageFilter_h
#define itkSpatialImportanceImageFilter_h
#include "itkClampedGaussianImageFilter.h"

namespace itk
{
/** \class SpatialImportanceImageFilter
 * \brief The spatial importance map Delta D = G*V - V of thesis eq. 7.1: an unsharp mask of the intensities.
 *
 * ClampedGaussianImageFilter with its one difference switched on: the same radius (voxels, or millimetres;
 * sigma = R/3) and passes, the difference taken as the last pass writes each voxel, so the filter allocates one
 * float volume. Positive values mark voxels next to a denser material, negative ones voxels next to a lighter one
 * (sec. 7.3.1). Bit-identical for any number of work units.
 * \ingroup Obscura
 */
template <typename TInputImage, typename TOutputImage = Image<float, 3>>
class ITK_TEMPLATE_EXPORT SpatialImportanceImageFilter : public ClampedGaussianImageFilter<TInputImage, TOutputImage>
{
public:
  ITK_DISALLOW_COPY_AND_MOVE(SpatialImportanceImageFilter);

  using Self = SpatialImportanceImageFilter;
  using Superclass = ClampedGaussianImageFilter<TInputImage, TOutputImage>;
  using Pointer = SmartPointer<Self>;
  using ConstPointer = SmartPointer<const Self>;

  itkNewMacro(Self);
  itkTypeMacro(SpatialImportanceImageFilter, ClampedGaussianImageFilter);

protected:
  SpatialImportanceImageFilter() { this->SetSubtractInput(true); }
  ~SpatialImportanceImageFilter() override = default;
};
} // namespace itk
#endif
