// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraVoxelLines_h
#define obscuraVoxelLines_h
#include "obscuraObscuranceKernel.h"
#include <glm/vec3.hpp>
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace obscura
{
/** \brief Parallel 3D Bresenham lines that sweep a voxel grid along one direction, every voxel on exactly one line
 * (the traversal of the obscurance sweep, thesis sec. 5.3.1).
 *
 * Let m be the direction's major axis (largest |component| in index space) and e the direction scaled so that
 * |e_m| = 1. The line template visits, at step s = 0, 1, ..., the voxel whose major coordinate is s (or n_m-1-s
 * when e_m < 0) and whose minor coordinates are round(s e_a), round(s e_b) (round: floor(x + 0.5)). Every line is
 * the template translated by (u, v) along the two minor axes. A voxel (major coordinate at step s, minor a, b)
 * therefore lies on exactly one line, u = a - round(s e_a), v = b - round(s e_b); because the template's minor
 * coordinates are monotone in s, the steps of a line inside the grid form one interval [begin, end).
 *
 * Successive steps move along +e, so a voxel reached at a later step lies further along the direction. Lines are
 * numbered with u (the minor axis of smaller memory stride) fastest, so consecutive lines are neighbours in
 * memory: a sweep in line order reuses the cache lines the previous line loaded.
 *
 * The construction and the line numbering are obscura::kernels::VoxelLineSet's (cuda/kernels), which the CUDA
 * sweep uses too: one definition of the lines for both paths. */
class VoxelLines
{
public:
  /** \param size grid size (x, y, z); \param indexDirection the direction in index space (need not be unit, not 0). */
  VoxelLines(const std::array<int, 3> & size, const glm::dvec3 & indexDirection);

  /** One line: voxel at step s (begin <= s < end) has linear index base + StepOffset(s); empty when begin == end. */
  struct Line
  {
    std::ptrdiff_t base = 0;
    int            begin = 0;
    int            end = 0;
  };
  std::size_t
  LineCount() const
  {
    return std::size_t(m_Set.countU) * std::size_t(m_Set.countV);
  }
  Line
  GetLine(std::size_t l) const;
  /** Linear offset (x fastest) of the template's voxel at step s, 0 <= s < Steps(). */
  std::ptrdiff_t
  StepOffset(int s) const
  {
    return m_Set.stepOffset[s];
  }
  const std::vector<std::ptrdiff_t> &
  StepOffsets() const
  {
    return m_Set.stepOffset;
  }
  /** Steps of the template: the grid size along the major axis. */
  int
  Steps() const
  {
    return static_cast<int>(m_Set.stepOffset.size());
  }
  int
  MajorAxis() const
  {
    return m_Set.major;
  }
  /** The direction scaled to |e_major| = 1: one step is this vector in index space. */
  const glm::dvec3 &
  Step() const
  {
    return m_Step;
  }

  /** The plain-array lines (what the CUDA sweep uploads). */
  const kernels::VoxelLineSet &
  Set() const
  {
    return m_Set;
  }

private:
  static kernels::VoxelLineSet
                        Make(const std::array<int, 3> & size, const glm::dvec3 & indexDirection);
  kernels::VoxelLineSet m_Set;
  glm::dvec3            m_Step{ 0.0 };
};
} // namespace obscura
#endif
