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
/** \brief A study's defaults, chosen from its data: the transfer function and the radii of the thesis' filters,
 * each with one sentence a report can print (which evidence chose it, and how to override it).
 *
 * Transfer function (ChooseStudyDefaults() steps 1-3):
 *  1. The family from the modality: DICOM Modality "CT" is CT, "MR" is MR. Otherwise (no modality, or another
 *     one) the intensities decide: Hounsfield-like when at least kAirShare of the voxels lie at or below
 *     kAirHU (air or padding, which MR magnitudes never reach) and some voxel is above 0 (water); else MR.
 *  2. The tissue: the object's voxels (Background::object) outside the background's intensity range, all voxels
 *     when there is none. Angiography, within the family:
 *     - CT (absolute HU): contrast-filled vessels lie in [kContrastLowHU, kContrastHighHU], cortical bone at and
 *       above kBoneHU. Angiography when at least kContrastShare of the tissue is contrast and there is no more
 *       bone than contrast (a head CTA whose skull dominates stays CT-Bone, which shows the skull and the brighter
 *       vessels alike). CT_AVM (HU clipped to 0..563): 34.5% contrast, no bone -> CT-Angio.
 *     - MR (arbitrary units): a bright sparse tail, R = (q99 - base) / (q50 - base) >= kAngioTailRatio over the
 *       tissue, base the background's highest intensity (the volume's lowest without a background): vessels far
 *       brighter than the bulk of the tissue. R measured: ch2bet 1.29, ch2better 1.28, MR_Gd 1.61, ITK's
 *       KmeansTest_T1UCharRaw 2.62, BrainProtonDensity3Slices 1.44; chris_MRA 4.54, CT_AVM (as if MR) 5.63.
 *  3. The preset: CT-Angio or CT-Bone for CT, MRA-Vessels or MR-Brain for MR. Presets are absolute in intensity
 *     (Resources/README.md), and nothing downstream rescales them (ClassifyVolume samples the preset over the
 *     volume's own range), so:
 *     - CT presets are in HU and kept as they are (HU are calibrated; rescaling would move bone onto tissue).
 *     - MR presets were drawn on 8-bit data (MR-Brain on ch2, MRA-Vessels on chris_MRA) and MR units are
 *       arbitrary: every node x becomes base + presetScale * x, presetScale = (q - base) / qRef with q the tissue's
 *       q95 (MR-Brain, qRef kBrainReference, ch2bet's) or q99 (MRA-Vessels, qRef kVesselReference, chris_MRA's).
 *       On ch2bet the scale is 1; on MR_Gd (0..1653) 5.1, where the unscaled preset would show only the 50..140
 *       partial-volume rim. The rule is invariant under any positive scale of the intensities.
 *     - When the chosen preset leaves every voxel transparent (a soft-tissue CT crop such as pydicom's CT5N, -888..
 *       85 HU, below CT-Bone's and CT-Angio's 100-120 HU thresholds), or the tissue has no spread to scale by (a
 *       constant volume), transferFunction is a grey opacity ramp from 0 to kRampOpacity over the tissue's
 *       [q05, q95] (falling instead of rising when the background is brighter than the tissue, as CT5N's is:
 *       DetectBackground takes its -162..85 HU border as background; [value - 1, value] for a constant volume,
 *       which then shows as a solid box), unshaded, the usual first look at unknown data, with preset empty and
 *       the reason saying so.
 *
 * Radii (step 4): the thesis' settings are in voxels on volumes of about 256 voxels across (ch. 6: AO radius 10;
 * ch. 7: Gaussian radius 10; the session's obscurance d_max 32), i.e. fractions of the object's size:
 * kAORadiusFraction = kSpatialImportanceFraction = 10 / 256 and kObscuranceFraction = 32 / 256. objectSizeMm is
 * the largest side of the object's voxel box along the volume's own axes (index extent times spacing): the extent a
 * view of the object spans, independent of the volume's orientation (an oblique acquisition of the same head gives
 * the same size) and not shrunk by a thin slab as the smallest side would be. Voxel radii are the mm radii in voxels
 * of the smallest spacing (what d_max is measured in; the AO and spatial-importance filters also take the mm radius
 * per axis), rounded, at least kMinimumRadiusVoxels: ch2bet (1 mm) and ch2better (0.5 mm) have the same object
 * box, so the same mm radii. */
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
constexpr double       kAngioTailRatio = 3.5;    ///< between the brains' <= 2.62 and the angiograms' >= 4.5
constexpr double       kBrainReference = 116.0;  ///< ch2bet's tissue q95 (MR-Brain's white matter, 95..120)
constexpr double       kVesselReference = 254.0; ///< chris_MRA's tissue q99 (MRA-Vessels' top node, 255)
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
