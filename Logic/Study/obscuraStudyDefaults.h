// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraStudyDefaults_h
#define obscuraStudyDefaults_h
#include "obscuraBackground.h"
#include "obscuraFraming.h"
#include "obscuraImageTypes.h"
#include "obscuraTransferFunction.h"
#include <string>

namespace obscura
{
/** \brief A study's defaults, chosen from its data: the transfer function and the radii of the thesis' filters
 * (M. Ruiz 2011), each with one sentence a report can print (the evidence that chose it, and its override).
 *
 * Transfer function (ChooseStudyDefaults() steps 1-3):
 *  1. The family: DICOM Modality "CT" or "MR"; otherwise CT when the intensities are Hounsfield-like (at least
 *     kAirShare of the voxels at or below kAirHU, which MR magnitudes never reach, and some voxel above 0).
 *  2. Angiography, over the tissue (the object's voxels outside the background's range; all voxels without one):
 *     CT when at least kContrastShare of it lies in [kContrastLowHU, kContrastHighHU] and there is no more bone
 *     (>= kBoneHU) than contrast (a CTA whose skull dominates stays CT-Bone, which shows the vessels as well); MR
 *     when the bright tail R = (q99 - base) / (q50 - base) >= kAngioTailRatio, base the background's highest
 *     intensity (the volume's lowest without a background).
 *  3. The preset (absolute in intensity, Resources/README.md; nothing downstream rescales it): CT-Angio or CT-Bone
 *     kept in HU (calibrated: rescaling would move bone onto tissue); MRA-Vessels or MR-Brain, drawn on 8-bit data,
 *     every node x mapped to base + presetScale * x, presetScale = (q - base) / qRef with q the tissue's q99 and
 *     qRef kVesselReference (vessels) or q95 and kBrainReference (brain): invariant under any positive scale of the
 *     intensities. Where the preset leaves every voxel transparent, or the tissue has no spread, a grey unshaded
 *     ramp 0..kRampOpacity over the tissue's [q05, q95] (falling when the background is brighter than the tissue;
 *     [value - 1, value] for a constant volume), with preset empty.
 *
 * Radii (step 4): the thesis' voxel settings on volumes about 256 voxels across (ch. 6 AO radius 10, ch. 7 Gaussian
 * radius 10, the session's obscurance d_max 32) as fractions of objectSizeMm, the largest side of the object's voxel
 * box (index extent times spacing: independent of the orientation, not shrunk by a thin slab), in voxels of the
 * smallest spacing, rounded, at least kMinimumRadiusVoxels. Measured values: README, "Your own study".
 * \sa ChooseStudyDefaults, DetectBackground, TransferFunction::Preset */
struct StudyDefaults
{
  std::string      preset;                     ///< a built-in preset (TransferFunction::PresetNames()); empty: the ramp
  std::string      presetReason;               ///< one sentence: the evidence, the mapping, the override
  TransferFunction transferFunction;           ///< what to render with: the preset mapped onto the volume (or the ramp)
  double           presetScale = 1.0;          ///< volume units per preset unit (MR presets); 1 for CT presets
  double           presetOffset = 0.0;         ///< the volume intensity the preset's 0 maps to (MR presets)
  bool             computedTomography = false; ///< the CT family (by modality or Hounsfield-like intensities)
  bool             angiography = false;
  double           angiographyEvidence = 0.0; ///< CT: the contrast share of the tissue; MR: the tail ratio R

  PhysicalBox  objectBox;                  ///< the object's physical box (MaskBounds of Background::object)
  double       objectSizeMm = 0.0;         ///< the largest side of the object's voxel box, mm
  double       volumetricAORadiusMm = 0.0; ///< kAORadiusFraction * objectSizeMm
  unsigned int volumetricAORadius = 0;     ///< voxels of the smallest spacing
  double       obscuranceDmaxMm = 0.0;     ///< kObscuranceFraction * objectSizeMm
  double       obscuranceDmax = 0.0;       ///< voxels of the smallest spacing (ObscuranceSettings::dmax's unit)
  double       spatialImportanceRadiusMm = 0.0;
  unsigned int spatialImportanceRadius = 0;
  std::string  sizeReason; ///< one sentence: the mm figures and the voxel radii they became
};

constexpr double       kAirHU = -500.0;
constexpr double       kAirShare = 0.05;
constexpr double       kContrastLowHU = 150.0, kContrastHighHU = 500.0, kBoneHU = 700.0;
constexpr double       kContrastShare = 0.01;
constexpr double       kAngioTailRatio = 3.5;    ///< between the brain MRs' tail ratios and the angiograms' (README)
constexpr double       kBrainReference = 116.0;  ///< tissue q95 of MR-Brain's brain (its white matter, 95..120)
constexpr double       kVesselReference = 254.0; ///< tissue q99 of MRA-Vessels' angiogram (its top node, 255)
constexpr double       kAORadiusFraction = 10.0 / 256.0;
constexpr double       kSpatialImportanceFraction = 10.0 / 256.0;
constexpr double       kObscuranceFraction = 32.0 / 256.0;
constexpr unsigned int kMinimumRadiusVoxels = 2;
constexpr double       kRampOpacity = 0.5; ///< the fallback ramp's highest opacity (per mm)

/** \brief The defaults of a study (see StudyDefaults for the rules): `modality` is DICOM's Modality (0008,0060)
 * when known ("CT", "MR"; case and spaces ignored), empty otherwise; `background` is DetectBackground()'s (or the
 * user's BackgroundFromRange()) for this volume. Deterministic, single-threaded (sorts of copies), never NaN.
 * Throws obscura::Error naming "ChooseStudyDefaults" for a null or empty volume, non-finite voxels, or a background
 * whose object map is not the voxel count. */
StudyDefaults
ChooseStudyDefaults(const VolumeType * volume, const std::string & modality, const Background & background);
} // namespace obscura
#endif
