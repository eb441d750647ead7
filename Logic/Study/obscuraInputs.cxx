// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraInputs.h"
#include <algorithm>
#include "obscuraError.h"
#include "obscuraSegmentation.h"
#include "itkMinimumMaximumImageCalculator.h"
#include <iomanip>
#include <sstream>

namespace obscura
{
bool
IsPresetName(const std::string & tf)
{
  return tf.find('/') == std::string::npos && tf.find(".json") == std::string::npos;
}

TransferFunction
LoadTransferFunction(const std::string & presetOrPath)
{
  return IsPresetName(presetOrPath) ? TransferFunction::Preset(presetOrPath)
                                    : TransferFunction::ReadVolumePropertyJson(presetOrPath);
}

Classification
ClassifyVolume(const TransferFunction & tf, const VolumeType * volume, const std::string & tfName,
               const std::string & volumeName)
{
  auto mm = itk::MinimumMaximumImageCalculator<VolumeType>::New();
  mm->SetImage(volume);
  mm->Compute();
  const double   lo = mm->GetMinimum(), hi = mm->GetMaximum() > lo ? mm->GetMaximum() : lo + 1.0;
  Classification c = tf.BuildClassification(lo, hi);
  if (c.FullyTransparent())
  {
    std::ostringstream range;
    range << std::setprecision(6) << lo << ".." << hi;
    throw Error(tfName,
                "gives zero opacity over the whole intensity range of " + volumeName + " (" + range.str() +
                  "): nothing would be visible");
  }
  return c;
}

std::vector<unsigned short>
LabelsPresent(const LabelMapType * labels)
{
  std::vector<bool>      present(65536, false);
  const unsigned short * p = labels->GetBufferPointer();
  const std::size_t      n = labels->GetLargestPossibleRegion().GetNumberOfPixels();
  for (std::size_t i = 0; i < n; ++i)
    present[p[i]] = true;
  std::vector<unsigned short> out;
  for (int l = 1; l < 65536; ++l)
    if (present[l])
      out.push_back(static_cast<unsigned short>(l));
  return out;
}

LabelMapType::Pointer
LoadMask(const std::string & path, const std::string & segments, const VolumeType * volume,
         std::vector<unsigned short> & selection, LabelTable * table)
{
  Segmentation          seg = ReadSegmentation(path);
  LabelMapType::Pointer labels = ResampleLabelMapToVolume(seg.labelMap, volume);
  selection.clear();
  if (!segments.empty())
    selection = SelectSegments(seg.table, segments);
  else
    for (const Segment & s : seg.table.segments)
      selection.push_back(s.label);
  if (selection.empty()) // a label map without a table: every non-zero label present
    selection = LabelsPresent(labels);
  CheckMaskOverlap(labels, selection, path);
  if (table)
  {
    *table = seg.table;
    for (unsigned short l : selection)
      if (std::none_of(table->segments.begin(), table->segments.end(), [l](const Segment & t) { return t.label == l; }))
        table->segments.push_back({ std::to_string(l), l, std::nullopt, SegmentColorSource::None });
  }
  return labels;
}

double
CheckMaskInObject(const LabelMapType * labels, const std::vector<unsigned short> & selection,
                  const std::vector<std::uint8_t> & object, const std::string & maskPath,
                  const std::string & volumePath)
{
  const std::size_t n = labels->GetBufferedRegion().GetNumberOfPixels();
  if (object.size() != n)
    throw Error(maskPath, "the object map is not on the mask's grid");
  std::vector<std::uint8_t> selected(65536, 0);
  for (unsigned short l : selection)
    selected[l] = 1;
  const unsigned short * l = labels->GetBufferPointer();
  std::size_t            inside = 0, all = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (selected[l[i]])
    {
      ++all;
      inside += object[i] != 0;
    }
  const double share = all ? double(inside) / double(all) : 0.0;
  if (share < kMinimumMaskShareInObject)
  {
    std::ostringstream text;
    text << "only " << std::fixed << std::setprecision(1) << 100.0 * share
         << "% of the selected segments' voxels lie inside the object of " << volumePath
         << " (its non-background voxels; at least " << 100.0 * kMinimumMaskShareInObject
         << "% must): the mask does not belong to this study (another space or another subject?)";
    throw Error(maskPath, text.str());
  }
  return share;
}
} // namespace obscura
