// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraEntropyRateCounts.h"
#include "obscuraKernelDevice.cuh"

namespace obscura::kernels
{
void
EntropyRateCounts(Backend backend, const EntropyRateGrid & grid, const EntropyRateProbe & probe, const float * volume,
                  int directions, const EntropyRateBundle * bundles, std::uint64_t * longCounts,
                  std::uint64_t * shortCounts, std::uint64_t * samples, KernelTiming * timing)
{
  if (probe.bins < 1 || probe.blockLength < 1 || probe.blockLength > 64)
    throw std::invalid_argument("entropy rate: bins >= 1 and a block length in [1, 64] are needed");
  std::uint64_t longSpace = 1;
  for (int i = 0; i < probe.blockLength; ++i)
  {
    longSpace *= std::uint64_t(probe.bins);
    if (longSpace > (std::uint64_t(1) << 22))
      throw std::invalid_argument("entropy rate: the kernel counts dense histograms of at most 2^22 blocks");
  }
  RunOn(backend, "entropy rate", timing, [&](auto & ex) {
    RunEntropyRateCounts(ex, grid, probe, volume, directions, bundles, longCounts, shortCounts, samples);
  });
}
} // namespace obscura::kernels
