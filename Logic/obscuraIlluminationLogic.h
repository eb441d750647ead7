#ifndef obscuraIlluminationLogic_h
#define obscuraIlluminationLogic_h
#include "obscuraClassification.h"
#include "obscuraImageTypes.h"
#include "obscuraViewpointSaliency.h"
#include "obscuraVisibilityChannel.h"
#include <array>
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace obscura
{
/** Scalar results of a computation, name = value, in the order they were computed. */
using NamedResults = std::vector<std::pair<std::string, std::string>>;
/** Progress of one computation: stage name and fraction in [0, 1] within the stage. */
using StageProgress = std::function<void(const std::string & stage, double fraction)>;

/** \brief The in-memory computations of the illumination chapters, shared by the command-line modules (which add
 * file reading and writing) and by the VTK-facing host logic (which adds conversions). Each computes only the
 * outputs its settings ask for. */

/** Visibility channel (thesis ch. 3) over `directions` (a sphere, or a subset of it). */
struct VisibilityChannelSettings
{
  std::vector<glm::dvec3> directions;
  double raySpacing = 0.0, sampleDistance = 0.0;
  bool vomi = false, ambientOcclusion = false, measures = false;
  std::vector<glm::dvec3> viewpointColors; ///< one per direction: colour ambient occlusion when not empty
};
struct VisibilityChannelOutputs
{
  VolumeType::Pointer vomi, ambientOcclusion;
  RGBVolumeType::Pointer colorAmbientOcclusion;
  ViewpointMeasures measures; ///< filled when settings.measures
  double mutualInformation = 0.0, maximumVOMI = 0.0;
};
VisibilityChannelOutputs ComputeVisibilityChannel(const VolumeType * volume, const Classification & classification,
                                                  const LabelMapType * labels, const std::vector<unsigned short> & selection,
                                                  const VisibilityChannelSettings & settings);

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

/** Spatial importance ΔD = G*V - V (thesis ch. 7). */
struct SpatialImportanceOutputs
{
  VolumeType::Pointer delta;
  NamedResults results; ///< radiusVoxels, minimum, maximum
};
SpatialImportanceOutputs ComputeSpatialImportance(const VolumeType * volume, unsigned int radius, double radiusMm = 0.0);
} // namespace obscura
#endif
