// SPDX-License-Identifier: BSD-3-Clause
#include "itkCentralDifferenceGradientImageFilter.h"
#include "itkMultiThreaderBase.h"
#include "obscuraError.h"
#include "obscuraTestErrors.h"
#include "obscuraTestVolumes.h"
#include "obscuraTurntable.h"
#include "obscuraVolumeRenderer.h"
#include <glm/geometric.hpp>
#include <gtest/gtest.h>
#include <cmath>
#include <cstring>
#include <array>
#include <random>

using namespace obscura;
using obscura_test::MakeClassification;
using obscura_test::MakeVolume;

namespace
{
struct Scene
{
  VolumeType::Pointer volume;
  VolumeGeometry      geometry;
  VolumeRenderer      renderer;
  explicit Scene(VolumeType::Pointer v)
    : volume(v)
    , geometry(VolumeGeometry::FromImage(v.GetPointer()))
  {
    renderer.SetVolume(volume);
  }
};
RenderSettings
Unshaded(int size)
{
  RenderSettings s;
  s.width = s.height = size;
  s.shade = false;
  s.earlyTermination = 0.0;
  return s;
}
const float *
Pixel(const std::vector<float> & img, int w, int x, int y)
{
  return &img[(std::size_t(y) * w + x) * 4];
}
/** A gradient volume of zeros on the volume's grid: a flat region, where shading has no normal. */
GradientImageType::Pointer
ZeroGradientLike(const VolumeType * volume)
{
  auto gradient = GradientImageType::New();
  gradient->CopyInformation(volume);
  gradient->SetRegions(volume->GetLargestPossibleRegion());
  gradient->Allocate();
  gradient->FillBuffer(itk::CovariantVector<float, 3>(0.0f));
  return gradient;
}
} // namespace

TEST(VolumeRenderer, ConstantMediumMatchesClosedForm)
{
  const int    n = 20;
  Scene        scene(MakeVolume(n, n, n, 1.0, [](int, int, int) { return 0.5f; }));
  const double a = 0.05, step = 0.25;
  scene.renderer.SetClassification(MakeClassification(
    0, 1, 3, [=](double) { return float(a); }, 1.f, 0.5f, 0.25f));
  RenderSettings s = Unshaded(33);
  s.sampleDistance = step;
  s.background = { 0.0, 0.0, 1.0 };
  Camera     cam = Camera::LookingAt(scene.geometry, { 0, 0, 1 }, true);
  const auto img = scene.renderer.Render(cam, s);
  // The centre pixel's ray crosses the box along z: N samples on the depth grid from the camera.
  const double  distance = glm::length(cam.position - cam.focalPoint);
  const double  tEnter = distance - 0.5 * n, tExit = distance + 0.5 * n;
  const long    N = long(std::floor(tExit / step)) - long(std::ceil(tEnter / step)) + 1;
  const double  aStep = 1.0 - std::pow(1.0 - a, step);
  const double  alpha = 1.0 - std::pow(1.0 - aStep, double(N));
  const float * p = Pixel(img, 33, 16, 16);
  EXPECT_NEAR(p[0], alpha * 1.0, 1e-6);
  EXPECT_NEAR(p[1], alpha * 0.5, 1e-6);
  EXPECT_NEAR(p[2], alpha * 0.25 + (1.0 - alpha) * 1.0, 1e-6);
  EXPECT_NEAR(p[3], alpha, 1e-6);
  // A corner pixel misses the box (the view spans the bounding sphere): pure background.
  const float * corner = Pixel(img, 33, 0, 0);
  EXPECT_EQ(corner[2], 1.0f);
  EXPECT_EQ(corner[3], 0.0f);
}

TEST(VolumeRenderer, MaximumIntensityProjectionFindsTheBrightestVoxel)
{
  const int n = 15;
  Scene scene(MakeVolume(n, n, n, 1.0, [](int x, int y, int z) { return (x == 7 && y == 7 && z == 3) ? 1.f : 0.1f; }));
  scene.renderer.SetClassification(MakeClassification(0, 1, 11, [](double s) { return float(s); }));
  RenderSettings s = Unshaded(31);
  s.blend = BlendMode::MaximumIntensity;
  const auto    img = scene.renderer.Render(Camera::LookingAt(scene.geometry, { 0, 0, 1 }, true), s);
  const float * centre = Pixel(img, 31, 15, 15);
  EXPECT_NEAR(centre[3], 1.0, 1e-6);          // the max value 1 maps to opacity 1
  const float * off = Pixel(img, 31, 15, 10); // inside the box's projection, away from the bright voxel
  EXPECT_NEAR(off[3], 0.1, 1e-6);
}

