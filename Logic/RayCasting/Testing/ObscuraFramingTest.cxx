// SPDX-License-Identifier: BSD-3-Clause
// Framing a physical box (obscuraFraming.h): projected extents against closed forms, and in a rendered image.
#include "obscuraError.h"
#include "obscuraTestErrors.h"
#include "obscuraFraming.h"
#include "obscuraTestVolumes.h"
#include "obscuraVolumeRenderer.h"
#include <glm/geometric.hpp>
#include <gtest/gtest.h>
#include <cmath>

using namespace obscura;
using obscura_test::MakeClassification;
using obscura_test::MakeVolume;

namespace
{
VolumeGeometry
Geometry(int n, double spacing)
{
  auto v = MakeVolume(n, n, n, spacing, [](int, int, int) { return 0.f; });
  return VolumeGeometry::FromImage(v.GetPointer());
}

PhysicalBox
Box(glm::dvec3 lo, glm::dvec3 hi)
{
  PhysicalBox b;
  b.lo = lo;
  b.hi = hi;
  return b;
}
} // namespace

TEST(Framing, ParallelBoxFillsTheClosedFormFraction)
{
  const VolumeGeometry g = Geometry(100, 1.0);
  // 40 mm along y, 10 along z, seen from +x: image x is world y (|right| = 40 / 2), image y is world z (up = 10 / 2).
  const PhysicalBox box = Box({ 30, 20, 40 }, { 50, 60, 50 });
  for (double aspect : { 1.0, 2.0, 0.5 })
    for (double zoom : { 1.0, 1.5, 0.6 })
    {
      const Camera c = FramingCamera(g, box, { 1, 0, 0 }, true, aspect, zoom);
      EXPECT_TRUE(c.parallel);
      EXPECT_NEAR(glm::length(c.focalPoint - box.Centre()), 0.0, 1e-12);
      // Closed form: parallelScale = max(10 / 2, (40 / 2) / aspect) / (0.9 zoom).
      const double scale = std::max(5.0, 20.0 / aspect) / (kFramingFill * zoom);
      EXPECT_NEAR(c.parallelScale, scale, 1e-9);
      const ImageExtent e = ProjectedExtent(c, box, aspect);
      EXPECT_NEAR(e.xMax, 20.0 / (scale * aspect), 1e-9);
      EXPECT_NEAR(e.xMin, -e.xMax, 1e-9);
      EXPECT_NEAR(e.yMax, 5.0 / scale, 1e-9);
      EXPECT_NEAR(std::max(e.xMax, e.yMax), kFramingFill * zoom, 1e-9);
      // At zoom 1 the larger projected extent spans at least 70% of the image's smaller side.
      if (zoom == 1.0)
      {
        const double spanX = (e.xMax - e.xMin) * aspect, spanY = e.yMax - e.yMin; // in half-heights
        EXPECT_GE(std::max(spanX, spanY) / (2.0 * std::min(aspect, 1.0)), 0.7);
      }
      // The camera is outside the volume: nothing in front of the box is cut away.
      EXPECT_GT(glm::length(c.position - g.centre), g.radius);
    }
}

TEST(Framing, PerspectiveCubeClosedFormDistance)
{
  const VolumeGeometry g = Geometry(64, 1.0);
  const double         s = 40.0;
  const glm::dvec3     centre = g.centre;
  const PhysicalBox    box = Box(centre - s / 2, centre + s / 2);
  const Camera         c = FramingCamera(g, box, { 0, 0, 1 }, false);
  // Head on, the near face's corners decide: D = s/2 + (s/2) / (0.9 tan 15 deg).
  const double tanHalf = std::tan(15.0 * M_PI / 180.0);
  const double D = s / 2 + (s / 2) / (kFramingFill * tanHalf);
  EXPECT_NEAR(glm::length(c.position - centre), D, 1e-9);
  EXPECT_DOUBLE_EQ(c.viewAngle, 30.0);
  const ImageExtent e = ProjectedExtent(c, box, 1.0);
  EXPECT_NEAR(e.xMax, kFramingFill, 1e-9);
  EXPECT_NEAR(e.yMax, kFramingFill, 1e-9);
  EXPECT_NEAR(e.xMin, -kFramingFill, 1e-9);
  // The span covers more than 70% of the side.
  EXPECT_GE(0.5 * (e.xMax - e.xMin), 0.7);
}

