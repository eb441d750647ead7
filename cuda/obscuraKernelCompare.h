// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraKernelCompare_h
#define obscuraKernelCompare_h
/** \file
 * \brief How a kernel's output is compared with the CPU path's: the largest absolute difference, NaN-aware. What
 * the kernel check (cuda/check) and the self-check (obscuraKernelSelfCheck.h) judge against their bounds. */
#include <cstddef>

namespace obscura::kernels
{
/** Max |a - b| over the arrays (NaN against non-NaN counts as infinite; two NaNs agree). */
double
MaxAbsDifference(const float * a, const float * b, std::size_t count);
double
MaxAbsDifference(const double * a, const double * b, std::size_t count);
} // namespace obscura::kernels
#endif
