// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraViewpointSphere.h"
#include "obscuraError.h"
#include <glm/geometric.hpp>
#include <algorithm>
#include <cmath>
#include <map>
#include <string>

namespace obscura
{
bool
ViewpointSphere::IsValidCount(int count)
{
  return count == 12 || count == 42 || count == 162 || count == 642 || count == 2562;
}

ViewpointSphere::ViewpointSphere(int count)
{
  if (!IsValidCount(count))
    throw Error("viewpoints", std::to_string(count) + " is not a subdivided icosahedron size (12|42|162|642|2562)");
  const double phi = (1.0 + std::sqrt(5.0)) / 2.0;
  const double raw[12][3] = { { -1, phi, 0 }, { 1, phi, 0 }, { -1, -phi, 0 }, { 1, -phi, 0 },
                              { 0, -1, phi }, { 0, 1, phi }, { 0, -1, -phi }, { 0, 1, -phi },
                              { phi, 0, -1 }, { phi, 0, 1 }, { -phi, 0, -1 }, { -phi, 0, 1 } };
  for (const auto & r : raw)
    m_Directions.push_back(glm::normalize(glm::dvec3(r[0], r[1], r[2])));
  m_Triangles = { { 0, 11, 5 },  { 0, 5, 1 },  { 0, 1, 7 },  { 0, 7, 10 }, { 0, 10, 11 }, { 1, 5, 9 }, { 5, 11, 4 },
                  { 11, 10, 2 }, { 10, 7, 6 }, { 7, 1, 8 },  { 3, 9, 4 },  { 3, 4, 2 },   { 3, 2, 6 }, { 3, 6, 8 },
                  { 3, 8, 9 },   { 4, 9, 5 },  { 2, 4, 11 }, { 6, 2, 10 }, { 8, 6, 7 },   { 9, 8, 1 } };
  while (Size() < count)
  {
    std::map<std::pair<int, int>, int> midpoints; // edge (low, high) -> new vertex
    auto                               midpoint = [&](int a, int b) {
      const std::pair<int, int> key(std::min(a, b), std::max(a, b));
      auto                      it = midpoints.find(key);
      if (it != midpoints.end())
        return it->second;
      m_Directions.push_back(glm::normalize(m_Directions[a] + m_Directions[b]));
      const int id = Size() - 1;
      midpoints.emplace(key, id);
      return id;
    };
    std::vector<std::array<int, 3>> finer;
    finer.reserve(m_Triangles.size() * 4);
    for (const auto & t : m_Triangles)
    {
      const int ab = midpoint(t[0], t[1]), bc = midpoint(t[1], t[2]), ca = midpoint(t[2], t[0]);
      finer.push_back({ t[0], ab, ca });
      finer.push_back({ t[1], bc, ab });
      finer.push_back({ t[2], ca, bc });
      finer.push_back({ ab, bc, ca });
    }
    m_Triangles.swap(finer);
  }

  m_Neighbours.assign(Size(), {});
  for (const auto & t : m_Triangles)
    for (int e = 0; e < 3; ++e)
    {
      m_Neighbours[t[e]].push_back(t[(e + 1) % 3]);
      m_Neighbours[t[(e + 1) % 3]].push_back(t[e]);
    }
  for (auto & n : m_Neighbours)
  {
    std::sort(n.begin(), n.end());
    n.erase(std::unique(n.begin(), n.end()), n.end());
  }
  m_Antipodes.resize(Size());
  for (int i = 0; i < Size(); ++i)
    m_Antipodes[i] = Nearest(-m_Directions[i]);
}

int
ViewpointSphere::Nearest(const glm::dvec3 & direction) const
{
  int    best = 0;
  double bestDot = -2.0;
  for (int i = 0; i < Size(); ++i)
  {
    const double d = glm::dot(m_Directions[i], direction);
    if (d > bestDot) // strict: ties go to the lowest index, deterministically
    {
      bestDot = d;
      best = i;
    }
  }
  return best;
}

double
ViewpointSphere::MaxNeighbourAngle() const
{
  double worst = 0.0;
  for (int i = 0; i < Size(); ++i)
    for (int j : m_Neighbours[i])
      worst = std::max(worst, std::acos(std::clamp(glm::dot(m_Directions[i], m_Directions[j]), -1.0, 1.0)));
  return worst;
}
} // namespace obscura