TEST(VolumeRenderer, AmbientVolumeScalesTheColour)
{
  const int n = 10;
  Scene     scene(MakeVolume(n, n, n, 1.0, [](int, int, int) { return 1.f; }));
  scene.renderer.SetClassification(MakeClassification(0, 1, 3, [](double) { return 1.f; }));
  auto         ambient = MakeVolume(n, n, n, 1.0, [](int, int, int) { return 0.25f; });
  const Camera cam = Camera::LookingAt(scene.geometry, { 1, 0, 0 }, true);
  const auto   plain = scene.renderer.Render(cam, Unshaded(21));
  scene.renderer.SetAmbientVolume(ambient);
  const auto dimmed = scene.renderer.Render(cam, Unshaded(21));
  EXPECT_NEAR(Pixel(plain, 21, 10, 10)[0], 1.0, 1e-6);
  EXPECT_NEAR(Pixel(dimmed, 21, 10, 10)[0], 0.25, 1e-6);
}

TEST(VolumeRenderer, ShadingOfAFlatRegionIsAmbientOnly)
{
  const int n = 10;
  Scene     scene(MakeVolume(n, n, n, 1.0, [](int, int, int) { return 1.f; }));
  scene.renderer.SetClassification(MakeClassification(
    0, 1, 3, [](double) { return 1.f; }, 0.8f, 0.8f, 0.8f));
  auto gradient = ZeroGradientLike(scene.volume);
  scene.renderer.SetGradient(gradient);
  RenderSettings s = Unshaded(11);
  s.shade = true;
  const auto img = scene.renderer.Render(Camera::LookingAt(scene.geometry, { 0, 1, 0 }, false), s);
  EXPECT_NEAR(Pixel(img, 11, 5, 5)[0], s.ambient * 0.8, 1e-6);
}

TEST(VolumeRenderer, ShadingNeedsAGradient)
{
  Scene scene(MakeVolume(4, 4, 4, 1.0, [](int, int, int) { return 1.f; }));
  scene.renderer.SetClassification(MakeClassification(0, 1, 3, [](double) { return 1.f; }));
  RenderSettings s = Unshaded(8);
  s.shade = true;
  EXPECT_ONE_LINE_ERROR(scene.renderer.Render(Camera::LookingAt(scene.geometry, { 0, 0, 1 }, true), s));
}

TEST(VolumeRenderer, BitIdenticalForAnyThreadCountAndSkipsEmptySpace)
{
  std::mt19937                          rng(11);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  // Random blob in the middle, zeros around it: empty-space skipping must not change the image.
  Scene scene(MakeVolume(40, 36, 30, 0.8, [&](int x, int y, int z) {
    const double r = std::hypot(x - 20.0, y - 18.0, z - 15.0);
    return r < 10 ? u(rng) : 0.f;
  }));
  scene.renderer.SetClassification(MakeClassification(0, 1, 256, [](double s) { return s < 0.2 ? 0.f : float(s); }));
  const Camera                    cam = Camera::LookingAt(scene.geometry, { 0.2, 0.9, -0.4 }, false);
  const auto                      saved = itk::MultiThreaderBase::GetGlobalDefaultNumberOfThreads();
  std::vector<std::vector<float>> images;
  for (int t : { 1, 2, 5 })
  {
    itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(t);
    images.push_back(scene.renderer.Render(cam, Unshaded(64)));
  }
  itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(saved);
  for (std::size_t k = 1; k < images.size(); ++k)
    EXPECT_EQ(0, std::memcmp(images[k].data(), images[0].data(), images[0].size() * sizeof(float)));
  double coverage = 0.0;
  for (std::size_t i = 3; i < images[0].size(); i += 4)
    coverage += images[0][i];
  EXPECT_GT(coverage, 10.0);
}

TEST(VolumeRenderer, EmptySpaceLeapingChangesNoPixel)
{
  // Sparse blobs in air. The reference gives air a negligible but non-zero opacity, so no block is empty and
  // nothing is skipped; the two images must agree to that negligible opacity.
  std::mt19937                          rng(5);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  Scene                                 scene(MakeVolume(48, 40, 36, 0.9, [&](int x, int y, int z) {
    const bool blob = std::hypot(x - 12.0, y - 10.0, z - 9.0) < 4 || std::hypot(x - 35.0, y - 28.0, z - 25.0) < 6;
    return blob ? 0.5f + 0.5f * u(rng) : 0.f;
  }));
  auto                                  opacity = [](double v) { return v > 0.25 ? float(v) : 0.f; };
  const Camera                          cam = Camera::LookingAt(scene.geometry, { 0.3, -0.8, 0.5 }, true);
  scene.renderer.SetClassification(MakeClassification(0, 1, 256, opacity));
  const auto leaped = scene.renderer.Render(cam, Unshaded(80));
  scene.renderer.SetClassification(
    MakeClassification(0, 1, 256, [&](double v) { return v > 0.25 ? float(v) : 1e-30f; }));
  const auto full = scene.renderer.Render(cam, Unshaded(80));
  double     covered = 0.0;
  for (std::size_t i = 0; i < full.size(); ++i)
  {
    EXPECT_NEAR(leaped[i], full[i], 1e-6) << i;
    covered += (i % 4 == 3) ? full[i] : 0.0;
  }
  EXPECT_GT(covered, 20.0);
}

