// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraGradient.h"
#include "obscuraKernelDevice.cuh"

namespace obscura::kernels
{
void
CentralDifferenceGradient(Backend backend, const GradientGrid & grid, const float * volume, float * gradient,
                          KernelTiming * timing)
{
  RunOn(backend, "gradient", timing, [&](auto & ex) { RunCentralDifferenceGradient(ex, grid, volume, gradient); });
}
} // namespace obscura::kernels
