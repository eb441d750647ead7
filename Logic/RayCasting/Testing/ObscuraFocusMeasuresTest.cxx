// SPDX-License-Identifier: BSD-3-Clause
// The renderer's image-space focus measures (obscuraFocusMeasures.h) against closed forms on synthetic volumes.
#include "itkMultiThreaderBase.h"
#include "obscuraError.h"
#include "obscuraTestErrors.h"
#include "obscuraFocusMeasures.h"
#include "obscuraTestVolumes.h"
#include "obscuraVolumeRenderer.h"
#include <glm/geometric.hpp>
#include <gtest/gtest.h>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <random>

using namespace obscura;
using obscura_test::MakeClassification;
using obscura_test::MakeVolume;

namespace
{
RenderSettings
Unshaded(int size)
{
  RenderSettings s;
  s.width = s.height = size;
  s.shade = false;
  s.earlyTermination = 0.0;
  return s;
}

/** A per-voxel map of a volume's grid from a predicate on the voxel index. */
std::vector<std::uint8_t>
MapOf(const VolumeGeometry & g, const std::function<bool(int, int, int)> & inside)
{
  std::vector<std::uint8_t> m(g.VoxelCount());
  std::size_t               i = 0;
  for (int z = 0; z < g.size[2]; ++z)
    for (int y = 0; y < g.size[1]; ++y)
      for (int x = 0; x < g.size[0]; ++x)
        m[i++] = inside(x, y, z) ? 1 : 0;
  return m;
}

/** The voxel a continuous index falls in: (i - 1/2, i + 1/2], ties to the lower (the nearest-voxel rule). */
int
VoxelAt(double c)
{
  return int(std::ceil(c - 0.5));
}

/** The index-space origin and direction of pixel (col, row)'s ray, built as the renderer builds it. */
void
PixelRay(const Camera & cam, const VolumeGeometry & g, int w, int h, int col, int row, glm::dvec3 & o, glm::dvec3 & d)
{
  const glm::dvec3 forward = glm::normalize(cam.focalPoint - cam.position);
  const glm::dvec3 right = glm::normalize(glm::cross(forward, cam.viewUp));
  const glm::dvec3 up = glm::cross(right, forward);
  const double     halfH = cam.parallelScale, halfW = halfH * w / h;
  const double     px = halfW * (2.0 * (col + 0.5) / w - 1.0), py = halfH * (1.0 - 2.0 * (row + 0.5) / h);
  o = g.PhysicalToIndex(cam.position + px * right + py * up);
  d = g.physicalToIndex * forward;
}

/** Counts, along an index-space ray, the renderer's samples (t = k step from the box entry) whose voxel's z lies
 * in [z0, z1]: the n of T = (1 - a)^n. */
long
SamplesInZ(const VolumeGeometry & g, const glm::dvec3 & o, const glm::dvec3 & d, double step, int z0, int z1)
{
  double tEnter, tExit;
  if (!g.ClipRay(o, d, tEnter, tExit))
    return 0;
  long n = 0;
  for (long k = long(std::ceil(std::max(tEnter, 0.0) / step)); k * step <= tExit; ++k)
  {
    const int z = std::clamp(VoxelAt(o.z + k * step * d.z), 0, g.size[2] - 1);
    n += z >= z0 && z <= z1;
  }
  return n;
}

/** A constant medium (value 1, opacity `a` per mm) of n^3 voxels of 1 mm viewed along -z by a parallel camera. */
struct Medium
{
  VolumeType::Pointer volume;
  VolumeGeometry      g;
  VolumeRenderer      renderer;
  Camera              cam;
  Medium(int n, double a)
    : volume(MakeVolume(n, n, n, 1.0, [](int, int, int) { return 1.f; }))
    , g(VolumeGeometry::FromImage(volume.GetPointer()))
  {
    renderer.SetVolume(volume);
    renderer.SetClassification(MakeClassification(0, 2, 3, [=](double) { return float(a); }));
    cam = Camera::LookingAt(g, { 0, 0, 1 }, true);
  }
};

bool
SameBits(const std::vector<float> & a, const std::vector<float> & b)
{
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

void
ExpectSameMeasures(const FocusMeasures & a, const FocusMeasures & b)
{
  EXPECT_EQ(a.focusPixels, b.focusPixels);
  EXPECT_EQ(a.coveredPixels, b.coveredPixels);
  EXPECT_EQ(a.contextPixels, b.contextPixels);
  EXPECT_EQ(a.keptContextPixels, b.keptContextPixels);
  EXPECT_EQ(a.outsidePixels, b.outsidePixels);
  EXPECT_EQ(0, std::memcmp(&a.focusOpacity, &b.focusOpacity, sizeof(double)));
  EXPECT_EQ(0, std::memcmp(&a.totalOpacity, &b.totalOpacity, sizeof(double)));
  EXPECT_EQ(0, std::memcmp(&a.outsideOpacity, &b.outsideOpacity, sizeof(double)));
  EXPECT_EQ(0, std::memcmp(&a.focusCoverage, &b.focusCoverage, sizeof(double)));
  EXPECT_EQ(0, std::memcmp(&a.focusImageShare, &b.focusImageShare, sizeof(double)));
  EXPECT_EQ(0, std::memcmp(&a.contextCoverage, &b.contextCoverage, sizeof(double)));
  EXPECT_EQ(0, std::memcmp(&a.fogLevel, &b.fogLevel, sizeof(double)));
  EXPECT_TRUE(SameBits(a.coverageMap, b.coverageMap));
}

/** The closed form of a focus cube (x, y in [c0, c1], z in [z0, z1]) in a constant medium seen along -z: every
 * ray through the box takes the same samples, so per pixel F = (1 - a)^front (1 - (1 - a)^focus) and
 * A = 1 - (1 - a)^all, a the per-step opacity; the measures follow from the pixel counts. */
void
CheckFocusCube(double a, int c0, int c1, int z0, int z1, int size, bool covered)
{
  const int  n = 20;
  Medium     m(n, a);
  const auto focus =
    MapOf(m.g, [&](int x, int y, int z) { return x >= c0 && x <= c1 && y >= c0 && y <= c1 && z >= z0 && z <= z1; });
  m.renderer.SetFocusMask(&focus);
  RenderSettings s = Unshaded(size);
  s.sampleDistance = 0.5;
  FocusMeasures fm;
  const auto    image = m.renderer.Render(m.cam, s, &fm);

  // Pixel counts from the pixel rays' (x, y) cells.
  std::size_t focusPixels = 0, boxPixels = 0;
  glm::dvec3  o, d, oBox;
  for (int row = 0; row < size; ++row)
    for (int col = 0; col < size; ++col)
    {
      PixelRay(m.cam, m.g, size, size, col, row, o, d);
      const bool inBox = o.x >= -0.5 && o.x <= n - 0.5 && o.y >= -0.5 && o.y <= n - 0.5;
      boxPixels += inBox;
      if (inBox)
        oBox = o;
      const int vx = VoxelAt(o.x), vy = VoxelAt(o.y);
      focusPixels += inBox && vx >= c0 && vx <= c1 && vy >= c0 && vy <= c1;
    }
  ASSERT_GT(focusPixels, 0u);
  // The classification stores opacities in float.
  const double as = Classification::OpacityForStep(double(float(a)), s.sampleDistance, 1.0);
  const long   front = SamplesInZ(m.g, oBox, d, s.sampleDistance, z1 + 1, n - 1);
  const long   inFocus = SamplesInZ(m.g, oBox, d, s.sampleDistance, z0, z1);
  const long   all = SamplesInZ(m.g, oBox, d, s.sampleDistance, 0, n - 1);
  const double F = std::pow(1.0 - as, double(front)) * (1.0 - std::pow(1.0 - as, double(inFocus)));
  const double A = 1.0 - std::pow(1.0 - as, double(all));

  EXPECT_EQ(fm.width, size);
  EXPECT_EQ(fm.focusPixels, focusPixels);
  EXPECT_EQ(fm.contextPixels, boxPixels - focusPixels);
  EXPECT_EQ(fm.outsidePixels, std::size_t(size) * size - boxPixels);
  EXPECT_EQ(F >= 0.5 * A, covered); // the case is the one the test means
  EXPECT_EQ(fm.focusCoverage, F >= 0.5 * A ? 1.0 : 0.0);
  EXPECT_NEAR(fm.focusImageShare, double(focusPixels) * F / (double(boxPixels) * A), 1e-12);
  EXPECT_NEAR(fm.totalOpacity, double(boxPixels) * A, 1e-9);
  EXPECT_EQ(fm.contextCoverage, A >= 0.2 ? 1.0 : 0.0);
  EXPECT_EQ(fm.fogLevel, 0.0); // no object map: the object is the whole box, outside it nothing has opacity
  // The image's alpha is the same A.
  double alphaSum = 0.0;
  for (std::size_t i = 3; i < image.size(); i += 4)
    alphaSum += image[i];
  EXPECT_NEAR(alphaSum, fm.totalOpacity, 1e-4 * boxPixels);
}
} // namespace

TEST(FocusMeasures, FocusCubeBehindAContextSlabMatchesClosedForm)
{
  // Ten voxels of context in front of the focus: T = (1 - a)^n hides most of it.
  CheckFocusCube(0.1, 6, 13, 3, 8, 41, false);
}

TEST(FocusMeasures, FocusCubeInFrontIsCovered)
{
  // The focus at the front, thick and dense enough to give more than half of each pixel's opacity.
  CheckFocusCube(0.2, 5, 12, 12, 19, 37, true);
}

TEST(FocusMeasures, FocusHiddenByOpaqueContextHasCoverageZero)
{
  // Opaque context: early termination stops every ray before it reaches the focus, whose silhouette is still
  // found geometrically.
  Medium     m(20, 0.999);
  const auto focus = MapOf(m.g, [](int x, int y, int z) { return x >= 6 && x <= 13 && y >= 6 && y <= 13 && z <= 5; });
  m.renderer.SetFocusMask(&focus);
  RenderSettings s = Unshaded(32);
  s.earlyTermination = 0.01;
  FocusMeasures fm;
  m.renderer.Render(m.cam, s, &fm);
  EXPECT_GT(fm.focusPixels, 20u);
  EXPECT_EQ(fm.coveredPixels, 0u);
  EXPECT_EQ(fm.focusCoverage, 0.0);
  EXPECT_EQ(fm.focusOpacity, 0.0);
  EXPECT_EQ(fm.focusImageShare, 0.0);
  EXPECT_EQ(fm.contextCoverage, 1.0);
  // The coverage map marks the focus silhouette uncovered (red).
  std::size_t red = 0;
  for (std::size_t i = 0; i < fm.coverageMap.size(); i += 4)
    red += fm.coverageMap[i] == 1.0f && fm.coverageMap[i + 1] == 0.0f && fm.coverageMap[i + 2] == 0.0f;
  EXPECT_EQ(red, fm.focusPixels);
}

TEST(FocusMeasures, EmptyContextGivesCoverageOneAndNoFog)
{
  // Only a focus slab (x in [6, 13], all y and z) has opacity; along x the interpolated value exceeds 1/2 exactly
  // where the nearest voxel is in the slab, so every opaque sample is a focus sample.
  const int            n = 20;
  auto                 volume = MakeVolume(n, n, n, 1.0, [](int x, int, int) { return x >= 6 && x <= 13 ? 1.f : 0.f; });
  const VolumeGeometry g = VolumeGeometry::FromImage(volume.GetPointer());
  VolumeRenderer       r;
  r.SetVolume(volume);
  r.SetClassification(MakeClassification(0, 1, 2, [](double v) { return v > 0.5 ? 0.3f : 0.f; }));
  const auto focus = MapOf(g, [](int x, int, int) { return x >= 6 && x <= 13; });
  r.SetFocusMask(&focus);
  FocusMeasures fm;
  r.Render(Camera::LookingAt(g, { 0, 0, 1 }, true), Unshaded(40), &fm);
  EXPECT_GT(fm.focusPixels, 100u);
  EXPECT_EQ(fm.focusCoverage, 1.0);
  EXPECT_NEAR(fm.focusImageShare, 1.0, 1e-12); // sum of T alpha against 1 - prod(1 - alpha): equal up to rounding
  EXPECT_EQ(fm.fogLevel, 0.0);
  EXPECT_GT(fm.contextPixels, 0u);
  EXPECT_EQ(fm.keptContextPixels, 0u); // the context is empty: nothing kept
  EXPECT_EQ(fm.contextCoverage, 0.0);
}

TEST(FocusMeasures, FogOutsideTheObjectMatchesClosedForm)
{
  // A fog of opacity a everywhere; the object is a column x in [8, 11]; the view lies inside the box, so every
  // pixel outside the object's silhouette sees the fog over the whole depth: fogLevel = 1 - (1 - a)^k.
  const int    n = 20;
  const double a = 0.05;
  Medium       m(n, a);
  const auto   object = MapOf(m.g, [](int x, int, int) { return x >= 8 && x <= 11; });
  m.renderer.SetObjectMask(&object);
  m.cam.parallelScale = 8.0;
  RenderSettings s = Unshaded(30);
  s.sampleDistance = 0.7;
  FocusMeasures fm;
  m.renderer.Render(m.cam, s, &fm);
  glm::dvec3  o, d;
  std::size_t outside = 0;
  for (int row = 0; row < 30; ++row)
    for (int col = 0; col < 30; ++col)
    {
      PixelRay(m.cam, m.g, 30, 30, col, row, o, d);
      const int vx = VoxelAt(o.x);
      outside += !(vx >= 8 && vx <= 11);
    }
  const long k = SamplesInZ(m.g, o, d, s.sampleDistance, 0, n - 1);
  EXPECT_EQ(fm.outsidePixels, outside);
  EXPECT_EQ(fm.focusPixels, 0u); // no focus map: no focus
  EXPECT_EQ(fm.focusCoverage, 0.0);
  const double af = double(float(a)); // the classification stores opacities in float
  EXPECT_NEAR(
    fm.fogLevel, 1.0 - std::pow(1.0 - Classification::OpacityForStep(af, s.sampleDistance, 1.0), double(k)), 1e-12);
  EXPECT_NEAR(fm.fogLevel, 1.0 - std::pow(1.0 - af, k * s.sampleDistance), 1e-12);
}

TEST(FocusMeasures, SilhouettesIgnoreEmptySpaceSkipping)
{
  // A transparent volume: every block is skipped and no sample is taken, yet the maps' silhouettes are found.
  const int            n = 24;
  auto                 volume = MakeVolume(n, n, n, 1.0, [](int, int, int) { return 0.f; });
  const VolumeGeometry g = VolumeGeometry::FromImage(volume.GetPointer());
  VolumeRenderer       r;
  r.SetVolume(volume);
  r.SetClassification(MakeClassification(0, 1, 2, [](double v) { return v > 0.5 ? 1.f : 0.f; }));
  const auto focus = MapOf(g, [](int x, int y, int z) { return x >= 5 && x <= 9 && y >= 10 && y <= 15 && z == 12; });
  const auto object = MapOf(g, [](int x, int y, int) { return x >= 3 && x <= 20 && y >= 3 && y <= 20; });
  r.SetFocusMask(&focus);
  r.SetObjectMask(&object);
  const Camera  cam = Camera::LookingAt(g, { 0, 0, 1 }, true);
  FocusMeasures fm;
  r.Render(cam, Unshaded(48), &fm);
  EXPECT_EQ(r.LastSampleCount(), 0u);
  std::size_t focusPixels = 0, objectPixels = 0;
  glm::dvec3  o, d;
  for (int row = 0; row < 48; ++row)
    for (int col = 0; col < 48; ++col)
    {
      PixelRay(cam, g, 48, 48, col, row, o, d);
      const int vx = VoxelAt(o.x), vy = VoxelAt(o.y);
      focusPixels += vx >= 5 && vx <= 9 && vy >= 10 && vy <= 15;
      objectPixels += vx >= 3 && vx <= 20 && vy >= 3 && vy <= 20;
    }
  EXPECT_EQ(fm.focusPixels, focusPixels);
  EXPECT_EQ(fm.contextPixels, objectPixels - focusPixels);
  EXPECT_EQ(fm.outsidePixels, 48u * 48u - objectPixels);
  // No opacity anywhere: every ratio is 0, and the denominators say which ones are undefined.
  EXPECT_FALSE(fm.HasOpacity());
  EXPECT_EQ(fm.focusImageShare, 0.0);
  EXPECT_EQ(fm.focusCoverage, 0.0);
  EXPECT_EQ(fm.contextCoverage, 0.0);
  EXPECT_EQ(fm.fogLevel, 0.0);
}

TEST(FocusMeasures, ObliqueSilhouetteMatchesABruteForceCellTest)
{
  // A perspective view from an oblique direction: the focus silhouette against a brute-force test of the pixel
  // rays against every focus cell (slab intersection of the ray with each cell).
  const int            n = 16;
  auto                 volume = MakeVolume(n, n, n, 1.0, [](int, int, int) { return 0.f; });
  const VolumeGeometry g = VolumeGeometry::FromImage(volume.GetPointer());
  VolumeRenderer       r;
  r.SetVolume(volume);
  r.SetClassification(MakeClassification(0, 1, 2, [](double) { return 0.f; }));
  auto inFocus = [](int x, int y, int z) { return (x - 6) * (x - 6) + (y - 9) * (y - 9) + (z - 7) * (z - 7) <= 6; };
  const auto focus = MapOf(g, inFocus);
  r.SetFocusMask(&focus);
  const Camera  cam = Camera::LookingAt(g, glm::normalize(glm::dvec3(0.3, -0.5, 0.8)), false);
  const int     size = 40;
  FocusMeasures fm;
  r.Render(cam, Unshaded(size), &fm);
  const glm::dvec3 forward = glm::normalize(cam.focalPoint - cam.position);
  const glm::dvec3 right = glm::normalize(glm::cross(forward, cam.viewUp));
  const glm::dvec3 up = glm::cross(right, forward);
  const double     halfH = std::tan(0.5 * cam.viewAngle * M_PI / 180.0);
  std::size_t      expected = 0, ambiguous = 0;
  for (int row = 0; row < size; ++row)
    for (int col = 0; col < size; ++col)
    {
      const double     px = halfH * (2.0 * (col + 0.5) / size - 1.0), py = halfH * (1.0 - 2.0 * (row + 0.5) / size);
      const glm::dvec3 o = g.PhysicalToIndex(cam.position);
      const glm::dvec3 d = g.physicalToIndex * glm::normalize(forward + px * right + py * up);
      // The smallest margin by which the ray misses or hits any focus cell decides whether rounding could matter.
      bool   hit = false;
      double closest = 1e9;
      for (int z = 0; z < n; ++z)
        for (int y = 0; y < n; ++y)
          for (int x = 0; x < n; ++x)
          {
            if (!inFocus(x, y, z))
              continue;
            double       t0 = -1e300, t1 = 1e300;
            const double c[3] = { double(x), double(y), double(z) };
            for (int a = 0; a < 3; ++a)
            {
              double ta = (c[a] - 0.5 - o[a]) / d[a], tb = (c[a] + 0.5 - o[a]) / d[a];
              if (ta > tb)
                std::swap(ta, tb);
              t0 = std::max(t0, ta);
              t1 = std::min(t1, tb);
            }
            hit = hit || t1 > t0;
            closest = std::min(closest, std::abs(t1 - t0));
          }
      expected += hit;
      ambiguous += closest < 1e-9;
      const float * cell = &fm.coverageMap[4 * (std::size_t(row) * size + col)];
      const bool    inSilhouette = cell[0] == 1.0f && cell[1] == 0.0f && cell[2] == 0.0f; // uncovered focus: red
      if (closest >= 1e-9)
      {
        EXPECT_EQ(inSilhouette, hit) << col << ", " << row;
      }
    }
  EXPECT_GT(expected, 30u);
  EXPECT_NEAR(double(fm.focusPixels), double(expected), double(ambiguous));
}

TEST(FocusMeasures, FocusOfOneVoxelAndFocusOnTheBorder)
{
  // One voxel, and a slab on the volume's face (its cells reach the sampled box's face at -1/2): the silhouettes
  // are the pixels whose rays cross those cells, and in a constant medium every such pixel has F > 0.
  const int n = 12, size = 64;
  Medium    m(n, 0.3);
  for (int which = 0; which < 2; ++which)
  {
    auto       inside = [&](int x, int y, int z) { return which == 0 ? (x == 4 && y == 7 && z == 9) : x <= 1; };
    const auto focus = MapOf(m.g, inside);
    m.renderer.SetFocusMask(&focus);
    FocusMeasures fm;
    m.renderer.Render(m.cam, Unshaded(size), &fm);
    std::size_t expected = 0;
    glm::dvec3  o, d;
    for (int row = 0; row < size; ++row)
      for (int col = 0; col < size; ++col)
      {
        PixelRay(m.cam, m.g, size, size, col, row, o, d);
        const bool inBox = o.x >= -0.5 && o.x <= n - 0.5 && o.y >= -0.5 && o.y <= n - 0.5;
        const int  vx = std::clamp(VoxelAt(o.x), 0, n - 1), vy = std::clamp(VoxelAt(o.y), 0, n - 1);
        expected += inBox && (which == 0 ? (vx == 4 && vy == 7) : vx <= 1);
      }
    EXPECT_GT(expected, 0u) << which;
    EXPECT_EQ(fm.focusPixels, expected) << which;
    // The one voxel is behind 2 voxels of medium (z 10 and 11): not covered; the slab runs the whole depth.
    EXPECT_EQ(fm.focusCoverage, which == 0 ? 0.0 : 1.0) << which;
    EXPECT_GT(fm.focusOpacity, 0.0) << which;
  }
}

TEST(FocusMeasures, BitIdenticalForAnyThreadCount)
{
  std::mt19937                          rng(3);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  auto                                  volume = MakeVolume(
    36, 32, 28, 0.9, [&](int x, int y, int z) { return std::hypot(x - 18.0, y - 16.0, z - 14.0) < 12 ? u(rng) : 0.f; });
  const VolumeGeometry g = VolumeGeometry::FromImage(volume.GetPointer());
  VolumeRenderer       r;
  r.SetVolume(volume);
  r.SetClassification(MakeClassification(0, 1, 64, [](double s) { return s < 0.3 ? 0.f : float(0.5 * s); }));
  const auto focus = MapOf(g, [](int x, int y, int z) { return std::hypot(x - 16.0, y - 15.0, z - 12.0) < 5; });
  const auto object = MapOf(g, [](int x, int y, int z) { return std::hypot(x - 18.0, y - 16.0, z - 14.0) < 12; });
  r.SetFocusMask(&focus);
  r.SetObjectMask(&object);
  const Camera   cam = Camera::LookingAt(g, glm::normalize(glm::dvec3(0.4, 0.8, -0.3)), false);
  RenderSettings s = Unshaded(57);
  s.earlyTermination = 0.01;
  const auto                      saved = itk::MultiThreaderBase::GetGlobalDefaultNumberOfThreads();
  std::vector<std::vector<float>> images;
  std::vector<FocusMeasures>      measures;
  for (int t : { 1, 2, 3 })
  {
    itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(t);
    measures.emplace_back();
    images.push_back(r.Render(cam, s, &measures.back()));
  }
  itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(saved);
  EXPECT_GT(measures[0].focusPixels, 50u);
  EXPECT_GT(measures[0].focusOpacity, 0.0);
  for (std::size_t k = 1; k < images.size(); ++k)
  {
    EXPECT_TRUE(SameBits(images[k], images[0]));
    ExpectSameMeasures(measures[k], measures[0]);
  }
}

TEST(FocusMeasures, MeasuresLeaveTheImageBitIdentical)
{
  // Shaded, with early termination and a focus: asking for the measures changes no bit of the image, plain or
  // exploded.
  std::mt19937                          rng(8);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  auto                                  volume = MakeVolume(30, 30, 30, 1.0, [&](int x, int y, int z) {
    return std::hypot(x - 15.0, y - 15.0, z - 15.0) < 11 ? 0.3f + 0.7f * u(rng) : 0.f;
  });
  const VolumeGeometry                  g = VolumeGeometry::FromImage(volume.GetPointer());
  auto                                  gradient = GradientImageType::New();
  gradient->CopyInformation(volume);
  gradient->SetRegions(volume->GetLargestPossibleRegion());
  gradient->Allocate();
  for (std::size_t i = 0; i < g.VoxelCount(); ++i)
    gradient->GetBufferPointer()[i] = itk::CovariantVector<float, 3>(float(u(rng) - 0.5f));
  VolumeRenderer r;
  r.SetVolume(volume);
  r.SetGradient(gradient);
  r.SetClassification(MakeClassification(
    0, 1, 128, [](double s) { return s < 0.4 ? 0.f : float(s); }, 0.9f, 0.6f, 0.3f));
  const auto     focus = MapOf(g, [](int x, int y, int z) { return std::hypot(x - 12.0, y - 16.0, z - 15.0) < 4; });
  RenderSettings s;
  s.width = 48;
  s.height = 40;
  const Camera cam = Camera::LookingAt(g, glm::normalize(glm::dvec3(-0.5, 0.6, 0.6)), true);
  const auto   before = r.Render(cam, s);
  r.SetFocusMask(&focus);
  FocusMeasures fm;
  const auto    measured = r.Render(cam, s, &fm);
  const auto    after = r.Render(cam, s);
  EXPECT_TRUE(SameBits(before, measured));
  EXPECT_TRUE(SameBits(before, after));
  EXPECT_GT(fm.focusPixels, 0u);

  r.SetExplosion({ 1, 0, 0 }, { -3.0, 4.0 }, { -6.0, 0.0, 5.0 });
  const auto    exploded = r.Render(cam, s);
  FocusMeasures efm;
  const auto    explodedMeasured = r.Render(cam, s, &efm);
  EXPECT_TRUE(SameBits(exploded, explodedMeasured));
  EXPECT_GT(efm.focusPixels, 0u);
}

TEST(FocusMeasures, ExplodedViewMovesTheSilhouetteWithItsSlab)
{
  // A focus cube right of the cutting plane: its slab moves +5 mm along x, and so does its silhouette.
  const int  n = 20;
  Medium     m(n, 0.1);
  const auto focus = MapOf(m.g, [](int x, int y, int z) { return x >= 12 && x <= 16 && y >= 4 && y <= 9 && z >= 5; });
  m.renderer.SetFocusMask(&focus);
  m.renderer.SetExplosion({ 1, 0, 0 }, { 0.0 }, { -5.0, 5.0 });
  const int     size = 50;
  FocusMeasures fm;
  m.renderer.Render(m.cam, Unshaded(size), &fm);
  std::size_t expected = 0;
  glm::dvec3  o, d;
  for (int row = 0; row < size; ++row)
    for (int col = 0; col < size; ++col)
    {
      PixelRay(m.cam, m.g, size, size, col, row, o, d);
      const int vx = VoxelAt(o.x - 5.0), vy = VoxelAt(o.y);
      expected += vx >= 12 && vx <= 16 && vy >= 4 && vy <= 9;
    }
  EXPECT_GT(expected, 20u);
  EXPECT_EQ(fm.focusPixels, expected);
  // With no displacement the exploded view is the plain one, measures included.
  m.renderer.SetExplosion({ 1, 0, 0 }, { 0.0 }, { 0.0, 0.0 });
  FocusMeasures still, plain;
  m.renderer.Render(m.cam, Unshaded(size), &still);
  m.renderer.SetExplosion({ 1, 0, 0 }, {}, {});
  m.renderer.Render(m.cam, Unshaded(size), &plain);
  EXPECT_EQ(still.focusPixels, plain.focusPixels);
  EXPECT_EQ(still.coveredPixels, plain.coveredPixels);
  EXPECT_NEAR(still.focusImageShare, plain.focusImageShare, 1e-12);
}

TEST(FocusMeasures, RefusesMaximumIntensityProjectionAndWrongSizes)
{
  Medium         m(8, 0.1);
  RenderSettings s = Unshaded(8);
  FocusMeasures  fm;
  s.blend = BlendMode::MaximumIntensity;
  EXPECT_ONE_LINE_ERROR(m.renderer.Render(m.cam, s, &fm));
  EXPECT_NO_THROW(m.renderer.Render(m.cam, s)); // MIP itself still renders
  s.blend = BlendMode::Composite;
  const std::vector<std::uint8_t> wrong(10, 1);
  m.renderer.SetFocusMask(&wrong);
  EXPECT_ONE_LINE_ERROR(m.renderer.Render(m.cam, s, &fm));
  EXPECT_NO_THROW(m.renderer.Render(m.cam, s)); // maps are not read without measures
  m.renderer.SetFocusMask(nullptr);
  m.renderer.SetObjectMask(&wrong);
  EXPECT_ONE_LINE_ERROR(m.renderer.Render(m.cam, s, &fm));
}

TEST(FocusMeasures, ReductionDegenerateCases)
{
  // Nothing at all: every measure 0, every denominator 0.
  FocusMeasures none = ReduceFocusMeasures(std::vector<FocusPixel>(6), 3, 2);
  EXPECT_EQ(none.focusCoverage, 0.0);
  EXPECT_EQ(none.focusImageShare, 0.0);
  EXPECT_EQ(none.contextCoverage, 0.0);
  EXPECT_EQ(none.fogLevel, 0.0);
  EXPECT_FALSE(none.HasFocus() || none.HasOpacity() || none.HasContext());
  EXPECT_EQ(none.outsidePixels, 6u);
  EXPECT_EQ(none.coverageMap.size(), 24u);
  // Hand-made pixels: covered at exactly half, uncovered below, F = 0 never covered, context threshold 0.2.
  std::vector<FocusPixel> p(6);
  const std::uint8_t      fo = FocusPixel::kFocus | FocusPixel::kObject;
  p[0] = { 0.25, 0.5, fo };                 // exactly half: covered
  p[1] = { 0.2, 0.5, fo };                  // below half
  p[2] = { 0.0, 0.0, fo };                  // transparent focus pixel: not covered
  p[3] = { 0.0, 0.2, FocusPixel::kObject }; // context kept at exactly 0.2
  p[4] = { 0.0, 0.1, FocusPixel::kObject }; // context lost
  p[5] = { 0.0, 0.3, 0 };                   // fog
  const FocusMeasures m = ReduceFocusMeasures(p, 2, 3);
  EXPECT_EQ(m.focusPixels, 3u);
  EXPECT_EQ(m.coveredPixels, 1u);
  EXPECT_DOUBLE_EQ(m.focusCoverage, 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(m.focusImageShare, 0.45 / 1.6);
  EXPECT_EQ(m.contextPixels, 2u);
  EXPECT_DOUBLE_EQ(m.contextCoverage, 0.5);
  EXPECT_EQ(m.outsidePixels, 1u);
  EXPECT_DOUBLE_EQ(m.fogLevel, 0.3);
  EXPECT_EQ(m.coverageMap[1], 1.0f);  // covered: green
  EXPECT_EQ(m.coverageMap[4], 1.0f);  // uncovered: red
  EXPECT_EQ(m.coverageMap[22], 0.3f); // fog: blue = A
  EXPECT_ONE_LINE_ERROR(ReduceFocusMeasures(p, 3, 3));
}

TEST(FocusMeasures, ShownLuminanceIsTheObjectsOwnColourWeightedByOpacity)
{
  // Three object pixels over a grey-blue background bg: an opaque white one (L = 1), a 25%-opaque red one whose own
  // colour is (0.8, 0, 0) before compositing (L = 0.2126 * 0.8), and a fully transparent one (weight 0); a fourth
  // pixel outside the object is ignored. Weighted: (1 * 1 + 0.25 * 0.2126 * 0.8) / 1.25.
  const glm::dvec3   bg(0.1, 0.2, 0.4);
  auto               over = [&](glm::dvec3 c, double a) { return c * a + (1.0 - a) * bg; };
  std::vector<float> rgba;
  for (auto [c, a] : { std::pair{ glm::dvec3(1.0), 1.0 },
                       std::pair{ glm::dvec3(0.8, 0, 0), 0.25 },
                       std::pair{ glm::dvec3(0.5), 0.0 },
                       std::pair{ glm::dvec3(1.0), 1.0 } })
  {
    const glm::dvec3 p = over(c, a);
    rgba.insert(rgba.end(), { float(p.r), float(p.g), float(p.b), float(a) });
  }
  const std::vector<std::uint8_t> object{ 1, 1, 1, 0 };
  EXPECT_NEAR(ShownLuminance(rgba, object, bg), (1.0 + 0.25 * 0.2126 * 0.8) / 1.25, 1e-6);
  // MeanLuminance counts the background seen through the transparent pixels as the object's brightness.
  EXPECT_LT(MeanLuminance(rgba, object), ShownLuminance(rgba, object, bg));
  // The opacity the weighting leaves out: (1 + 0.25 + 0) / 3 over the object.
  EXPECT_NEAR(MeanOpacity(rgba, object), 1.25 / 3.0, 1e-7);
  EXPECT_EQ(MeanOpacity(rgba, { 0, 0, 0, 0 }), 0.0);
  // Nothing opaque: 0, not a division by zero; a set of the wrong size is refused.
  EXPECT_EQ(ShownLuminance(rgba, { 0, 0, 1, 0 }, bg), 0.0);
  EXPECT_ONE_LINE_ERROR(ShownLuminance(rgba, { 1, 1 }, bg));
}
