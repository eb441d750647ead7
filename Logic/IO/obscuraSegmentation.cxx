// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraSegmentation.h"

#include "obscuraError.h"
#include "obscuraVolumeIO.h"

#include "itkIdentityTransform.h"
#include "itkImageRegionConstIteratorWithIndex.h"
#include "itkMetaDataObject.h"
#include "itkNearestNeighborInterpolateImageFunction.h"
#include "itkResampleImageFilter.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <sstream>
#include <sys/stat.h>

namespace obscura
{
namespace
{
bool
Exists(const std::string & path)
{
  struct stat st;
  return ::stat(path.c_str(), &st) == 0;
}

/** Parses a whole string as an integer label 0..65535; false otherwise. */
bool
ParseLabel(const std::string & text, unsigned short & label)
{
  if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos || text.size() > 5)
    return false;
  const unsigned long v = std::stoul(text);
  label = static_cast<unsigned short>(v);
  return v <= 65535;
}

/** The value of a string key of a metadata dictionary, or "" when absent. */
std::string
GetString(const itk::MetaDataDictionary & dict, const std::string & key)
{
  std::string value;
  itk::ExposeMetaData<std::string>(dict, key, value);
  return value;
}

/** Adds a segment, refusing a label used twice: a label map voxel cannot belong to two segments. */
void
AddSegment(LabelTable & table, Segment segment, const std::string & where)
{
  for (const Segment & s : table.segments)
    if (s.label == segment.label)
      throw Error(where,
                  "label value " + std::to_string(segment.label) + " is used by both '" + s.name + "' and '" +
                    segment.name + "'");
  table.segments.push_back(std::move(segment));
}

LabelTable
ReadTextTable(const std::string & path)
{
  std::ifstream in(path);
  if (!in)
    throw Error(path, "cannot open label table");
  LabelTable table;
  table.source = path;
  std::string line;
  for (int lineNumber = 1; std::getline(in, line); ++lineNumber)
  {
    std::istringstream fields(line);
    std::string        valueText, name;
    if (!(fields >> valueText) || valueText[0] == '#')
      continue;
    const std::string where = path + ":" + std::to_string(lineNumber);
    unsigned short    label = 0;
    if (!ParseLabel(valueText, label) || !(fields >> name))
    {
      std::string shown; // a carriage return (a stray one: CRLF lines read fine) shown, not printed
      for (const char c : line)
        shown += c == '\r' ? std::string("\\r") : std::string(1, c);
      throw Error(where, "expected '<label value 0..65535> <name>', got '" + shown + "'");
    }
    if (label != 0)
      AddSegment(table, { name, label, std::nullopt }, where);
  }
  if (table.segments.empty())
    throw Error(path, "label table has no segments");
  return table;
}

/** Slicer's legacy multi-layer files are 4D (or vector-valued in ITK's view): one layer per component. */
void
CheckSingleLayer(const itk::ImageIOBase * io, const std::string & path)
{
  const unsigned int layers =
    io->GetNumberOfDimensions() > 3 ? static_cast<unsigned int>(io->GetDimensions(0)) : io->GetNumberOfComponents();
  if (io->GetNumberOfDimensions() > 3 || io->GetNumberOfComponents() > 1)
    throw Error(path,
                "is a multi-layer segmentation (" + std::to_string(layers) +
                  " layers, overlapping segments); only single-layer (3D label map) .seg.nrrd is supported");
}

LabelTable
ReadSegNrrdTable(const std::string & path)
{
  itk::ImageIOBase::Pointer io = ReadImageHeader(path);
  CheckSingleLayer(io, path);
  const itk::MetaDataDictionary & dict = io->GetMetaDataDictionary();
  LabelTable                      table;
  table.source = path;
  for (int n = 0;; ++n)
  {
    const std::string prefix = "Segment" + std::to_string(n) + "_";
    if (!dict.HasKey(prefix + "ID") && !dict.HasKey(prefix + "Name"))
      break;
    const std::string layer = GetString(dict, prefix + "Layer");
    if (!layer.empty() && layer != "0")
      throw Error(
        path, "segment " + std::to_string(n) + " is on layer " + layer + "; only single-layer .seg.nrrd is supported");
    Segment segment;
    segment.name = GetString(dict, prefix + "Name");
    const std::string labelText = GetString(dict, prefix + "LabelValue");
    if (labelText.empty())
      segment.label = static_cast<unsigned short>(n + 1);
    else if (!ParseLabel(labelText, segment.label) || segment.label == 0)
      throw Error(path, prefix + "LabelValue '" + labelText + "' is not a label value 1..65535");
    std::array<double, 3> rgb;
    std::istringstream    color(GetString(dict, prefix + "Color"));
    if (color >> rgb[0] >> rgb[1] >> rgb[2])
    {
      segment.color = rgb;
      segment.colorSource = SegmentColorSource::Segmentation;
    }
    AddSegment(table, std::move(segment), path);
  }
  if (table.segments.empty())
    throw Error(path, "has no Segment0_* keys: not a Slicer segmentation");
  return table;
}

/** Golden-angle hues: neighbouring labels get clearly different, reproducible colors. */
std::array<double, 3>
DefaultColor(unsigned short label)
{
  const double h = std::fmod(label * 0.618033988749895, 1.0) * 6.0;
  const double s = 0.6, v = 0.9;
  const double f = h - std::floor(h), p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
  switch (static_cast<int>(h))
  {
    case 0:
      return { v, t, p };
    case 1:
      return { q, v, p };
    case 2:
      return { p, v, t };
    case 3:
      return { p, q, v };
    case 4:
      return { t, p, v };
    default:
      return { v, p, q };
  }
}

/** Per label, the bounding box of its voxels in index space: {i0, i1, j0, j1, k0, k1}. */
std::map<unsigned short, std::array<long, 6>>
LabelExtents(const LabelMapType * labelMap)
{
  std::map<unsigned short, std::array<long, 6>> extents;
  for (itk::ImageRegionConstIteratorWithIndex<LabelMapType> it(labelMap, labelMap->GetBufferedRegion()); !it.IsAtEnd();
       ++it)
  {
    if (it.Get() == 0)
      continue;
    const auto index = it.GetIndex();
    auto       found = extents.find(it.Get());
    if (found == extents.end())
    {
      extents[it.Get()] = { index[0], index[0], index[1], index[1], index[2], index[2] };
      continue;
    }
    for (int d = 0; d < 3; ++d)
    {
      found->second[2 * d] = std::min<long>(found->second[2 * d], index[d]);
      found->second[2 * d + 1] = std::max<long>(found->second[2 * d + 1], index[d]);
    }
  }
  return extents;
}
} // namespace

