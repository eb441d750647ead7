// SPDX-License-Identifier: BSD-3-Clause
#include "itkImageRegionIteratorWithIndex.h"
#include "itkMultiThreaderBase.h"
#include "itkVoxelVisibilityImageFilter.h"
#include "obscuraBinVisibilityRayCaster.h"
#include "obscuraTestErrors.h"
#include "obscuraError.h"
#include "obscuraTestVolumes.h"
#include "obscuraViewpointSphere.h"
#include "obscuraVisibilityRayCaster.h"
#include <gtest/gtest.h>
#include <cmath>
#include <cstring>
#include <numeric>
#include <random>

using namespace obscura;
using obscura_test::MakeClassification;
using obscura_test::MakeVolume;

namespace
{
VolumeType::Pointer
RandomVolume(int n, unsigned seed)
{
  std::mt19937                          rng(seed);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  return MakeVolume(n, n + 3, n - 2, 1.0, [&](int, int, int) { return u(rng); });
}
Classification
Ramp(double maxOpacity)
{
  return MakeClassification(0.0, 1.0, 256, [=](double s) { return static_cast<float>(maxOpacity * s); });
}
} // namespace

TEST(VisibilityRayCaster, EveryRayConservesEnergy)
{
  auto                volume = RandomVolume(20, 1);
  VisibilityRayCaster caster;
  caster.SetVolume(volume);
  caster.SetClassification(Ramp(0.3));
  caster.SetEarlyTerminationTransparency(0.0); // no early termination: the full telescoping sum
  const ViewpointSphere sphere(12);
  for (int v = 0; v < sphere.Size(); ++v)
  {
    const VisibilityResult r = caster.Cast(sphere.Direction(v), VisibilityRequest{});
    ASSERT_EQ(r.rayEnergy.size(), std::size_t(r.raysU) * r.raysW);
    int hit = 0;
    for (std::size_t i = 0; i < r.rayEnergy.size(); ++i)
    {
      EXPECT_NEAR(r.rayEnergy[i] + r.rayTransparency[i], 1.0, 1e-12);
      hit += r.rayEnergy[i] > 0.0;
    }
    EXPECT_GT(hit, 100);
    // Trilinear splat weights sum to one: the voxels receive exactly the absorbed energy.
    const double voxelSum = std::accumulate(r.voxelVisibility.begin(), r.voxelVisibility.end(), 0.0);
    EXPECT_NEAR(voxelSum, r.totalEnergy, 1e-9 * r.totalEnergy);
    EXPECT_GT(r.totalEnergy, 0.0);
  }
}

TEST(VisibilityRayCaster, EarlyTerminationStillConserves)
{
  auto                volume = RandomVolume(16, 2);
  VisibilityRayCaster caster;
  caster.SetVolume(volume);
  caster.SetClassification(Ramp(0.9));
  caster.SetEarlyTerminationTransparency(0.05);
  const VisibilityResult r = caster.Cast({ 1, 2, 3 }, VisibilityRequest{});
  for (std::size_t i = 0; i < r.rayEnergy.size(); ++i)
  {
    EXPECT_NEAR(r.rayEnergy[i] + r.rayTransparency[i], 1.0, 1e-12);
    if (r.rayEnergy[i] > 0.0 && r.rayTransparency[i] < 0.05)
    {
      EXPECT_GT(r.rayTransparency[i], 0.05 * 0.1); // stopped at the first sample past the threshold
    }
  }
}

TEST(VisibilityRayCaster, ConstantMediumMatchesBeerLambert)
{
  // Constant value, opacity a per mm: a ray crossing N samples absorbs 1 - (1 - a_step)^N (closed form).
  const int           n = 12;
  auto                volume = MakeVolume(n, n, n, 1.0, [](int, int, int) { return 0.5f; });
  const double        a = double(0.1f), step = 0.5; // the table stores float opacities
  VisibilityRayCaster caster;
  caster.SetVolume(volume);
  caster.SetClassification(MakeClassification(0.0, 1.0, 3, [=](double) { return float(a); }));
  caster.SetSampleDistance(step);
  caster.SetEarlyTerminationTransparency(0.0);
  const VisibilityResult r = caster.Cast({ 0, 0, -1 }, VisibilityRequest{}); // rays travel along +z
  const double           R = caster.GetGeometry().radius;
  // The box spans z in [-0.5, n - 0.5] index = physical; the front plane is R before the centre.
  const double      tEnter = R - 0.5 * n, tExit = R + 0.5 * n;
  const long        N = static_cast<long>(std::floor(tExit / step)) - static_cast<long>(std::ceil(tEnter / step)) + 1;
  const double      aStep = 1.0 - std::pow(1.0 - a, step);
  const double      expected = 1.0 - std::pow(1.0 - aStep, double(N));
  const std::size_t centre = std::size_t(r.raysW / 2) * r.raysU + r.raysU / 2;
  EXPECT_NEAR(r.rayEnergy[centre], expected, 1e-12);
}

