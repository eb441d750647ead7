// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraImageTypes_h
#define obscuraImageTypes_h
#include "itkImage.h"
#include "itkVector.h"

namespace obscura
{
/** Voxel data is kept in float32 (thesis volumes are 8–16 bit; float keeps HU and rescaled values exactly). */
using VolumeType = itk::Image<float, 3>;
/** Label maps: segment values 0..65535, 0 is background (Slicer's label map convention). */
using LabelMapType = itk::Image<unsigned short, 3>;
/** Accumulated per-voxel quantities (visibility and the like) are double: they sum many small terms. */
using AccumulatorImageType = itk::Image<double, 3>;
using RGBVolumeType = itk::Image<itk::Vector<float, 3>, 3>;

/** A new image of type TImage on the grid of `reference` (origin, spacing, direction, size), allocated. */
template <class TImage, class TReference>
typename TImage::Pointer
AllocateLike(const TReference * reference)
{
  auto image = TImage::New();
  image->CopyInformation(reference);
  image->SetRegions(reference->GetLargestPossibleRegion());
  image->Allocate();
  return image;
}
} // namespace obscura
#endif
