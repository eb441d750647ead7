// SPDX-License-Identifier: BSD-3-Clause
/** \file
 * \brief Fuzz target of the segmentation reader: a Slicer .seg.nrrd (ReadSegmentation: its Segment<N>_ keys, the
 * label map's voxels and the table's colours). A read that succeeds has a label map and a colour for each segment. */
#include "obscuraFuzzContract.h"
#include "obscuraSegmentation.h"
#include "obscuraVolumeIO.h"
#include "itkObject.h"

namespace
{
constexpr double kMaximumDeclaredVoxels = 16.0 * 1024 * 1024; // as the volume target's
/** ITK's warnings on stderr (a reader's complaints about a header it still reads) are no finding, and slow a run. */
[[maybe_unused]] const bool kQuietItk = (itk::Object::GlobalWarningDisplayOff(), true);

void
ReadAndWalk(const std::string & path)
{
  const auto io = obscura::ReadImageHeader(path);
  double     voxels = io->GetNumberOfComponents();
  for (unsigned int d = 0; d < io->GetNumberOfDimensions(); ++d)
    voxels *= static_cast<double>(io->GetDimensions(d));
  if (voxels > kMaximumDeclaredVoxels)
    return;
  const obscura::Segmentation segmentation = obscura::ReadSegmentation(path);
  if (!segmentation.labelMap || segmentation.labelMap->GetBufferedRegion().GetNumberOfPixels() == 0)
    obscura::fuzz::Violation("ReadSegmentation returned no label map");
  for (const obscura::Segment & segment : segmentation.table.segments)
    if (!segment.color || segment.label == 0)
      obscura::fuzz::Violation("ReadSegmentation returned a segment without a colour or with label 0");
}
} // namespace

extern "C" int
LLVMFuzzerTestOneInput(const std::uint8_t * data, std::size_t size)
{
  return obscura::fuzz::RunUnderContract(data, size, "input.seg.nrrd", ReadAndWalk);
}
