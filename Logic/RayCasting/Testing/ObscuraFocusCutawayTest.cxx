// SPDX-License-Identifier: BSD-3-Clause
// The cutaway focus+context mode (RenderSettings::FocusContext::Cutaway): its image-space cut (FocusCutaway)
// against a brute-force distance search, and the renderer on synthetic phantoms against the plain render and the
// uniform context factor, with the focus measures as the yardstick.
#include "itkMultiThreaderBase.h"
#include "obscuraError.h"
#include "obscuraTestErrors.h"
#include "obscuraFocusCutaway.h"
#include "obscuraTestVolumes.h"
#include "obscuraVolumeRenderer.h"
#include <gtest/gtest.h>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <random>

using namespace obscura;
using obscura_test::MakeClassification;
using obscura_test::MakeVolume;

namespace
{
const double kInf = std::numeric_limits<double>::infinity();

bool
SameBits(const std::vector<float> & a, const std::vector<float> & b)
{
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

/** Checks Build() against its definition by brute force: r the smallest distance to a silhouette pixel, depth the
 * entry of one silhouette pixel at that distance, the limit the smoothstep funnel. */
void
CheckAgainstBruteForce(const std::vector<double> & entry, int w, int h, double c, double margin)
{
  const FocusCutaway cut = FocusCutaway::Build(entry, w, h, c, margin);
  ASSERT_EQ(cut.limit.size(), entry.size());
  for (int row = 0; row < h; ++row)
    for (int col = 0; col < w; ++col)
    {
      long best = std::numeric_limits<long>::max();
      for (int r = 0; r < h; ++r)
        for (int q = 0; q < w; ++q)
          if (entry[std::size_t(r) * w + q] < kInf)
            best = std::min(best, long(r - row) * (r - row) + long(q - col) * (q - col));
      const std::size_t i = std::size_t(row) * w + col;
      if (best == std::numeric_limits<long>::max())
      {
        EXPECT_EQ(cut.distance[i], kInf);
        EXPECT_EQ(cut.depth[i], kInf);
        EXPECT_EQ(cut.limit[i], 1.0);
        continue;
      }
      const double r = std::sqrt(double(best));
      ASSERT_EQ(cut.distance[i], r) << "pixel " << col << ", " << row;
      bool depthOfANearest = false;
      for (int rr = 0; rr < h; ++rr)
        for (int q = 0; q < w; ++q)
        {
          const double e = entry[std::size_t(rr) * w + q];
          if (e < kInf && long(rr - row) * (rr - row) + long(q - col) * (q - col) == best && e == cut.depth[i])
            depthOfANearest = true;
        }
      EXPECT_TRUE(depthOfANearest) << "pixel " << col << ", " << row;
      const double x = margin > 0.0 ? std::min(1.0, r / margin) : (r > 0.0 ? 1.0 : 0.0);
      EXPECT_NEAR(cut.limit[i], c + (1.0 - c) * x * x * (3.0 - 2.0 * x), 1e-15);
      if (r >= margin && r > 0.0)
      {
        EXPECT_EQ(cut.limit[i], 1.0); // exactly: the context beyond the margin is untouched
      }
    }
}

/** A dense phantom: a focus ball (value 0.5, radius `focusRadius`) at the centre of a medium (0.3) inside a dense
 * shell (1.0) from radius `shellInner` to 17, zeros beyond; n = 40 voxels of 1 mm. */
struct Phantom
{
  VolumeType::Pointer       volume;
  VolumeType::Pointer       uniform; ///< the uniform mode's opacity factor: 1 on the focus, 0.15 elsewhere
  VolumeGeometry            g;
  std::vector<std::uint8_t> focus;
  VolumeRenderer            renderer;
  Camera                    cam;

  Phantom(double focusRadius, double shellInner, const std::function<bool(int, int, int)> & inFocus = nullptr)
  {
    const int  n = 40;
    const auto r = [](int x, int y, int z) { return std::hypot(x - 19.5, y - 19.5, z - 19.5); };
    auto       isFocus = [&](int x, int y, int z) { return inFocus ? inFocus(x, y, z) : r(x, y, z) < focusRadius; };
    volume = MakeVolume(n, n, n, 1.0, [&](int x, int y, int z) {
      const double d = r(x, y, z);
      return isFocus(x, y, z) ? 0.5f : d < shellInner ? 0.3f : d < 17.0 ? 1.0f : 0.0f;
    });
    uniform = MakeVolume(n, n, n, 1.0, [&](int x, int y, int z) { return isFocus(x, y, z) ? 1.0f : 0.15f; });
    g = VolumeGeometry::FromImage(volume.GetPointer());
    focus.resize(g.VoxelCount());
    std::size_t i = 0;
    for (int z = 0; z < n; ++z)
      for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x)
          focus[i++] = isFocus(x, y, z);
    renderer.SetVolume(volume);
    renderer.SetClassification(MakeClassification(0, 1, 256, [](double v) {
      return v < 0.05 ? 0.f : v < 0.4 ? 0.1f : v < 0.7 ? 0.8f : 0.95f;
    }));
    renderer.SetFocusMask(&focus);
    cam = Camera::LookingAt(g, { 0.3, -0.5, 0.8 }, false);
  }
  static RenderSettings
  Settings(RenderSettings::FocusContext mode)
  {
    RenderSettings s;
    s.width = s.height = 64;
    s.shade = false;
    s.focusContext = mode;
    return s;
  }
  std::vector<float>
  Render(RenderSettings::FocusContext mode, FocusMeasures & m, bool withUniform = false)
  {
    renderer.SetOpacityModulation(withUniform ? uniform.GetPointer() : nullptr);
    auto image = renderer.Render(cam, Settings(mode), &m);
    renderer.SetOpacityModulation(nullptr);
    return image;
  }
};

/** Pixels of the measures' focus silhouette (red or green in the coverage map). */
std::vector<bool>
FocusSilhouette(const FocusMeasures & m)
{
  std::vector<bool> fs(std::size_t(m.width) * m.height);
  for (std::size_t i = 0; i < fs.size(); ++i)
    fs[i] = m.coverageMap[4 * i + 2] == 0.0f && (m.coverageMap[4 * i] == 1.0f) != (m.coverageMap[4 * i + 1] == 1.0f);
  return fs;
}

/** Every pixel farther than `reach` pixels from the focus silhouette is bit-identical in a and b. Returns how many
 * pixels differ at all. */
int
ExpectUnchangedAwayFromFocus(const std::vector<float> & a, const std::vector<float> & b, const FocusMeasures & m,
                             double reach)
{
  const std::vector<bool> fs = FocusSilhouette(m);
  int                     differing = 0;
  for (int row = 0; row < m.height; ++row)
    for (int col = 0; col < m.width; ++col)
    {
      const std::size_t i = std::size_t(row) * m.width + col;
      const bool        same = std::memcmp(&a[4 * i], &b[4 * i], 4 * sizeof(float)) == 0;
      differing += !same;
      if (same)
        continue;
      double nearest = kInf;
      for (int r = 0; r < m.height; ++r)
        for (int q = 0; q < m.width; ++q)
          if (fs[std::size_t(r) * m.width + q])
            nearest = std::min(nearest, std::hypot(r - row, q - col));
      EXPECT_LE(nearest, reach) << "pixel " << col << ", " << row << " changed far from the focus";
    }
  return differing;
}
} // namespace