TEST(VisibilityRayCaster, OpaqueFirstSlabTakesAllVisibility)
{
  const int n = 16;
  // Slab z in {0, 1} is value 1 (opaque), the rest 0.5 (semi-transparent).
  auto                volume = MakeVolume(n, n, n, 1.0, [](int, int, int z) { return z <= 1 ? 1.f : 0.5f; });
  VisibilityRayCaster caster;
  caster.SetVolume(volume);
  caster.SetClassification(MakeClassification(0.0, 1.0, 3, [](double s) { return s >= 1.0 ? 1.f : 0.2f; }));
  caster.SetEarlyTerminationTransparency(0.0);
  const VisibilityResult r = caster.Cast({ 0, 0, -1 }, VisibilityRequest{}); // viewer on the z = 0 side
  double                 slab = 0.0, behind = 0.0;
  for (int z = 0; z < n; ++z)
    for (int i = 0; i < n * n; ++i)
      (z <= 2 ? slab : behind) += r.voxelVisibility[std::size_t(z) * n * n + i];
  EXPECT_EQ(behind, 0.0); // nothing behind the opaque slab is seen, exactly
  EXPECT_NEAR(slab, r.totalEnergy, 1e-12);
  for (std::size_t i = 0; i < r.rayEnergy.size(); ++i)
    if (r.rayEnergy[i] > 0.0)
    {
      EXPECT_EQ(r.rayTransparency[i], 0.0);
      EXPECT_EQ(r.rayEnergy[i], 1.0);
    }
}

TEST(VisibilityRayCaster, BitIdenticalForAnyThreadCount)
{
  auto                volume = RandomVolume(24, 3);
  VisibilityRayCaster caster;
  caster.SetVolume(volume);
  caster.SetClassification(Ramp(0.5));
  caster.SetBinLayout(BinLayout::Uniform(0.0, 1.0, 64));
  VisibilityRequest request;
  request.binVisibility = true;
  const auto                    saved = itk::MultiThreaderBase::GetGlobalDefaultNumberOfThreads();
  std::vector<VisibilityResult> results;
  for (int threads : { 1, 2, 3, 8 })
  {
    itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(threads);
    results.push_back(caster.Cast({ 0.3, -0.5, 0.8 }, request));
  }
  itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(saved);
  for (std::size_t k = 1; k < results.size(); ++k)
  {
    ASSERT_EQ(results[k].voxelVisibility.size(), results[0].voxelVisibility.size());
    EXPECT_EQ(0,
              std::memcmp(results[k].voxelVisibility.data(),
                          results[0].voxelVisibility.data(),
                          results[0].voxelVisibility.size() * sizeof(double)));
    EXPECT_EQ(0,
              std::memcmp(results[k].binVisibility.data(),
                          results[0].binVisibility.data(),
                          results[0].binVisibility.size() * sizeof(double)));
    EXPECT_EQ(results[k].totalEnergy, results[0].totalEnergy);
  }
}

TEST(VisibilityRayCaster, BinVisibilityPartitionsTheEnergy)
{
  auto volume = RandomVolume(18, 4);
  // Label map: left half is segment 7, right half background.
  auto labels = LabelMapType::New();
  labels->CopyInformation(volume);
  labels->SetRegions(volume->GetLargestPossibleRegion());
  labels->Allocate();
  for (itk::ImageRegionIteratorWithIndex<LabelMapType> it(labels, labels->GetLargestPossibleRegion()); !it.IsAtEnd();
       ++it)
    it.Set(it.GetIndex()[0] < 9 ? 7 : 0);
  VisibilityRayCaster caster;
  caster.SetVolume(volume);
  caster.SetClassification(Ramp(0.4));
  BinLayout layout = BinLayout::Uniform(0.0, 1.0, 32);
  layout.slotCount = 2;
  std::vector<std::uint8_t> slots(labels->GetLargestPossibleRegion().GetNumberOfPixels());
  for (std::size_t v = 0; v < slots.size(); ++v)
    slots[v] = labels->GetBufferPointer()[v] == 7 ? 1 : 0;
  caster.SetBinLayout(layout);
  caster.SetSlots(&slots);
  VisibilityRequest request;
  request.binVisibility = true;
  // Looking along -x from the +x side: the background half is in front, the segment behind.
  const VisibilityResult r = caster.Cast({ 1, 0, 0 }, request);
  ASSERT_EQ(r.binVisibility.size(), 64u);
  const double outside = std::accumulate(r.binVisibility.begin(), r.binVisibility.begin() + 32, 0.0);
  const double inside = std::accumulate(r.binVisibility.begin() + 32, r.binVisibility.end(), 0.0);
  EXPECT_NEAR(outside + inside, r.totalEnergy, 1e-9 * r.totalEnergy);
  EXPECT_GT(outside, inside); // the nearer half is seen more
  EXPECT_GT(inside, 0.0);
  // Per-voxel check of the same split: visibility of voxels x < 9 vs the inside bins (nearest-label
  // assignment and trilinear splatting differ only along the boundary plane).
  double leftVoxels = 0.0;
  for (int z = 0; z < 16; ++z)
    for (int y = 0; y < 21; ++y)
      for (int x = 0; x < 9; ++x)
        leftVoxels += r.voxelVisibility[(std::size_t(z) * 21 + y) * 18 + x];
  EXPECT_NEAR(inside, leftVoxels, 0.1 * leftVoxels);
}

