#ifndef obscuraObscuranceLogic_h
#define obscuraObscuranceLogic_h
#include "obscuraClassification.h"
#include "obscuraImageTypes.h"
#include "obscuraResults.h"
#include "obscuraViewpointSaliency.h"
#include <array>
#include <string>
#include <vector>

namespace obscura
{
/** The in-memory computation of this chapter, shared by the command-line modules (which add file reading and
 * writing), the scenes and sessions, and the VTK-facing host logic (which adds conversions). It computes only the
 * outputs its settings ask for. */
/** Obscurances (thesis ch. 5). rho: sqrt | linear | exponential | all-or-nothing; density: intensity | opacity. */
struct ObscuranceSettings
{
  int directions = 162;
  double dmax = 64.0;
  std::string rho = "sqrt", density = "intensity";
  bool colorBleeding = false;
  std::array<double, 3> ambientColor{ 1.0, 1.0, 1.0 };
  bool saliency = false;          ///< S(z) = |grad O| in [0, 1]
  int saliencyViewpoints = 0;     ///< > 0: viewpoint saliency S(v) over a sphere of that size (needs the saliency)
};
struct ObscuranceOutputs
{
  VolumeType::Pointer obscurance, saliency;
  RGBVolumeType::Pointer colorBleeding;
  ViewpointSaliency viewpointSaliency; ///< filled when saliencyViewpoints > 0
  NamedResults results;                ///< obscuranceMinimum, obscuranceMean, directions, maximumObscuranceGradient, ...
};
ObscuranceOutputs ComputeObscurances(const VolumeType * volume, const Classification & classification,
                                     const ObscuranceSettings & settings, const StageProgress & progress = {});

} // namespace obscura
#endif
