// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraVisibility_h
#define obscuraVisibility_h
/** \file
 * \brief Plain-array entry point of the visibility ray caster kernel (kernels/obscuraVisibilityKernel.h). */
#include "obscuraKernelBackend.h"
#include "obscuraVisibilityKernel.h"

namespace obscura::kernels
{
/** One viewpoint's cast: per ray energy, transparency and samples, and (where their arrays are given) vis(z|v)
 * per voxel and vis(b|v) per bin, all in host memory. */
void
VisibilityCast(Backend backend, const VisibilityCastParameters & parameters, const VisibilityCastArrays & arrays,
               KernelTiming * timing = nullptr);
} // namespace obscura::kernels
#endif
