// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraSpatialImportanceLogic_h
#define obscuraSpatialImportanceLogic_h
#include "obscuraCudaDevice.h"
#include "obscuraImageTypes.h"
#include "obscuraResults.h"
#include <array>
#include <string>
#include <vector>

namespace obscura
{
/** The in-memory computation of this chapter, shared by the command-line modules (which add file reading and
 * writing), the scenes and sessions, and the VTK-facing host logic (which adds conversions). It computes only the
 * outputs its settings ask for. */
/** Spatial importance ΔD = G*V - V (thesis ch. 7). */
struct SpatialImportanceOutputs
{
  VolumeType::Pointer delta;
  NamedResults        results; ///< radiusVoxels, minimum, maximum
};
/** The map for a radius in voxels (or in mm when radiusMm > 0), on \p device (default the CPU threads). */
SpatialImportanceOutputs
ComputeSpatialImportance(const VolumeType * volume, unsigned int radius, double radiusMm = 0.0,
                         const DeviceChoice & device = {});
} // namespace obscura
#endif
