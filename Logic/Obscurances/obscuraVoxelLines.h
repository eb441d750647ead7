#ifndef obscuraVoxelLines_h
#define obscuraVoxelLines_h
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
 * memory: a sweep in line order reuses the cache lines the previous line loaded. */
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
    return std::size_t(m_CountU) * std::size_t(m_CountV);
  }
  Line
  GetLine(std::size_t l) const;
  /** Linear offset (x fastest) of the template's voxel at step s, 0 <= s < Steps(). */
  std::ptrdiff_t
  StepOffset(int s) const
  {
    return m_StepOffset[s];
  }
  const std::vector<std::ptrdiff_t> &
  StepOffsets() const
  {
    return m_StepOffset;
  }
  /** Steps of the template: the grid size along the major axis. */
  int
  Steps() const
  {
    return static_cast<int>(m_StepOffset.size());
  }
  int
  MajorAxis() const
  {
    return m_Major;
  }
  /** The direction scaled to |e_major| = 1: one step is this vector in index space. */
  const glm::dvec3 &
  Step() const
  {
    return m_Step;
  }

private:
  int                           m_Major = 0, m_MinorA = 1, m_MinorB = 2;
  glm::dvec3                    m_Step{ 0.0 };
  std::array<int, 3>            m_Size{};
  std::array<std::ptrdiff_t, 3> m_Stride{};
  std::vector<int>              m_A, m_B; ///< template minor coordinates per step (monotone)
  std::vector<std::ptrdiff_t>   m_StepOffset;
  int                           m_MinU = 0, m_MinV = 0, m_CountU = 0, m_CountV = 0;
};
} // namespace obscura
#endif
