#ifndef itkSpatialImportanceImageFilter_h
#define itkSpatialImportanceImageFilter_h
#include "itkClampedGaussianImageFilter.h"

namespace itk
{
/** \class SpatialImportanceImageFilter
 * \brief The spatial importance map Delta D = G*V - V of thesis eq. 7.1: an unsharp mask of the intensities.
 *
 * G*V is ClampedGaussianImageFilter's passes with the same radius (voxels, or millimetres; sigma = R/3); the
 * difference is taken as the last pass writes each voxel, so the filter allocates one float volume. Positive values mark voxels next to a
 * denser material, negative ones voxels next to a lighter one (sec. 7.3.1). Bit-identical for any thread count.
 * \ingroup Obscura
 */
template <typename TInputImage, typename TOutputImage = Image<float, 3>>
class ITK_TEMPLATE_EXPORT SpatialImportanceImageFilter
  : public SeparableNeighborhoodImageFilter<TInputImage, TOutputImage>
{
public:
  ITK_DISALLOW_COPY_AND_MOVE(SpatialImportanceImageFilter);

  using Self = SpatialImportanceImageFilter;
  using Superclass = SeparableNeighborhoodImageFilter<TInputImage, TOutputImage>;
  using Pointer = SmartPointer<Self>;
  using ConstPointer = SmartPointer<const Self>;

  itkNewMacro(Self);
  itkTypeMacro(SpatialImportanceImageFilter, SeparableNeighborhoodImageFilter);

protected:
  SpatialImportanceImageFilter() = default;
  ~SpatialImportanceImageFilter() override = default;
  void
  GenerateData() override
  {
    const TInputImage * input = this->GetInput();
    TOutputImage * output = this->AllocateOutput(0);
    const auto r = this->GetEffectiveRadius(input);
    using obscura::separable::GaussianHalfKernel;
    obscura::separable::ClampedGaussianPasses(input->GetBufferPointer(), input->GetLargestPossibleRegion().GetSize(),
                                              GaussianHalfKernel(r[0]), GaussianHalfKernel(r[1]),
                                              GaussianHalfKernel(r[2]), output->GetBufferPointer(),
                                              this->GetMultiThreader(), true);
  }
};
} // namespace itk
#endif
