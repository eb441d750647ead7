// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraGradient_h
#define obscuraGradient_h
/** \file
 * \brief Plain-array entry point of the gradient kernel (kernels/obscuraGradientKernel.h). */
#include "obscuraGradientKernel.h"
#include "obscuraKernelBackend.h"

namespace obscura::kernels
{
/** `gradient` (3 floats per voxel, host memory) = the central-difference gradient of `volume` (host memory). */
void
CentralDifferenceGradient(Backend backend, const GradientGrid & grid, const float * volume, float * gradient,
                          KernelTiming * timing = nullptr);
} // namespace obscura::kernels
#endif
