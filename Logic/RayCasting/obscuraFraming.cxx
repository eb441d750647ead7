// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraFraming.h"
#include "obscuraError.h"
#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <algorithm>
#include <cmath>
#include <string>

namespace obscura
{
namespace
{
/** The renderer's image axes for a camera (obscuraVolumeRenderer.cxx builds them the same way). */
void
ImageAxes(const Camera & c, glm::dvec3 & forward, glm::dvec3 & right, glm::dvec3 & up)
{
  forward = glm::normalize(c.focalPoint - c.position);
  right = glm::normalize(glm::cross(forward, c.viewUp));
  up = glm::cross(right, forward);
}

PhysicalBox
IndexBoxBounds(const VolumeGeometry & g, const glm::dvec3 & lo, const glm::dvec3 & hi)
{
  PhysicalBox box;
  for (int i = 0; i < 8; ++i)
    box.Extend(g.IndexToPhysical({ (i & 1) ? hi.x : lo.x, (i & 2) ? hi.y : lo.y, (i & 4) ? hi.z : lo.z }));
  return box;
}
} // namespace

PhysicalBox
MaskBounds(const VolumeGeometry & g, const std::vector<std::uint8_t> & mask)
{
  if (mask.size() != g.VoxelCount())
    throw Error("mask bounds",
                std::to_string(mask.size()) + " voxels for a volume of " + std::to_string(g.VoxelCount()));
  int         lo[3] = { g.size[0], g.size[1], g.size[2] }, hi[3] = { -1, -1, -1 };
  std::size_t i = 0;
  for (int z = 0; z < g.size[2]; ++z)
    for (int y = 0; y < g.size[1]; ++y)
      for (int x = 0; x < g.size[0]; ++x, ++i)
        if (mask[i])
        {
          const int p[3] = { x, y, z };
          for (int a = 0; a < 3; ++a)
          {
            lo[a] = std::min(lo[a], p[a]);
            hi[a] = std::max(hi[a], p[a]);
          }
        }
  if (hi[0] < 0)
    return PhysicalBox{};
  // The voxels' cells: half a voxel beyond the outermost centres.
  return IndexBoxBounds(g, glm::dvec3(lo[0], lo[1], lo[2]) - 0.5, glm::dvec3(hi[0], hi[1], hi[2]) + 0.5);
}

std::vector<std::uint8_t>
VisibleVoxels(const VolumeType * volume, const Classification & classification)
{
  if (!volume || classification.Size() < 2)
    throw Error("visible voxels", "needs a volume and a transfer function");
  const std::size_t                   count = volume->GetBufferedRegion().GetNumberOfPixels();
  const float *                       v = volume->GetBufferPointer();
  const Classification::ScalarIndexer index = classification.Indexer();
  std::vector<std::uint8_t>           visible(count);
  for (std::size_t i = 0; i < count; ++i)
    visible[i] = classification.opacity[index(v[i])] > 0.0f;
  return visible;
}

PhysicalBox
VolumeBounds(const VolumeGeometry & g)
{
  return IndexBoxBounds(g, glm::dvec3(-0.5), glm::dvec3(g.size[0], g.size[1], g.size[2]) - 0.5);
}

ImageExtent
ProjectedExtent(const Camera & c, const PhysicalBox & box, double aspect)
{
  glm::dvec3 forward, right, up;
  ImageAxes(c, forward, right, up);
  const double halfH = c.parallel ? c.parallelScale : std::tan(0.5 * c.viewAngle * M_PI / 180.0);
  ImageExtent  e{ std::numeric_limits<double>::infinity(),
                 -std::numeric_limits<double>::infinity(),
                 std::numeric_limits<double>::infinity(),
                 -std::numeric_limits<double>::infinity() };
  for (int i = 0; i < 8; ++i)
  {
    const glm::dvec3 rel = box.Corner(i) - c.position;
    double           x = glm::dot(rel, right), y = glm::dot(rel, up);
    if (!c.parallel)
    {
      const double z = glm::dot(rel, forward);
      x /= z;
      y /= z;
    }
    x /= halfH * aspect;
    y /= halfH;
    e.xMin = std::min(e.xMin, x);
    e.xMax = std::max(e.xMax, x);
    e.yMin = std::min(e.yMin, y);
    e.yMax = std::max(e.yMax, y);
  }
  return e;
}

namespace
{
void
CheckFraming(const glm::dvec3 & direction, double aspect, double zoom)
{
  if (!(glm::length(direction) > 0.0))
    throw Error("framing", "the view direction is the zero vector");
  if (!(zoom > 0.0) || !std::isfinite(zoom))
    throw Error("framing", "zoom must be positive");
  if (!(aspect > 0.0) || !std::isfinite(aspect))
    throw Error("framing", "the image aspect must be positive");
}

/** The camera math of FramingCamera for any 8 corners around `centre`: `c` already looks from `view`. */
Camera
FrameCorners(const VolumeGeometry & g, Camera c, const glm::dvec3 & view, const glm::dvec3 & centre,
             const glm::dvec3 (&corner)[8], double aspect, double zoom)
{
  c.focalPoint = centre;
  // Axes as the renderer builds them; they depend on the view only, not on the distance.
  c.position = centre + view;
  glm::dvec3 forward, right, up;
  ImageAxes(c, forward, right, up);
  const double fill = kFramingFill * zoom;
  double       across[8], towards[8], widest = 0.0;
  for (int i = 0; i < 8; ++i)
  {
    const glm::dvec3 rel = corner[i] - centre;
    across[i] = std::max(std::abs(glm::dot(rel, up)), std::abs(glm::dot(rel, right)) / aspect);
    towards[i] = glm::dot(rel, view);
    widest = std::max(widest, across[i]);
  }
  if (!(widest > 0.0))
    throw Error("framing", "the box has no extent across the view");
  // Outside the volume's bounding sphere, so no part of the volume in front of the box is cut away.
  const double outside = glm::length(centre - g.centre) + g.radius;
  if (c.parallel)
  {
    c.parallelScale = widest / fill;
    c.position = centre + (outside + g.radius) * view;
    return c;
  }
  const double tanHalf = std::tan(0.5 * c.viewAngle * M_PI / 180.0);
  double       distance = 0.0;
  for (int i = 0; i < 8; ++i)
    distance = std::max(distance, towards[i] + across[i] / (fill * tanHalf));
  if (distance < outside)
  {
    // A small box deep inside: stay outside and narrow the lens instead of moving in.
    distance = outside;
    double needed = 0.0;
    for (int i = 0; i < 8; ++i)
      needed = std::max(needed, across[i] / (distance - towards[i]));
    c.viewAngle = 2.0 * std::atan(needed / fill) * 180.0 / M_PI;
  }
  c.position = centre + distance * view;
  return c;
}
} // namespace

Camera
FramingCamera(const VolumeGeometry & g, const PhysicalBox & box, const glm::dvec3 & direction, bool parallel,
              double aspect, double zoom)
{
  if (box.Empty() || !std::isfinite(box.lo.x + box.lo.y + box.lo.z + box.hi.x + box.hi.y + box.hi.z))
    throw Error("framing", "the box to frame is empty");
  CheckFraming(direction, aspect, zoom);
  glm::dvec3 corner[8];
  for (int i = 0; i < 8; ++i)
    corner[i] = box.Corner(i);
  return FrameCorners(
    g, Camera::LookingAt(g, direction, parallel), glm::normalize(direction), box.Centre(), corner, aspect, zoom);
}

Camera
FramingCameraOnVoxels(const VolumeGeometry & g, const std::vector<std::uint8_t> & mask, const glm::dvec3 & direction,
                      bool parallel, double aspect, double zoom, double reach)
{
  if (mask.size() != g.VoxelCount())
    throw Error("framing", std::to_string(mask.size()) + " voxels for a volume of " + std::to_string(g.VoxelCount()));
  CheckFraming(direction, aspect, zoom);
  Camera           c = Camera::LookingAt(g, direction, parallel); // its view-up and view angle
  const glm::dvec3 view = glm::normalize(direction);
  c.focalPoint = g.centre;
  c.position = g.centre + view;
  glm::dvec3 forward, right, up;
  ImageAxes(c, forward, right, up);
  auto forEachVoxel = [&](auto && f) {
    std::size_t i = 0;
    for (int z = 0; z < g.size[2]; ++z)
      for (int y = 0; y < g.size[1]; ++y)
        for (int x = 0; x < g.size[0]; ++x, ++i)
          if (mask[i])
            f(g.IndexToPhysical(glm::dvec3(x, y, z)));
  };
  // The centre: the middle of the voxel centres' extent along the camera's own axes.
  glm::dvec3 lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
  forEachVoxel([&](const glm::dvec3 & p) {
    const glm::dvec3 a(glm::dot(p, right), glm::dot(p, up), glm::dot(p, view));
    lo = glm::min(lo, a);
    hi = glm::max(hi, a);
  });
  if (!(lo.x <= hi.x))
    throw Error("framing", "no voxel to frame");
  const glm::dvec3 mid = 0.5 * (lo + hi);
  const glm::dvec3 centre = mid.x * right + mid.y * up + mid.z * view;
  c.focalPoint = centre;
  const double fill = kFramingFill * zoom;
  const double outside = glm::length(centre - g.centre) + g.radius;
  // A sample reaches `reach` voxels from a centre along each index axis: that box projects onto a unit axis u as
  // reach * sum_a |(indexToPhysical column a) . u|, so an anisotropic volume is padded by each axis' own spacing.
  auto reachAlong = [&](const glm::dvec3 & u) {
    double r = 0.0;
    for (int a = 0; a < 3; ++a)
      r += std::abs(glm::dot(g.indexToPhysical[a], u));
    return reach * r;
  };
  const double reachUp = reachAlong(up), reachRight = reachAlong(right), reachView = reachAlong(view);
  // Each voxel's offset across the view (the limiting side's, padded) and towards the camera.
  auto across = [&](const glm::dvec3 & rel) {
    return std::max(std::abs(glm::dot(rel, up)) + reachUp, (std::abs(glm::dot(rel, right)) + reachRight) / aspect);
  };
  if (parallel)
  {
    double widest = 0.0;
    forEachVoxel([&](const glm::dvec3 & p) { widest = std::max(widest, across(p - centre)); });
    c.parallelScale = widest / fill;
    c.position = centre + (outside + g.radius) * view;
    return c;
  }
  // Perspective, exact for every voxel: one at offset a across and t towards the camera is inside the view at
  // distance D when a / (D - t) <= fill tan(half angle), that is D >= t + a / (fill tan(half angle)).
  const double tanHalf = std::tan(0.5 * c.viewAngle * M_PI / 180.0);
  double       distance = 0.0;
  forEachVoxel([&](const glm::dvec3 & p) {
    const glm::dvec3 rel = p - centre;
    distance = std::max(distance, glm::dot(rel, view) + reachView + across(rel) / (fill * tanHalf));
  });
  if (distance < outside)
  {
    // A small object deep inside: stay outside and narrow the lens instead of moving in.
    distance = outside;
    double needed = 0.0;
    forEachVoxel([&](const glm::dvec3 & p) {
      const glm::dvec3 rel = p - centre;
      needed = std::max(needed, across(rel) / (distance - glm::dot(rel, view) - reachView));
    });
    c.viewAngle = 2.0 * std::atan(needed / fill) * 180.0 / M_PI;
  }
  c.position = centre + distance * view;
  return c;
}
ImageExtent
OpaqueExtent(const std::vector<float> & rgba, int width, int height, float alpha)
{
  if (width <= 0 || height <= 0 || rgba.size() != 4 * std::size_t(width) * std::size_t(height))
    throw Error("opaque extent",
                "the image buffer does not match " + std::to_string(width) + "x" + std::to_string(height));
  int x0 = width, x1 = -1, y0 = height, y1 = -1;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      if (rgba[4 * (std::size_t(y) * width + x) + 3] >= alpha)
      {
        x0 = std::min(x0, x);
        x1 = std::max(x1, x);
        y0 = std::min(y0, y);
        y1 = std::max(y1, y);
      }
  if (x1 < 0)
    return { std::numeric_limits<double>::infinity(),
             -std::numeric_limits<double>::infinity(),
             std::numeric_limits<double>::infinity(),
             -std::numeric_limits<double>::infinity() };
  // Column c spans [2c / w - 1, 2 (c + 1) / w - 1]; row r spans y in [1 - 2 (r + 1) / h, 1 - 2 r / h].
  return {
    2.0 * x0 / width - 1.0, 2.0 * (x1 + 1) / width - 1.0, 1.0 - 2.0 * (y1 + 1) / height, 1.0 - 2.0 * y0 / height
  };
}

Camera
ReframeOnImageExtent(const Camera & c, const ImageExtent & e, double aspect, double zoom)
{
  CheckFraming(c.focalPoint - c.position, aspect, zoom);
  const double fill = kFramingFill * zoom;
  if (!(e.xMin <= e.xMax && e.yMin <= e.yMax) || e.xMin <= -1.0 || e.xMax >= 1.0 || e.yMin <= -1.0 || e.yMax >= 1.0)
    return c;
  const double cx = 0.5 * (e.xMin + e.xMax), cy = 0.5 * (e.yMin + e.yMax);
  // The extent about its centre, in units of the half-image: its larger half-side lands on fill.
  const double half = std::max(0.5 * (e.xMax - e.xMin), 0.5 * (e.yMax - e.yMin));
  if (!(half > 0.0) || half >= fill)
    return c;
  glm::dvec3 forward, right, up;
  ImageAxes(c, forward, right, up);
  const double halfH = c.parallel ? c.parallelScale : std::tan(0.5 * c.viewAngle * M_PI / 180.0);
  const double ratio = half / fill;
  Camera       r = c;
  if (c.parallel)
  {
    const glm::dvec3 shift = (cx * halfH * aspect) * right + (cy * halfH) * up;
    r.position += shift;
    r.focalPoint += shift;
    r.parallelScale = c.parallelScale * ratio;
    return r;
  }
  const double     distance = glm::length(c.focalPoint - c.position);
  const glm::dvec3 towards = glm::normalize(forward + (cx * halfH * aspect) * right + (cy * halfH) * up);
  r.focalPoint = c.position + distance * towards;
  r.viewAngle = 2.0 * std::atan(halfH * ratio) * 180.0 / M_PI;
  return r;
}

Camera
TightenedOnDrawing(const VolumeRenderer & renderer, const Camera & camera, const RenderSettings & settings, double zoom)
{
  RenderSettings preview = settings;
  preview.width = std::min(settings.width, std::max(96, settings.width / 4));
  preview.height = std::max(1, static_cast<int>(std::lround(double(preview.width) * settings.height / settings.width)));
  ImageExtent drawn = OpaqueExtent(renderer.Render(camera, preview), preview.width, preview.height, kDrawnAlpha);
  drawn = { drawn.xMin - 2.0 / preview.width,
            drawn.xMax + 2.0 / preview.width,
            drawn.yMin - 2.0 / preview.height,
            drawn.yMax + 2.0 / preview.height };
  return ReframeOnImageExtent(camera, drawn, double(settings.width) / settings.height, zoom);
}

double
ObjectSpan(const std::vector<float> & rgba, int width, int height)
{
  const ImageExtent e = OpaqueExtent(rgba, width, height, kDrawnAlpha);
  if (!(e.xMin <= e.xMax))
    return 0.0;
  return std::max(0.5 * (e.xMax - e.xMin) * width, 0.5 * (e.yMax - e.yMin) * height) / std::min(width, height);
}

NamedResults
PictureMeasures(const std::vector<float> & rgba, int width, int height, const FocusMeasures * measures,
                const glm::dvec3 & background)
{
  NamedResults r;
  if (const double span = ObjectSpan(rgba, width, height); span > 0.0)
    r.emplace_back("objectSpan", FormatNumber(span));
  if (measures)
  {
    const std::vector<std::uint8_t> object = ObjectSilhouette(*measures);
    if (std::find(object.begin(), object.end(), 1) != object.end())
    {
      r.emplace_back("objectLuminance", FormatNumber(ShownLuminance(rgba, object, background)));
      r.emplace_back("objectOpacity", FormatNumber(MeanOpacity(rgba, object)));
    }
  }
  return r;
}
} // namespace obscura
