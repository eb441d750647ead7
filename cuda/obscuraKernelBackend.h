// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraKernelBackend_h
#define obscuraKernelBackend_h
/** \file
 * \brief The plain-array entry points' common vocabulary: which launch runs a kernel, and what it measured. */
#include "obscuraKernelLimit.h" // KernelLimit, what an entry point throws for an input past its limits
#include <stdexcept>
#include <string>

namespace obscura::kernels
{
/** Which executor runs a kernel: the CPU-emulated launch (always built) or the CUDA device (nvcc builds). */
enum class Backend
{
  Emulated,
  Device
};

/** What one entry-point call measured: the kernels' time (CUDA events on the device, wall time emulated),
 * transfers excluded. */
struct KernelTiming
{
  double kernelMs = 0.0;
};

/** Thrown by an entry point asked for the device in a build without nvcc. */
struct NoCudaBuild : std::runtime_error
{
  explicit NoCudaBuild(const std::string & kernel)
    : std::runtime_error(kernel + ": this build has no CUDA (nvcc was not found at configure time)")
  {}
};

} // namespace obscura::kernels
#endif
