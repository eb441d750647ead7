// SPDX-License-Identifier: BSD-3-Clause
#include "itkMultiThreaderBase.h"
#include "obscuraError.h"
#include "obscuraTestErrors.h"
#include "obscuraFraming.h"
#include "obscuraTestVolumes.h"
#include "obscuraTurntable.h"
#include <gtest/gtest.h>
#include <glm/geometric.hpp>
#include <cmath>
#include <cstring>

using namespace obscura;
using obscura_test::MakeClassification;
using obscura_test::MakeVolume;

namespace
{
const glm::dvec3 kUp(0.0, 0.0, 1.0);

void
ExpectNear(const glm::dvec3 & a, const glm::dvec3 & b, double tolerance)
{
  EXPECT_NEAR(a.x, b.x, tolerance);
  EXPECT_NEAR(a.y, b.y, tolerance);
  EXPECT_NEAR(a.z, b.z, tolerance);
}

/** An off-centre box of voxels, so the object's cylinder is not the volume's. */
VolumeType::Pointer
OffCentreBlock()
{
  return MakeVolume(24, 20, 16, 1.5, [](int x, int y, int z) {
    return x >= 12 && x < 20 && y >= 4 && y < 10 && z >= 3 && z < 13 ? 0.8f : 0.0f;
  });
}

std::vector<std::uint8_t>
Above(const VolumeType * v, float threshold)
{
  const std::size_t         n = v->GetLargestPossibleRegion().GetNumberOfPixels();
  std::vector<std::uint8_t> mask(n);
  for (std::size_t i = 0; i < n; ++i)
    mask[i] = v->GetBufferPointer()[i] > threshold;
  return mask;
}
} // namespace

TEST(Turntable, TurnedCameraIsTheRotationAboutTheAxisLine)
{
  Camera start;
  start.position = { 11.0, 2.0, 5.0 };
  start.focalPoint = { 1.0, 2.0, -3.0 };
  start.viewUp = { 0.0, 0.0, 1.0 };
  const glm::dvec3 centre(1.0, 2.0, 0.0);
  // A quarter turn about +z: (x, y) -> (-y, x) relative to the axis; height and view-up unchanged.
  const Camera quarter = TurnedCamera(start, centre, kUp, 0.5 * M_PI);
  ExpectNear(quarter.position, { 1.0, 12.0, 5.0 }, 1e-12);
  ExpectNear(quarter.focalPoint, { 1.0, 2.0, -3.0 }, 1e-12);
  ExpectNear(quarter.viewUp, kUp, 1e-12);
  // N turns of 2 pi / N come back to the start.
  Camera c = start;
  for (int k = 0; k < 36; ++k)
    c = TurnedCamera(c, centre, kUp, 2.0 * M_PI / 36);
  ExpectNear(c.position, start.position, 1e-9);
  EXPECT_ONE_LINE_ERROR(TurnedCamera(start, centre, { 0.0, 0.0, 2.0 }, 1.0));
}

TEST(Turntable, ObjectCylinderHoldsEveryVoxelAndTouchesTheFarthest)
{
  const VolumeType::Pointer       v = OffCentreBlock();
  const VolumeGeometry            g = VolumeGeometry::FromImage(v.GetPointer());
  const std::vector<std::uint8_t> mask = Above(v, 0.5f);
  const TurntableCylinder         c = ObjectCylinder(g, mask, kUp, 0.0);
  // Brute force: the middle of the voxels' x, y and z extents, the farthest voxel across the axis from it.
  glm::dvec3  lo(1e30), hi(-1e30);
  std::size_t i = 0;
  for (int z = 0; z < 16; ++z)
    for (int y = 0; y < 20; ++y)
      for (int x = 0; x < 24; ++x, ++i)
        if (mask[i])
        {
          const glm::dvec3 p = g.IndexToPhysical({ double(x), double(y), double(z) });
          lo = glm::min(lo, p);
          hi = glm::max(hi, p);
        }
  const glm::dvec3 mid = 0.5 * (lo + hi);
  ExpectNear(c.centre, mid, 1e-9);
  // The block's corners are the farthest: half its x and y extents.
  EXPECT_NEAR(c.radius, std::hypot(0.5 * (hi.x - lo.x), 0.5 * (hi.y - lo.y)), 1e-9);
  EXPECT_NEAR(c.below, lo.z - mid.z, 1e-9);
  EXPECT_NEAR(c.above, hi.z - mid.z, 1e-9);
  const TurntableCylinder padded = ObjectCylinder(g, mask, kUp, 1.5);
  EXPECT_NEAR(padded.radius, c.radius + 1.5, 1e-9);
  EXPECT_NEAR(padded.above - padded.below, c.above - c.below + 3.0, 1e-9);
  EXPECT_ONE_LINE_ERROR(ObjectCylinder(g, std::vector<std::uint8_t>(mask.size(), 0), kUp, 0.0));
  EXPECT_ONE_LINE_ERROR(ObjectCylinder(g, std::vector<std::uint8_t>(7, 1), kUp, 0.0));
}

