// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraVoxelLines.h"
#include "obscuraError.h"
#include <cmath>

namespace obscura
{
kernels::VoxelLineSet
VoxelLines::Make(const std::array<int, 3> & size, const glm::dvec3 & d)
{
  if (size[0] < 1 || size[1] < 1 || size[2] < 1)
    throw Error("VoxelLines", "empty grid");
  if (!(std::isfinite(d.x) && std::isfinite(d.y) && std::isfinite(d.z)) || (d.x == 0.0 && d.y == 0.0 && d.z == 0.0))
    throw Error("VoxelLines", "the direction must be finite and non-zero");
  const int    grid[3] = { size[0], size[1], size[2] };
  const double direction[3] = { d.x, d.y, d.z };
  return kernels::VoxelLineSet(grid, direction);
}

VoxelLines::VoxelLines(const std::array<int, 3> & size, const glm::dvec3 & d)
  : m_Set(Make(size, d))
  , m_Step(m_Set.step[0], m_Set.step[1], m_Set.step[2])
{}

VoxelLines::Line
VoxelLines::GetLine(std::size_t l) const
{
  Line line;
  m_Set.View().GetLine(l, line.base, line.begin, line.end);
  return line;
}
} // namespace obscura
