// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraKernelDevice.cuh"
#include "obscuraObscurance.h"

namespace obscura::kernels
{
void
Obscurance(Backend backend, const ObscuranceGrid & grid, const ObscuranceParameters & p, const float * volume,
           float * obscurance, float * color, KernelTiming * timing)
{
  if (!ObscuranceFitsStack(grid, p))
    throw KernelLimit("obscurance: d_max exceeds the sweep's stack of " + std::to_string(kObscuranceStack) +
                      " line steps");
  RunOn(backend, "obscurance", timing, [&](auto & ex) { RunObscurance(ex, grid, p, volume, obscurance, color); });
}

void
ObscuranceSaliency(Backend backend, const Extent3 & extent, const int radius[3], const SaliencyPair * pairs,
                   int pairCount, const float * obscurance, float * magnitude, KernelTiming * timing)
{
  RunOn(backend, "obscurance saliency", timing, [&](auto & ex) {
    RunObscuranceSaliency(ex, extent, radius, pairs, pairCount, obscurance, magnitude);
  });
}
} // namespace obscura::kernels
