// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraBinVisibility_h
#define obscuraBinVisibility_h
/** \file
 * \brief Plain-array entry point of the transfer-function optimiser's bin visibility kernel
 * (kernels/obscuraBinVisibilityKernel.h). */
#include "obscuraBinVisibilityKernel.h"
#include "obscuraKernelBackend.h"

namespace obscura::kernels
{
/** One viewpoint's cast: per bin coverage e_b (and occlusion O_b with weights), per ray absorbed energy, whether
 * it met a sample, and its samples, all in host memory. */
void
BinVisibilityCast(Backend backend, const BinCastParameters & parameters, const BinCastArrays & arrays,
                  KernelTiming * timing = nullptr);
} // namespace obscura::kernels
#endif
