// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraKernelLimit_h
#define obscuraKernelLimit_h
/** \file
 * \brief What a kernel runner throws when an input exceeds the kernel's own limits. */
#include <stdexcept>

namespace obscura::kernels
{
/** Thrown where an input exceeds a kernel's limits (the obscurance sweep's stack, the bin cast's tape): not a
 * device fault, a case the CPU path (which has no such limit) takes over under `--device auto`. */
struct KernelLimit : std::runtime_error
{
  using std::runtime_error::runtime_error;
};
} // namespace obscura::kernels
#endif
