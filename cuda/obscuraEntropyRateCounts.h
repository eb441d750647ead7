// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraEntropyRateCounts_h
#define obscuraEntropyRateCounts_h
/** \file
 * \brief Plain-array entry point of the entropy-rate block counting (kernels/obscuraEntropyRateKernel.h). Named
 * ...Counts: Logic/ExplodedViews/obscuraEntropyRate.h is the estimator's header, and both are installed side by
 * side. */
#include "obscuraEntropyRateKernel.h"
#include "obscuraKernelBackend.h"

namespace obscura::kernels
{
/** The dense block histograms of `directions` bundles over `volume` (host memory): `longCounts` N^L per
 * direction, `shortCounts` N^(L-1) per direction, `samples` one per direction. Throws std::invalid_argument when
 * N^L exceeds 2^22 (the estimator keeps such block spaces on the CPU). */
void
EntropyRateCounts(Backend backend, const EntropyRateGrid & grid, const EntropyRateProbe & probe, const float * volume,
                  int directions, const EntropyRateBundle * bundles, std::uint64_t * longCounts,
                  std::uint64_t * shortCounts, std::uint64_t * samples, KernelTiming * timing = nullptr);
} // namespace obscura::kernels
#endif