TEST(BinVisibilityRayCaster, CachedCastsAreBitIdenticalToWalkedOnes)
{
  // Intensity, gradient and slot bins, oblique directions, early termination and the adjoint's weights: a cast
  // from the cache must give exactly what walking the volume gives.
  auto                      volume = RandomVolume(14, 9), gradient = RandomVolume(14, 10);
  std::vector<std::uint8_t> slots(volume->GetLargestPossibleRegion().GetNumberOfPixels());
  for (std::size_t v = 0; v < slots.size(); ++v)
    slots[v] = v % 14 < 7 ? 1 : 0;
  BinLayout layout = BinLayout::Uniform(0.0, 1.0, 16);
  layout.slotCount = 2;
  layout.gradientBins = 3;
  layout.gradientWidth = 1.0 / 3.0;
  BinVisibilityRayCaster caster;
  caster.SetVolume(volume);
  caster.SetGradientMagnitude(gradient);
  caster.SetSlots(&slots);
  caster.SetLayout(layout);
  caster.SetRaySpacing(0.7);
  caster.SetSampleDistance(0.6);
  caster.SetEarlyTerminationTransparency(1e-3);
  const std::vector<glm::dvec3>          directions = ViewpointSphere(12).Directions();
  std::mt19937                           rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const int                              n = layout.BinCount();
  std::vector<double>                    alpha(n), weights(n);
  for (int b = 0; b < n; ++b)
  {
    alpha[b] = b % 5 == 0 ? 0.0 : b % 7 == 0 ? 0.999 : 0.3 * u(rng); // transparent, nearly opaque, in between
    weights[b] = 2.0 * u(rng) - 1.0;
  }
  auto castAll = [&] {
    std::vector<BinVisibilityRayCaster::Result> out(directions.size());
    for (std::size_t d = 0; d < directions.size(); ++d)
      caster.Cast(directions[d], alpha, out[d], &weights);
    return out;
  };
  auto expectSame = [&](const std::vector<BinVisibilityRayCaster::Result> & a,
                        const std::vector<BinVisibilityRayCaster::Result> & b) {
    for (std::size_t d = 0; d < a.size(); ++d)
    {
      EXPECT_EQ(a[d].coverage, b[d].coverage) << d;
      EXPECT_EQ(a[d].occlusion, b[d].occlusion) << d;
      EXPECT_EQ(a[d].energy, b[d].energy) << d;
      EXPECT_EQ(a[d].maximumEnergy, b[d].maximumEnergy) << d;
      EXPECT_EQ(a[d].samples, b[d].samples) << d;
    }
  };
  const auto walked = castAll();
  caster.CacheBins(directions);
  ASSERT_EQ(caster.CachedDirections(), directions.size());
  EXPECT_GT(caster.CachedBytes(), 0u);
  const auto cached = castAll();
  expectSame(walked, cached);
  alpha.assign(n, 0.0); // transparent: every sample of every ray
  std::vector<BinVisibilityRayCaster::Result> full(1);
  caster.Cast(directions[0], alpha, full[0]);
  EXPECT_LT(walked[0].samples, full[0].samples); // the early termination was exercised

  // What the bins depend on drops the cache; a budget too small for one direction caches none, and casts still
  // walk the volume.
  caster.SetLayout(layout);
  EXPECT_EQ(caster.CachedDirections(), 0u);
  EXPECT_EQ(caster.CachedBytes(), 0u);
  caster.CacheBins(directions, 1);
  EXPECT_EQ(caster.CachedDirections(), 0u);
  std::vector<BinVisibilityRayCaster::Result> walkedAgain(1);
  caster.Cast(directions[0], alpha, walkedAgain[0]);
  expectSame(full, walkedAgain);
}

