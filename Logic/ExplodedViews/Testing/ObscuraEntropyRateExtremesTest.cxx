// SPDX-License-Identifier: BSD-3-Clause
// Extreme numerics of the entropy-rate probe and the slab grid (issue 33, item 2). Both quantise trilinear samples
// into N bins over the intensity range, so a volume scaled by a power of two must give the same symbols, rates and
// partitions, from denormals to FLT_MAX; closed forms on background and one-voxel volumes; spacings; one and two
// slices; a non-finite voxel.
#include "obscuraEntropyRate.h"
#include "obscuraSlabPartition.h"
#include "obscuraTestExtremes.h"
#include "obscuraTestVolumes.h"
#include <gtest/gtest.h>
#include <cmath>
#include <numeric>
#include <random>

using namespace obscura;
using obscura_test::MakeVolume;

namespace
{
/** Levels 0 ... 5 times \p scale, on 9 x 9 x nz voxels: an odd size, so the probe's rays and samples (centred,
 * whole voxels apart) never fall on the sampled box's faces, where the rounding of a position decides. */
VolumeType::Pointer
Levels(double scale, int nz = 9)
{
  return obscura_test::ScaledLevels(9, 9, nz, 6, 31, scale);
}
EntropyRateEstimator::SphereRates
Rates(const VolumeType * v, int bins = 6)
{
  EntropyRateEstimator e;
  e.SetVolume(v);
  EntropyRateParameters p;
  p.bins = bins;
  e.SetParameters(p);
  return e.Sphere(ViewpointSphere(42));
}
SlabGrid
Grid(const VolumeType * v, int bins = 6)
{
  return ResampleAlongAxis(v, glm::normalize(glm::dvec3(0.3, 0.2, 1.0)), bins);
}
/** The rate along x by counting the voxel rows by hand: rays one voxel apart through the voxel centres. */
double
RowRate(const VolumeType * v, int bins)
{
  const auto    s = v->GetLargestPossibleRegion().GetSize();
  const float * d = v->GetBufferPointer();
  const auto [lo, hi] = std::minmax_element(d, d + s[0] * s[1] * s[2]);
  BlockEntropyCounter rows(bins, 3);
  for (std::size_t z = 0, i = 0; z < s[2]; ++z)
    for (std::size_t y = 0; y < s[1]; ++y)
    {
      rows.Break();
      for (std::size_t x = 0; x < s[0]; ++x, ++i)
        rows.Push(std::min(bins - 1, int((double(d[i]) - *lo) * bins / (double(*hi) - *lo))));
    }
  return rows.EntropyRate();
}
} // namespace

// The volume times 2^-149 (every value a denormal), 2^64 and 2^120, and +-FLT_MAX against +-(2 - 2^-23): the same
// rates over the 42 viewpoints, the same best view and the same slab grid symbols, bit for bit; the grid's
// intensity range is the volume's. Before issue 33, +-FLT_MAX neighbours overflowed the float trilinear difference
// (every such sample bin 0) and denormal samples lost their bits.
TEST(EntropyRateExtremes, ScaledByAPowerOfTwoGivesTheSameSymbolsAndRates)
{
  const auto base = Levels(1.0);
  const auto rates = Rates(base);
  const auto grid = Grid(base);
  for (double scale : { 0x1p-149, 0x1p64, 0x1p120 })
  {
    const auto v = Levels(scale);
    const auto r = Rates(v);
    EXPECT_EQ(r.rate, rates.rate) << scale;
    EXPECT_EQ(r.best, rates.best) << scale;
    const SlabGrid g = Grid(v);
    EXPECT_EQ(g.symbols, grid.symbols) << scale;
    EXPECT_EQ(g.intensityMax, 5 * scale) << scale;
  }
  EXPECT_EQ(Rates(obscura_test::TwoValued(9, 8, 7, FLT_MAX)).rate,
            Rates(obscura_test::TwoValued(9, 8, 7, 2.0f - 0x1p-23f)).rate);
  EXPECT_EQ(Grid(obscura_test::TwoValued(9, 8, 7, FLT_MAX), 4).symbols,
            Grid(obscura_test::TwoValued(9, 8, 7, 2.0f - 0x1p-23f), 4).symbols);
}

// An all-background volume (0): one symbol everywhere, every rate exactly 0, the best view 0 (ties go to the
// lowest index), every grid symbol 0 and the top-down partition one slab.
TEST(EntropyRateExtremes, AllBackgroundVolumeHasNoStructure)
{
  const auto v = MakeVolume(7, 6, 5, 1.0, [](int, int, int) { return 0.0f; });
  const auto r = Rates(v);
  for (double h : r.rate)
    ASSERT_EQ(h, 0.0);
  EXPECT_EQ(r.best, 0);
  const SlabGrid g = Grid(v);
  for (std::uint8_t s : g.symbols)
    ASSERT_TRUE(s == 0 || s == g.Excluded());
  EXPECT_EQ(TopDownPartition(SliceHistograms(g), 6, 3).Slabs(), 1);
}

// One voxel of 1 in a background of 0 (7^3: an odd ray grid, centred, so rays one voxel apart along x run through
// the voxel centres and sample the voxels themselves), two bins: the rate is the one of the voxel rows counted by
// hand (one row holds the 1), and it is positive but below 0.05 bit.
TEST(EntropyRateExtremes, OneVoxelObjectGivesTheRateOfItsRows)
{
  const auto v = MakeVolume(7, 7, 7, 1.0, [](int x, int y, int z) { return x == 3 && y == 3 && z == 3 ? 1.0f : 0.0f; });
  EntropyRateEstimator e;
  e.SetVolume(v);
  e.SetParameters({ 1.0, 0.0, 2, 3 }); // rays 1 mm apart, samples 1 mm apart, 2 bins, 3-blocks
  const double h = e.Rate({ 1, 0, 0 });
  EXPECT_NEAR(h, RowRate(v, 2), 1e-12);
  EXPECT_GT(h, 0.0);
  EXPECT_LT(h, 0.05);
}