TEST(Turntable, EveryFrameHoldsTheWholeObjectAtOneScale)
{
  const VolumeType::Pointer       v = OffCentreBlock();
  const VolumeGeometry            g = VolumeGeometry::FromImage(v.GetPointer());
  const std::vector<std::uint8_t> mask = Above(v, 0.5f);
  const TurntableCylinder         c = ObjectCylinder(g, mask, kUp, 0.0);
  for (bool parallel : { true, false })
    for (const glm::dvec3 & direction : { glm::dvec3(1, 0, 0), glm::dvec3(0.3, -0.8, 0.5), glm::dvec3(0, 0.1, 1) })
    {
      const Camera start = TurntableCamera(g, c, glm::normalize(direction), parallel, 1.25, 1.0);
      double       reach = 0.0; // the farthest a voxel gets from the image centre, over all frames (1: the edge)
      for (int k = 0; k < 24; ++k)
      {
        const Camera cam = TurnedCamera(start, c.centre, kUp, 2.0 * M_PI * k / 24);
        EXPECT_DOUBLE_EQ(cam.parallelScale, start.parallelScale);
        const glm::dvec3 view = glm::normalize(cam.position - cam.focalPoint);
        const glm::dvec3 up = glm::normalize(cam.viewUp - glm::dot(cam.viewUp, view) * view);
        const glm::dvec3 right = glm::cross(up, view);
        std::size_t      i = 0;
        for (int z = 0; z < 16; ++z)
          for (int y = 0; y < 20; ++y)
            for (int x = 0; x < 24; ++x, ++i)
              if (mask[i])
              {
                const glm::dvec3 q = g.IndexToPhysical({ double(x), double(y), double(z) }) - cam.focalPoint;
                const double     across = std::max(std::abs(glm::dot(q, up)), std::abs(glm::dot(q, right)) / 1.25);
                const double     half = parallel ? cam.parallelScale
                                                 : (glm::length(cam.position - cam.focalPoint) - glm::dot(q, view)) *
                                                 std::tan(0.5 * cam.viewAngle * M_PI / 180.0);
                reach = std::max(reach, across / half);
              }
      }
      // Inside the image with the framing margin; the cylinder's rims are sampled every 5 degrees, so a point
      // between two samples reaches at most 1 / cos(2.5 degrees) beyond them.
      EXPECT_LE(reach, kFramingFill / std::cos(M_PI / 72.0) + 1e-9) << parallel << " " << direction.x;
      EXPECT_GT(reach, 0.5 * kFramingFill) << parallel << " " << direction.x; // and not lost in the frame
    }
}

