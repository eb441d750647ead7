// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraSeparable_h
#define obscuraSeparable_h
/** \file
 * \brief Plain-array entry points of the separable kernels (kernels/obscuraSeparableKernel.h): volumes are
 * host memory, float, in buffer order (x fastest); radii are per axis in voxels. */
#include "obscuraKernelBackend.h"
#include "obscuraSeparableKernel.h"

namespace obscura::kernels
{
/** `output` = the clamped Gaussian of `volume` with the half kernels `half[a]` (radius[a] + 1 taps each,
 * obscura::separable::GaussianHalfKernel), minus `volume` when `subtractInput` (the spatial importance, eq. 7.1). */
void
ClampedGaussian(Backend backend, const Extent3 & extent, const float * volume, const float * const half[3],
                const int radius[3], bool subtractInput, float * output, KernelTiming * timing = nullptr);

/** `minimum` and `maximum` = the box minimum and maximum over the (2R+1)^3 box truncated to the volume. */
void
BoxMinimumMaximum(Backend backend, const Extent3 & extent, const float * volume, const int radius[3], float * minimum,
                  float * maximum, KernelTiming * timing = nullptr);

/** `mean` and, when not null, `variance` = the box mean and population variance over the (2R+1)^3 box. */
void
BoxMeanVariance(Backend backend, const Extent3 & extent, const float * volume, const int radius[3], float * mean,
                float * variance, KernelTiming * timing = nullptr);
} // namespace obscura::kernels
#endif
