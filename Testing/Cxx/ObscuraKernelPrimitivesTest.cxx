// SPDX-License-Identifier: BSD-3-Clause
// The primitives the CPU engines and the kernels share (obscuraRayPrimitives.h, obscuraTableIndex.h,
// obscuraBinIndex.h) against their definitions: a ray clipped to a box against dense samples of the ray, the table
// and voxel indices against the nearest entry found by search, a disc ray's origin against its formula.
#include "obscuraBinIndex.h"
#include "obscuraRayPrimitives.h"
#include "obscuraTableIndex.h"
#include <gtest/gtest.h>
#include <cmath>
#include <limits>
#include <random>

namespace
{
using namespace obscura::kernels;

bool
Inside(const double p[3], const double lo[3], const double hi[3], double tolerance)
{
  for (int a = 0; a < 3; ++a)
    if (p[a] < lo[a] - tolerance || p[a] > hi[a] + tolerance)
      return false;
  return true;
}
} // namespace

TEST(KernelPrimitives, ClipRayToBoxKeepsExactlyThePointsInsideTheBox)
{
  std::mt19937                           rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int                                    hits = 0, misses = 0;
  for (int r = 0; r < 400; ++r)
  {
    const double lo[3] = { -0.5, -0.5, -0.5 }, hi[3] = { 4.5 + 3 * u(rng), 6.5 + 2 * u(rng), 2.5 + u(rng) };
    double       o[3], d[3];
    for (int a = 0; a < 3; ++a)
    {
      o[a] = 3.0 + 8.0 * u(rng);
      d[a] = u(rng);
    }
    if (r % 5 == 0)
      d[r % 3] = 0.0; // parallel to a pair of faces
    double     tEnter = -INFINITY, tExit = INFINITY;
    const bool hit = ClipRayToBox(o, d, lo, hi, 1e-300, tEnter, tExit);
    // Dense samples of the ray: inside the box exactly on [tEnter, tExit] (up to the sample spacing).
    const double dt = 1e-3;
    for (double t = -40.0; t <= 40.0; t += dt)
    {
      const double p[3] = { o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2] };
      if (hit && t >= tEnter + 1e-9 && t <= tExit - 1e-9)
      {
        ASSERT_TRUE(Inside(p, lo, hi, 1e-9)) << "ray " << r << " t " << t;
      }
      if (!hit || t < tEnter - 1e-9 || t > tExit + 1e-9)
      {
        ASSERT_FALSE(Inside(p, lo, hi, -1e-9)) << "ray " << r << " t " << t;
      }
    }
    (hit ? hits : misses) += 1;
  }
  EXPECT_GT(hits, 50);
  EXPECT_GT(misses, 50);
}

TEST(KernelPrimitives, ParallelAxesAndTheSampledBox)
{
  const double lo[3] = { 0.0, 0.0, 0.0 }, hi[3] = { 1.0, 1.0, 1.0 };
  const double inside[3] = { 0.5, 0.5, -2.0 }, outside[3] = { 1.5, 0.5, -2.0 };
  const double d[3] = { 0.0, 1e-301, 1.0 };
  double       t0 = -INFINITY, t1 = INFINITY;
  // |d_y| = 1e-301 is parallel below 1e-300: the interval is z's [2, 3].
  ASSERT_TRUE(ClipRayToBox(inside, d, lo, hi, 1e-300, t0, t1));
  EXPECT_EQ(t0, 2.0);
  EXPECT_EQ(t1, 3.0);
  // With parallel 0 only d = 0 is parallel: y's slab is then crossed in t in [-0.5e301, 0.5e301], which z narrows.
  t0 = -INFINITY;
  t1 = INFINITY;
  ASSERT_TRUE(ClipRayToBox(inside, d, lo, hi, 0.0, t0, t1));
  EXPECT_EQ(t0, 2.0);
  EXPECT_EQ(t1, 3.0);
  t0 = -INFINITY;
  t1 = INFINITY;
  EXPECT_FALSE(ClipRayToBox(outside, d, lo, hi, 0.0, t0, t1)); // outside x's slab, parallel to it
  // The interval given is narrowed, not replaced.
  t0 = 2.5;
  t1 = 10.0;
  ASSERT_TRUE(ClipRayToBox(inside, d, lo, hi, 0.0, t0, t1));
  EXPECT_EQ(t0, 2.5);
  EXPECT_EQ(t1, 3.0);
  t0 = 3.5;
  t1 = 10.0;
  EXPECT_FALSE(ClipRayToBox(inside, d, lo, hi, 0.0, t0, t1));
  // The sampled box of a 4 x 3 x 2 volume is [-0.5, n - 0.5].
  const int    size[3] = { 4, 3, 2 };
  const double o[3] = { -10.0, 1.0, 0.25 }, x[3] = { 2.0, 0.0, 0.0 };
  ASSERT_TRUE(ClipRayToSampledBox(size, o, x, t0, t1));
  EXPECT_EQ(t0, 4.75);
  EXPECT_EQ(t1, 6.75);
  const double above[3] = { -10.0, 2.6, 0.25 };
  EXPECT_FALSE(ClipRayToSampledBox(size, above, x, t0, t1));
}

