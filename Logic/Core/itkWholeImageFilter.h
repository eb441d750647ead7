// SPDX-License-Identifier: BSD-3-Clause
#ifndef itkWholeImageFilter_h
#define itkWholeImageFilter_h
#include "itkImageToImageFilter.h"

namespace itk
{
/** \class WholeImageFilter
 * \brief Base of Obscura's filters that read every input whole and write every output whole.
 *
 * Rays, voxel lines and separable passes cross the whole volume, and normalisations need global extrema, so these
 * filters cannot stream: they ask for the largest possible region of every image input (a label map or a gradient
 * magnitude as well as the volume) and always produce the largest possible region of every output. Subclasses run
 * their loops with obscura::ParallelizeArray (obscuraFilterThreading.h) or ImageSource's threading, which take the
 * filter's number of work units, report its progress and honour AbortGenerateData.
 * \ingroup Obscura
 */
template <typename TInputImage, typename TOutputImage>
class ITK_TEMPLATE_EXPORT WholeImageFilter : public ImageToImageFilter<TInputImage, TOutputImage>
{
public:
  ITK_DISALLOW_COPY_AND_MOVE(WholeImageFilter);

  using Self = WholeImageFilter;
  using Superclass = ImageToImageFilter<TInputImage, TOutputImage>;
  using Pointer = SmartPointer<Self>;
  using ConstPointer = SmartPointer<const Self>;

  itkTypeMacro(WholeImageFilter, ImageToImageFilter);

protected:
  WholeImageFilter() = default;
  ~WholeImageFilter() override = default;

  /** Every image input is read whole. */
  void
  GenerateInputRequestedRegion() override
  {
    Superclass::GenerateInputRequestedRegion();
    for (unsigned int i = 0; i < this->GetNumberOfIndexedInputs(); ++i)
      if (auto * input = dynamic_cast<ImageBase<TInputImage::ImageDimension> *>(
            const_cast<DataObject *>(this->ProcessObject::GetInput(i))))
        input->SetRequestedRegionToLargestPossibleRegion();
  }
  /** Every output is produced whole. */
  void
  EnlargeOutputRequestedRegion(DataObject * output) override
  {
    Superclass::EnlargeOutputRequestedRegion(output);
    output->SetRequestedRegionToLargestPossibleRegion();
  }
};
} // namespace itk
#endif
