// SPDX-License-Identifier: BSD-3-Clause
// The extreme inputs of issue 33's numerics cases, shared by the tests: denormal and near-float-max intensities, the
// spacings and the anisotropic grid, a check that a buffer holds no NaN or infinity (the filters' tests), and a
// phantom of short binary fractions, so that a power-of-two scale (to denormals, to 1e30, to float's maximum)
// changes no mantissa bit and every engine that classifies in double must give the unscaled result exactly (the
// renderer's, the visibility casters' and the design's tests).
#pragma once
#include "obscuraImageTypes.h"
#include "obscuraTestVolumes.h"
#include <gtest/gtest.h>
#include <algorithm>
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

/** Largest magnitude of ShellValue: 1.96875 * scale (3.35e38 at scale 2^127). */
constexpr double kShellTop = 1.96875;

/** Level 0 (outside) .. 3 (core) mapped to scale * (level - 1.5) * 1.3125. */
inline float
ShellValue(int level, double scale)
{
  return float(scale * (level - 1.5) * 1.3125);
}

/** Nested shells of levels 0 .. 3 (radii 2, 3.5, 5 voxels) in an n^3 cube of the given spacing. */
inline obscura::VolumeType::Pointer
ScaledShells(double scale, double spacing = 1.0, int n = 12)
{
  return MakeVolume(n, n, n, spacing, [=](int x, int y, int z) {
    const double c = 0.5 * (n - 1), r = std::sqrt((x - c) * (x - c) + (y - c) * (y - c) + (z - c) * (z - c));
    return ShellValue(r < 2 ? 3 : r < 3.5 ? 2 : r < 5 ? 1 : 0, scale);
  });
}

/** A ramp over the shells' range, level 0 transparent, opacities per `unitDistance` mm. */
inline obscura::Classification
ScaledShellClassification(double scale, double unitDistance = 1.0)
{
  obscura::Classification c = MakeClassification(
    -kShellTop * scale,
    kShellTop * scale,
    64,
    [=](double s) { return float(0.3 * std::max(0.0, s / scale / 1.3125 + 1.5)); },
    1.f,
    0.5f,
    0.25f);
  c.unitDistance = unitDistance;
  return c;
}
} // namespace obscura_test
