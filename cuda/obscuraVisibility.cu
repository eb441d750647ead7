// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraKernelDevice.cuh"
#include "obscuraVisibility.h"

namespace obscura::kernels
{
void
VisibilityCast(Backend backend, const VisibilityCastParameters & parameters, const VisibilityCastArrays & arrays,
               KernelTiming * timing)
{
  RunOn(backend, "visibility", timing, [&](auto & ex) { RunVisibilityCast(ex, parameters, arrays); });
}
} // namespace obscura::kernels