TEST(FocusCutaway, DistancesDepthsAndLimitsMatchBruteForce)
{
  std::mt19937                           rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (const auto & [w, h, density] : std::vector<std::tuple<int, int, double>>{
         { 17, 13, 0.03 }, { 9, 21, 0.2 }, { 31, 1, 0.1 }, { 1, 12, 0.3 }, { 12, 12, 0.9 } })
  {
    std::vector<double> entry(std::size_t(w) * h, kInf);
    for (double & e : entry)
      if (u(rng) < density)
        e = std::floor(10.0 * u(rng)); // repeated depths make ties of distance and depth both occur
    for (double margin : { 0.0, 1.0, 3.5, 40.0 })
      CheckAgainstBruteForce(entry, w, h, 0.15, margin);
  }
}

TEST(FocusCutaway, EdgeCases)
{
  // No silhouette pixel: nothing is cut.
  CheckAgainstBruteForce(std::vector<double>(35, kInf), 7, 5, 0.15, 2.0);
  // One pixel image, inside and outside.
  CheckAgainstBruteForce({ 2.5 }, 1, 1, 0.0, 3.0);
  CheckAgainstBruteForce({ kInf }, 1, 1, 0.0, 3.0);
  // A single silhouette pixel in a corner, and the whole image.
  std::vector<double> corner(48, kInf);
  corner[47] = 1.0;
  CheckAgainstBruteForce(corner, 8, 6, 0.3, 4.0);
  CheckAgainstBruteForce(std::vector<double>(48, 3.0), 8, 6, 1.0, 4.0);
  // Huge and tiny depths are carried through untouched.
  const FocusCutaway extreme = FocusCutaway::Build({ 1e300, kInf, 1e-300, kInf }, 4, 1, 0.5, 1.0);
  EXPECT_EQ(extreme.depth[1], 1e300);
  EXPECT_EQ(extreme.depth[3], 1e-300);
  EXPECT_EQ(extreme.limit[1], 1.0);
}

