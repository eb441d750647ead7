// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraTurntable.h"
#include "obscuraError.h"
#include "obscuraFraming.h"
#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <algorithm>
#include <cmath>
#include <limits>

namespace obscura
{
namespace
{
void
CheckAxis(const glm::dvec3 & axis)
{
  if (!(std::abs(glm::length(axis) - 1.0) < 1e-9))
    throw Error("turntable", "the axis must be a unit vector");
}

/** Two unit vectors across the unit axis, completing a right-handed frame with it. */
std::pair<glm::dvec3, glm::dvec3>
Across(const glm::dvec3 & axis)
{
  const glm::dvec3 e1 =
    glm::normalize(glm::cross(axis, std::abs(axis.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0)));
  return { e1, glm::cross(axis, e1) };
}

/** Rodrigues' rotation of v about the unit axis a. */
glm::dvec3
Rotated(const glm::dvec3 & v, const glm::dvec3 & a, double c, double s)
{
  return v * c + glm::cross(a, v) * s + a * glm::dot(a, v) * (1.0 - c);
}
} // namespace

TurntableCylinder
ObjectCylinder(const VolumeGeometry & geometry, const std::vector<std::uint8_t> & mask, const glm::dvec3 & axis,
               double padding)
{
  CheckAxis(axis);
  const std::size_t nx = geometry.size[0], ny = geometry.size[1], nz = geometry.size[2];
  if (mask.size() != nx * ny * nz)
    throw Error("turntable", "the object mask does not have one value per voxel");
  // Two passes: the middle of the voxels' extent (across and along the axis), then the farthest voxel from it.
  const auto       across = Across(axis);
  const glm::dvec3 e1 = across.first, e2 = across.second;
  glm::dvec3       lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
  auto             each = [&](const auto & visit) {
    std::size_t i = 0;
    for (std::size_t z = 0; z < nz; ++z)
      for (std::size_t y = 0; y < ny; ++y)
        for (std::size_t x = 0; x < nx; ++x, ++i)
          if (mask[i])
            visit(geometry.IndexToPhysical(glm::dvec3(double(x), double(y), double(z))));
  };
  each([&](const glm::dvec3 & p) {
    const glm::dvec3 q(glm::dot(p, e1), glm::dot(p, e2), glm::dot(p, axis));
    lo = glm::min(lo, q);
    hi = glm::max(hi, q);
  });
  if (!(lo.x <= hi.x))
    throw Error("turntable", "nothing to turn (no voxel of the object is set)");
  TurntableCylinder c;
  c.axis = axis;
  const glm::dvec3 mid = 0.5 * (lo + hi);
  c.centre = mid.x * e1 + mid.y * e2 + mid.z * axis;
  double r2 = 0.0;
  each([&](const glm::dvec3 & p) {
    const glm::dvec3 q = p - c.centre;
    const double     h = glm::dot(q, axis);
    r2 = std::max(r2, glm::dot(q, q) - h * h);
  });
  c.radius = std::sqrt(r2) + padding;
  c.below = lo.z - mid.z - padding;
  c.above = hi.z - mid.z + padding;
  return c;
}

Camera
TurntableCamera(const VolumeGeometry & geometry, const TurntableCylinder & cylinder, const glm::dvec3 & direction,
                bool parallel, double aspect, double zoom)
{
  if (!(aspect > 0.0 && zoom > 0.0))
    throw Error("turntable", "aspect and zoom must be positive");
  Camera           camera = Camera::LookingAt(geometry, direction, parallel);
  const glm::dvec3 view = glm::normalize(camera.position - camera.focalPoint);
  const glm::dvec3 up = glm::normalize(camera.viewUp - glm::dot(camera.viewUp, view) * view);
  const glm::dvec3 right = glm::cross(up, view);
  const glm::dvec3 axis = cylinder.axis;
  const auto       across = Across(axis);
  const glm::dvec3 e1 = across.first, e2 = across.second;
  const glm::dvec3 middle = cylinder.centre + 0.5 * (cylinder.below + cylinder.above) * axis;
  // (across, along the view): every rim point's half-extent in the image (divided by the aspect horizontally)
  // and its offset towards the camera.
  std::vector<std::pair<double, double>> rims;
  for (int step = 0; step < 72; ++step)
    for (double h : { cylinder.below, cylinder.above })
    {
      const double     a = 2.0 * M_PI * step / 72.0;
      const glm::dvec3 q =
        cylinder.centre + h * axis + cylinder.radius * (std::cos(a) * e1 + std::sin(a) * e2) - middle;
      rims.emplace_back(std::max(std::abs(glm::dot(q, up)), std::abs(glm::dot(q, right)) / aspect), glm::dot(q, view));
    }
  const double fill = kFramingFill * zoom, offCentre = glm::length(middle - geometry.centre);
  camera.focalPoint = middle;
  if (parallel)
  {
    double extent = 0.0;
    for (const auto & [across, towards] : rims)
      extent = std::max(extent, across);
    camera.parallelScale = std::max(extent, 1e-6) / fill;
    camera.position = middle + (2.0 * geometry.radius + offCentre) * view;
    return camera;
  }
  const double tanHalf = std::tan(0.5 * camera.viewAngle * M_PI / 180.0);
  double       distance = 0.0;
  for (const auto & [across, towards] : rims)
    distance = std::max(distance, towards + across / (fill * tanHalf));
  const double outside = geometry.radius + offCentre; // never inside the volume's bounding sphere
  if (distance < outside)
  {
    distance = outside;
    double tangent = 0.0;
    for (const auto & [across, towards] : rims)
      tangent = std::max(tangent, across / (fill * (distance - towards)));
    camera.viewAngle = 2.0 * std::atan(tangent) * 180.0 / M_PI;
  }
  camera.position = middle + distance * view;
  return camera;
}

Camera
TurnedCamera(const Camera & camera, const glm::dvec3 & centre, const glm::dvec3 & axis, double radians)
{
  CheckAxis(axis);
  const double c = std::cos(radians), s = std::sin(radians);
  Camera       out = camera;
  out.position = centre + Rotated(camera.position - centre, axis, c, s);
  out.focalPoint = centre + Rotated(camera.focalPoint - centre, axis, c, s);
  out.viewUp = Rotated(camera.viewUp, axis, c, s);
  return out;
}

Camera
TightenedTurntable(const VolumeRenderer & renderer, const Camera & start, const glm::dvec3 & centre,
                   const glm::dvec3 & axis, const RenderSettings & settings, double zoom, int previews)
{
  if (previews < 2)
    throw Error("turntable", "tightening needs at least 2 previews, not " + std::to_string(previews));
  RenderSettings preview = settings;
  preview.width = std::min(settings.width, std::max(96, settings.width / 4));
  preview.height = std::max(1, static_cast<int>(std::lround(double(preview.width) * settings.height / settings.width)));
  ImageExtent         drawn{ 1.0, -1.0, 1.0, -1.0 };
  std::vector<Camera> turned;
  for (int k = 0; k < previews; ++k)
    turned.push_back(TurnedCamera(start, centre, axis, 2.0 * M_PI * k / previews));
  // One sequence, so a device uploads the volume once for every preview.
  renderer.RenderSequence(turned, preview, [&](int, const std::vector<float> & rgba) {
    const ImageExtent e = OpaqueExtent(rgba, preview.width, preview.height, kDrawnAlpha);
    if (!(e.xMin <= e.xMax))
      return;
    drawn = { std::min(drawn.xMin, e.xMin),
              std::max(drawn.xMax, e.xMax),
              std::min(drawn.yMin, e.yMin),
              std::max(drawn.yMax, e.yMax) };
  });
  if (!(drawn.xMin <= drawn.xMax))
    return start;
  // One preview pixel of margin each way, as TightenedOnDrawing; symmetric across the axis' column.
  const double across = std::max(std::abs(drawn.xMin), std::abs(drawn.xMax)) + 2.0 / preview.width;
  drawn = { -across, across, drawn.yMin - 2.0 / preview.height, drawn.yMax + 2.0 / preview.height };
  return ReframeOnImageExtent(start, drawn, double(settings.width) / settings.height, zoom);
}

void
RenderTurntable(const VolumeRenderer & renderer, const Camera & start, const glm::dvec3 & centre,
                const glm::dvec3 & axis, int frames, const RenderSettings & settings,
                const std::function<void(int k, const std::vector<float> & rgba)> & frame)
{
  if (frames < 2)
    throw Error("turntable", "needs at least 2 frames, not " + std::to_string(frames));
  std::vector<Camera> cameras;
  for (int k = 0; k < frames; ++k)
    cameras.push_back(TurnedCamera(start, centre, axis, 2.0 * M_PI * k / frames));
  // One sequence: on a device (VolumeRenderer::SetDevice) the volume, classification and gradient go up once.
  renderer.RenderSequence(cameras, settings, frame);
}
} // namespace obscura
