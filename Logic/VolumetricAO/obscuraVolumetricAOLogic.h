#ifndef obscuraVolumetricAOLogic_h
#define obscuraVolumetricAOLogic_h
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
/** Volumetric ambient occlusion (thesis ch. 6). method: cdf | gaussian | chebyshev | exact. */
struct VolumetricAOSettings
{
  std::string method = "cdf";
  unsigned int radius = 10;
  double radiusMm = 0.0;
  bool approximateErf = true, tieCorrection = true;
  bool variance = false;  ///< the box variance, or the eq. 6.13 factor when sigmaMax2 > 0
  double sigmaMax2 = 0.0;
  bool aoGradient = false; ///< |grad AO| in [0, 1] (sec. 6.4.2)
};
struct VolumetricAOOutputs
{
  VolumeType::Pointer ambientOcclusion, variance, aoGradient;
  NamedResults results; ///< radiusVoxels, meanOcclusion, tieValue
};
VolumetricAOOutputs ComputeVolumetricAO(const VolumeType * volume, const VolumetricAOSettings & settings,
                                        const StageProgress & progress = {});

} // namespace obscura
#endif
