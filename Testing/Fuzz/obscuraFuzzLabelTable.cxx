// SPDX-License-Identifier: BSD-3-Clause
/** \file
 * \brief Fuzz target of the text label tables shipped beside atlases (ReadLabelTable on "<value> <name>" lines). A
 * table read has at least one segment, each with a name and a label in 1..65535, no label twice. */
#include "obscuraFuzzContract.h"
#include "obscuraSegmentation.h"

#include <set>

namespace
{
void
ReadAndWalk(const std::string & path)
{
  const obscura::LabelTable table = obscura::ReadLabelTable(path);
  std::set<unsigned short>  labels;
  for (const obscura::Segment & segment : table.segments)
    if (segment.label == 0 || segment.name.empty() || !labels.insert(segment.label).second)
      obscura::fuzz::Violation("ReadLabelTable returned label 0, an empty name or a label twice");
  if (labels.empty())
    obscura::fuzz::Violation("ReadLabelTable returned an empty table");
}
} // namespace

extern "C" int
LLVMFuzzerTestOneInput(const std::uint8_t * data, std::size_t size)
{
  return obscura::fuzz::RunUnderContract(data, size, "input.nii.txt", ReadAndWalk);
}
