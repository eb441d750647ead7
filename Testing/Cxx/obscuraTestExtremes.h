// SPDX-License-Identifier: BSD-3-Clause
// A phantom for the extreme-number tests of the renderer, the visibility casters and the design: its values are
// short binary fractions, so a power-of-two scale (to denormals, to 1e30, to float's maximum) changes no mantissa
// bit, and every engine that classifies in double must give the unscaled result exactly.
#pragma once
#include "obscuraTestVolumes.h"
#include <algorithm>
#include <cmath>

namespace obscura_test
{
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