// Spacings of 1e-6 ... 1e6 mm (isotropic): the default ray spacing and sample distance are in units of the smallest
// spacing, so the rays sample the same points to a rounding of their positions and, with 7 bins over [0, 5] (bin
// boundaries 5k/7, which no interpolation of integer levels at dyadic weights meets), the same symbols: the axis
// rates and the slab grid are the same bits; over the sphere an oblique ray's sample that lands on the sampled
// box's face falls in or out with that rounding, so the mean rate is that of 1 mm within 1%. On 0.1 x 0.1 x 10 mm
// every rate is finite and
// the grid along z has one slice per 0.1 mm (the smallest spacing): 100 per voxel, 900 in all within one.
TEST(EntropyRateExtremes, ExtremeAndAnisotropicSpacings)
{
  const auto   base = Levels(1.0);
  auto         mean = [](const std::vector<double> & r) { return std::accumulate(r.begin(), r.end(), 0.0) / r.size(); };
  const double unit = mean(Rates(base, 7).rate);
  auto         axisRates = [](const VolumeType * v) {
    EntropyRateEstimator e;
    e.SetVolume(v);
    e.SetParameters({ 0.0, 0.0, 7, 3 });
    return std::vector<double>{ e.Rate({ 1, 0, 0 }), e.Rate({ 0, 1, 0 }), e.Rate({ 0, 0, 1 }) };
  };
  for (double sp : obscura_test::kExtremeSpacings)
  {
    auto v = Levels(1.0);
    obscura_test::SetSpacing(v, sp, sp, sp);
    EXPECT_EQ(axisRates(v), axisRates(base)) << sp;
    EXPECT_NEAR(mean(Rates(v, 7).rate), unit, 0.01 * unit) << sp;
    EXPECT_EQ(Grid(v, 7).symbols, Grid(base, 7).symbols) << sp;
  }
  auto v = Levels(1.0);
  obscura_test::SetSpacing(v, 0.1, 0.1, 10.0);
  for (double h : Rates(v).rate)
    ASSERT_TRUE(std::isfinite(h)) << h;
  EXPECT_NEAR(ResampleAlongAxis(v, { 0, 0, 1 }, 6).slices, 900, 1);
}

// One- and two-slice volumes: every rate is finite (not bounded below by 0: H(X^L) - H(X^{L-1}) counts one
// (L-1)-block more than L-blocks per run, so on the short oblique runs of a thin volume it can be negative, the
// estimator as the thesis defines it); rays along z hold one sample of a single slice, no 3-block, so that rate is
// exactly 0; the grid along z has as many slices as the volume, and the partitions at most that many slabs.
TEST(EntropyRateExtremes, OneAndTwoSliceVolumes)
{
  for (int slices : { 1, 2 })
  {
    const auto v = Levels(1.0, slices);
    for (double h : Rates(v).rate)
      ASSERT_TRUE(std::isfinite(h)) << slices << " " << h;
    EntropyRateEstimator e;
    e.SetVolume(v);
    e.SetParameters({});
    if (slices == 1)
    {
      EXPECT_EQ(e.Rate({ 0, 0, 1 }), 0.0);
    }
    const SlabGrid g = ResampleAlongAxis(v, { 0, 0, 1 }, 6);
    EXPECT_EQ(g.slices, slices);
    EXPECT_LE(TopDownPartition(SliceHistograms(g), 6, 4).Slabs(), slices);
    EXPECT_LE(BottomUpGrouping(g, 4).Slabs(), slices);
  }
}

// A NaN or infinite voxel: the bins span the finite values (the intensity range is theirs: before issue 33 an
// infinite voxel made the range infinite and every sample bin 0, every rate 0), a NaN sample is bin 0, +-inf the last
// or the first bin; every rate is finite and in [0, log2 N].
TEST(EntropyRateExtremes, ANonFiniteVoxelKeepsTheFiniteRange)
{
  const auto ordinary = Levels(1.0);
  const auto rates = Rates(ordinary);
  for (float bad : { NAN, INFINITY, -INFINITY })
  {
    auto v = Levels(1.0);
    v->GetBufferPointer()[4 + 9 * (4 + 9 * 4)] = bad;
    EntropyRateEstimator e;
    e.SetVolume(v);
    e.SetParameters({ 0.0, 0.0, 6, 3 });
    EXPECT_EQ(e.GetIntensityMin(), 0.0) << bad;
    EXPECT_EQ(e.GetIntensityMax(), 5.0) << bad;
    const auto r = e.Sphere(ViewpointSphere(42));
    double     largest = 0.0;
    for (double h : r.rate)
    {
      ASSERT_TRUE(h >= 0.0 && h <= std::log2(6.0) + 1e-12) << bad << " " << h;
      largest = std::max(largest, h);
    }
    EXPECT_GT(largest, 0.5 * *std::max_element(rates.rate.begin(), rates.rate.end())) << bad;
    const SlabGrid g = Grid(v);
    EXPECT_EQ(g.intensityMin, 0.0) << bad;
    EXPECT_EQ(g.intensityMax, 5.0) << bad;
  }
}