LabelTable
ReadLabelTable(const std::string & path)
{
  return HasExtension(path, ".nrrd") ? ReadSegNrrdTable(path) : ReadTextTable(path);
}

Segmentation
ReadSegmentation(const std::string & path)
{
  Segmentation result;
  if (HasExtension(path, ".seg.nrrd"))
  {
    result.table = ReadSegNrrdTable(path);
    result.labelMap = ReadLabelMap(path);
    AssignSegmentColors(result.table, FindLookupTable(path));
    return result;
  }
  result.labelMap = ReadLabelMap(path);
  std::vector<std::string> sidecars{ path + ".txt" };
  if (HasExtension(path, ".gz"))
    sidecars.push_back(path.substr(0, path.size() - 3) + ".txt");
  for (const std::string & sidecar : sidecars)
    if (Exists(sidecar))
    {
      result.table = ReadTextTable(sidecar);
      AssignSegmentColors(result.table, FindLookupTable(path));
      return result;
    }
  std::set<unsigned short>        present;
  const LabelMapType::PixelType * p = result.labelMap->GetBufferPointer();
  present.insert(p, p + result.labelMap->GetBufferedRegion().GetNumberOfPixels());
  present.erase(0);
  result.table.source = path;
  for (unsigned short label : present)
    result.table.segments.push_back({ "Label_" + std::to_string(label), label, std::nullopt });
  AssignSegmentColors(result.table, FindLookupTable(path));
  return result;
}

