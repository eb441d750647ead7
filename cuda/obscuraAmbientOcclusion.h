// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraAmbientOcclusion_h
#define obscuraAmbientOcclusion_h
/** \file
 * \brief Plain-array entry point of the volumetric-AO kernels (kernels/obscuraAmbientOcclusionKernel.h). */
#include "obscuraAmbientOcclusionKernel.h"
#include "obscuraKernelBackend.h"

namespace obscura::kernels
{
/** `occlusion` (host memory) = VAO of `volume` (host memory, float, buffer order) by the method of `parameters`,
 * as itk::VolumetricAmbientOcclusionImageFilter computes it. Returns the tie value used (NaN: none). */
double
VolumetricAmbientOcclusion(Backend backend, const Extent3 & extent, const float * volume,
                           const AmbientOcclusionParameters & parameters, float * occlusion,
                           KernelTiming * timing = nullptr);
} // namespace obscura::kernels
#endif
