// SPDX-License-Identifier: BSD-3-Clause
// The visibility casters and the channel on extreme numbers: denormal, 1e30-sized and near-float-maximum
// intensities, spacings from 1e-6 to 1e6 mm and a 0.1 x 0.1 x 10 mm grid, a fully opaque volume and a one-voxel
// object. (A volume that is all background, no voxel seen, is ATransparentTransferFunctionIsAClearError.)
#include "obscuraBinVisibilityRayCaster.h"
#include "obscuraTestExtremes.h"
#include "obscuraViewpointSphere.h"
#include "obscuraVisibilityChannel.h"
#include <gtest/gtest.h>
#include <cmath>
#include <cstring>

using namespace obscura;
using obscura_test::MakeClassification;
using obscura_test::MakeVolume;

namespace
{
const std::vector<glm::dvec3> kAxes = {
  { 1, 0, 0 }, { -1, 0, 0 }, { 0, 1, 0 }, { 0, -1, 0 }, { 0, 0, 1 }, { 0, 0, -1 }
};

struct Channel
{
  VolumeType::Pointer volume;
  VisibilityRayCaster caster;
  VisibilityChannel   channel;
  Channel(VolumeType::Pointer v, const Classification & c, const std::vector<glm::dvec3> & views = kAxes,
          double raySpacing = 0.0)
    : volume(v)
  {
    caster.SetVolume(volume);
    caster.SetRaySpacing(raySpacing);
    caster.SetClassification(c);
    caster.SetEarlyTerminationTransparency(0.0);
    channel.SetCaster(&caster);
    channel.SetViewpoints(views);
    ChannelRequest r;
    r.viewpointEntropy = true;
    r.viewpointInformation = true;
    channel.Compute(r);
  }
};

template <class TVector>
bool
AllFinite(const TVector & values)
{
  return std::all_of(values.begin(), values.end(), [](double v) { return std::isfinite(v); });
}

template <class TVector>
double
LargestRelativeDifference(const TVector & a, const TVector & b)
{
  double worst = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i)
    worst = std::max(worst, std::abs(a[i] - b[i]) / std::max(1e-300, std::max(std::abs(a[i]), std::abs(b[i]))));
  return worst;
}

/** The bin caster on the shells: 4 uniform bins over the scaled range, per-bin opacities `alpha`. */
BinVisibilityRayCaster::Result
BinCast(const VolumeType * volume, double scale, const std::vector<double> & alpha)
{
  BinVisibilityRayCaster caster;
  caster.SetVolume(volume);
  caster.SetLayout(BinLayout::Uniform(-obscura_test::kShellTop * scale, obscura_test::kShellTop * scale, 4));
  BinVisibilityRayCaster::Result r;
  caster.Cast(glm::normalize(glm::dvec3(0.3, -0.4, 1.0)), alpha, r);
  return r;
}
} // namespace

TEST(VisibilityChannelExtremes, PowerOfTwoIntensityScalesGiveTheSameChannelBitForBit)
{
  // Both casters interpolate and classify (or bin) in double, invariant under a power-of-two scale of the values
  // and of the table's range: denormal voxels (2^-140), voxels near 1e30 (2^100) and near float's maximum
  // (+-3.35e38, 2^127) give the unscaled vis(z|v), VOMI, viewpoint entropy and per-bin coverage exactly.
  const Channel reference(obscura_test::ScaledShells(1.0), obscura_test::ScaledShellClassification(1.0));
  ASSERT_GT(reference.channel.MaximumVoxelInformation(), 0.0);
  const std::vector<double> alpha{ 0.0, 0.2, 0.5, 0.9 };
  const auto                bins = BinCast(reference.volume, 1.0, alpha);
  ASSERT_GT(bins.energy, 0.0);
  for (const int exponent : { -140, 100, 127 })
  {
    const double  scale = std::ldexp(1.0, exponent);
    const Channel scaled(obscura_test::ScaledShells(scale), obscura_test::ScaledShellClassification(scale));
    const auto &  vomi = scaled.channel.VoxelInformation();
    EXPECT_TRUE(AllFinite(vomi)) << "2^" << exponent;
    EXPECT_EQ(0, std::memcmp(vomi.data(), reference.channel.VoxelInformation().data(), vomi.size() * sizeof(double)))
      << "2^" << exponent;
    EXPECT_EQ(scaled.channel.Measures().entropy, reference.channel.Measures().entropy) << "2^" << exponent;
    EXPECT_EQ(scaled.channel.MutualInformation(), reference.channel.MutualInformation()) << "2^" << exponent;
    const auto scaledBins = BinCast(scaled.volume, scale, alpha);
    EXPECT_EQ(scaledBins.coverage, bins.coverage) << "2^" << exponent;
    EXPECT_EQ(scaledBins.energy, bins.energy) << "2^" << exponent;
  }
}

TEST(VisibilityChannelExtremes, SpacingsFromAMicrometreToAKilometreGiveTheSameChannel)
{
  // Ray spacing, sample distance and opacity unit follow the spacing, so vis(z|v) (dimensionless) and every
  // information measure are the 1 mm ones up to the rounding of ray and sample positions: within 1e-9 relative.
  // Rays 0.77 voxels apart: at the default (one voxel) the outermost rays run exactly in the box's faces, where
  // rounding alone decides whether they enter.
  const Channel reference(obscura_test::ScaledShells(1.0), obscura_test::ScaledShellClassification(1.0), kAxes, 0.77);
  for (const double spacing : { 1e-6, 1e-3, 0.02, 1e3, 1e6 })
  {
    const Channel scaled(obscura_test::ScaledShells(1.0, spacing),
                         obscura_test::ScaledShellClassification(1.0, spacing),
                         kAxes,
                         0.77 * spacing);
    EXPECT_LT(LargestRelativeDifference(scaled.channel.Measures().entropy, reference.channel.Measures().entropy), 1e-9)
      << spacing;
    EXPECT_NEAR(scaled.channel.MutualInformation(),
                reference.channel.MutualInformation(),
                1e-9 * reference.channel.MutualInformation())
      << spacing;
    EXPECT_EQ(scaled.channel.SeenVoxels(), reference.channel.SeenVoxels()) << spacing;
  }
}

