#ifndef itkSpatialImportanceImageFilter_h
#define itkSpatialImportanceImageFilter_h
#include "itkClampedGaussianImageFilter.h"

namespace itk
{
/** \class SpatialImportanceImageFilter
 * \brief The spatial importance map Delta D = G*V - V of thesis eq. 7.1: an unsharp mask of the intensities.
 *
 * G*V is ClampedGaussianImageFilter with the same radius (voxels, or millimetres; sigma = R/3); the difference is
 * taken in place in its output, so the filter allocates one float volume. Positive values mark voxels next to a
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
    auto blur = ClampedGaussianImageFilter<TInputImage, TOutputImage>::New();
    blur->SetInput(input);
    blur->SetRadius(this->GetEffectiveRadius(input));
    blur->SetNumberOfWorkUnits(this->GetNumberOfWorkUnits());
    blur->GraftOutput(this->GetOutput());
    blur->Update();
    this->GraftOutput(blur->GetOutput());
    const auto size = input->GetLargestPossibleRegion().GetSize();
    const std::size_t slice = size[0] * size[1];
    const auto * in = input->GetBufferPointer();
    float * out = this->GetOutput()->GetBufferPointer();
    this->GetMultiThreader()->ParallelizeArray(
      0, size[2],
      [&](SizeValueType z) {
        for (std::size_t i = z * slice; i < (z + 1) * slice; ++i)
          out[i] -= static_cast<float>(in[i]);
      },
      nullptr);
  }
};
} // namespace itk
#endif
