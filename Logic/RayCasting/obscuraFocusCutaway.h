// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraFocusCutaway_h
#define obscuraFocusCutaway_h
#include <cstddef>
#include <vector>

namespace obscura
{
/** \brief The image-space cut of a cutaway focus+context render (importance-driven volume rendering, Viola et al.
 * 2004; the view-dependent cut of Bruckner et al. 2006): per pixel, the most opacity the context in front of the
 * focus may accumulate, and the depth the cut reaches.
 *
 * From the depth at which each pixel's ray first reaches the focus (+infinity where it misses it: outside the
 * focus' projected silhouette), with r the Euclidean distance in pixels from a pixel's centre to the nearest
 * silhouette pixel's centre (0 inside the silhouette) and m the margin in pixels:
 *   limit = contextOpacity + (1 - contextOpacity) * smoothstep(r / m)   (smoothstep(x) = x^2 (3 - 2x), 1 for x >= 1)
 *   depth  = the entry depth of that nearest silhouette pixel (ties to the lowest row, then the lowest column)
 * so the cut is a smooth funnel around the silhouette, exactly 1 (no cut) from the margin on. m = 0 cuts the
 * silhouette only. Without any silhouette pixel every limit is 1 and every depth +infinity. The distances are an
 * exact two-pass transform (Felzenszwalb and Huttenlocher's lower envelope along rows over column distances),
 * computed on one thread in a fixed order: the same for any thread count. */
struct FocusCutaway
{
  int                 width = 0, height = 0;
  std::vector<double> limit;    ///< per pixel, row-major: the context's opacity limit, in [contextOpacity, 1]
  std::vector<double> depth;    ///< per pixel: the cut reaches this ray depth (+inf without any silhouette)
  std::vector<double> distance; ///< per pixel: r, pixels to the nearest silhouette pixel (+inf without one)

  /** Throws obscura::Error("cutaway", ...) when entryDepth is not width * height, a size is not positive,
   * contextOpacity is outside [0, 1] or marginPixels is negative or not finite. */
  static FocusCutaway
  Build(const std::vector<double> & entryDepth, int width, int height, double contextOpacity, double marginPixels);
};
} // namespace obscura
#endif
