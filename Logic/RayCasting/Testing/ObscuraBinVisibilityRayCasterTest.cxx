// SPDX-License-Identifier: BSD-3-Clause
#include "itkMultiThreaderBase.h"
#include "obscuraBinVisibilityRayCaster.h"
#include "obscuraTestVolumes.h"
#include "obscuraViewpointSphere.h"
#include <gtest/gtest.h>
#include <cmath>
#include <random>

using namespace obscura;
using obscura_test::MakeVolume;

namespace
{
/** What the caster is set to, for the definition below. */
struct CasterSetup
{
  VolumeType::Pointer       volume, gradient;
  std::vector<std::uint8_t> slots;
  BinLayout                 layout;
  double                    raySpacing = 0.0, sampleDistance = 0.0, threshold = 1e-12;

  void
  Apply(BinVisibilityRayCaster & caster) const
  {
    caster.SetVolume(volume);
    caster.SetGradientMagnitude(gradient);
    caster.SetSlots(&slots);
    caster.SetLayout(layout);
    caster.SetRaySpacing(raySpacing);
    caster.SetSampleDistance(sampleDistance);
    caster.SetEarlyTerminationTransparency(threshold);
  }
};

/** The caster's rays x rays grid over the bounding sphere's disc. */
int
RayCount(const BinVisibilityRayCaster & caster)
{
  return std::max(1, static_cast<int>(std::ceil(2.0 * caster.GetGeometry().radius / caster.GetRaySpacing())));
}

/** One ray's samples front to back: each one's bin and the transparency in front of it, and the transparency left. */
struct RaySamples
{
  std::vector<int>    bin;
  std::vector<double> front;
  double              left = 1.0;
};

/** Ray (i, j) by the definition: its origin on the disc, the depth grid k * step clipped to the sampled box, each
 * sample's bin (kernels::SampleBinner, the bin of both casters), T multiplied by 1 - alpha after each sample, the
 * ray stopping once T < threshold. */
RaySamples
WalkRay(const CasterSetup & s, const BinVisibilityRayCaster & caster, const glm::dvec3 & view,
        const std::vector<double> & alpha, int n, int i, int j)
{
  const VolumeGeometry & g = caster.GetGeometry();
  const ViewFrame        frame(view);
  const double           spacing = caster.GetRaySpacing(), step = caster.GetSampleDistance();
  const glm::dvec3       d = g.physicalToIndex * (-frame.view);
  const glm::dvec3       o =
    g.DiscRayOrigin(g.centre + g.radius * frame.view, frame.u, frame.w, spacing, 0.5 * n * spacing, i, j);
  const BinLayout &           L = s.layout;
  const kernels::SampleBinner bin{ { g.size[0], g.size[1], g.size[2] },
                                   s.volume->GetBufferPointer(),
                                   L.gradientBins > 1 ? s.gradient->GetBufferPointer() : nullptr,
                                   L.slotCount > 1 ? s.slots.data() : nullptr,
                                   L.intensityBins,
                                   L.gradientBins,
                                   L.intensityLow,
                                   1.0 / L.intensityWidth,
                                   1.0 / L.gradientWidth };
  RaySamples                  ray;
  double                      tEnter, tExit;
  if (!g.ClipRay(o, d, tEnter, tExit))
    return ray;
  for (long k = static_cast<long>(std::ceil(tEnter / step)); k * step <= tExit && !(ray.left < s.threshold); ++k)
  {
    const glm::dvec3 ci = o + (k * step) * d;
    const double     c[3] = { ci.x, ci.y, ci.z };
    ray.bin.push_back(bin(c));
    ray.front.push_back(ray.left);
    ray.left *= 1.0 - alpha[ray.bin.back()];
  }
  return ray;
}

/** The cast by its definition, ray after ray: e_b = sum of T over the samples of bin b; O_b = sum over the samples l
 * of bin b of the sum of w alpha T over the samples behind l, summed from the back of the ray; E = sum of 1 - T
 * left; E_max = the rays with a sample. Summed per block of four rows of rays, then the blocks in order: the
 * caster's reduction, which fixes the bits. */
BinVisibilityRayCaster::Result
DefinitionCast(const CasterSetup & s, const BinVisibilityRayCaster & caster, const glm::dvec3 & view,
               const std::vector<double> & alpha, const std::vector<double> * weights)
{
  const int                      bins = s.layout.BinCount();
  const int                      n = RayCount(caster);
  BinVisibilityRayCaster::Result total;
  total.coverage.assign(bins, 0.0);
  total.occlusion.assign(weights ? bins : 0, 0.0);
  for (int j0 = 0; j0 < n; j0 += 4)
  {
    BinVisibilityRayCaster::Result rows;
    rows.coverage.assign(bins, 0.0);
    rows.occlusion.assign(weights ? bins : 0, 0.0);
    for (int j = j0; j < std::min(n, j0 + 4); ++j)
      for (int i = 0; i < n; ++i)
      {
        const RaySamples ray = WalkRay(s, caster, view, alpha, n, i, j);
        if (ray.bin.empty())
          continue;
        rows.maximumEnergy += 1.0;
        rows.energy += 1.0 - ray.left;
        rows.samples += ray.bin.size();
        for (std::size_t l = 0; l < ray.bin.size(); ++l)
          rows.coverage[ray.bin[l]] += ray.front[l];
        double behind = 0.0;
        for (std::size_t l = ray.bin.size(); weights && l-- > 0;)
        {
          const int b = ray.bin[l];
          rows.occlusion[b] += behind;
          behind += (*weights)[b] * alpha[b] * ray.front[l];
        }
      }
    for (int b = 0; b < bins; ++b)
    {
      total.coverage[b] += rows.coverage[b];
      if (weights)
        total.occlusion[b] += rows.occlusion[b];
    }
    total.energy += rows.energy;
    total.maximumEnergy += rows.maximumEnergy;
    total.samples += rows.samples;
  }
  return total;
}

void
ExpectSameBits(const BinVisibilityRayCaster::Result & a, const BinVisibilityRayCaster::Result & b,
               const std::string & what)
{
  EXPECT_EQ(a.coverage, b.coverage) << what;
  EXPECT_EQ(a.occlusion, b.occlusion) << what;
  EXPECT_EQ(a.energy, b.energy) << what;
  EXPECT_EQ(a.maximumEnergy, b.maximumEnergy) << what;
  EXPECT_EQ(a.samples, b.samples) << what;
}

/** Intensity, gradient and slot bins over a random volume. */
CasterSetup
BinnedRandomVolume()
{
  std::mt19937                          rng(21);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  CasterSetup                           s;
  s.volume = MakeVolume(13, 16, 11, 1.0, [&](int, int, int) { return u(rng); });
  s.gradient = MakeVolume(13, 16, 11, 1.0, [&](int, int, int) { return u(rng); });
  s.slots.resize(s.volume->GetLargestPossibleRegion().GetNumberOfPixels());
  for (std::size_t v = 0; v < s.slots.size(); ++v)
    s.slots[v] = v % 13 < 6 ? 1 : 0;
  s.layout = BinLayout::Uniform(0.0, 1.0, 12);
  s.layout.slotCount = 2;
  s.layout.gradientBins = 3;
  s.layout.gradientWidth = 1.0 / 3.0;
  s.raySpacing = 0.8;
  s.sampleDistance = 0.55;
  s.threshold = 1e-3;
  return s;
}

/** Transparent, nearly opaque and in-between bins; signed weights. */
void
RandomOpacities(int bins, std::vector<double> & alpha, std::vector<double> & weights)
{
  std::mt19937                           rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  alpha.resize(bins);
  weights.resize(bins);
  for (int b = 0; b < bins; ++b)
  {
    alpha[b] = b % 5 == 0 ? 0.0 : b % 7 == 0 ? 0.999 : 0.3 * u(rng);
    weights[b] = 2.0 * u(rng) - 1.0;
  }
}
/** A caster on BinnedRandomVolume with RandomOpacities. */
struct BinnedCast
{
  CasterSetup            s = BinnedRandomVolume();
  BinVisibilityRayCaster caster;
  std::vector<double>    alpha, weights;
  BinnedCast()
  {
    s.Apply(caster);
    RandomOpacities(s.layout.BinCount(), alpha, weights);
  }
};

} // namespace

