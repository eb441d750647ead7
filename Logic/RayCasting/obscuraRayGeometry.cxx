// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraRayGeometry.h"
#include <glm/geometric.hpp>

namespace obscura
{
ViewFrame::ViewFrame(const glm::dvec3 & viewDirection)
{
  view = glm::normalize(viewDirection);
  // The world axis least aligned with the view gives a well-conditioned cross product.
  const glm::dvec3 a = std::abs(view.x) <= std::abs(view.y) && std::abs(view.x) <= std::abs(view.z)
                         ? glm::dvec3(1, 0, 0)
                         : (std::abs(view.y) <= std::abs(view.z) ? glm::dvec3(0, 1, 0) : glm::dvec3(0, 0, 1));
  u = glm::normalize(glm::cross(a, view));
  w = glm::cross(view, u);
}
} // namespace obscura