TEST(KernelPrimitives, TableIndexIsTheNearestEntryClampedToTheTable)
{
  const std::size_t last = 9;
  for (double t = -3.0; t <= 13.0; t += 0.0625)
  {
    std::size_t nearest = 0; // by search, ties to the upper entry
    for (std::size_t k = 1; k <= last; ++k)
      if (std::abs(t - double(k)) <= std::abs(t - double(nearest)))
        nearest = k;
    EXPECT_EQ(TableIndex(t, last), nearest) << t;
  }
  EXPECT_EQ(TableIndex(std::numeric_limits<double>::quiet_NaN(), last), 0u);
  const ScalarIndexer indexer{ 100.0, 0.5, last }; // entries every 2 units from 100
  EXPECT_EQ(indexer(100.0), 0u);
  EXPECT_EQ(indexer(104.9), 2u);
  EXPECT_EQ(indexer(105.0), 3u);
  EXPECT_EQ(indexer(1e9), last);
}

TEST(KernelPrimitives, NearestIndexRoundsHalvesAwayFromZeroAndClamps)
{
  const long n = 6;
  for (double c = -3.0; c <= 9.0; c += 0.125)
  {
    long nearest = 0; // by search, halves to the entry farther from zero (lround)
    for (long k = 1; k < n; ++k)
      if (std::abs(c - double(k)) < std::abs(c - double(nearest)) ||
          (std::abs(c - double(k)) == std::abs(c - double(nearest)) && std::abs(double(k)) > std::abs(double(nearest))))
        nearest = k;
    EXPECT_EQ(NearestIndex(c, n), nearest) << c;
  }
  EXPECT_EQ(BinIndex(5.999, 6), 5);
  EXPECT_EQ(BinIndex(1e30, 6), 5);
}

TEST(KernelPrimitives, DiscRayOriginIsThePlanePointInIndexSpace)
{
  // physicalToIndex column-major: index = M (p - origin) with M = [[0, 2, 0], [0.5, 0, 0], [0, 0, 1]].
  const double front[3] = { 1.0, 2.0, 3.0 }, u[3] = { 1.0, 0.0, 0.0 }, w[3] = { 0.0, 0.0, 1.0 };
  const double m[9] = { 0.0, 0.5, 0.0, 2.0, 0.0, 0.0, 0.0, 0.0, 1.0 }, origin[3] = { 0.5, 0.5, 0.5 };
  double       o[3];
  DiscRayOrigin(front, u, w, m, origin, 0.25, 1.0, 2, 5, o); // a = 0.625 - 1, b = 1.375 - 1
  const double p[3] = { 1.0 - 0.375 - 0.5, 2.0 - 0.5, 3.0 + 0.375 - 0.5 };
  EXPECT_EQ(o[0], 2.0 * p[1]);
  EXPECT_EQ(o[1], 0.5 * p[0]);
  EXPECT_EQ(o[2], p[2]);
}