std::array<std::array<double, 3>, 256>
ReadLookupTable(const std::string & path)
{
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw Error(path, "cannot open colour table");
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (bytes.size() != 768)
    throw Error(path,
                "is " + std::to_string(bytes.size()) +
                  " bytes; a binary colour table (.lut) is 768: 256 red, 256 green, 256 blue bytes");
  std::array<std::array<double, 3>, 256> lut;
  for (int i = 0; i < 256; ++i)
    for (int c = 0; c < 3; ++c)
      lut[i][c] = static_cast<unsigned char>(bytes[256 * c + i]) / 255.0;
  return lut;
}

std::string
FindLookupTable(const std::string & labelMapPath)
{
  std::vector<std::string> candidates{ labelMapPath + ".lut" };
  if (HasExtension(labelMapPath, ".gz"))
    candidates.push_back(labelMapPath.substr(0, labelMapPath.size() - 3) + ".lut");
  for (const std::string & candidate : candidates)
    if (Exists(candidate))
      return candidate;
  return "";
}

const std::vector<std::array<double, 3>> &
CategoricalPalette()
{
  // Okabe & Ito (2008), "Color Universal Design", in 8-bit sRGB as published.
  static const std::vector<std::array<double, 3>> palette = [] {
    const int rgb[7][3] = { { 230, 159, 0 }, { 86, 180, 233 }, { 0, 158, 115 },  { 240, 228, 66 },
                            { 0, 114, 178 }, { 213, 94, 0 },   { 204, 121, 167 } };
    std::vector<std::array<double, 3>> out;
    for (const auto & c : rgb)
      out.push_back({ c[0] / 255.0, c[1] / 255.0, c[2] / 255.0 });
    return out;
  }();
  return palette;
}

void
AssignSegmentColors(LabelTable & table, const std::string & lookupTable)
{
  std::optional<std::array<std::array<double, 3>, 256>> lut;
  if (!lookupTable.empty())
    lut = ReadLookupTable(lookupTable);
  std::vector<unsigned short> labels;
  for (const Segment & s : table.segments)
    labels.push_back(s.label);
  std::sort(labels.begin(), labels.end());
  const auto & palette = CategoricalPalette();
  for (Segment & s : table.segments)
  {
    if (s.color)
      continue;
    if (lut && s.label < 256)
    {
      s.color = (*lut)[s.label];
      s.colorSource = SegmentColorSource::LookupTable;
      continue;
    }
    const std::size_t rank = std::lower_bound(labels.begin(), labels.end(), s.label) - labels.begin();
    s.color = palette[rank % palette.size()];
    s.colorSource = SegmentColorSource::Palette;
  }
}

void
WriteSegmentation(const LabelMapType * labelMap, const LabelTable & table, const std::string & path)
{
  if (!HasExtension(path, ".seg.nrrd"))
    throw Error(path, "a segmentation is written as .seg.nrrd");
  if (!labelMap)
    throw Error(path, "no label map to write");

  const auto              extents = LabelExtents(labelMap);
  itk::MetaDataDictionary dict;
  itk::EncapsulateMetaData<std::string>(dict, "Segmentation_MasterRepresentation", "Binary labelmap");
  itk::EncapsulateMetaData<std::string>(dict, "Segmentation_ContainedRepresentationNames", "Binary labelmap|");
  itk::EncapsulateMetaData<std::string>(dict, "Segmentation_ReferenceImageExtentOffset", "0 0 0");
  for (std::size_t n = 0; n < table.segments.size(); ++n)
  {
    const Segment &             segment = table.segments[n];
    const std::string           prefix = "Segment" + std::to_string(n) + "_";
    const std::array<double, 3> rgb = segment.color ? *segment.color : DefaultColor(segment.label);
    std::ostringstream          color, extent;
    color << rgb[0] << " " << rgb[1] << " " << rgb[2];
    const auto found = extents.find(segment.label);
    if (found == extents.end())
      extent << "0 -1 0 -1 0 -1";
    else
      for (int i = 0; i < 6; ++i)
        extent << (i ? " " : "") << found->second[i];
    itk::EncapsulateMetaData<std::string>(dict, prefix + "ID", "Segment_" + std::to_string(segment.label));
    itk::EncapsulateMetaData<std::string>(dict, prefix + "Name", segment.name);
    itk::EncapsulateMetaData<std::string>(dict, prefix + "NameAutoGenerated", "0");
    itk::EncapsulateMetaData<std::string>(dict, prefix + "LabelValue", std::to_string(segment.label));
    itk::EncapsulateMetaData<std::string>(dict, prefix + "Layer", "0");
    itk::EncapsulateMetaData<std::string>(dict, prefix + "Color", color.str());
    itk::EncapsulateMetaData<std::string>(dict,
                                          prefix + "ColorAutoGenerated",
                                          segment.color && segment.colorSource != SegmentColorSource::Palette ? "0"
                                                                                                              : "1");
    itk::EncapsulateMetaData<std::string>(dict, prefix + "Extent", extent.str());
  }

  // A view sharing the caller's voxels (the writer only reads them) that carries the segmentation keys, so the
  // caller's image and its dictionary are left as they are.
  auto view = LabelMapType::New();
  view->CopyInformation(labelMap);
  view->SetRegions(labelMap->GetBufferedRegion());
  view->SetPixelContainer(const_cast<LabelMapType::PixelContainer *>(labelMap->GetPixelContainer()));
  view->SetMetaDataDictionary(dict);
  WriteImage<LabelMapType>(view, path);
}