TEST(EmptySpaceMap, DistancesAreExactChessboardDistances)
{
  std::mt19937                       rng(9);
  std::uniform_int_distribution<int> pick(0, 999);
  // A few isolated bright voxels; everything else is 0, which the classification leaves transparent.
  auto                 volume = MakeVolume(37, 29, 22, 1.0, [&](int, int, int) { return pick(rng) < 2 ? 1.f : 0.f; });
  const Classification cls = MakeClassification(0, 1, 16, [](double v) { return v > 0.5 ? 1.f : 0.f; });
  EmptySpaceMap        map;
  map.Build(volume);
  const auto distances = map.Classify(cls, cls.OpacityTableForStep(1.0));
  const int  k = EmptySpaceMap::kBlock, nb[3] = { (37 + k - 1) / k, (29 + k - 1) / k, (22 + k - 1) / k };
  // Brute force: a block is visible when a bright voxel lies in it or its one-voxel border.
  std::vector<std::array<int, 3>> visible;
  for (int bz = 0; bz < nb[2]; ++bz)
    for (int by = 0; by < nb[1]; ++by)
      for (int bx = 0; bx < nb[0]; ++bx)
      {
        bool any = false;
        for (int z = std::max(0, bz * k - 1); z < std::min(22, bz * k + k + 1); ++z)
          for (int y = std::max(0, by * k - 1); y < std::min(29, by * k + k + 1); ++y)
            for (int x = std::max(0, bx * k - 1); x < std::min(37, bx * k + k + 1); ++x)
              any = any || volume->GetPixel({ { x, y, z } }) > 0.5f;
        if (any)
          visible.push_back({ bx, by, bz });
      }
  ASSERT_FALSE(visible.empty());
  for (int bz = 0; bz < nb[2]; ++bz)
    for (int by = 0; by < nb[1]; ++by)
      for (int bx = 0; bx < nb[0]; ++bx)
      {
        int best = 255;
        for (const auto & v : visible)
          best = std::min(best, std::max({ std::abs(v[0] - bx), std::abs(v[1] - by), std::abs(v[2] - bz) }));
        const glm::dvec3 centre(std::min(bx * k + 1, 36), std::min(by * k + 1, 28), std::min(bz * k + 1, 21));
        EXPECT_EQ(map.Distance(distances, centre), best) << bx << "," << by << "," << bz;
      }
}

