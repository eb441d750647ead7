// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraViewpointSphere_h
#define obscuraViewpointSphere_h
#include <glm/vec3.hpp>
#include <array>
#include <vector>

namespace obscura
{
/** \brief The sphere of viewpoints: a subdivided icosahedron (thesis sec. 2.9, 3.3).
 *
 * Subdividing every triangle of the icosahedron into four k times gives 10*4^k + 2 almost evenly spaced
 * directions: 12, 42, 162, 642 and 2562. The order is deterministic (the 12 icosahedron vertices first, then each
 * level's edge midpoints in edge order), so a viewpoint index means the same direction on every run and machine.
 * Directions are unit vectors in physical (LPS) space pointing from the volume centre towards the viewer. The set
 * is centrally symmetric: every direction's opposite is also a viewpoint (Antipode()). */
class ViewpointSphere
{
public:
  /** Throws obscura::Error unless count is one of 12, 42, 162, 642, 2562. */
  explicit ViewpointSphere(int count);

  static bool
  IsValidCount(int count);
  int
  Size() const
  {
    return static_cast<int>(m_Directions.size());
  }
  const glm::dvec3 &
  Direction(int i) const
  {
    return m_Directions[i];
  }
  const std::vector<glm::dvec3> &
  Directions() const
  {
    return m_Directions;
  }
  /** Viewpoints sharing a triangle edge with i, ascending (5 for the 12 original vertices, 6 otherwise). */
  const std::vector<int> &
  Neighbours(int i) const
  {
    return m_Neighbours[i];
  }
  const std::vector<std::array<int, 3>> &
  Triangles() const
  {
    return m_Triangles;
  }
  /** Index of the viewpoint closest to a (not necessarily unit) direction. */
  int
  Nearest(const glm::dvec3 & direction) const;
  /** Index of the opposite viewpoint. */
  int
  Antipode(int i) const
  {
    return m_Antipodes[i];
  }
  /** Largest angle (radians) between a viewpoint and its neighbours: the sphere's "step". */
  double
  MaxNeighbourAngle() const;

private:
  std::vector<glm::dvec3>         m_Directions;
  std::vector<std::vector<int>>   m_Neighbours;
  std::vector<std::array<int, 3>> m_Triangles;
  std::vector<int>                m_Antipodes;
};
} // namespace obscura
#endif