TEST(BinVisibilityRayCaster, WalkedAndCachedCastsAreTheDefinition)
{
  BinnedCast                                  c;
  const CasterSetup &                         s = c.s;
  BinVisibilityRayCaster &                    caster = c.caster;
  const std::vector<double> &                 alpha = c.alpha, &weights = c.weights;
  const std::vector<glm::dvec3>               directions = ViewpointSphere(12).Directions();
  std::vector<BinVisibilityRayCaster::Result> plain(directions.size()), weighted(directions.size());
  for (std::size_t d = 0; d < directions.size(); ++d)
  {
    caster.Cast(directions[d], alpha, plain[d]);
    caster.Cast(directions[d], alpha, weighted[d], &weights);
    ExpectSameBits(plain[d], DefinitionCast(s, caster, directions[d], alpha, nullptr), "walked " + std::to_string(d));
    ExpectSameBits(
      weighted[d], DefinitionCast(s, caster, directions[d], alpha, &weights), "walked, weighted " + std::to_string(d));
    EXPECT_TRUE(plain[d].occlusion.empty());
    EXPECT_GT(plain[d].samples, 1000u);
  }
  caster.CacheBins(directions);
  ASSERT_EQ(caster.CachedDirections(), directions.size());
  for (std::size_t d = 0; d < directions.size(); ++d)
  {
    BinVisibilityRayCaster::Result cachedPlain, cachedWeighted;
    caster.Cast(directions[d], alpha, cachedPlain);
    caster.Cast(directions[d], alpha, cachedWeighted, &weights);
    ExpectSameBits(cachedPlain, plain[d], "cached " + std::to_string(d));
    ExpectSameBits(cachedWeighted, weighted[d], "cached, weighted " + std::to_string(d));
  }
}