TEST(EmptySpaceMap, TheMarchTakesExactlyTheSamplesOfVisibleBlocks)
{
  // Brute force: every sample k * step of the ray in the box, kept where its block's distance is 0. The leaps must
  // keep the same samples in the same order, for rays from far outside (a perspective camera's origin), rays along
  // an axis (zero and negative-zero components), and a component so small that 1 / (step d) overflows.
  std::mt19937                       rng(21);
  std::uniform_int_distribution<int> pick(0, 999);
  auto                 volume = MakeVolume(45, 38, 29, 1.0, [&](int, int, int) { return pick(rng) < 1 ? 1.f : 0.f; });
  const Classification cls = MakeClassification(0, 1, 16, [](double v) { return v > 0.5 ? 1.f : 0.f; });
  EmptySpaceMap        map;
  map.Build(volume);
  const auto                                     distances = map.Classify(cls, cls.OpacityTableForStep(1.0));
  const VolumeGeometry                           g = VolumeGeometry::FromImage(volume.GetPointer());
  std::uniform_real_distribution<double>         u(-1.0, 1.0);
  std::vector<std::pair<glm::dvec3, glm::dvec3>> rays; // (origin, direction), index space
  for (int r = 0; r < 300; ++r)
  {
    const glm::dvec3 target(22 + 20 * u(rng), 19 + 17 * u(rng), 14 + 13 * u(rng));
    const glm::dvec3 d = glm::normalize(glm::dvec3(u(rng), u(rng), u(rng)));
    rays.push_back({ target - (r % 2 ? 400.0 : 60.0) * d, d });
  }
  rays.push_back({ { -5.0, 10.3, 7.7 }, { 1.0, 0.0, -0.0 } });
  rays.push_back({ { 50.0, 20.1, 3.2 }, { -1.0, -0.0, 1e-300 } });
  rays.push_back({ { 10.2, 40.0, 30.0 }, glm::normalize(glm::dvec3(0.0, -1.0, -1.0)) });
  std::size_t leapt = 0, kept = 0;
  for (const double step : { 0.5, 0.37, 1.3 })
    for (const auto & [o, d] : rays)
    {
      double tEnter, tExit;
      if (!g.ClipRay(o, d, tEnter, tExit))
        continue;
      std::vector<long> expected, marched;
      for (long k = static_cast<long>(std::ceil(tEnter / step)); k * step <= tExit; ++k)
      {
        if (map.Distance(distances, o + (k * step) * d) == 0)
          expected.push_back(k);
        else
          ++leapt;
      }
      map.MarchSamples(distances, o, d, tEnter, tExit, step, [&](const glm::dvec3 & ci, long k) {
        EXPECT_EQ(ci, o + (k * step) * d);
        marched.push_back(k);
        return true;
      });
      ASSERT_EQ(marched, expected) << "step " << step << " from " << o.x << "," << o.y << "," << o.z;
      kept += expected.size();
    }
  EXPECT_GT(kept, 1000u);
  EXPECT_GT(leapt, 2 * kept); // mostly empty: the leaps were exercised
}

TEST(EmptySpaceMap, EveryCellWithAVisibleSampleIsMarkedAndTheRestAreNot)
{
  // Smooth random values over a ramp whose lower half is transparent, one NaN voxel: brute force samples each cell
  // at many points (its stencil, as the renderer interpolates) and records whether any sample has opacity.
  const int                              nx = 11, ny = 9, nz = 7;
  std::mt19937                           rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  auto                                   volume =
    MakeVolume(nx, ny, nz, 1.0, [&](int x, int y, int z) { return float(0.5 * u(rng) + 0.05 * (x + y - z)); });
  volume->SetPixel({ { 3, 4, 2 } }, std::numeric_limits<float>::quiet_NaN());
  const Classification cls = MakeClassification(0, 1, 64, [](double v) { return v > 0.6 ? float(v - 0.6) : 0.f; });
  const auto           alpha = cls.OpacityTableForStep(1.0);
  EmptySpaceMap        map;
  map.Build(volume);
  const EmptySpaceMap::CellMask cells = map.VisibleCells(cls.Indexer(), alpha);
  ASSERT_EQ(cells.size(), std::size_t(nx) * ny * nz);
  const int     size[3] = { nx, ny, nz };
  std::size_t   needed = 0;
  const float * values = volume->GetBufferPointer();
  const auto    index = cls.Indexer();
  for (int z = -1; z < nz; ++z)
    for (int y = -1; y < ny; ++y)
      for (int x = -1; x < nx; ++x)
      {
        bool visible = false;
        for (int s = 0; s < 64; ++s)
        {
          // Points of the sampled box [-0.5, n - 0.5] whose stencil's lower corner is (x, y, z), clamped.
          const glm::dvec3 ci(std::clamp(x + u(rng), -0.5, nx - 0.5),
                              std::clamp(y + u(rng), -0.5, ny - 0.5),
                              std::clamp(z + u(rng), -0.5, nz - 0.5));
          TrilinearStencil st;
          st.Set(ci, size);
          const double v = st.Interpolate(values);
          if (alpha[index(v)] > 0.0)
          {
            visible = true;
            EXPECT_TRUE(cells[map.CellOf(ci)]) << "a visible sample at " << ci.x << "," << ci.y << "," << ci.z;
          }
        }
        needed += visible;
      }
  EXPECT_GT(needed, 0u);
  // Cells whose corners all lie more than two table entries below the ramp's start are not marked; cells with the
  // NaN corner are (a NaN sample's index is 0).
  std::size_t skipped = 0;
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < nx; ++x)
      {
        float highest = -1.f;
        bool  nan = false;
        for (int c = 0; c < 8; ++c)
        {
          const float v = volume->GetPixel(
            { { std::min(x + (c & 1), nx - 1), std::min(y + (c >> 1 & 1), ny - 1), std::min(z + (c >> 2), nz - 1) } });
          nan = nan || std::isnan(v);
          highest = std::max(highest, v);
        }
        const std::uint8_t mark = cells[(std::size_t(z) * ny + y) * nx + x];
        if (nan)
        {
          EXPECT_TRUE(mark) << "the NaN voxel's cell " << x << "," << y << "," << z;
        }
        else if (highest < 0.6 - 2.0 / 63.0)
        {
          EXPECT_FALSE(mark) << "a transparent cell " << x << "," << y << "," << z;
        }
        skipped += !mark;
      }
  EXPECT_GT(skipped, cells.size() / 10); // the phantom leaves about a fifth of its cells below the ramp
}

