// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraBackground_h
#define obscuraBackground_h
#include "obscuraImageTypes.h"
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace obscura
{
/** \brief A closed intensity range [lo, hi]; empty when lo > hi (the default), e.g. "no background". */
struct IntensityRange
{
  double lo = 1.0, hi = 0.0;
  bool
  Empty() const
  {
    return !(lo <= hi);
  }
  bool
  Contains(double v) const
  {
    return lo <= v && v <= hi;
  }
};

/** \brief Parses a user's intensity range at the edge (a `--background` option): "lo:hi" with two finite numbers,
 * lo <= hi (either may be negative, e.g. "-1024:-900"), or "none" for an explicit "there is no background"
 * (an empty range). Throws obscura::Error("<what>: ...") naming the text otherwise. */
IntensityRange
ParseIntensityRange(const std::string & text, const std::string & what = "--background");

/** \brief A volume's background: the voxels that are air or padding around the object, not a tissue.
 *
 * `object` has one byte per voxel in buffer order: 1 = not background (what the renderer's object map and the
 * designs' masks take), 0 = background. `range` is the intensity range the background was grown through; empty
 * when the volume has no background (every voxel is object). `rule` says in one line how it was decided (for
 * reports). */
struct Background
{
  IntensityRange            range;
  std::vector<std::uint8_t> object;
  std::size_t               backgroundVoxels = 0;
  std::string               rule;
  bool
  Found() const
  {
    return backgroundVoxels > 0;
  }
  double
  BackgroundFraction() const
  {
    return object.empty() ? 0.0 : double(backgroundVoxels) / double(object.size());
  }
};

/** Default half width (mm) of the box that closes the object (step 6 of DetectBackground()). */
constexpr double kBackgroundClosingRadius = 4.0;
/** Default margin (mm) the object is dilated by (step 6 of DetectBackground()). */
constexpr double kBackgroundMargin = 2.0;

/** \brief The parameters of DetectBackground()'s rule. */
struct BackgroundDetectionOptions
{
  int    bins = 256;           ///< histogram bins over [min, max]
  double tailFraction = 0.01;  ///< the range ends where a bin holds less than this fraction of the mode's count
  double borderFraction = 0.5; ///< the range must hold at least this fraction of the border voxels
  double valleyRise = 0.5;     ///< a valley: the smoothed histogram rises this much above its lowest since the mode
  int    smoothing = 2;        ///< half width (bins) of the moving average the valley test looks at
  double closingRadius = kBackgroundClosingRadius; ///< mm; clefts narrower than about twice this are object
  double margin = kBackgroundMargin;               ///< mm the object is dilated by at the end
};

/** \brief Detects the background of a volume: the border's intensity, grown from the border.
 *
 * The rule, in order (every step is deterministic and independent of thread count):
 *  1. Histogram the voxels into `bins` equal bins over [min, max] (in double, so huge and tiny float values bin
 *     as well as ordinary ones: the rule is invariant under any positive scale and offset of the intensities).
 *     A constant volume (min == max) has no background: nothing tells background from object.
 *  2. The mode: the bin holding most of the volume's border voxels (ties to the lower bin). The border is the six
 *     faces, except the two across an axis shorter than a quarter of the longest (a slab of a few slices, whose
 *     faces are its slices themselves). The
 *     background is what the border is made of, so a bright background (an inverted image, a phantom in bright
 *     fluid) is found as well as the usual dark air; it need not be the lowest intensity.
 *  3. The range: from the mode, bin by bin down and up, while the next bin holds at least `tailFraction` of the
 *     mode's count; the walk ends early at the first valley: where the histogram (smoothed over 2 * smoothing + 1
 *     bins) rises by more than `valleyRise` above the lowest value it had since the mode, the range ends at that
 *     lowest bin (noise on a plateau rises far less). [lo, hi] are the lowest and highest voxel values in the bins
 *     taken, so "in [lo, hi]" and "in those bins" are the same test.
 *  4. Accepted only when the range reaches the volume's lowest or its highest intensity (air and padding are
 *     extremes; a mid-range mode on the border is tissue cut by the field of view) and holds at least
 *     `borderFraction` of the border voxels. Otherwise there is no background.
 *  5. The background: the voxels in [lo, hi] 6-connected to the border through voxels in [lo, hi] (a flood fill
 *     from every border voxel in range). Dark voxels inside the object (ventricles, lungs) stay object.
 *  6. The object is closed (dilated, then eroded) with a box of half width `closingRadius` mm, rounded to whole
 *     voxels per axis, and keeps every voxel it had: clefts of background intensity open to the outside but
 *     narrower than about twice the radius (sulci in a skull-stripped brain) are the object's, so the object is
 *     its envelope. Outside the volume counts as background, so a gap between the object and the border stays.
 *     Then the object is dilated by `margin` mm (whole voxels per axis): trilinear samples up to a voxel outside
 *     the object's cells still carry its opacity (they are the object's edge, not fog), and a tight skull
 *     stripping leaves partial-volume cortex at the background's intensity, within a voxel or two of tissue.
 *  7. When the fill takes every voxel (a volume that is all "background" has no object, e.g. a uniform noise
 *     field), there is no background either.
 * "No background" returns an empty range, backgroundVoxels = 0 and every voxel object. Non-finite voxels are
 * never background (and are ignored by the histogram). Throws obscura::Error for a null or empty volume or
 * options out of range. */
Background
DetectBackground(const VolumeType * volume, const BackgroundDetectionOptions & options = {});

/** \brief The background for a given range (the user's override): steps 5 and 6 of DetectBackground() with
 * [lo, hi] as given. An empty range means no background (every voxel object). */
Background
BackgroundFromRange(const VolumeType * volume, const IntensityRange & range,
                    double closingRadius = kBackgroundClosingRadius, double margin = kBackgroundMargin);

/** \brief A focus map from intensity ranges (the focus when importance is given to intensities, not to a mask):
 * 1 where a voxel lies in any of the ranges. */
std::vector<std::uint8_t>
MaskFromIntensityRanges(const VolumeType * volume, const std::vector<IntensityRange> & ranges);
} // namespace obscura
#endif
