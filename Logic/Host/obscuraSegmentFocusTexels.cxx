// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraSegmentFocusTexels.h"
#include "obscuraError.h"
#include "obscuraFocusContextColors.h"
#include "obscuraSegmentation.h"
#include <itkSignedMaurerDistanceMapImageFilter.h>
#include <algorithm>
#include <cmath>
#include <string>

namespace obscura::host
{
std::vector<int>
FocusSelection(const LabelMapType * map, const std::vector<int> & focusLabels)
{
  const unsigned short * l = map->GetBufferPointer();
  const std::size_t      n = map->GetLargestPossibleRegion().GetNumberOfPixels();
  std::vector<int>       selection = focusLabels;
  if (selection.empty())
  {
    std::vector<bool> seen(65536, false);
    for (std::size_t i = 0; i < n; ++i)
      seen[l[i]] = true;
    for (int v = 1; v < 65536; ++v)
      if (seen[v])
        selection.push_back(v);
  }
  for (int label : selection)
    if (label <= 0 || label > 65535)
      throw Error("label map", "focus label " + std::to_string(label) + " is not a label value");
  return selection;
}

std::vector<unsigned char>
SegmentColourTexels(const VolumeType * volume, const LabelMapType * map, const std::vector<int> & selection,
                    const std::map<int, std::array<double, 3>> & colours)
{
  // Each focus segment's colour: the caller's, else the palette's in selection order (as ObscuraRender without a
  // colour table).
  const auto &         palette = CategoricalPalette();
  std::vector<Segment> segments;
  for (std::size_t k = 0; k < selection.size(); ++k)
  {
    Segment s;
    s.label = static_cast<unsigned short>(selection[k]);
    s.name = std::to_string(selection[k]);
    const auto given = colours.find(selection[k]);
    s.color = given != colours.end() ? given->second : palette[k % palette.size()];
    segments.push_back(s);
  }
  const std::size_t n = map->GetLargestPossibleRegion().GetNumberOfPixels();
  const float *     v = volume->GetBufferPointer();
  const auto [lo, hi] = std::minmax_element(v, v + n);
  const RGBVolumeType::Pointer rgb =
    FocusColorModulation(volume, map, segments, IntensityAxis::Uniform(*lo, *hi > *lo ? *hi : *lo + 1.0, 256));
  const float *              c = reinterpret_cast<const float *>(rgb->GetBufferPointer());
  std::vector<unsigned char> bytes(4 * n, 255);
  for (std::size_t i = 0; i < n; ++i)
    for (int ch = 0; ch < 3; ++ch)
      bytes[4 * i + ch] = static_cast<unsigned char>(std::lround(std::clamp(c[3 * i + ch], 0.0f, 1.0f) * 255.0f));
  return bytes;
}

std::vector<float>
FocusDistanceTexels(const LabelMapType * map, const std::vector<int> & selection)
{
  const unsigned short * l = map->GetBufferPointer();
  const std::size_t      n = map->GetLargestPossibleRegion().GetNumberOfPixels();
  std::vector<bool>      inFocus(65536, false);
  for (int s : selection)
    inFocus[s] = true;
  using MaskType = itk::Image<unsigned char, 3>;
  auto mask = MaskType::New();
  mask->CopyInformation(map);
  mask->SetRegions(map->GetLargestPossibleRegion());
  mask->Allocate();
  for (std::size_t i = 0; i < n; ++i)
    mask->GetBufferPointer()[i] = inFocus[l[i]] ? 1 : 0;
  using DistanceType = itk::Image<float, 3>;
  auto distance = itk::SignedMaurerDistanceMapImageFilter<MaskType, DistanceType>::New();
  distance->SetInput(mask);
  distance->SetUseImageSpacing(true);
  distance->SetSquaredDistance(false);
  distance->SetInsideIsPositive(false);
  distance->Update();
  const float *      d = distance->GetOutput()->GetBufferPointer();
  std::vector<float> values(2 * n);
  for (std::size_t i = 0; i < n; ++i)
  {
    values[2 * i] = mask->GetBufferPointer()[i] ? 1.0f : 0.0f;
    values[2 * i + 1] = mask->GetBufferPointer()[i] ? 0.0f : std::max(d[i], 0.0f);
  }
  return values;
}
} // namespace obscura::host
