// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraBinIndex_h
#define obscuraBinIndex_h
/** \file
 * \brief The bin of a bin coordinate, for BinLayout (Logic/RayCasting) and the visibility kernels alike (one
 * definition, so the CPU casters and the kernels bin every sample the same way). */
#include "obscuraKernelLaunch.h"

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
} // namespace obscura::kernels
#endif
