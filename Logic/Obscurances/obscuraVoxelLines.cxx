#include "obscuraVoxelLines.h"
#include "obscuraError.h"
#include <algorithm>
#include <cmath>

namespace obscura
{
namespace
{
/** Steps s where lo <= values[s] <= hi, for values monotone in s: an interval, found by bisection. */
void
MonotoneInterval(const std::vector<int> & values, bool increasing, int lo, int hi, int & begin, int & end)
{
  if (increasing)
  {
    begin = int(std::partition_point(values.begin(), values.end(), [lo](int x) { return x < lo; }) - values.begin());
    end = int(std::partition_point(values.begin(), values.end(), [hi](int x) { return x <= hi; }) - values.begin());
  }
  else
  {
    begin = int(std::partition_point(values.begin(), values.end(), [hi](int x) { return x > hi; }) - values.begin());
    end = int(std::partition_point(values.begin(), values.end(), [lo](int x) { return x >= lo; }) - values.begin());
  }
}
} // namespace

VoxelLines::VoxelLines(const std::array<int, 3> & size, const glm::dvec3 & d)
  : m_Size(size)
{
  if (size[0] < 1 || size[1] < 1 || size[2] < 1)
    throw Error("VoxelLines", "empty grid");
  if (!(std::isfinite(d.x) && std::isfinite(d.y) && std::isfinite(d.z)) || (d.x == 0.0 && d.y == 0.0 && d.z == 0.0))
    throw Error("VoxelLines", "the direction must be finite and non-zero");
  m_Major = 0;
  for (int i = 1; i < 3; ++i)
    if (std::abs(d[i]) > std::abs(d[m_Major]))
      m_Major = i;
  // Minor axes in axis order, so that u runs along the smaller stride.
  m_MinorA = m_Major == 0 ? 1 : 0;
  m_MinorB = m_Major == 2 ? 1 : 2;
  m_Step = d / std::abs(d[m_Major]);
  m_Stride = { 1, std::ptrdiff_t(size[0]), std::ptrdiff_t(size[0]) * size[1] };

  const int n = size[m_Major];
  m_A.resize(n);
  m_B.resize(n);
  m_StepOffset.resize(n);
  for (int s = 0; s < n; ++s)
  {
    m_A[s] = int(std::floor(s * m_Step[m_MinorA] + 0.5));
    m_B[s] = int(std::floor(s * m_Step[m_MinorB] + 0.5));
    const int major = m_Step[m_Major] > 0 ? s : n - 1 - s;
    m_StepOffset[s] = major * m_Stride[m_Major] + m_A[s] * m_Stride[m_MinorA] + m_B[s] * m_Stride[m_MinorB];
  }
  const auto [minA, maxA] = std::minmax_element(m_A.begin(), m_A.end());
  const auto [minB, maxB] = std::minmax_element(m_B.begin(), m_B.end());
  // u = a - A[s] over all grid a and template steps s.
  m_MinU = -*maxA;
  m_CountU = size[m_MinorA] + *maxA - *minA;
  m_MinV = -*maxB;
  m_CountV = size[m_MinorB] + *maxB - *minB;
}

VoxelLines::Line
VoxelLines::GetLine(std::size_t l) const
{
  const int u = m_MinU + int(l % std::size_t(m_CountU));
  const int v = m_MinV + int(l / std::size_t(m_CountU));
  int       b0, e0, b1, e1;
  MonotoneInterval(m_A, m_Step[m_MinorA] >= 0, -u, m_Size[m_MinorA] - 1 - u, b0, e0);
  MonotoneInterval(m_B, m_Step[m_MinorB] >= 0, -v, m_Size[m_MinorB] - 1 - v, b1, e1);
  Line line;
  line.begin = std::max(b0, b1);
  line.end = std::max(line.begin, std::min(e0, e1));
  line.base = u * m_Stride[m_MinorA] + v * m_Stride[m_MinorB];
  return line;
}
} // namespace obscura