TEST(VolumeRenderer, OpacityAndColourModulationScaleEachSample)
{
  // A constant, unshaded medium: the closed form of the composite with opacity a*m and colour c*rgb.
  const int    n = 12;
  Scene        scene(MakeVolume(n, n, n, 1.0, [](int, int, int) { return 0.5f; }));
  const double a = 0.2, m = 0.5, step = 0.5;
  scene.renderer.SetClassification(MakeClassification(
    0, 1, 3, [=](double) { return float(a); }, 0.8f, 0.8f, 0.8f));
  auto opacityModulation = MakeVolume(n, n, n, 1.0, [=](int, int, int) { return float(m); });
  auto colourModulation = RGBVolumeType::New();
  colourModulation->CopyInformation(scene.volume);
  colourModulation->SetRegions(scene.volume->GetLargestPossibleRegion());
  colourModulation->Allocate();
  itk::Vector<float, 3> rgb;
  rgb[0] = 1.0f;
  rgb[1] = 0.5f;
  rgb[2] = 0.25f;
  colourModulation->FillBuffer(rgb);
  scene.renderer.SetOpacityModulation(opacityModulation);
  scene.renderer.SetColorModulation(colourModulation);
  RenderSettings s = Unshaded(25);
  s.sampleDistance = step;
  const Camera cam = Camera::LookingAt(scene.geometry, { 0, 1, 0 }, true);
  const auto   img = scene.renderer.Render(cam, s);
  const double distance = glm::length(cam.position - cam.focalPoint);
  const long   N = long(std::floor((distance + 0.5 * n) / step)) - long(std::ceil((distance - 0.5 * n) / step)) + 1;
  // The factor modulates the opacity per unit distance before the step correction (thesis eqs. 3.9, 7.5).
  const double  aStep = 1.0 - std::pow(1.0 - double(float(a)) * m, step);
  const double  alpha = 1.0 - std::pow(1.0 - aStep, double(N));
  const float * p = Pixel(img, 25, 12, 12);
  EXPECT_NEAR(p[3], alpha, 1e-6);
  EXPECT_NEAR(p[0], alpha * 0.8 * 1.0, 1e-6);
  EXPECT_NEAR(p[1], alpha * 0.8 * 0.5, 1e-6);
  EXPECT_NEAR(p[2], alpha * 0.8 * 0.25, 1e-6);
}

TEST(VolumeRenderer, AmbientOcclusionAsAnAdditiveTerm)
{
  // Thesis eq. 3.7 on a flat, opaque region (no normal: N.L = 0): (1 - w) * 0 + w k_i AO C.
  const int n = 10;
  Scene     scene(MakeVolume(n, n, n, 1.0, [](int, int, int) { return 1.f; }));
  scene.renderer.SetClassification(MakeClassification(
    0, 1, 3, [](double) { return 1.f; }, 0.8f, 0.6f, 0.4f));
  auto gradient = ZeroGradientLike(scene.volume);
  scene.renderer.SetGradient(gradient);
  auto ao = MakeVolume(n, n, n, 1.0, [](int, int, int) { return 0.5f; });
  scene.renderer.SetAmbientVolume(ao);
  RenderSettings s = Unshaded(11);
  s.shade = true;
  s.ambientMode = RenderSettings::AmbientMode::Additive;
  s.ambientWeight = 0.4;
  s.ambientIntensity = 1.5;
  const auto img = scene.renderer.Render(Camera::LookingAt(scene.geometry, { 1, 0, 0 }, true), s);
  EXPECT_NEAR(Pixel(img, 11, 5, 5)[0], 0.4 * 1.5 * 0.5 * 0.8, 1e-6);
  EXPECT_NEAR(Pixel(img, 11, 5, 5)[2], 0.4 * 1.5 * 0.5 * 0.4, 1e-6);
}

