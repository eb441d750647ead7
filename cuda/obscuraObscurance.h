// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraObscurance_h
#define obscuraObscurance_h
/** \file
 * \brief Plain-array entry point of the obscurance sweep (kernels/obscuraObscuranceKernel.h). */
#include "obscuraKernelBackend.h"
#include "obscuraObscuranceKernel.h"
#include "obscuraObscuranceSaliencyKernel.h"

namespace obscura::kernels
{
/** `obscurance` (1 float per voxel) and, with p.color, `color` (3 floats per voxel) of `volume`, all host memory:
 * itk::VolumetricObscuranceImageFilter's outputs. Needs ObscuranceFitsStack(grid, p). */
void
Obscurance(Backend backend, const ObscuranceGrid & grid, const ObscuranceParameters & p, const float * volume,
           float * obscurance, float * color, KernelTiming * timing = nullptr);
/** `magnitude` = the raw obscurance gradient |grad O| (eq. 5.4) of `obscurance` over the regression box's pairs
 * (host memory): itk::ObscuranceSaliencyImageFilter's per-voxel pass, before its scaling by the maximum. */
void
ObscuranceSaliency(Backend backend, const Extent3 & extent, const int radius[3], const SaliencyPair * pairs,
                   int pairCount, const float * obscurance, float * magnitude, KernelTiming * timing = nullptr);
} // namespace obscura::kernels
#endif