TEST(VisibilityChannelExtremes, AnisotropicGridConservesEachRaysEnergy)
{
  // 0.1 x 0.1 x 10 mm voxels: each ray's absorbed energy plus the transparency it keeps is 1 (a telescoping sum)
  // and the voxels' vis(z|v) add up to the total energy, within 1e-12 per ray.
  auto volume = MakeVolume(16, 16, 6, 1.0, [](int x, int, int) { return x < 8 ? 0.3f : 0.8f; });
  obscura::VolumeType::SpacingType spacing;
  spacing[0] = spacing[1] = 0.1;
  spacing[2] = 10.0;
  volume->SetSpacing(spacing);
  VisibilityRayCaster caster;
  caster.SetVolume(volume);
  caster.SetClassification(MakeClassification(0, 1, 16, [](double s) { return float(0.05 * s); }));
  caster.SetEarlyTerminationTransparency(0.0);
  for (const auto & view : { glm::dvec3(1, 0, 0), glm::dvec3(0, 0, 1), glm::normalize(glm::dvec3(1, 1, 1)) })
  {
    const VisibilityResult r = caster.Cast(view, VisibilityRequest{});
    double                 sum = 0.0;
    for (double w : r.voxelVisibility)
      sum += w;
    ASSERT_GT(r.totalEnergy, 0.0);
    EXPECT_NEAR(sum, r.totalEnergy, 1e-12 * r.rayEnergy.size());
    for (std::size_t k = 0; k < r.rayEnergy.size(); ++k)
      EXPECT_NEAR(r.rayEnergy[k] + r.rayTransparency[k], 1.0, 1e-12) << k;
  }
}

TEST(VisibilityChannelExtremes, FullyOpaqueVolumeHasDefinedMeasures)
{
  // Opacity 1 everywhere: each ray stops at its first sample (T = 0 behind it, whose terms are left out, never
  // log 0 or 0/0), so only the skin is seen. VOMI is finite and >= 0, the hidden centre voxel gets I(z;V) = 0 and
  // AO 1, the six axis views are alike (equal entropies within 1e-12 relative), each H(Z|v) is finite, > 0 and at
  // most log2 of the voxels seen, and every ray that meets the box absorbs exactly 1 (E = E_max in the bin caster).
  const int     n = 8;
  const Channel opaque(MakeVolume(n, n, n, 1.0, [](int, int, int) { return 1.f; }),
                       MakeClassification(0, 1, 2, [](double) { return 1.f; }));
  const auto &  vomi = opaque.channel.VoxelInformation();
  EXPECT_TRUE(AllFinite(vomi));
  EXPECT_GE(*std::min_element(vomi.begin(), vomi.end()), 0.0);
  const std::size_t centre = (std::size_t(n / 2) * n + n / 2) * n + n / 2;
  EXPECT_EQ(vomi[centre], 0.0);
  EXPECT_EQ(opaque.channel.AmbientOcclusion()[centre], 1.0f);
  ASSERT_LT(opaque.channel.SeenVoxels(), std::size_t(n) * n * n);
  const auto & entropy = opaque.channel.Measures().entropy;
  for (double h : entropy)
  {
    EXPECT_TRUE(std::isfinite(h));
    EXPECT_GT(h, 0.0);
    EXPECT_LE(h, std::log2(double(opaque.channel.SeenVoxels())));
    EXPECT_NEAR(h, entropy[0], 1e-12 * entropy[0]);
  }
  EXPECT_TRUE(std::isfinite(opaque.channel.MutualInformation()));
  EXPECT_TRUE(AllFinite(opaque.channel.Measures().mutualInformation));
  EXPECT_TRUE(AllFinite(opaque.channel.Measures().informativeness));

  const auto bins = BinCast(opaque.volume, 1.0 / obscura_test::kShellTop, { 1.0, 1.0, 1.0, 1.0 });
  EXPECT_GT(bins.maximumEnergy, 0.0);
  EXPECT_EQ(bins.energy, bins.maximumEnergy);
}

TEST(VisibilityChannelExtremes, OneVoxelObjectIsSeenAlikeFromEveryAxis)
{
  // One voxel of value 1 in 9^3 zeros (opacity s, 256 entries): the six axis views see the same splat, so p(v) = 1/6
  // and p(v|z) = p(v) for the voxel itself: I(z;V) = 0 within the clamp's 1e-12, every H(Z|v) equal and finite.
  const int     n = 9;
  const Channel one(
    MakeVolume(n, n, n, 1.0, [](int x, int y, int z) { return x == 4 && y == 4 && z == 4 ? 1.f : 0.f; }),
    MakeClassification(0, 1, 256, [](double s) { return float(s); }));
  const auto & p = one.channel.Measures().probability;
  for (double pv : p)
    EXPECT_NEAR(pv, 1.0 / 6.0, 1e-12);
  EXPECT_NEAR(one.channel.VoxelInformation()[(std::size_t(4) * n + 4) * n + 4], 0.0, 1e-12);
  for (double h : one.channel.Measures().entropy)
  {
    EXPECT_TRUE(std::isfinite(h));
    EXPECT_NEAR(h, one.channel.Measures().entropy[0], 1e-12);
  }
  EXPECT_GT(one.channel.SeenVoxels(), std::size_t(0));
}
