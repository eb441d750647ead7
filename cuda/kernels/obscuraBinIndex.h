// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraBinIndex_h
#define obscuraBinIndex_h
/** \file
 * \brief The index in [0, n) of a coordinate: the bin of a bin coordinate (BinLayout, Logic/RayCasting, the
 * visibility kernels, the entropy-rate symbols) and the nearest voxel of a continuous index (the label lookups of
 * the exploded views, the tangent sphere of the volumetric AO). One definition each, so the CPU paths and the
 * kernels index every sample the same way. */
#include "obscuraKernelLaunch.h"

#include <cmath>

namespace obscura::kernels
{
/** floor(t) clamped to [0, n): 0 for t <= 0 and for NaN, n - 1 from n on. */
OBSCURA_HD inline int
BinIndex(double t, int n)
{
  if (!(t > 0.0))
    return 0; // also NaN
  return t >= n ? n - 1 : static_cast<int>(t);
}

/** The nearest of the n voxels along an axis to continuous index c: lround(c) (halves away from zero) clamped to
 * [0, n - 1]. */
OBSCURA_HD inline long
NearestIndex(double c, long n)
{
  const long r = lround(c);
  return r < 0 ? 0 : r > n - 1 ? n - 1 : r;
}
} // namespace obscura::kernels
#endif
