// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraSeparable.h"
#include "obscuraKernelDevice.cuh"

namespace obscura::kernels
{
void
ClampedGaussian(Backend backend, const Extent3 & extent, const float * volume, const float * const half[3],
                const int radius[3], bool subtractInput, float * output, KernelTiming * timing)
{
  RunOn(backend, "clamped-gaussian", timing, [&](auto & ex) {
    RunClampedGaussian(ex, extent, volume, half, radius, subtractInput, output);
  });
}

void
BoxMinimumMaximum(Backend backend, const Extent3 & extent, const float * volume, const int radius[3], float * minimum,
                  float * maximum, KernelTiming * timing)
{
  RunOn(backend, "box-min-max", timing, [&](auto & ex) {
    RunBoxMinimumMaximum(ex, extent, volume, radius, minimum, maximum);
  });
}

void
BoxMeanVariance(Backend backend, const Extent3 & extent, const float * volume, const int radius[3], float * mean,
                float * variance, KernelTiming * timing)
{
  RunOn(backend, "box-mean-variance", timing, [&](auto & ex) {
    RunBoxMeanVariance(ex, extent, volume, radius, mean, variance);
  });
}
} // namespace obscura::kernels