std::vector<unsigned short>
SelectSegments(const LabelTable & table, const std::string & spec)
{
  auto validNames = [&table]() {
    std::string names;
    for (std::size_t i = 0; i < table.segments.size() && i < 5; ++i)
      names += (i ? ", " : "") + table.segments[i].name;
    return names + " (" + std::to_string(table.segments.size()) + " segments in all)";
  };
  std::vector<unsigned short> selection;
  std::istringstream          items(spec);
  std::string                 item;
  while (std::getline(items, item, ','))
  {
    const auto first = item.find_first_not_of(" \t");
    if (first == std::string::npos)
      continue;
    item = item.substr(first, item.find_last_not_of(" \t") - first + 1);
    unsigned short value = 0;
    const bool     isValue = ParseLabel(item, value);
    const auto     found = std::find_if(table.segments.begin(), table.segments.end(), [&](const Segment & s) {
      return isValue ? s.label == value : s.name == item;
    });
    if (found == table.segments.end())
      throw Error(table.source,
                  "no segment " + std::string(isValue ? "with label value " : "named ") + "'" + item +
                    "'; valid names include " + validNames());
    if (std::find(selection.begin(), selection.end(), found->label) == selection.end())
      selection.push_back(found->label);
  }
  if (selection.empty())
    throw Error(table.source, "empty segment selection '" + spec + "'; valid names include " + validNames());
  return selection;
}

LabelMapType::Pointer
ResampleLabelMapToVolume(const LabelMapType * mask, const VolumeType * volume)
{
  using ResampleType = itk::ResampleImageFilter<LabelMapType, LabelMapType, double>;
  auto resample = ResampleType::New();
  resample->SetInput(mask);
  resample->SetTransform(itk::IdentityTransform<double, 3>::New());
  resample->SetInterpolator(itk::NearestNeighborInterpolateImageFunction<LabelMapType, double>::New());
  resample->SetOutputParametersFromImage(volume);
  resample->SetDefaultPixelValue(0);
  resample->Update();
  return resample->GetOutput();
}

std::size_t
CheckMaskOverlap(const LabelMapType * resampled, const std::vector<unsigned short> & selection,
                 const std::string & maskPath)
{
  if (selection.empty())
    throw Error(maskPath, "no segment selected");
  std::vector<bool> selected(65536, false);
  std::string       labels;
  for (unsigned short label : selection)
  {
    selected[label] = true;
    labels += (labels.empty() ? "" : ", ") + std::to_string(label);
  }
  std::size_t                     count = 0;
  const LabelMapType::PixelType * p = resampled->GetBufferPointer();
  const std::size_t               n = resampled->GetBufferedRegion().GetNumberOfPixels();
  for (std::size_t i = 0; i < n; ++i)
    count += selected[p[i]] ? 1 : 0;
  if (count == 0)
    throw Error(maskPath, "the selected segments (labels " + labels + ") do not overlap the volume");
  return count;
}
} // namespace obscura
