// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraKernelSelfCheck_h
#define obscuraKernelSelfCheck_h
/** \file
 * \brief The kernels prove themselves before a run trusts a device (issue 30): each kernel family on a small
 * phantom through the device's launch, against the same kernels run serially on host memory (the CPU path's
 * rules: the output buffers are the caller's own, nothing poisoned). Plain C++, no ITK.
 *
 * Bounds, per family (what the device may differ by; the emulated launch must be bit-identical everywhere):
 * gradient, clamped Gaussian, box minimum and maximum, box mean and variance, obscurance sweep, obscurance
 * saliency, visibility cast, bin visibility cast and entropy-rate counting: 0 (the same operations in the same
 * order, nvcc builds with --fmad=false; the casts' sums are fixed point and the counts integers, exact in any
 * order); volumetric AO (CDF) and the render: 2^-23 on the device (CUDA's erf, and the opacity modulation's expm1
 * and log1p, may move a float result in [0, 1] by one rounding). The phantom holds 3,840 voxels; the check takes
 * about 50 ms emulated on two cores (the first CUDA launch's module load aside). */
#include "obscuraKernelBackend.h"

#include <string>

namespace obscura::kernels
{
struct SelfCheckResult
{
  bool        pass = true;
  std::string failure;      ///< one line: the first family out of its bound, and by how much
  int         families = 0; ///< families checked
  double      milliseconds = 0.0;
};

/** Runs the check on `backend`. Under the emulated launch the injected faults (EmulatedDeviceFaults) are held
 * aside while it runs, except `check=N`, which corrupts the N-th family's result so that a test can see the check
 * fail; the emulated device's counters are left as they were. */
SelfCheckResult
KernelSelfCheck(Backend backend);
} // namespace obscura::kernels
#endif
