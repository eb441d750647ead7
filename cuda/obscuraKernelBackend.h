// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraKernelBackend_h
#define obscuraKernelBackend_h
/** \file
 * \brief The plain-array entry points' common vocabulary: which launch runs a kernel (and with which device
 * context), what it measured, and what it planned. */
#include "obscuraDeviceMemory.h"
#include "obscuraKernelLimit.h" // KernelLimit, what an entry point throws for an input past its limits

#include <stdexcept>
#include <string>

namespace obscura::kernels
{
class DeviceContext;

/** \brief Which executor runs a kernel: the CPU-emulated launch (always built), the CUDA device (nvcc builds), or
 * the emulated device's plan alone (what an emulated run would allocate, within the emulated memory, nothing run).
 * `context`, when set, is the scene's or session's device context (obscuraDeviceContext.h): the inputs it keeps
 * stay on the device between the calls. */
struct Backend
{
  enum Kind
  {
    Emulated,
    Device,
    EmulatedPlan
  };
  Kind            kind = Emulated;
  DeviceContext * context = nullptr;

  constexpr Backend(Kind k = Emulated, DeviceContext * c = nullptr)
    : kind(k)
    , context(c)
  {}
  friend constexpr bool
  operator==(const Backend & b, Kind k)
  {
    return b.kind == k;
  }
  friend constexpr bool
  operator!=(const Backend & b, Kind k)
  {
    return b.kind != k;
  }
};

/** What one entry-point call measured: the kernels' time (CUDA events on the device, wall time emulated),
 * transfers excluded, and its device memory plan. */
struct KernelTiming
{
  double           kernelMs = 0.0;
  DeviceMemoryPlan plan;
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