TEST(FocusCutaway, BadArgumentsAreErrors)
{
  const std::vector<double> entry(12, kInf);
  EXPECT_ONE_LINE_ERROR(FocusCutaway::Build(entry, 4, 4, 0.1, 1.0)); // 12 depths for 16 pixels
  EXPECT_ONE_LINE_ERROR(FocusCutaway::Build(entry, 0, 12, 0.1, 1.0));
  EXPECT_ONE_LINE_ERROR(FocusCutaway::Build(entry, 3, 4, -0.1, 1.0));
  EXPECT_ONE_LINE_ERROR(FocusCutaway::Build(entry, 3, 4, 1.5, 1.0));
  EXPECT_ONE_LINE_ERROR(FocusCutaway::Build(entry, 3, 4, std::nan(""), 1.0));
  EXPECT_ONE_LINE_ERROR(FocusCutaway::Build(entry, 3, 4, 0.1, -1.0));
  EXPECT_ONE_LINE_ERROR(FocusCutaway::Build(entry, 3, 4, 0.1, kInf));
  // And through the renderer's settings.
  Phantom        p(4.0, 10.0);
  RenderSettings s = Phantom::Settings(RenderSettings::FocusContext::Cutaway);
  s.cutawayMargin = -0.01;
  EXPECT_ONE_LINE_ERROR(p.renderer.Render(p.cam, s));
  s.cutawayMargin = 0.05;
  s.contextOpacity = 2.0;
  EXPECT_ONE_LINE_ERROR(p.renderer.Render(p.cam, s));
}

TEST(FocusCutaway, OffIsThePlainRender)
{
  Phantom        p(4.0, 10.0);
  const auto     off = p.renderer.Render(p.cam, Phantom::Settings(RenderSettings::FocusContext::Off));
  VolumeRenderer plain; // no focus map at all
  plain.SetVolume(p.volume);
  plain.SetClassification(MakeClassification(0, 1, 256, [](double v) {
    return v < 0.05 ? 0.f : v < 0.4 ? 0.1f : v < 0.7 ? 0.8f : 0.95f;
  }));
  EXPECT_TRUE(SameBits(off, plain.Render(p.cam, Phantom::Settings(RenderSettings::FocusContext::Off))));
  // Cutaway without a focus map is Off too.
  EXPECT_TRUE(SameBits(off, plain.Render(p.cam, Phantom::Settings(RenderSettings::FocusContext::Cutaway))));
  // So is Cutaway for maximum-intensity projection, which nothing occludes.
  RenderSettings mip = Phantom::Settings(RenderSettings::FocusContext::Off);
  mip.blend = BlendMode::MaximumIntensity;
  const auto mipOff = p.renderer.Render(p.cam, mip);
  mip.focusContext = RenderSettings::FocusContext::Cutaway;
  EXPECT_TRUE(SameBits(mipOff, p.renderer.Render(p.cam, mip)));
}

TEST(FocusCutaway, DeepFocusSeenWhereUniformHidesIt)
{
  Phantom       p(6.0, 10.0);
  FocusMeasures plain, uniform, cut;
  const auto    plainImage = p.Render(RenderSettings::FocusContext::Off, plain);
  p.Render(RenderSettings::FocusContext::Off, uniform, true);
  const auto cutImage = p.Render(RenderSettings::FocusContext::Cutaway, cut);
  ASSERT_GT(cut.focusPixels, 50u);
  EXPECT_LT(plain.focusCoverage, 0.05);
  EXPECT_LT(uniform.focusCoverage, 0.3); // the uniform factor leaves the dense shell nearly opaque
  EXPECT_GE(cut.focusCoverage, 0.8);
  EXPECT_GE(cut.contextCoverage, plain.contextCoverage - 1e-12); // the context around the cut is kept
  // Beyond the margin (0.05 * 64 = 3.2 pixels; one more for the two silhouettes' grazing rays) nothing changes.
  const int differing = ExpectUnchangedAwayFromFocus(plainImage, cutImage, cut, 0.05 * 64 + 1.5);
  EXPECT_GE(differing, int(0.9 * cut.focusPixels));
  // A limit of 1 cuts nothing.
  RenderSettings none = Phantom::Settings(RenderSettings::FocusContext::Cutaway);
  none.contextOpacity = 1.0;
  EXPECT_TRUE(SameBits(plainImage, p.renderer.Render(p.cam, none)));
  // The context behind the focus is kept: a centre pixel accumulates more than the focus alone.
  const std::size_t centre = (32 * 64 + 32);
  EXPECT_GT(cutImage[4 * centre + 3], 0.99f);
}