TEST(VisibilityRayCaster, TransparentTransferFunctionSeesNothing)
{
  auto                volume = RandomVolume(10, 5);
  VisibilityRayCaster caster;
  caster.SetVolume(volume);
  caster.SetClassification(Ramp(0.0));
  const VisibilityResult r = caster.Cast({ 0, 1, 0 }, VisibilityRequest{});
  EXPECT_EQ(r.totalEnergy, 0.0);
  for (double t : r.rayTransparency)
    EXPECT_EQ(t, 1.0);
}

TEST(VisibilityRayCaster, GradientOpacityNeedsAGradientVolume)
{
  auto                volume = RandomVolume(8, 6);
  VisibilityRayCaster caster;
  caster.SetVolume(volume);
  Classification c = Ramp(0.5);
  c.gradientOpacity = { 0.f, 1.f };
  caster.SetClassification(c);
  EXPECT_ONE_LINE_ERROR(caster.Cast({ 0, 0, 1 }, VisibilityRequest{}));
}

TEST(VoxelVisibilityImageFilter, KeepsGeometryAndSumsToTheEnergy)
{
  auto                  volume = RandomVolume(14, 7);
  VolumeType::PointType origin;
  origin[0] = -20;
  origin[1] = 5;
  origin[2] = 100;
  volume->SetOrigin(origin);
  VolumeType::DirectionType dir;
  dir.SetIdentity();
  dir[0][0] = -1;
  dir[1][1] = -1; // RAS-stored data as ITK reads it
  volume->SetDirection(dir);
  using Filter = itk::VoxelVisibilityImageFilter<>;
  auto filter = Filter::New();
  filter->SetInput(volume);
  filter->SetClassification(Ramp(0.3));
  Filter::VectorType v;
  v[0] = 0;
  v[1] = 1;
  v[2] = 1;
  filter->SetViewDirection(v);
  filter->Update();
  auto out = filter->GetOutput();
  EXPECT_EQ(out->GetOrigin(), volume->GetOrigin());
  EXPECT_EQ(out->GetSpacing(), volume->GetSpacing());
  EXPECT_EQ(out->GetDirection(), volume->GetDirection());
  double sum = 0.0;
  for (itk::ImageRegionConstIterator<AccumulatorImageType> it(out, out->GetLargestPossibleRegion()); !it.IsAtEnd();
       ++it)
    sum += it.Get();
  EXPECT_GT(filter->GetTotalEnergy(), 0.0);
  EXPECT_NEAR(sum, filter->GetTotalEnergy(), 1e-9 * sum);
}

TEST(VisibilityRayCaster, SkippingTransparentBlocksChangesNothing)
{
  // Mostly zero volume (fully transparent under the ramp's threshold) with a random core: compare every ray
  // with an independent march over the same sample positions that skips nothing.
  std::mt19937                          rng(8);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  auto                                  volume = MakeVolume(40, 34, 28, 0.7, [&](int x, int y, int z) {
    return (x > 14 && x < 26 && y > 10 && y < 22 && z > 8 && z < 20) ? u(rng) : 0.f;
  });
  const Classification cls = MakeClassification(0.0, 1.0, 256, [](double s) { return s < 0.3 ? 0.f : float(0.6 * s); });
  VisibilityRayCaster  caster;
  caster.SetVolume(volume);
  caster.SetClassification(cls);
  caster.SetEarlyTerminationTransparency(0.0);
  const glm::dvec3          view(0.4, -0.3, 0.85);
  const VisibilityResult    r = caster.Cast(view, VisibilityRequest{});
  const VolumeGeometry &    g = caster.GetGeometry();
  const ViewFrame           frame(view);
  const double              spacing = caster.GetRaySpacing(), step = caster.GetSampleDistance();
  const std::vector<double> alpha = cls.OpacityTableForStep(step);
  const double              half = 0.5 * r.raysU * spacing;
  int                       compared = 0;
  for (int j = 0; j < r.raysW; ++j)
    for (int i = 0; i < r.raysU; ++i)
    {
      const glm::dvec3 p = g.centre + g.radius * frame.view + ((i + 0.5) * spacing - half) * frame.u +
                           ((j + 0.5) * spacing - half) * frame.w;
      const glm::dvec3 o = g.PhysicalToIndex(p), d = g.physicalToIndex * (-frame.view);
      double           t0, t1, T = 1.0;
      if (!g.ClipRay(o, d, t0, t1))
        continue;
      TrilinearStencil st;
      for (long k = long(std::ceil(t0 / step)); k * step <= t1; ++k)
      {
        st.Set(o + (k * step) * d, g.size);
        T *= 1.0 - alpha[cls.ScalarIndex(st.Interpolate(volume->GetBufferPointer()))];
      }
      EXPECT_NEAR(r.rayTransparency[std::size_t(j) * r.raysU + i], T, 1e-13);
      compared += T < 1.0;
    }
  EXPECT_GT(compared, 50);
}

