// SPDX-License-Identifier: BSD-3-Clause
/** \file
 * \brief Fuzz target of the segmentation reader: a Slicer .seg.nrrd (ReadSegmentation: its Segment<N>_ keys, the
 * label map's voxels and the table's colours). A read that succeeds has a label map and a colour for each segment. */
#include "obscuraFuzzContract.h"
#include "obscuraFuzzImageHeader.h"
#include "obscuraSegmentation.h"

namespace
{
void
ReadAndWalk(const std::string & path)
{
  if (obscura::fuzz::DeclaresTooManyVoxels(path))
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