namespace
{
/** The render kernel through the CPU-emulated launch (what --device cuda does with OBSCURA_CUDA_EMULATE=1). */
DeviceChoice
EmulatedKernels()
{
  DeviceChoice d;
  d.kernels = true;
  d.emulated = true;
  d.label = "CUDA kernels, emulated on the CPU";
  return d;
}

/** A blob with structure at every scale, its gradient and a volume of every hook, for the kernel's comparisons. */
struct DeviceScene
{
  VolumeType::Pointer        volume, ambient, opacity, offset, stipple;
  RGBVolumeType::Pointer     colour;
  GradientImageType::Pointer gradient;
  std::vector<std::uint8_t>  focus, slots;
  DeviceScene()
  {
    std::mt19937                          rng(5);
    std::uniform_real_distribution<float> u(0.f, 1.f);
    auto radius = [](int x, int y, int z) { return std::hypot(x - 20.0, 0.9 * (y - 17.0), 1.1 * (z - 14.0)); };
    volume = MakeVolume(40, 34, 28, 0.7, [&](int x, int y, int z) {
      const double r = radius(x, y, z);
      return r < 13 ? float(0.5 + 0.3 * std::sin(0.7 * x) * std::cos(0.5 * y) + 0.2 * u(rng)) : 0.f;
    });
    auto field = [&](const std::function<float(int, int, int)> & f) { return MakeVolume(40, 34, 28, 0.7, f); };
    ambient = field([](int x, int y, int z) { return float(0.5 + 0.5 * std::cos(0.3 * (x + y - z))); });
    opacity = field([](int x, int, int z) { return float(0.2 + 0.8 * ((x + z) % 7) / 6.0); });
    offset = field([](int x, int y, int) { return float(std::sin(0.2 * x * y)); });
    stipple = field([&](int, int, int) { return u(rng); });
    colour = RGBVolumeType::New();
    colour->CopyInformation(volume);
    colour->SetRegions(volume->GetLargestPossibleRegion());
    colour->Allocate();
    for (std::size_t i = 0; i < volume->GetLargestPossibleRegion().GetNumberOfPixels(); ++i)
      for (int ch = 0; ch < 3; ++ch)
        colour->GetBufferPointer()[i][ch] = float((i * (ch + 3)) % 11) / 10.f;
    auto filter = itk::CentralDifferenceGradientImageFilter<VolumeType, GradientImageType>::New();
    filter->SetInput(volume);
    filter->Update();
    gradient = filter->GetOutput();
    std::size_t i = 0;
    for (int z = 0; z < 28; ++z)
      for (int y = 0; y < 34; ++y)
        for (int x = 0; x < 40; ++x, ++i)
        {
          focus.push_back(std::hypot(x - 22.0, y - 15.0, z - 14.0) < 5.0);
          slots.push_back(x < 20 ? 0 : 1 + (y % 2));
        }
  }
};

/** The same render on the CPU path and through the emulated kernel: image bits, sample count and measures. */
void
ExpectKernelMatchesCpu(VolumeRenderer & renderer, const Camera & camera, const RenderSettings & s, bool measure,
                       const char * what)
{
  SCOPED_TRACE(what);
  FocusMeasures cpuMeasures, kernelMeasures;
  renderer.SetDevice(DeviceChoice{});
  const std::vector<float> cpu = renderer.Render(camera, s, measure ? &cpuMeasures : nullptr);
  const std::size_t        cpuSamples = renderer.LastSampleCount();
  renderer.SetDevice(EmulatedKernels());
  const std::vector<float> kernel = renderer.Render(camera, s, measure ? &kernelMeasures : nullptr);
  renderer.SetDevice(DeviceChoice{});
  ASSERT_EQ(cpu.size(), kernel.size());
  std::size_t differing = 0;
  for (std::size_t i = 0; i < cpu.size(); ++i)
    differing += std::memcmp(&cpu[i], &kernel[i], sizeof(float)) != 0;
  EXPECT_EQ(differing, 0u);
  EXPECT_EQ(cpuSamples, renderer.LastSampleCount());
  EXPECT_GT(cpuSamples, 0u);
  double drawn = 0.0;
  for (std::size_t i = 3; i < cpu.size(); i += 4)
    drawn += cpu[i];
  EXPECT_GT(drawn, 20.0); // the comparison is over a picture, not an empty frame
  if (measure)
  {
    EXPECT_EQ(cpuMeasures.focusPixels, kernelMeasures.focusPixels);
    EXPECT_EQ(cpuMeasures.coveredPixels, kernelMeasures.coveredPixels);
    EXPECT_EQ(cpuMeasures.contextPixels, kernelMeasures.contextPixels);
    EXPECT_EQ(cpuMeasures.keptContextPixels, kernelMeasures.keptContextPixels);
    EXPECT_EQ(cpuMeasures.focusOpacity, kernelMeasures.focusOpacity);
    EXPECT_EQ(cpuMeasures.totalOpacity, kernelMeasures.totalOpacity);
    EXPECT_EQ(cpuMeasures.outsideOpacity, kernelMeasures.outsideOpacity);
  }
}
} // namespace