TEST(VisibilityRayCaster, GradientOpacityAndTwoDimensionalBins)
{
  // Constant value 0.5 and a gradient magnitude volume that is 3 in the left half and 9 in the right half.
  // Gradient opacity 0.25 below |g| = 5, 1 above: with rays along x the two halves are separate closed forms,
  // and every sample's energy lands in the bin (intensity 0.5, gradient 3 or 9).
  const int      n = 16;
  auto           volume = MakeVolume(n, n, n, 1.0, [](int, int, int) { return 0.5f; });
  auto           gradient = MakeVolume(n, n, n, 1.0, [](int, int y, int) { return y < 8 ? 3.f : 9.f; });
  Classification cls = MakeClassification(0.0, 1.0, 3, [](double) { return 0.1f; });
  cls.gradientMax = 10.0;
  cls.gradientOpacity.resize(11);
  for (int i = 0; i <= 10; ++i)
    cls.gradientOpacity[i] = i < 5 ? 0.25f : 1.0f;
  VisibilityRayCaster caster;
  caster.SetVolume(volume);
  caster.SetGradientMagnitude(gradient);
  caster.SetClassification(cls);
  caster.SetEarlyTerminationTransparency(0.0);
  BinLayout layout = BinLayout::Uniform(0.0, 1.0, 4);
  layout.gradientBins = 5;
  layout.gradientWidth = 10.0 / 5;
  caster.SetBinLayout(layout);
  VisibilityRequest request;
  request.binVisibility = true;
  const VisibilityResult r = caster.Cast({ -1, 0, 0 }, request);
  ASSERT_EQ(r.binVisibility.size(), 20u);
  // intensity 0.5 -> bin 2 of 4; gradient 3 -> bin 1 of 5, gradient 9 -> bin 4 (the boundary plane y = 7.5
  // interpolates between them and lands in between).
  double total = 0.0;
  for (double b : r.binVisibility)
    total += b;
  EXPECT_NEAR(total, r.totalEnergy, 1e-9 * total);
  EXPECT_GT(r.binVisibility[2 * 5 + 1], 0.2 * total);
  EXPECT_GT(r.binVisibility[2 * 5 + 4], r.binVisibility[2 * 5 + 1]); // the opaque half absorbs more
  for (int b = 0; b < 20; ++b)
    if (b / 5 != 2)
    {
      EXPECT_EQ(r.binVisibility[b], 0.0) << b;
    }
  // Closed form per ray, well inside each half: N samples of opacity (0.25 or 1) * alpha_step.
  const VolumeGeometry & g = caster.GetGeometry();
  const ViewFrame        frame({ -1, 0, 0 });
  const double           step = caster.GetSampleDistance(), spacing = caster.GetRaySpacing();
  const double           aStep = 1.0 - std::pow(1.0 - double(0.1f), step / cls.unitDistance);
  const double           tEnter = g.radius - 0.5 * n, tExit = g.radius + 0.5 * n;
  const long             N = long(std::floor(tExit / step)) - long(std::ceil(tEnter / step)) + 1;
  int                    checked = 0;
  for (int j = 0; j < r.raysW; ++j)
    for (int i = 0; i < r.raysU; ++i)
    {
      const glm::dvec3 p = g.centre + ((i + 0.5) * spacing - 0.5 * r.raysU * spacing) * frame.u +
                           ((j + 0.5) * spacing - 0.5 * r.raysW * spacing) * frame.w;
      if (std::abs(p.z - 7.5) > 6.0 || std::abs(p.y - 7.5) > 6.0 || std::abs(p.y - 7.5) < 1.0)
        continue; // near a face or the boundary plane: no single closed form
      const double factor = p.y < 7.5 ? 0.25 : 1.0;
      EXPECT_NEAR(r.rayEnergy[std::size_t(j) * r.raysU + i], 1.0 - std::pow(1.0 - factor * aStep, double(N)), 1e-12);
      ++checked;
    }
  EXPECT_GT(checked, 50);
}