TEST(Framing, SmallBoxDeepInsideNarrowsTheLens)
{
  // A 6 mm box at the centre of a 200 mm volume: moving close would put the camera inside the volume, so it stays
  // outside the bounding sphere and the view angle narrows until the box fills 0.9 of the half-image.
  const VolumeGeometry g = Geometry(200, 1.0);
  const PhysicalBox    box = Box(g.centre - 3.0, g.centre + 3.0);
  const glm::dvec3     dir = glm::normalize(glm::dvec3(1, 2, -0.5));
  const Camera         c = FramingCamera(g, box, dir, false);
  const double         distance = glm::length(c.position - box.Centre());
  EXPECT_NEAR(distance, g.radius, 1e-9); // box centre = volume centre
  EXPECT_LT(c.viewAngle, 5.0);
  const ImageExtent e = ProjectedExtent(c, box, 1.0);
  EXPECT_NEAR(std::max({ e.xMax, -e.xMin, e.yMax, -e.yMin }), kFramingFill, 1e-9);
  // Parallel: scale from the projected half extents; oblique, so compare with the brute-force maximum.
  const Camera      p = FramingCamera(g, box, dir, true, 1.0, 2.0);
  const ImageExtent ep = ProjectedExtent(p, box, 1.0);
  EXPECT_NEAR(std::max({ ep.xMax, -ep.xMin, ep.yMax, -ep.yMin }), 2.0 * kFramingFill, 1e-9);
}

TEST(Framing, MaskBoundsCoverTheVoxelCells)
{
  auto                  v = MakeVolume(10, 12, 8, 2.0, [](int, int, int) { return 0.f; });
  VolumeType::PointType origin;
  origin[0] = 5;
  origin[1] = -3;
  origin[2] = 1;
  v->SetOrigin(origin);
  const VolumeGeometry      g = VolumeGeometry::FromImage(v.GetPointer());
  std::vector<std::uint8_t> mask(g.VoxelCount(), 0);
  EXPECT_TRUE(MaskBounds(g, mask).Empty());
  mask[(std::size_t(2) * 12 + 4) * 10 + 3] = 1; // voxel (3, 4, 2)
  mask[(std::size_t(5) * 12 + 9) * 10 + 6] = 1; // voxel (6, 9, 5)
  const PhysicalBox b = MaskBounds(g, mask);
  EXPECT_NEAR(b.lo.x, 5 + 2 * 2.5, 1e-12);
  EXPECT_NEAR(b.hi.x, 5 + 2 * 6.5, 1e-12);
  EXPECT_NEAR(b.lo.y, -3 + 2 * 3.5, 1e-12);
  EXPECT_NEAR(b.hi.y, -3 + 2 * 9.5, 1e-12);
  EXPECT_NEAR(b.lo.z, 1 + 2 * 1.5, 1e-12);
  EXPECT_NEAR(b.hi.z, 1 + 2 * 5.5, 1e-12);
  const PhysicalBox all = VolumeBounds(g);
  EXPECT_NEAR(all.lo.x, 5 - 1.0, 1e-12);
  EXPECT_NEAR(all.hi.z, 1 + 2 * 7.5, 1e-12);
  EXPECT_ONE_LINE_ERROR(MaskBounds(g, std::vector<std::uint8_t>(3, 1)));
}

