// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraFocusMeasures_h
#define obscuraFocusMeasures_h
#include "obscuraRayGeometry.h"
#include <glm/vec3.hpp>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace obscura
{
/** \brief Image-space focus measures of one composited render: how much of what a pixel shows is the focus.
 *
 * The renderer computes, per pixel and front to back, A = 1 - T (the pixel's accumulated opacity, as in its alpha
 * but in double) and F = sum of T_i alpha_i over the samples i whose nearest voxel (the largest trilinear weight,
 * ties to the lowest corner, as the visibility caster takes slots) is in the focus map, on rays in the focus
 * silhouette (so F > 0 only there, and rays that miss the focus cost no test per sample). F <= A always.
 * Silhouettes are geometric, independent of opacity, empty-space skipping and early termination: a pixel is in
 * the focus silhouette when its ray (each displaced slab's piece of it, in an exploded view) crosses the cell of a
 * focus voxel, in the object silhouette when it crosses the cell of an object voxel or of a focus voxel (a focus
 * voxel always counts as object). Without an object map every voxel is object; without a focus map nothing is
 * focus.
 *
 * With FS the focus silhouette, OS the object silhouette, C = OS \ FS (the context) and O = all pixels \ OS:
 *   focusCoverage   = #{p in FS : F_p > 0 and F_p >= kCoveredShare * A_p} / #FS
 *   focusImageShare = (sum_p F_p) / (sum_p A_p), over all pixels
 *   contextCoverage = #{p in C : A_p >= kContextKept} / #C
 *   fogLevel        = (sum_{p in O} A_p) / #O   (O includes pixels whose ray misses the volume: A = 0 there)
 * Degenerate cases never divide by zero: a measure whose denominator is zero (no focus silhouette pixel, no
 * opacity at all, no context pixel, no pixel outside the object) is 0, and the denominators are returned beside
 * it (focusPixels, totalOpacity, contextPixels, outsidePixels) so a caller can tell "0" from "undefined". 0 is
 * the conservative value for the coverages (a missing focus never looks covered) and the natural one for fog.
 * Sums are reduced in pixel order on one thread, so every figure is bit-identical for any thread count. */
struct FocusMeasures
{
  static constexpr double kCoveredShare = 0.5; ///< a focus pixel is covered when F >= this * A (and F > 0)
  static constexpr double kContextKept = 0.2;  ///< a context pixel is kept when A >= this

  int    width = 0, height = 0;
  double focusCoverage = 0.0;
  double focusImageShare = 0.0;
  double contextCoverage = 0.0;
  double fogLevel = 0.0;

  std::size_t focusPixels = 0;       ///< #FS
  std::size_t coveredPixels = 0;     ///< pixels of FS where the focus contributes at least half
  std::size_t contextPixels = 0;     ///< #C
  std::size_t keptContextPixels = 0; ///< pixels of C with A >= kContextKept
  std::size_t outsidePixels = 0;     ///< #O
  double      focusOpacity = 0.0;    ///< sum of F over all pixels
  double      totalOpacity = 0.0;    ///< sum of A over all pixels
  double      outsideOpacity = 0.0;  ///< sum of A over O

  /** width * height RGBA floats, row 0 at the top (as the renderer's image, for WriteRenderedImage):
   * covered focus green (0, 1, 0), uncovered focus red (1, 0, 0), kept context light grey (0.6), context not kept
   * dark grey (0.25), outside the object blue with intensity A (fog), all with alpha 1. */
  std::vector<float> coverageMap;

  bool
  HasFocus() const
  {
    return focusPixels > 0;
  }
  bool
  HasOpacity() const
  {
    return totalOpacity > 0.0;
  }
  bool
  HasContext() const
  {
    return contextPixels > 0;
  }
  bool
  HasOutside() const
  {
    return outsidePixels > 0;
  }
};

/** The object's silhouette of a measured render, one byte per pixel: 1 where the coverage map draws focus or
 * context (red or green above 0), 0 outside the object (blue only). */
std::vector<std::uint8_t>
ObjectSilhouette(const FocusMeasures & measures);

/** Rec. 709 luminance of a premultiplied RGBA image (over its background), averaged over the pixels set in
 * `pixels`; 0 when none is. */
double
MeanLuminance(const std::vector<float> & rgba, const std::vector<std::uint8_t> & pixels);

/** How bright what a render draws is: the Rec. 709 luminance of the object's own colour (the pixel's colour minus
 * the background seen through it, (1 - alpha) * background), averaged over the pixels set in `pixels` with each
 * pixel weighted by its opacity alpha: sum L(rgb - (1 - alpha) bg) / sum alpha. Unlike MeanLuminance it neither
 * counts the background's colour nor lets a mostly transparent object (vessels in a head) read as dark; 0 when
 * no set pixel is opaque at all. */
double
ShownLuminance(const std::vector<float> & rgba, const std::vector<std::uint8_t> & pixels,
               const glm::dvec3 & background);

/** The mean opacity (alpha) of the pixels set in `pixels`: how much of the object's silhouette the render covers,
 * what ShownLuminance's weighting leaves out (a faint object reads bright there); 0 when none is set. */
double
MeanOpacity(const std::vector<float> & rgba, const std::vector<std::uint8_t> & pixels);

/** \brief What the renderer records per pixel for the focus measures. */
struct FocusPixel
{
  static constexpr std::uint8_t kFocus = 1, kObject = 2;
  double                        focus = 0.0;    ///< F
  double                        total = 0.0;    ///< A = 1 - T
  std::uint8_t                  silhouette = 0; ///< kFocus | kObject bits
};

/** The measures of a width * height image from its pixels (row-major, row 0 at the top), reduced in pixel order.
 * Throws obscura::Error when the sizes do not match. */
FocusMeasures
ReduceFocusMeasures(const std::vector<FocusPixel> & pixels, int width, int height);

/** The nearest voxel of a trilinear sample: the corner with the largest weight, ties to the lowest corner (the
 * first in the stencil's order, x fastest), exactly as the visibility casters pick a voxel's slot. */
inline std::size_t
NearestVoxel(const TrilinearStencil & st)
{
  return st.NearestOffset();
}

/** \brief The geometric silhouettes of a focus map and an object map: which maps a ray crosses.
 *
 * A voxel's cell is the unit cube around its centre in continuous index space, (i - 1/2, i + 1/2] on each axis
 * (the upper face belongs to it, as a sample exactly halfway takes the lower voxel), edge cells extending to the
 * sampled box's faces. Trace() walks the cells a ray segment crosses (Amanatides and Woo's grid traversal) at three
 * levels, for each map within the map's own voxel box: over superblocks of 16^3 voxels, their 4^3 blocks, and
 * voxels, descending only into cells that hold a voxel of the map, up to its first voxel. Rays that miss a map's box
 * cost one slab test, rays through empty blocks a few steps per block, and nothing here depends on the transfer
 * function. A ray grazing a cell's edge or corner within rounding may be reported on either side (and the sample it
 * takes in that corner counted or not with it). */
class MaskSilhouette
{
public:
  static constexpr int kBlock = 4;
  static constexpr int kSuper = 4; ///< blocks per superblock along each axis
  /** `focus` and `object` hold one byte per voxel in buffer order (non-zero = inside) or are null; null object
   * means every voxel is object. Throws obscura::Error when a map's size is not the voxel count. */
  void
  Build(const VolumeGeometry & geometry, const std::vector<std::uint8_t> * focus,
        const std::vector<std::uint8_t> * object);
  /** The FocusPixel bits the index-space segment o + t d, t in [tA, tB] (already clipped to the sampled box),
   * crosses, given the bits `found` already (they are kept and not searched again). */
  std::uint8_t
  Trace(const glm::dvec3 & o, const glm::dvec3 & d, double tA, double tB, std::uint8_t found) const;

private:
  /** Walks the blocks and voxels of the segment inside `box` (a map's voxel box) until a voxel of `goal` is found. */
  std::uint8_t
  Walk(const glm::dvec3 & o, const glm::dvec3 & d, double tA, double tB, std::uint8_t goal, const int box[6],
       std::uint8_t found) const;

  int                  m_Size[3] = { 0, 0, 0 };
  int                  m_FocusBox[6] = { 0, 0, 0, -1, -1, -1 };  ///< voxel box of the focus map: x0, y0, z0, x1, y1, z1
  int                  m_ObjectBox[6] = { 0, 0, 0, -1, -1, -1 }; ///< voxel box of the object (focus included)
  int                  m_Blocks[3] = { 0, 0, 0 };
  const std::uint8_t * m_Focus = nullptr;
  const std::uint8_t * m_Object = nullptr;
  std::vector<std::uint8_t> m_BlockBits; ///< per block: the bits of the voxels it holds
  int                       m_Supers[3] = { 0, 0, 0 };
  std::vector<std::uint8_t> m_SuperBits; ///< per superblock (kSuper^3 blocks): the bits of its blocks
};
} // namespace obscura
#endif
