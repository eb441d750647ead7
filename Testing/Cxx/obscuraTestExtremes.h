// SPDX-License-Identifier: BSD-3-Clause
// The extreme inputs of issue 33's numerics cases, shared by the filter families' tests: denormal and near-float-max
// intensities, the spacings and the anisotropic grid, and a check that a buffer holds no NaN or infinity.
#pragma once
#include "obscuraImageTypes.h"
#include "obscuraTestVolumes.h"
#include <gtest/gtest.h>
#include <cfloat>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace obscura_test
{
/** The smallest positive float (a denormal, 2^-149). */
constexpr float kDenormal = std::numeric_limits<float>::denorm_min();
/** Spacings from a micro-CT far below a voxel of 1 mm to a grid of kilometres. */
constexpr double kExtremeSpacings[] = { 1e-6, 1e-3, 1e3, 1e6 };

/** Random whole levels in [0, levels) times \p scale (a power of two: the volume a filter's scale invariance is
 * checked on), from \p seed. */
inline obscura::VolumeType::Pointer
ScaledLevels(int nx, int ny, int nz, int levels, unsigned seed, double scale)
{
  std::mt19937                       rng(seed);
  std::uniform_int_distribution<int> u(0, levels - 1);
  return MakeVolume(nx, ny, nz, 1.0, [&](int, int, int) { return float(u(rng) * scale); });
}
/** The two values +high and -high in a fixed pattern (3 voxels of 7 high). */
inline obscura::VolumeType::Pointer
TwoValued(int nx, int ny, int nz, float high)
{
  return MakeVolume(
    nx, ny, nz, 1.0, [high](int x, int y, int z) { return (x * 5 + y * 3 + z) % 7 < 3 ? high : -high; });
}

/** Sets a volume's spacing per axis (MakeVolume gives an isotropic one). */
inline void
SetSpacing(obscura::VolumeType * v, double sx, double sy, double sz)
{
  obscura::VolumeType::SpacingType s;
  s[0] = sx;
  s[1] = sy;
  s[2] = sz;
  v->SetSpacing(s);
}

/** Success when every value of the buffer is finite, else the first that is not. */
template <class T>
::testing::AssertionResult
AllFinite(const T * values, std::size_t n)
{
  for (std::size_t i = 0; i < n; ++i)
    if (!std::isfinite(static_cast<double>(values[i])))
      return ::testing::AssertionFailure() << "value " << i << " is " << values[i];
  return ::testing::AssertionSuccess();
}
inline ::testing::AssertionResult
AllFinite(const obscura::VolumeType * v)
{
  return AllFinite(v->GetBufferPointer(), v->GetLargestPossibleRegion().GetNumberOfPixels());
}
} // namespace obscura_test
