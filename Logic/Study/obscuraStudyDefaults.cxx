// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraStudyDefaults.h"
#include "obscuraError.h"
#include "obscuraRayGeometry.h"
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstddef>
#include <iomanip>
#include <sstream>
#include <vector>

namespace obscura
{
namespace
{
/** Three significant digits: what a report sentence needs. */
std::string
Short(double v)
{
  std::ostringstream s;
  s << std::setprecision(3) << v;
  return s.str();
}

/** The nearest-rank quantile f of `values` (reordered in place), 0 when empty. */
double
Quantile(std::vector<float> & values, double f)
{
  if (values.empty())
    return 0.0;
  const std::size_t k = std::min(values.size() - 1, static_cast<std::size_t>(f * double(values.size())));
  std::nth_element(values.begin(), values.begin() + std::ptrdiff_t(k), values.end());
  return values[k];
}

std::string
Normalised(const std::string & modality)
{
  std::string m;
  for (char c : modality)
    if (!std::isspace(static_cast<unsigned char>(c)))
      m += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return m;
}

/** The preset with every intensity node x moved to offset + scale * x (gradient nodes, in intensity per mm, times
 * scale), so that it means on this volume what it meant on the data it was drawn on. */
TransferFunction
MapPreset(const TransferFunction & preset, double scale, double offset)
{
  TransferFunction tf = preset;
  auto             opacity = preset.GetScalarOpacityPoints();
  for (auto & p : opacity)
    p.x = offset + scale * p.x;
  auto color = preset.GetColorPoints();
  for (auto & p : color)
    p.x = offset + scale * p.x;
  auto gradient = preset.GetGradientOpacityPoints();
  for (auto & p : gradient)
    p.x *= scale;
  tf.SetScalarOpacityPoints(opacity);
  tf.SetColorPoints(color);
  tf.SetGradientOpacityPoints(gradient);
  const std::array<double, 2> range = preset.GetEffectiveRange();
  tf.SetEffectiveRange(offset + scale * range[0], offset + scale * range[1]);
  return tf;
}

/** The fallback: opacity from 0 to kRampOpacity across [lo, hi] (falling instead when the background is the
 * brighter side, so that it stays transparent), a grey from 0.3 at the transparent end to 1 at the opaque one,
 * unshaded: a slow ramp's gradients are noise rather than surfaces, and shading would darken the object. */
TransferFunction
TissueRamp(double lo, double hi, bool falling)
{
  TransferFunction tf;
  tf.SetScalarOpacityPoints({ { lo, falling ? kRampOpacity : 0.0 }, { hi, falling ? 0.0 : kRampOpacity } });
  const double dim = 0.3, bright = 1.0; // the opaque end bright, so that what shows is never black
  tf.SetColorPoints({ { lo, falling ? bright : dim, falling ? bright : dim, falling ? bright : dim },
                      { hi, falling ? dim : bright, falling ? dim : bright, falling ? dim : bright } });
  tf.SetEffectiveRange(lo, hi);
  tf.SetShade(false);
  return tf;
}

/** The radius `fraction * size` mm in whole voxels of `spacing`, at least kMinimumRadiusVoxels. */
unsigned int
RadiusVoxels(double mm, double spacing)
{
  const double v = std::round(mm / spacing);
  return v > double(kMinimumRadiusVoxels) ? static_cast<unsigned int>(std::min(v, 1e6)) : kMinimumRadiusVoxels;
}


/** Throws obscura::Error naming `who` for a null or empty volume, a background object map that is not the voxel
 * count, or a voxel that is not finite. */
void
CheckStudyVolume(const VolumeType * volume, const Background & background, const std::string & who)
{
  if (!volume || volume->GetLargestPossibleRegion().GetNumberOfPixels() == 0)
    throw Error(who, "no volume (null or empty)");
  const std::size_t n = VolumeGeometry::FromImage(volume).VoxelCount();
  if (!background.object.empty() && background.object.size() != n)
    throw Error(who,
                "the background's object map has " + std::to_string(background.object.size()) + " voxels, the volume " +
                  std::to_string(n));
  const float * v = volume->GetBufferPointer();
  for (std::size_t i = 0; i < n; ++i)
    if (!std::isfinite(v[i]))
      throw Error(who, "voxel " + std::to_string(i) + " is not finite");
}

/** The tissue: the object without its background-intensity voxels (the closing's clefts and the margin). */
std::vector<float>
TissueValues(const float * v, std::size_t n, const Background & background)
{
  auto               isObject = [&](std::size_t i) { return background.object.empty() || background.object[i] != 0; };
  std::vector<float> tissue;
  for (std::size_t i = 0; i < n; ++i)
    if (isObject(i) && !background.range.Contains(v[i]))
      tissue.push_back(v[i]);
  if (tissue.empty()) // an object entirely of background intensity: its voxels are all the evidence there is
    tissue.assign(v, v + n);
  return tissue;
}

/** Step 1, the family: sets d.computedTomography and returns the evidence. */
std::string
ChooseFamily(StudyDefaults & d, const std::string & modality, const float * v, std::size_t n, double highest)
{
  const std::string m = Normalised(modality);
  std::string       evidence;
  if (m == "CT" || m == "MR")
  {
    d.computedTomography = m == "CT";
    evidence = "DICOM Modality " + m;
  }
  else
  {
    const std::size_t air = std::count_if(v, v + n, [](float x) { return x <= kAirHU; });
    const double      airShare = double(air) / double(n);
    d.computedTomography = airShare >= kAirShare && highest > 0.0;
    evidence = (m.empty() ? std::string("no modality") : "modality " + m + " (not CT or MR)") + ", " +
               Short(100.0 * airShare) + "% of voxels at or below " + Short(kAirHU) +
               (d.computedTomography ? " (Hounsfield-like)" : " (not Hounsfield-like)");
  }
  return evidence;
}

/** Step 2, angiography within the family: sets d.angiography and its evidence, adding it to `evidence`. */
void
DetectAngiography(StudyDefaults & d, std::vector<float> & tissue, double base, std::string & evidence)
{
  if (d.computedTomography)
  {
    std::size_t contrast = 0, bone = 0;
    for (float x : tissue)
    {
      contrast += x >= kContrastLowHU && x <= kContrastHighHU;
      bone += x >= kBoneHU;
    }
    d.angiographyEvidence = double(contrast) / double(tissue.size());
    d.angiography = d.angiographyEvidence >= kContrastShare && bone <= contrast;
    evidence += ", " + Short(100.0 * d.angiographyEvidence) + "% of the tissue in the contrast band " +
                Short(kContrastLowHU) + ".." + Short(kContrastHighHU) + " HU and " +
                Short(100.0 * double(bone) / double(tissue.size())) + "% at or above " + Short(kBoneHU) + " HU";
  }
  else
  {
    const double q50 = Quantile(tissue, 0.5), q99 = Quantile(tissue, 0.99);
    d.angiographyEvidence = q50 > base ? (q99 - base) / (q50 - base) : 1.0;
    d.angiography = d.angiographyEvidence >= kAngioTailRatio;
    evidence += ", tissue q99/q50 above " + Short(base) + " = " + Short(d.angiographyEvidence) +
                (d.angiography ? " (a bright sparse tail: vessels)" : " (no bright tail)");
  }
}

/** Step 3, the preset mapped onto the volume, or the tissue ramp where it shows nothing; sets d.presetReason. */
void
ChoosePreset(StudyDefaults & d, std::vector<float> & tissue, double base, double lowest, double highest,
             const Background & background, const std::string & evidence)
{
  d.preset =
    d.computedTomography ? (d.angiography ? "CT-Angio" : "CT-Bone") : (d.angiography ? "MRA-Vessels" : "MR-Brain");
  std::string mapping;
  bool        spread = true;
  if (d.computedTomography)
  {
    d.transferFunction = TransferFunction::Preset(d.preset);
    mapping = "in HU as it is";
  }
  else
  {
    const double q = Quantile(tissue, d.angiography ? 0.99 : 0.95);
    const double reference = d.angiography ? kVesselReference : kBrainReference;
    spread = q > base;
    d.presetScale = spread ? (q - base) / reference : 1.0;
    d.presetOffset = spread ? base : 0.0;
    d.transferFunction = MapPreset(TransferFunction::Preset(d.preset), d.presetScale, d.presetOffset);
    mapping = "mapped x -> " + Short(d.presetOffset) + " + " + Short(d.presetScale) + " x (the tissue's " +
              (d.angiography ? "q99 " : "q95 ") + Short(q) + " onto the preset's " + Short(reference) + ")";
  }
  const double top = highest > lowest ? highest : lowest + 1.0;
  if (!spread || d.transferFunction.BuildClassification(lowest, top).FullyTransparent())
  {
    const double      q05 = Quantile(tissue, 0.05), q50 = Quantile(tissue, 0.5), q95 = Quantile(tissue, 0.95);
    const bool        tissueSpread = q05 < q95;
    const double      lo = tissueSpread ? q05 : lowest - 1.0, hi = tissueSpread ? q95 : lowest;
    const bool        brightBackground = tissueSpread && background.Found() && background.range.lo > q50;
    const std::string why = spread
                              ? d.preset + " is transparent over the volume's " + Short(lowest) + ".." + Short(highest)
                              : "the tissue has no intensity spread to map " + d.preset + " by";
    d.preset.clear();
    d.presetScale = 1.0;
    d.presetOffset = 0.0;
    d.transferFunction = TissueRamp(lo, hi, brightBackground);
    mapping = std::string("a grey ramp ") + (brightBackground ? "falling" : "rising") + " over " + Short(lo) + ".." +
              Short(hi) + " instead, since " + why;
  }
  d.presetReason = "Transfer function " + (d.preset.empty() ? std::string("ramp") : d.preset) + " (" + evidence +
                   "), " + mapping +
                   "; override with the session's \"transferFunction\" (a preset name or a .vp.json).";
}

/** Step 4, the object's size and the radii; sets d.sizeReason. */
void
ChooseRadii(StudyDefaults & d, const VolumeGeometry & g, const Background & background)
{
  const std::size_t         n = g.VoxelCount();
  std::vector<std::uint8_t> object = background.object;
  if (object.empty())
    object.assign(n, 1);
  d.objectBox = MaskBounds(g, object);
  int lo[3] = { g.size[0], g.size[1], g.size[2] }, hi[3] = { -1, -1, -1 };
  for (int z = 0, i = 0; z < g.size[2]; ++z)
    for (int y = 0; y < g.size[1]; ++y)
      for (int x = 0; x < g.size[0]; ++x, ++i)
        if (object[std::size_t(i)])
        {
          const int at[3] = { x, y, z };
          for (int a = 0; a < 3; ++a)
          {
            lo[a] = std::min(lo[a], at[a]);
            hi[a] = std::max(hi[a], at[a]);
          }
        }
  for (int a = 0; a < 3; ++a)
    d.objectSizeMm = std::max(d.objectSizeMm, double(hi[a] - lo[a] + 1) * g.spacing[a]);
  const double spacing = std::min({ g.spacing.x, g.spacing.y, g.spacing.z });
  d.volumetricAORadiusMm = kAORadiusFraction * d.objectSizeMm;
  d.spatialImportanceRadiusMm = kSpatialImportanceFraction * d.objectSizeMm;
  d.obscuranceDmaxMm = kObscuranceFraction * d.objectSizeMm;
  d.volumetricAORadius = RadiusVoxels(d.volumetricAORadiusMm, spacing);
  d.spatialImportanceRadius = RadiusVoxels(d.spatialImportanceRadiusMm, spacing);
  d.obscuranceDmax = RadiusVoxels(d.obscuranceDmaxMm, spacing);
  d.sizeReason =
    "Object " + Short(d.objectSizeMm) + " mm across (its largest side); AO radius " + Short(d.volumetricAORadiusMm) +
    " mm = " + std::to_string(d.volumetricAORadius) + " voxels, spatial-importance radius " +
    Short(d.spatialImportanceRadiusMm) + " mm = " + std::to_string(d.spatialImportanceRadius) +
    " voxels, obscurance d_max " + Short(d.obscuranceDmaxMm) + " mm = " + Short(d.obscuranceDmax) + " voxels of " +
    Short(spacing) + " mm (the thesis' 10, 10 and 32 voxels per 256 across, at least " +
    std::to_string(kMinimumRadiusVoxels) +
    " voxels); override with the session's volumetricAO.radius, spatialImportance.radius and " + "obscurance.dmax.";
}
} // namespace

StudyDefaults
ChooseStudyDefaults(const VolumeType * volume, const std::string & modality, const Background & background)
{
  CheckStudyVolume(volume, background, "ChooseStudyDefaults");
  const VolumeGeometry g = VolumeGeometry::FromImage(volume);
  const std::size_t    n = g.VoxelCount();
  const float *        v = volume->GetBufferPointer();
  const auto           range = std::minmax_element(v, v + n);
  const double         lowest = *range.first, highest = *range.second;
  std::vector<float>   tissue = TissueValues(v, n, background);

  StudyDefaults d;
  std::string   evidence = ChooseFamily(d, modality, v, n, highest);
  const double  base = background.Found() ? background.range.hi : lowest;
  DetectAngiography(d, tissue, base, evidence);
  ChoosePreset(d, tissue, base, lowest, highest, background, evidence);
  ChooseRadii(d, g, background);
  return d;
}
} // namespace obscura
