// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraAmbientOcclusion.h"
#include "obscuraKernelDevice.cuh"

namespace obscura::kernels
{
double
VolumetricAmbientOcclusion(Backend backend, const Extent3 & extent, const float * volume,
                           const AmbientOcclusionParameters & parameters, float * occlusion, KernelTiming * timing)
{
  double tieUsed = NAN;
  RunOn(backend, "volumetric-ao", timing, [&](auto & ex) {
    tieUsed = RunVolumetricAmbientOcclusion(ex, extent, volume, parameters, occlusion);
  });
  return tieUsed;
}
} // namespace obscura::kernels