TEST(VolumeRendererDevice, EmulatedKernelGivesTheCpuImageForEveryEffect)
{
  DeviceScene          d;
  const VolumeGeometry geometry = VolumeGeometry::FromImage(d.volume.GetPointer());
  const Camera         perspective = Camera::LookingAt(geometry, { 0.3, -0.8, 0.5 }, false);
  const Camera         parallel = Camera::LookingAt(geometry, { -0.6, 0.2, -0.77 }, true);
  Classification       cls = MakeClassification(
    0, 1, 512, [](double v) { return v < 0.3 ? 0.f : float(0.6 * v); }, 0.9f, 0.6f, 0.4f);
  for (std::size_t i = 0; i < cls.Size(); ++i)
    cls.rgb[3 * i + 1] = float(i) / float(cls.Size()); // a colour ramp: lookups off by one entry show
  RenderSettings s;
  s.width = 48;
  s.height = 40;
  s.background = { 0.1, 0.2, 0.3 };
  auto fresh = [&](VolumeRenderer & r) {
    r.SetVolume(d.volume);
    r.SetClassification(cls);
    r.SetGradient(d.gradient);
  };
  {
    VolumeRenderer r;
    fresh(r);
    ExpectKernelMatchesCpu(r, perspective, s, false, "shaded composite, perspective");
    ExpectKernelMatchesCpu(r, parallel, s, false, "shaded composite, parallel");
    RenderSettings mip = s;
    mip.blend = BlendMode::MaximumIntensity;
    ExpectKernelMatchesCpu(r, perspective, mip, false, "maximum intensity");
    RenderSettings flat = s;
    flat.shade = false;
    flat.earlyTermination = 0.0;
    ExpectKernelMatchesCpu(r, parallel, flat, false, "unshaded, no early termination");
  }
  {
    VolumeRenderer r;
    fresh(r);
    r.SetAmbientVolume(d.ambient);
    RenderSettings a = s;
    for (auto mode : { RenderSettings::AmbientMode::Scale,
                       RenderSettings::AmbientMode::Additive,
                       RenderSettings::AmbientMode::Obscurance })
    {
      a.ambientMode = mode;
      a.ambientLow = mode == RenderSettings::AmbientMode::Obscurance ? 0.2 : 0.0;
      a.ambientHigh = mode == RenderSettings::AmbientMode::Obscurance ? 0.7 : 1.0;
      ExpectKernelMatchesCpu(r, perspective, a, false, "ambient modes");
    }
    a.shade = false;
    ExpectKernelMatchesCpu(r, perspective, a, false, "unshaded ambient");
  }
  {
    VolumeRenderer r;
    fresh(r);
    r.SetOpacityModulation(d.opacity);
    r.SetColorModulation(d.colour);
    r.SetColorOffset(d.offset);
    RenderSettings e = s;
    e.colorOffsetScale = 0.3;
    ExpectKernelMatchesCpu(r, parallel, e, false, "opacity and colour modulation, colour offset");
    r.SetStippleVolume(d.stipple);
    e.stippleThreshold = 0.8;
    e.stippleDensity = 0.6;
    e.stippleSeed = 9;
    ExpectKernelMatchesCpu(r, perspective, e, false, "stippling");
  }
  {
    VolumeRenderer r;
    fresh(r);
    Classification gradientCls = cls;
    gradientCls.gradientMax = 1.5;
    gradientCls.gradientOpacity = { 0.1f, 0.5f, 0.9f, 1.0f };
    r.SetClassification(gradientCls);
    ExpectKernelMatchesCpu(r, parallel, s, false, "gradient opacity");
  }
  {
    VolumeRenderer r;
    fresh(r);
    r.SetFocusMask(&d.focus);
    RenderSettings c = s;
    c.focusContext = RenderSettings::FocusContext::Cutaway;
    c.contextOpacity = 0.1;
    ExpectKernelMatchesCpu(r, perspective, c, true, "cutaway with the focus measures");
    ExpectKernelMatchesCpu(r, parallel, s, true, "focus measures");
    std::vector<Classification> perSlot = { cls, cls, cls };
    perSlot[1].rgb.assign(perSlot[1].rgb.size(), 0.3f);
    perSlot[2].opacity.assign(perSlot[2].Size(), 0.05f);
    r.SetSlots(&d.slots, perSlot);
    ExpectKernelMatchesCpu(r, perspective, c, true, "slots and cutaway");
    RenderSettings mip = s;
    mip.blend = BlendMode::MaximumIntensity;
    ExpectKernelMatchesCpu(r, parallel, mip, false, "slots, maximum intensity");
  }
}