TEST(Turntable, FramesAreTheRendersOfTheTurnedCamerasBitIdenticalForAnyThreadCount)
{
  const VolumeType::Pointer v = OffCentreBlock();
  const VolumeGeometry      g = VolumeGeometry::FromImage(v.GetPointer());
  VolumeRenderer            renderer;
  renderer.SetVolume(v);
  renderer.SetClassification(MakeClassification(0, 1, 256, [](double s) { return float(0.3 * s); }));
  RenderSettings settings;
  settings.width = 40;
  settings.height = 32;
  settings.shade = false;
  const TurntableCylinder                      c = ObjectCylinder(g, Above(v, 0.5f), kUp, 1.5);
  const Camera                                 start = TurntableCamera(g, c, { 0.0, -1.0, 0.0 }, false, 1.25);
  const auto                                   saved = itk::MultiThreaderBase::GetGlobalDefaultNumberOfThreads();
  std::vector<std::vector<std::vector<float>>> runs;
  for (int threads : { 1, 2 })
  {
    itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(threads);
    runs.emplace_back();
    RenderTurntable(renderer, start, c.centre, kUp, 6, settings, [&](int k, const std::vector<float> & rgba) {
      EXPECT_EQ(k, int(runs.back().size()));
      runs.back().push_back(rgba);
    });
  }
  itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(saved);
  ASSERT_EQ(runs[0].size(), 6u);
  for (int k = 0; k < 6; ++k)
  {
    const std::vector<float> single = renderer.Render(TurnedCamera(start, c.centre, kUp, 2.0 * M_PI * k / 6), settings);
    EXPECT_EQ(0, std::memcmp(runs[0][k].data(), single.data(), single.size() * sizeof(float))) << k;
    EXPECT_EQ(0, std::memcmp(runs[1][k].data(), single.data(), single.size() * sizeof(float))) << k;
  }
  // The off-centre block seen from the side: turning it changes the picture.
  EXPECT_NE(0, std::memcmp(runs[0][0].data(), runs[0][1].data(), runs[0][0].size() * sizeof(float)));
  EXPECT_ONE_LINE_ERROR(
    RenderTurntable(renderer, start, c.centre, kUp, 1, settings, [](int, const std::vector<float> &) {}));
}

TEST(Turntable, TighteningFillsTheFrameAtEveryAngleWithoutCuttingTheObject)
{
  // A cylinder padded well beyond what the block draws (6 mm): tightened, the widest frame's drawing reaches
  // about kFramingFill of the half-image and no frame's drawing touches an edge.
  const VolumeType::Pointer v = OffCentreBlock();
  const VolumeGeometry      g = VolumeGeometry::FromImage(v.GetPointer());
  VolumeRenderer            renderer;
  renderer.SetVolume(v);
  renderer.SetClassification(MakeClassification(0, 1, 256, [](double s) { return float(0.3 * s); }));
  RenderSettings settings;
  settings.width = 96;
  settings.height = 96;
  settings.shade = false;
  const TurntableCylinder c = ObjectCylinder(g, Above(v, 0.5f), kUp, 6.0);
  const Camera            start = TurntableCamera(g, c, { 0.0, -1.0, 0.0 }, true, 1.0);
  const Camera            tight = TightenedTurntable(renderer, start, c.centre, kUp, settings);
  EXPECT_LT(tight.parallelScale, start.parallelScale);
  double widest = 0.0;
  for (int k = 0; k < 12; ++k)
  {
    const ImageExtent e = OpaqueExtent(
      renderer.Render(TurnedCamera(tight, c.centre, kUp, 2.0 * M_PI * k / 12), settings), 96, 96, kDrawnAlpha);
    ASSERT_LE(e.xMin, e.xMax) << k;
    EXPECT_GT(e.xMin, -1.0) << k;
    EXPECT_LT(e.xMax, 1.0) << k;
    EXPECT_GT(e.yMin, -1.0) << k;
    EXPECT_LT(e.yMax, 1.0) << k;
    widest = std::max({ widest, -e.xMin, e.xMax, 0.5 * (e.yMax - e.yMin) });
  }
  EXPECT_GT(widest, kFramingFill - 0.1);
  EXPECT_LE(widest, kFramingFill + 0.05);
  EXPECT_ONE_LINE_ERROR(TightenedTurntable(renderer, start, c.centre, kUp, settings, 1.0, 1));
}
