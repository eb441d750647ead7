// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraBinVisibility.h"
#include "obscuraKernelDevice.cuh"

namespace obscura::kernels
{
void
BinVisibilityCast(Backend backend, const BinCastParameters & parameters, const BinCastArrays & arrays,
                  KernelTiming * timing)
{
  RunOn(backend, "bin visibility", timing, [&](auto & ex) { RunBinCast(ex, parameters, arrays); });
}
} // namespace obscura::kernels