TEST(VolumeRendererDevice, BreakingTheKernelsInputsIsSeen)
{
  // The comparison can fail: the kernel given another specular power than the CPU path differs from it.
  DeviceScene          d;
  const VolumeGeometry geometry = VolumeGeometry::FromImage(d.volume.GetPointer());
  const Camera         camera = Camera::LookingAt(geometry, { 0.3, -0.8, 0.5 }, false);
  VolumeRenderer       r;
  r.SetVolume(d.volume);
  r.SetClassification(MakeClassification(0, 1, 256, [](double v) { return v < 0.3 ? 0.f : float(v); }));
  r.SetGradient(d.gradient);
  RenderSettings s;
  s.width = s.height = 32;
  const std::vector<float> cpu = r.Render(camera, s);
  r.SetDevice(EmulatedKernels());
  s.specularPower = 11.0;
  const std::vector<float> kernel = r.Render(camera, s);
  EXPECT_NE(0, std::memcmp(cpu.data(), kernel.data(), cpu.size() * sizeof(float)));
}

TEST(VolumeRendererDevice, TurntableOnTheKernelsGivesTheCpuFrames)
{
  DeviceScene          d;
  const VolumeGeometry geometry = VolumeGeometry::FromImage(d.volume.GetPointer());
  VolumeRenderer       r;
  r.SetVolume(d.volume);
  r.SetClassification(MakeClassification(0, 1, 256, [](double v) { return v < 0.3 ? 0.f : float(v); }));
  r.SetGradient(d.gradient);
  RenderSettings s;
  s.width = 40;
  s.height = 32;
  const Camera                    start = Camera::LookingAt(geometry, { 1, 0, 0 }, true);
  std::vector<std::vector<float>> cpu, kernel;
  RenderTurntable(
    r, start, geometry.centre, { 0, 0, 1 }, 5, s, [&](int, const std::vector<float> & f) { cpu.push_back(f); });
  r.SetDevice(EmulatedKernels());
  RenderTurntable(r, start, geometry.centre, { 0, 0, 1 }, 5, s, [&](int k, const std::vector<float> & f) {
    EXPECT_EQ(int(kernel.size()), k);
    kernel.push_back(f);
  });
  ASSERT_EQ(cpu.size(), 5u);
  ASSERT_EQ(kernel.size(), 5u);
  for (std::size_t k = 0; k < cpu.size(); ++k)
    EXPECT_EQ(0, std::memcmp(cpu[k].data(), kernel[k].data(), cpu[k].size() * sizeof(float))) << "frame " << k;
  EXPECT_NE(0, std::memcmp(cpu[0].data(), cpu[1].data(), cpu[0].size() * sizeof(float))); // the frames turn
}

TEST(VolumeRendererDevice, ExplodedViewsOnTheKernelGiveTheCpuImage)
{
  // Rays up, down and across the explosion axis; the focus measures, the cutaway and slots through the slabs.
  DeviceScene          d;
  const VolumeGeometry geometry = VolumeGeometry::FromImage(d.volume.GetPointer());
  VolumeRenderer       r;
  r.SetVolume(d.volume);
  const Classification cls = MakeClassification(0, 1, 256, [](double v) { return v < 0.3 ? 0.f : float(v); });
  r.SetClassification(cls);
  r.SetGradient(d.gradient);
  r.SetExplosion({ 0.2, 0.1, 1 }, { -2.0, 0.0, 3.5 }, { -4.0, -1.0, 2.0, 5.0 });
  r.SetFocusMask(&d.focus);
  RenderSettings s;
  s.width = 40;
  s.height = 36;
  RenderSettings c = s;
  c.focusContext = RenderSettings::FocusContext::Cutaway;
  for (const glm::dvec3 & view : { glm::dvec3(1, 0.2, 0), glm::dvec3(0.3, -0.5, 0.8), glm::dvec3(-0.2, 0.4, -0.9) })
  {
    ExpectKernelMatchesCpu(r, Camera::LookingAt(geometry, view, true), s, true, "exploded, parallel, measures");
    ExpectKernelMatchesCpu(r, Camera::LookingAt(geometry, view, false), c, true, "exploded, perspective, cutaway");
  }
  r.SetSlots(&d.slots, { cls, cls, cls });
  ExpectKernelMatchesCpu(r, Camera::LookingAt(geometry, { 0.3, -0.5, 0.8 }, false), c, true, "exploded slots");
}
