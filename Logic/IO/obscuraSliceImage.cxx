// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraSliceImage.h"
#include "obscuraError.h"
#include "obscuraRenderedImage.h"
#include "obscuraResources.h"
#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <sstream>

namespace obscura
{
ColorMap
ColorMap::Load(const std::string & name)
{
  const std::string path = ResourceDirectory("ColorMaps") + "/" + name + ".csv";
  std::ifstream     in(path);
  if (!in)
    throw Error(path, "cannot open the colour map");
  ColorMap map;
  map.m_Name = name;
  std::string line;
  std::getline(in, line); // header
  while (std::getline(in, line))
  {
    std::istringstream row(line);
    double             v, r, g, b;
    char               c1, c2, c3;
    if (!(row >> v >> c1 >> r >> c2 >> g >> c3 >> b))
      throw Error(path, "bad colour map row '" + line + "'");
    if (!map.m_Values.empty() && !(v > map.m_Values.back()))
      throw Error(path, "colour map values must increase");
    map.m_Values.push_back(v);
    map.m_Colors.emplace_back(r, g, b);
  }
  if (map.m_Values.size() < 2)
    throw Error(path, "a colour map needs two rows at least");
  return map;
}

glm::dvec3
ColorMap::At(double t) const
{
  if (!(t > m_Values.front()))
    return m_Colors.front();
  if (t >= m_Values.back())
    return m_Colors.back();
  const std::size_t i = std::upper_bound(m_Values.begin(), m_Values.end(), t) - m_Values.begin();
  const double      f = (t - m_Values[i - 1]) / (m_Values[i] - m_Values[i - 1]);
  return m_Colors[i - 1] + f * (m_Colors[i] - m_Colors[i - 1]);
}

std::string
ColorMap::CssGradient() const
{
  std::ostringstream css;
  css << "linear-gradient(to right";
  for (std::size_t i = 0; i < m_Values.size(); ++i)
    css << ", rgb(" << int(std::lround(255 * m_Colors[i].r)) << "," << int(std::lround(255 * m_Colors[i].g)) << ","
        << int(std::lround(255 * m_Colors[i].b)) << ") " << 100.0 * m_Values[i] << "%";
  css << ")";
  return css.str();
}

namespace
{
/** Lays the three mid-slices side by side and fills each pixel from the voxel index it shows. */
template <typename TImage>
void
DrawMidSlices(const TImage * volume, const std::function<glm::dvec3(std::size_t)> & colourOf, const std::string & path)
{
  const auto   size = volume->GetLargestPossibleRegion().GetSize();
  const auto   spacing = volume->GetSpacing();
  const double pixel = std::min({ spacing[0], spacing[1], spacing[2] });
  int          extent[3];
  for (int a = 0; a < 3; ++a)
    extent[a] = std::max(1, int(std::lround(size[a] * spacing[a] / pixel)));
  // Panels: axial (x across, y down), coronal (x across, z up), sagittal (y across, z up).
  const int     panels[3][2] = { { 0, 1 }, { 0, 2 }, { 1, 2 } };
  const int     fixedAxis[3] = { 2, 1, 0 };
  constexpr int gap = 4;
  int           width = 2 * gap, height = 0;
  for (const auto & p : panels)
  {
    width += extent[p[0]];
    height = std::max(height, extent[p[1]]);
  }
  std::vector<float> rgba(std::size_t(width) * height * 4, 0.0f);
  int                x0 = 0;
  for (int k = 0; k < 3; ++k)
  {
    const int u = panels[k][0], v = panels[k][1];
    for (int py = 0; py < extent[v]; ++py)
      for (int px = 0; px < extent[u]; ++px)
      {
        std::size_t index[3];
        index[fixedAxis[k]] = size[fixedAxis[k]] / 2;
        index[u] = std::min<std::size_t>(size[u] - 1, std::size_t((px + 0.5) * pixel / spacing[u]));
        const std::size_t j = std::min<std::size_t>(size[v] - 1, std::size_t((py + 0.5) * pixel / spacing[v]));
        index[v] = v == 2 ? size[v] - 1 - j : j; // superior up
        const glm::dvec3 c = colourOf(index[0] + size[0] * (index[1] + size[1] * index[2]));
        float *          out = &rgba[(std::size_t(py) * width + x0 + px) * 4];
        for (int ch = 0; ch < 3; ++ch)
          out[ch] = static_cast<float>(std::clamp(c[ch], 0.0, 1.0));
        out[3] = 1.0f;
      }
    x0 += extent[u] + gap;
  }
  WriteRenderedImage(rgba, width, height, path);
}
} // namespace

ValueRange
WriteMidSlices(const VolumeType * volume, const ColorMap & map, const std::string & path)
{
  const float *     v = volume->GetBufferPointer();
  const std::size_t n = volume->GetLargestPossibleRegion().GetNumberOfPixels();
  ValueRange        range{ std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity() };
  for (std::size_t i = 0; i < n; ++i)
    if (!std::isnan(v[i]))
    {
      range.minimum = std::min(range.minimum, double(v[i]));
      range.maximum = std::max(range.maximum, double(v[i]));
    }
  if (!(range.minimum <= range.maximum)) // all NaN
    range = { 0.0, 0.0 };
  const double span = range.maximum - range.minimum;
  DrawMidSlices(
    volume,
    [&](std::size_t i) {
      if (std::isnan(v[i]))
        return glm::dvec3(0.0);
      return map.At(span > 0.0 ? (v[i] - range.minimum) / span : 0.5);
    },
    path);
  return range;
}

void
WriteMidSlices(const RGBVolumeType * volume, const std::string & path)
{
  const auto * p = volume->GetBufferPointer();
  DrawMidSlices(
    volume, [&](std::size_t i) { return glm::dvec3(p[i][0], p[i][1], p[i][2]); }, path);
}
} // namespace obscura
