// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraExposure.h"
#include "obscuraTestErrors.h"
#include "obscuraError.h"
#include "obscuraTestVolumes.h"
#include <gtest/gtest.h>
#include <cmath>
#include <random>

using namespace obscura;
using obscura_test::MakeVolume;

namespace
{
VolumeGeometry
Grid(int nx, int ny, int nz)
{
  auto v = MakeVolume(nx, ny, nz, 1.0, [](int, int, int) { return 0.f; });
  return VolumeGeometry::FromImage(v.GetPointer());
}
} // namespace

TEST(Exposure, ExposedSurfaceIsTheShownVoxelsWithAnUnshownNeighbourOrOnTheBorder)
{
  // A 5^3 cube inside a 9^3 grid: 5^3 - 3^3 = 98 surface voxels; the whole grid shown: its 9^3 - 7^3 border voxels.
  const VolumeGeometry      g = Grid(9, 9, 9);
  std::vector<std::uint8_t> cube(g.VoxelCount(), 0);
  std::size_t               i = 0;
  for (int z = 0; z < 9; ++z)
    for (int y = 0; y < 9; ++y)
      for (int x = 0; x < 9; ++x, ++i)
        cube[i] = x >= 2 && x <= 6 && y >= 2 && y <= 6 && z >= 2 && z <= 6;
  const auto surface = ExposedSurface(g, cube);
  EXPECT_EQ(std::count(surface.begin(), surface.end(), 1), 98);
  i = 0;
  for (int z = 0; z < 9; ++z)
    for (int y = 0; y < 9; ++y)
      for (int x = 0; x < 9; ++x, ++i)
        if (surface[i]) // on the cube's faces
        {
          EXPECT_TRUE(x == 2 || x == 6 || y == 2 || y == 6 || z == 2 || z == 6);
        }
  const auto border = ExposedSurface(g, std::vector<std::uint8_t>(g.VoxelCount(), 1));
  EXPECT_EQ(std::count(border.begin(), border.end(), 1), 9 * 9 * 9 - 7 * 7 * 7);
  EXPECT_ONE_LINE_ERROR(ExposedSurface(g, std::vector<std::uint8_t>(5, 1)));
}

TEST(Exposure, QuantileIsTheSortedElementAndObscuranceHighTheSurfaceQuartile)
{
  // Values 0.1 .. 0.9 on nine set voxels (shuffled), 5 on an unset one: q = 0.25 is the 3rd smallest, 0.3.
  std::vector<float>        v{ 0.5f, 0.9f, 0.1f, 5.0f, 0.7f, 0.3f, 0.2f, 0.8f, 0.4f, 0.6f };
  std::vector<std::uint8_t> set{ 1, 1, 1, 0, 1, 1, 1, 1, 1, 1 };
  EXPECT_FLOAT_EQ(QuantileOver(v.data(), set, 0.0), 0.1f);
  EXPECT_FLOAT_EQ(QuantileOver(v.data(), set, 0.25), 0.3f);
  EXPECT_FLOAT_EQ(QuantileOver(v.data(), set, 0.5), 0.5f);
  EXPECT_FLOAT_EQ(QuantileOver(v.data(), set, 1.0), 0.9f);
  EXPECT_DOUBLE_EQ(ObscuranceHighFromSurface(v.data(), set), double(0.3f));
  // Nothing set: NaN for the quantile, no remap (1) for the obscurance; a surface fully obscured (0): no remap.
  const std::vector<std::uint8_t> none(v.size(), 0);
  EXPECT_TRUE(std::isnan(QuantileOver(v.data(), none, 0.5)));
  EXPECT_EQ(ObscuranceHighFromSurface(v.data(), none), 1.0);
  const std::vector<float> black(v.size(), 0.0f);
  EXPECT_EQ(ObscuranceHighFromSurface(black.data(), set), 1.0);
  EXPECT_ONE_LINE_ERROR(QuantileOver(v.data(), set, 1.5));
}

TEST(Exposure, StippleDensityGivesTheTargetShareOfWhiteSamples)
{
  // Uniform n on [0, 1): mean min(1, f n) = f / 2 for f <= 1, so a 0.4 coverage needs f = 0.8; above 1 it is
  // 1 - 1 / (2 f), so 0.75 needs f = 2. Checked against the definition on the values themselves.
  const std::size_t                     count = 20000;
  std::vector<float>                    n(count);
  std::mt19937                          rng(7);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (float & x : n)
    x = u(rng);
  const std::vector<std::uint8_t> all(count, 1);
  auto                            share = [&](double f, double t) {
    double s = 0.0;
    for (float x : n)
      s += x >= t ? 1.0 : std::min(1.0, f * x);
    return s / count;
  };
  for (double target : { 0.05, 0.4, 0.75, 0.95 })
  {
    const double f = StippleDensityForCoverage(n.data(), all, 1.0, target);
    EXPECT_NEAR(share(f, 1.0), target, 1e-9) << target;
  }
  EXPECT_NEAR(StippleDensityForCoverage(n.data(), all, 1.0, 0.4), 0.8, 0.02);
  EXPECT_NEAR(StippleDensityForCoverage(n.data(), all, 1.0, 0.75), 2.0, 0.05);
  // A threshold t = 0.5 already whitens half the samples: a 0.4 coverage needs f = 0 (no random dot).
  EXPECT_NEAR(StippleDensityForCoverage(n.data(), all, 0.5, 0.4), 0.0, 1e-9);
  // Extremes: no importance on the surface (f changes nothing: 1), an empty surface (1), a target the sparse
  // importance cannot reach even with every n > 0 white (the largest useful f, 1 / smallest n).
  const std::vector<float> zero(count, 0.0f);
  EXPECT_EQ(StippleDensityForCoverage(zero.data(), all, 1.0, 0.4), 1.0);
  EXPECT_EQ(StippleDensityForCoverage(n.data(), std::vector<std::uint8_t>(count, 0), 1.0, 0.4), 1.0);
  std::vector<float> sparse(100, 0.0f);
  sparse[3] = 1e-30f; // a tiny value: f = 1e30 stays finite
  sparse[7] = 0.25f;
  EXPECT_FLOAT_EQ(float(StippleDensityForCoverage(sparse.data(), std::vector<std::uint8_t>(100, 1), 1.0, 0.4)), 1e30f);
  EXPECT_ONE_LINE_ERROR(StippleDensityForCoverage(n.data(), all, 1.0, 0.0));
  EXPECT_ONE_LINE_ERROR(StippleDensityForCoverage(n.data(), all, 1.0, 1.0));
}