TEST(FocusCutaway, FocusFullyEnclosedByDenseTissue)
{
  // No medium between the focus and an opaque shell: the focus touches the dense tissue on every side.
  Phantom       p(3.0, 0.0);
  FocusMeasures uniform, cut;
  p.Render(RenderSettings::FocusContext::Off, uniform, true);
  p.Render(RenderSettings::FocusContext::Cutaway, cut);
  EXPECT_LT(uniform.focusCoverage, 0.1);
  EXPECT_GE(cut.focusCoverage, 0.8);
}

TEST(FocusCutaway, FocusTouchingTheVolumeBorder)
{
  // A focus slab on the volume's first x layers, inside the dense tissue; seen from the far side (+x).
  Phantom p(0.0, 10.0, [](int x, int y, int z) { return x < 3 && std::abs(y - 20) < 6 && std::abs(z - 20) < 6; });
  p.cam = Camera::LookingAt(p.g, { 1, 0.1, 0.05 }, false);
  // Fill the volume's near half with dense tissue so that the focus is hidden.
  float * v = p.volume->GetBufferPointer();
  for (std::size_t i = 0; i < p.focus.size(); ++i)
    if (!p.focus[i])
      v[i] = 1.0f;
  p.renderer.SetVolume(p.volume);
  FocusMeasures plain, cut;
  const auto    plainImage = p.Render(RenderSettings::FocusContext::Off, plain);
  const auto    cutImage = p.Render(RenderSettings::FocusContext::Cutaway, cut);
  ASSERT_GT(cut.focusPixels, 20u);
  EXPECT_LT(plain.focusCoverage, 0.05);
  EXPECT_GE(cut.focusCoverage, 0.8);
  ExpectUnchangedAwayFromFocus(plainImage, cutImage, cut, 0.05 * 64 + 1.5);
}

TEST(FocusCutaway, OneVoxelFocus)
{
  Phantom p(0.0, 10.0, [](int x, int y, int z) { return x == 20 && y == 19 && z == 21; });
  // The medium around it as dense as the voxel (0.5): only the nearest-voxel rule tells the focus from it.
  float * v = p.volume->GetBufferPointer();
  for (std::size_t i = 0; i < p.focus.size(); ++i)
    v[i] = v[i] == 0.3f ? 0.5f : v[i];
  p.renderer.SetVolume(p.volume);
  FocusMeasures plain, cut;
  const auto    plainImage = p.Render(RenderSettings::FocusContext::Off, plain);
  const auto    cutImage = p.Render(RenderSettings::FocusContext::Cutaway, cut);
  ASSERT_GT(cut.focusPixels, 0u); // a voxel of 1 mm in a 64-pixel view of the 40 mm box: a few pixels
  EXPECT_EQ(plain.focusCoverage, 0.0);
  EXPECT_GE(cut.focusCoverage, 0.5); // a ray that only grazes the voxel's cell may take no sample of it
  for (float x : cutImage)
    EXPECT_TRUE(std::isfinite(x));
  ExpectUnchangedAwayFromFocus(plainImage, cutImage, cut, 0.05 * 64 + 1.5);
}

TEST(FocusCutaway, NoFocusVoxelChangesNothing)
{
  Phantom       p(0.0, 10.0, [](int, int, int) { return false; });
  FocusMeasures plain, cut;
  const auto    plainImage = p.Render(RenderSettings::FocusContext::Off, plain);
  const auto    cutImage = p.Render(RenderSettings::FocusContext::Cutaway, cut);
  EXPECT_TRUE(SameBits(plainImage, cutImage));
  EXPECT_EQ(cut.focusPixels, 0u);
  EXPECT_EQ(cut.focusCoverage, 0.0);
}

TEST(FocusCutaway, BitIdenticalForAnyThreadCount)
{
  Phantom        p(4.0, 10.0);
  RenderSettings s = Phantom::Settings(RenderSettings::FocusContext::Cutaway);
  s.shade = false;
  const auto                      saved = itk::MultiThreaderBase::GetGlobalDefaultNumberOfThreads();
  std::vector<std::vector<float>> images;
  for (int t : { 1, 3, 8 })
  {
    itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(t);
    images.push_back(p.renderer.Render(p.cam, s));
  }
  // An exploded view through the focus, too: its cut follows the slabs.
  p.renderer.SetExplosion({ 0, 0, 1 }, { 0.0 }, { -6.0, 6.0 });
  std::vector<std::vector<float>> exploded;
  for (int t : { 1, 3, 8 })
  {
    itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(t);
    exploded.push_back(p.renderer.Render(p.cam, s));
  }
  itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(saved);
  EXPECT_TRUE(SameBits(images[0], images[1]));
  EXPECT_TRUE(SameBits(images[0], images[2]));
  EXPECT_TRUE(SameBits(exploded[0], exploded[1]));
  EXPECT_TRUE(SameBits(exploded[0], exploded[2]));
  EXPECT_FALSE(SameBits(images[0], exploded[0]));
}