TEST(BinVisibilityRayCaster, OcclusionIsTheWeightedVisibilityBehindEachSample)
{
  // O_b summed pair by pair (every sample l of bin b, every sample m behind it): the suffix sums' value.
  BinnedCast                     c;
  const CasterSetup &            s = c.s;
  BinVisibilityRayCaster &       caster = c.caster;
  const std::vector<double> &    alpha = c.alpha, &weights = c.weights;
  const glm::dvec3               view(0.3, -0.4, 0.85);
  BinVisibilityRayCaster::Result r;
  caster.Cast(view, alpha, r, &weights);
  const int           n = RayCount(caster);
  std::vector<double> pairs(s.layout.BinCount(), 0.0), magnitude(s.layout.BinCount(), 0.0);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i)
    {
      const RaySamples ray = WalkRay(s, caster, view, alpha, n, i, j);
      for (std::size_t l = 0; l < ray.bin.size(); ++l)
        for (std::size_t m = l + 1; m < ray.bin.size(); ++m)
        {
          const double term = weights[ray.bin[m]] * alpha[ray.bin[m]] * ray.front[m];
          pairs[ray.bin[l]] += term;
          magnitude[ray.bin[l]] += std::abs(term);
        }
    }
  double largest = 0.0;
  for (int b = 0; b < s.layout.BinCount(); ++b)
  {
    EXPECT_NEAR(r.occlusion[b], pairs[b], 1e-12 * (1.0 + magnitude[b])) << b;
    largest = std::max(largest, std::abs(pairs[b]));
  }
  EXPECT_GT(largest, 1.0);
}

TEST(BinVisibilityRayCaster, BitIdenticalForAnyThreadCount)
{
  BinnedCast                           c;
  const CasterSetup &                  s = c.s;
  BinVisibilityRayCaster &             caster = c.caster;
  const std::vector<double> &          alpha = c.alpha, &weights = c.weights;
  const glm::dvec3                     view(-0.6, 0.2, 0.5);
  const BinVisibilityRayCaster::Result definition = DefinitionCast(s, caster, view, alpha, &weights);
  const auto                           saved = itk::MultiThreaderBase::GetGlobalDefaultNumberOfThreads();
  for (bool cached : { false, true })
  {
    if (cached)
      caster.CacheBins({ view });
    for (int threads : { 1, 2, 3, 8 })
    {
      itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(threads);
      BinVisibilityRayCaster::Result r;
      caster.Cast(view, alpha, r, &weights);
      ExpectSameBits(r, definition, (cached ? "cached, " : "walked, ") + std::to_string(threads) + " threads");
    }
  }
  itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(saved);
}

TEST(BinVisibilityRayCaster, RaysOfAnyLengthOnTheCpu)
{
  // A column 2100 voxels deep sampled every 0.25 voxel along its axis: rays of some 8400 samples, with the adjoint.
  std::mt19937                          rng(8);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  CasterSetup                           s;
  s.volume = MakeVolume(3, 3, 2100, 1.0, [&](int, int, int) { return u(rng); });
  s.gradient = s.volume;
  s.slots.assign(s.volume->GetLargestPossibleRegion().GetNumberOfPixels(), 0);
  s.layout = BinLayout::Uniform(0.0, 1.0, 8);
  s.raySpacing = 2.0;
  s.sampleDistance = 0.25;
  BinVisibilityRayCaster caster;
  s.Apply(caster);
  std::vector<double> alpha(8, 1e-5), weights(8);
  for (int b = 0; b < 8; ++b)
    weights[b] = b - 3.5;
  const glm::dvec3               view(0.0001, 0.00005, 1.0);
  BinVisibilityRayCaster::Result walked, cached;
  caster.Cast(view, alpha, walked, &weights);
  ASSERT_GT(walked.maximumEnergy, 0.0);
  EXPECT_GT(double(walked.samples) / walked.maximumEnergy, 8192.0);
  ExpectSameBits(walked, DefinitionCast(s, caster, view, alpha, &weights), "walked");
  caster.CacheBins({ view });
  caster.Cast(view, alpha, cached, &weights);
  ExpectSameBits(cached, walked, "cached");
}
