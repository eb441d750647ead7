// SPDX-License-Identifier: BSD-3-Clause
// The extreme inputs of issue 33's numerics cases, shared by the filter families' tests: denormal and near-float-max
// intensities, the spacings and the anisotropic grid, and a check that a buffer holds no NaN or infinity.
#pragma once
#include "obscuraImageTypes.h"
#include <gtest/gtest.h>
#include <cfloat>
#include <cmath>
#include <limits>
#include <vector>

namespace obscura_test
{
/** The smallest positive float (a denormal, 2^-149). */
constexpr float kDenormal = std::numeric_limits<float>::denorm_min();
/** Spacings from a micro-CT far below a voxel of 1 mm to a grid of kilometres. */
constexpr double kExtremeSpacings[] = { 1e-6, 1e-3, 1e3, 1e6 };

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