TEST(Framing, RenderedObjectSpansTheFramedFraction)
{
  // An opaque cube of 8 voxels in a 40-voxel volume: framed from +y, its silhouette spans 0.9 of the image, where
  // the volume-box framing of Camera::LookingAt gives it a fifth.
  const int                 n = 40, size = 101;
  auto                      volume = MakeVolume(n, n, n, 1.0, [](int x, int y, int z) {
    return x >= 10 && x < 18 && y >= 16 && y < 24 && z >= 20 && z < 28 ? 1.f : 0.f;
  });
  const VolumeGeometry      g = VolumeGeometry::FromImage(volume.GetPointer());
  std::vector<std::uint8_t> object(g.VoxelCount());
  for (std::size_t i = 0; i < object.size(); ++i)
    object[i] = volume->GetBufferPointer()[i] > 0.5f;
  VolumeRenderer r;
  r.SetVolume(volume);
  r.SetClassification(MakeClassification(0, 1, 2, [](double v) { return v > 0.5 ? 1.f : 0.f; }));
  RenderSettings s;
  s.width = s.height = size;
  s.shade = false;
  auto spanOf = [&](const Camera & c) {
    const auto img = r.Render(c, s);
    int        lo = size, hi = -1;
    for (int row = 0; row < size; ++row)
      for (int col = 0; col < size; ++col)
        if (img[(std::size_t(row) * size + col) * 4 + 3] > 0.5f)
        {
          lo = std::min(lo, col);
          hi = std::max(hi, col);
        }
    return hi - lo + 1;
  };
  const PhysicalBox box = MaskBounds(g, object);
  for (bool parallel : { true, false })
  {
    const int framed = spanOf(FramingCamera(g, box, { 0, 1, 0 }, parallel));
    // The cube's face spans 0.9 of the image; the trilinear edge (value 1/2 at the cell faces) is within a pixel.
    EXPECT_NEAR(framed, kFramingFill * size, 2.0) << parallel;
    EXPECT_GE(framed, 0.7 * size);
    EXPECT_LT(spanOf(Camera::LookingAt(g, { 0, 1, 0 }, parallel)), 0.3 * size);
  }
}

TEST(Framing, VisibleVoxelsFollowTheTransferFunction)
{
  auto v = MakeVolume(
    6, 5, 4, 1.0, [](int x, int y, int z) { return x == 2 && y == 3 && z == 1 ? 0.9f : (x == 5 ? 0.4f : 0.f); });
  const VolumeGeometry g = VolumeGeometry::FromImage(v.GetPointer());
  const auto  visible = VisibleVoxels(v, MakeClassification(0, 1, 11, [](double s) { return s > 0.5 ? 1.f : 0.f; }));
  std::size_t n = 0;
  for (auto b : visible)
    n += b;
  EXPECT_EQ(n, 1u);
  EXPECT_EQ(visible[(std::size_t(1) * 5 + 3) * 6 + 2], 1);
  const PhysicalBox box = MaskBounds(g, visible);
  EXPECT_NEAR(box.lo.x, 1.5, 1e-12);
  EXPECT_NEAR(box.hi.z, 1.5, 1e-12);
  EXPECT_ONE_LINE_ERROR(VisibleVoxels(v, Classification{}));
}

TEST(Framing, RefusesDegenerateInput)
{
  const VolumeGeometry g = Geometry(10, 1.0);
  const PhysicalBox    box = Box({ 1, 1, 1 }, { 5, 5, 5 });
  EXPECT_ONE_LINE_ERROR(FramingCamera(g, PhysicalBox{}, { 1, 0, 0 }, true));
  EXPECT_ONE_LINE_ERROR(FramingCamera(g, box, { 0, 0, 0 }, true));
  EXPECT_ONE_LINE_ERROR(FramingCamera(g, box, { 1, 0, 0 }, true, 1.0, 0.0));
  EXPECT_ONE_LINE_ERROR(FramingCamera(g, box, { 1, 0, 0 }, false, -1.0));
  EXPECT_ONE_LINE_ERROR(FramingCamera(g, Box({ 1, 1, 1 }, { 1, 1, 1 }), { 1, 0, 0 }, true));
}

