// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraVisibilityChannelLogic_h
#define obscuraVisibilityChannelLogic_h
#include "obscuraClassification.h"
#include "obscuraCudaDevice.h"
#include "obscuraImageTypes.h"
#include "obscuraResults.h"
#include "obscuraVisibilityChannel.h"
#include <array>
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace obscura
{
/** Visibility channel (thesis ch. 3) over `directions` (a sphere, or a subset of it). */
struct VisibilityChannelSettings
{
  std::vector<glm::dvec3> directions;
  double                  raySpacing = 0.0, sampleDistance = 0.0;
  bool                    vomi = false, ambientOcclusion = false, measures = false;
  std::vector<glm::dvec3> viewpointColors; ///< one per direction: colour ambient occlusion when not empty
  /** A focus whose viewpoint measures come from the same casts (with `measures`): e.g. the segments a session
   * renders, for their own best view. */
  const LabelMapType *        focusLabels = nullptr;
  std::vector<unsigned short> focusSelection;
  DeviceChoice                device; ///< where the casts run (default the CPU; kernels: the visibility kernel)
};
struct VisibilityChannelOutputs
{
  VolumeType::Pointer    vomi, ambientOcclusion;
  RGBVolumeType::Pointer colorAmbientOcclusion;
  ViewpointMeasures      measures;      ///< filled when settings.measures
  ViewpointMeasures      focusMeasures; ///< with settings.focusLabels (VisibilityChannel::FocusMeasures)
  double                 mutualInformation = 0.0, maximumVOMI = 0.0;
};
VisibilityChannelOutputs
ComputeVisibilityChannel(const VolumeType * volume, const Classification & classification, const LabelMapType * labels,
                         const std::vector<unsigned short> & selection, const VisibilityChannelSettings & settings);

/** The focus+context opacity factor of every voxel (thesis eq. 3.9, FocusContextFactor) from the visibility
 * channel's ambient occlusion (normalised VOMI = 1 - AO); 1 outside the selected labels when a label map is given.
 * What ObscuraVisibilityChannel --focusContext writes and vtkObscuraLogic::ComputeFocusContextOpacity returns. */
VolumeType::Pointer
FocusContextOpacity(const VolumeType * volume, const VolumeType * ambientOcclusion, const LabelMapType * labels,
                    const std::vector<unsigned short> & selection, double tl, double th, double kl, double kh);

/** A colour at a direction of the viewpoint sphere; colour ambient occlusion interpolates them over the sphere. */
struct ViewpointColor
{
  glm::dvec3 direction, color;
};
/** Parses "x,y,z=r,g,b;x,y,z=r,g,b" (colours in [0, 1], non-zero directions); throws obscura::Error naming
 * `origin` on a malformed or empty list. */
std::vector<ViewpointColor>
ParseViewpointColors(const std::string & text, const std::string & origin);

/** \brief One visibility-channel run as a host asks for it (thesis ch. 3): inputs, options and output paths. Every
 * output is optional; only what the requested outputs need is computed (no colour AO asked: no colour
 * accumulators; no viewpoint table or sphere: no second pass). */
struct VisibilityChannelJob
{
  std::string volume, series, transferFunction = "MR-Brain", mask, segments;
  int         viewpoints = 42;
  int         subsetViewpoint = -1; ///< >= 0: VOMI from that viewpoint and its neighbours only (sec. 3.4.3)
  /** Colours at a few directions, interpolated over the sphere (ParseViewpointColors). The default is a warm
   * light from the patient's left (+x in LPS) and a cool one from the right, like a cool-and-warm illustration. */
  std::vector<ViewpointColor> viewpointColors{ { { 1, 0, 0 }, { 1, 0.6, 0.3 } }, { { -1, 0, 0 }, { 0.3, 0.6, 1 } } };
  double                      raySpacing = 0.0, sampleDistance = 0.0;
  std::string  vomi, ambientOcclusion, colorAmbientOcclusion, focusContext, viewpointTable, viewpointSphere;
  double       tl = 0.0, th = 1.0, kl = 1.0, kh = 1.0; ///< focus+context (eq. 3.9)
  DeviceChoice device;                                 ///< where the viewpoint casts run (`--device`)
};

/** \brief Runs the job and writes its outputs atomically (a failure removes what this run wrote). Returns the
 * scalar results: I(V;Z), the largest VOMI, seen voxels, and the best and worst viewpoint by VE (max), VMI (min)
 * and INF (max) when viewpoint measures were requested. */
NamedResults
RunVisibilityChannel(const VisibilityChannelJob & job, const StageProgress & progress = {});

} // namespace obscura
#endif