TEST(Framing, VoxelFramingIsTightForARoundObjectSeenObliquely)
{
  // A ball of radius 10 voxels: along any view its centres' extent is 2 x 10 (within a voxel), so a parallel
  // camera framing them, each grown by the box of one voxel around it (which projects onto an image axis u as
  // sum_a |u_a| on this unit grid), has parallelScale (10 + that reach) / kFramingFill; its box, seen along the
  // diagonal, projects to a hexagon sqrt(2) x wider across (and 2 / sqrt(3) x taller): the box framing is looser.
  const int                 n = 40;
  auto                      volume = MakeVolume(n, n, n, 1.0, [](int, int, int) { return 0.f; });
  const VolumeGeometry      g = VolumeGeometry::FromImage(volume.GetPointer());
  std::vector<std::uint8_t> ball(g.VoxelCount(), 0);
  std::size_t               i = 0;
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x, ++i)
        ball[i] = std::hypot(x - 19.5, y - 19.5, z - 19.5) <= 10.0;
  const glm::dvec3 diagonal = glm::normalize(glm::dvec3(1, 1, 1));
  const double     reach = 1.0;
  auto             l1 = [](const glm::dvec3 & u) { return std::abs(u.x) + std::abs(u.y) + std::abs(u.z); };
  const Camera     tight = FramingCameraOnVoxels(g, ball, diagonal, true, 1.0, 1.0, reach);
  {
    const glm::dvec3 forward = glm::normalize(tight.focalPoint - tight.position);
    const glm::dvec3 right = glm::normalize(glm::cross(forward, tight.viewUp));
    const glm::dvec3 up = glm::cross(right, forward);
    const double     pad = reach * std::max(l1(up), l1(right));
    EXPECT_NEAR(tight.parallelScale, (10.0 + pad) / kFramingFill, 1.0 / kFramingFill);
    EXPECT_LE(tight.parallelScale, (10.0 + pad) / kFramingFill + 1e-9);
  }
  const Camera box = FramingCamera(g, MaskBounds(g, ball), diagonal, true);
  EXPECT_GT(box.parallelScale, 1.1 * tight.parallelScale);
  // The camera looks at the ball's centre, from the view direction, outside the volume.
  EXPECT_NEAR(glm::length(glm::cross(tight.focalPoint - g.centre, diagonal)), 0.0, 1.0);
  EXPECT_GT(glm::dot(tight.position - tight.focalPoint, diagonal), g.radius);
  // zoom 2 halves the scale; an empty mask and a wrong size are errors.
  EXPECT_NEAR(
    FramingCameraOnVoxels(g, ball, diagonal, true, 1.0, 2.0, reach).parallelScale, 0.5 * tight.parallelScale, 1e-9);
  // Perspective: every voxel's reach box inside kFramingFill of the half-angle, the outermost exactly on it.
  const Camera persp = FramingCameraOnVoxels(g, ball, diagonal, false, 1.0, 1.0, reach);
  const double limit = kFramingFill * std::tan(0.5 * persp.viewAngle * M_PI / 180.0);
  // The renderer's image axes.
  const glm::dvec3 forward = glm::normalize(persp.focalPoint - persp.position);
  const glm::dvec3 right = glm::normalize(glm::cross(forward, persp.viewUp));
  const glm::dvec3 up = glm::cross(right, forward);
  double           widest = 0.0;
  i = 0;
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x, ++i)
        if (ball[i])
        {
          const glm::dvec3 rel = g.IndexToPhysical(glm::dvec3(x, y, z)) - persp.position;
          const double     depth = glm::dot(rel, forward) - reach * l1(forward);
          widest = std::max(
            widest,
            std::max(std::abs(glm::dot(rel, up)) + reach * l1(up), std::abs(glm::dot(rel, right)) + reach * l1(right)) /
              depth);
        }
  EXPECT_NEAR(widest, limit, 1e-9);
  EXPECT_ONE_LINE_ERROR(FramingCameraOnVoxels(g, std::vector<std::uint8_t>(g.VoxelCount(), 0), diagonal, true));
  EXPECT_ONE_LINE_ERROR(FramingCameraOnVoxels(g, std::vector<std::uint8_t>(3, 1), diagonal, true));
}

TEST(Framing, AnAnisotropicVolumeIsPaddedByEachAxisOwnSpacing)
{
  // Thin CT-like slabs (0.5 x 0.5 x 2.5 mm, 16 x 16 x 5) seen along z: across the view the voxel centres reach
  // 7.5 x 0.5 mm from the middle, and a sample one voxel beyond them, 0.5 mm more. The slice spacing (2.5 mm) must
  // not pad the in-plane extent: the scale is (3.75 + 0.5) / kFramingFill exactly.
  auto         volume = MakeVolume(16, 16, 5, 1.0, [](int, int, int) { return 0.f; });
  const double spacing[3] = { 0.5, 0.5, 2.5 };
  volume->SetSpacing(spacing);
  const VolumeGeometry            g = VolumeGeometry::FromImage(volume.GetPointer());
  const std::vector<std::uint8_t> all(g.VoxelCount(), 1);
  const Camera                    c = FramingCameraOnVoxels(g, all, glm::dvec3(0, 0, 1), true, 1.0, 1.0, 1.0);
  EXPECT_NEAR(c.parallelScale, (3.75 + 0.5) / kFramingFill, 1e-9);
  // Seen along x, the slices' own spacing pads the extent that crosses them: z spans 2 x 5 mm, plus 2.5 mm.
  const Camera side = FramingCameraOnVoxels(g, all, glm::dvec3(1, 0, 0), true, 1.0, 1.0, 1.0);
  EXPECT_NEAR(side.parallelScale, (5.0 + 2.5) / kFramingFill, 1e-9);
}

TEST(Framing, OpaqueExtentIsThePixelEdgesOfTheOpaquePixels)
{
  // An 8 x 4 image with opaque pixels at (col 2, row 1) and (col 5, row 2): x from 2 * 2 / 8 - 1 to 2 * 6 / 8 - 1,
  // y from 1 - 2 * 3 / 4 to 1 - 2 * 1 / 4 (row 0 at the top).
  std::vector<float> rgba(8 * 4 * 4, 0.0f);
  rgba[4 * (1 * 8 + 2) + 3] = 0.5f;
  rgba[4 * (2 * 8 + 5) + 3] = 0.05f;
  rgba[4 * (3 * 8 + 7) + 3] = 0.04f; // below the threshold
  const ImageExtent e = OpaqueExtent(rgba, 8, 4, 0.05f);
  EXPECT_DOUBLE_EQ(e.xMin, -0.5);
  EXPECT_DOUBLE_EQ(e.xMax, 0.5);
  EXPECT_DOUBLE_EQ(e.yMin, -0.5);
  EXPECT_DOUBLE_EQ(e.yMax, 0.5);
  const ImageExtent none = OpaqueExtent(std::vector<float>(8 * 4 * 4, 0.0f), 8, 4, 0.05f);
  EXPECT_GT(none.xMin, none.xMax);
  EXPECT_ONE_LINE_ERROR(OpaqueExtent(rgba, 8, 5, 0.05f));
}

TEST(Framing, ReframingOnADrawnExtentCentresItAndFillsTheFramedFraction)
{
  auto                 volume = MakeVolume(20, 20, 20, 1.0, [](int, int, int) { return 0.f; });
  const VolumeGeometry g = VolumeGeometry::FromImage(volume.GetPointer());
  const double         aspect = 1.5;
  // Parallel, exact: a box physically at known coordinates projects (ProjectedExtent) after reframing onto
  // [-fill, fill] on its limiting side, centred on both.
  PhysicalBox box;
  box.Extend(glm::dvec3(2, 3, 4));
  box.Extend(glm::dvec3(6, 5, 9));
  const Camera      wide = Camera::LookingAt(g, glm::dvec3(0, 0, 1), true);
  const ImageExtent before = ProjectedExtent(wide, box, aspect);
  const Camera      tight = ReframeOnImageExtent(wide, before, aspect);
  const ImageExtent after = ProjectedExtent(tight, box, aspect);
  EXPECT_NEAR(after.xMin + after.xMax, 0.0, 1e-12);
  EXPECT_NEAR(after.yMin + after.yMax, 0.0, 1e-12);
  EXPECT_NEAR(std::max(after.xMax, after.yMax), kFramingFill, 1e-12);
  // Perspective: the extent's centre direction becomes the view axis and the larger half-side lands on fill
  // (to first order off the axis: within 2% here).
  const Camera      persp = Camera::LookingAt(g, glm::dvec3(0, 0, 1), false);
  const ImageExtent pb = ProjectedExtent(persp, box, aspect);
  const ImageExtent pa = ProjectedExtent(ReframeOnImageExtent(persp, pb, aspect), box, aspect);
  EXPECT_NEAR(std::max(pa.xMax - pa.xMin, pa.yMax - pa.yMin) / 2.0, kFramingFill, 0.02);
  EXPECT_NEAR(pa.xMin + pa.xMax, 0.0, 0.02);
  // Unchanged when nothing is drawn, when the drawing touches an edge (it may go on beyond it), or when the
  // extent already fills more than the fraction.
  auto same = [&](const Camera & a) { return a.parallelScale == wide.parallelScale && a.position == wide.position; };
  EXPECT_TRUE(same(ReframeOnImageExtent(wide, OpaqueExtent(std::vector<float>(16, 0.0f), 2, 2, 0.05f), aspect)));
  EXPECT_TRUE(same(ReframeOnImageExtent(wide, { -1.0, 0.2, -0.2, 0.2 }, aspect)));
  EXPECT_TRUE(same(ReframeOnImageExtent(wide, { -0.95, 0.95, -0.2, 0.2 }, aspect)));
  EXPECT_ONE_LINE_ERROR(ReframeOnImageExtent(wide, before, 0.0));
}
