// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraEmptySpaceMarch_h
#define obscuraEmptySpaceMarch_h
/** \file
 * \brief The ray march every caster takes over EmptySpaceMap's block distances, CPU and kernels alike (one
 * definition, so the renderer, the visibility caster and their kernels take the same samples). */
#include "obscuraKernelLaunch.h"

#include <cmath>
#include <cstddef>
#include <cstdint>

namespace obscura::kernels
{
/** \brief The samples t = k step of the index-space ray o + t d on the global depth grid (neighbouring rays sample
 * the same planes), leaping over the empty cubes of a block-distance map (EmptySpaceMap: per 4^3 block, 0 where it
 * may have opacity, else its chessboard distance d in blocks to the nearest such block, so the (2d - 1)-block cube
 * around it is empty). */
struct EmptySpaceMarch
{
  static constexpr int kBlock = 4;
  const std::uint8_t * distances = nullptr; ///< per block, x fastest
  int                  size[3] = { 1, 1, 1 };
  int                  blocks[3] = { 1, 1, 1 };

  /** The block of continuous index c, which must lie in the sampled box [-0.5, n - 0.5]: its nearest voxel's block
   * (c + 0.5 >= 0, so truncation rounds to the nearest voxel), so the sample's trilinear stencil stays within the
   * block's one-voxel border. */
  OBSCURA_HD int
  BlockOf(double c, int axis) const
  {
    const int v = static_cast<int>(c + 0.5);
    return (v < 0 ? 0 : v > size[axis] - 1 ? size[axis] - 1 : v) / kBlock;
  }
  /** The distance of the block holding c; 0 means the sample may have opacity. */
  OBSCURA_HD int
  Distance(const double c[3]) const
  {
    return distances[(std::size_t(BlockOf(c[2], 2)) * blocks[1] + BlockOf(c[1], 1)) * blocks[0] + BlockOf(c[0], 0)];
  }

  /** Step index of the first sample that may lie outside the empty cube around the block of sample k (at c, of
   * distance `distance` >= 1). The cube's faces are planes, so the ray leaves it at the least of the axes' crossing
   * indices (face - o_a) / (step d_a), each one product with the ray's precomputed 1 / (step d_a) (`perSample`, 0
   * for an axis the ray does not move along). Samples before it all lie in the cube (convex), so none with opacity
   * is skipped; the backoff of 1e-6 of a step, millions of times the products' rounding, re-tests a sample that
   * rounding may put on either side of a face. Always > k. */
  OBSCURA_HD long long
  NextOutside(const double o[3], const double perSample[3], const double c[3], long long k, int distance) const
  {
    const double grow = double(distance - 1) * kBlock;
    double       exit = INFINITY;
    for (int a = 0; a < 3; ++a)
    {
      if (perSample[a] == 0.0)
        continue;
      const int    b = BlockOf(c[a], a);
      const double face = perSample[a] > 0.0 ? (b + 1) * kBlock - 0.5 + grow : b * kBlock - 0.5 - grow;
      const double at = (face - o[a]) * perSample[a];
      exit = at < exit ? at : exit;
    }
    const double next = ceil(exit - 1e-6);
    return next > double(k + 1) ? static_cast<long long>(next) : k + 1;
  }

  /** The march over [tStart, tExit]: `sample(c, k)` for every sample outside the empty cubes, c its continuous
   * index; the march stops when it returns false (early ray termination). With no distances, every sample. */
  template <class Sample>
  OBSCURA_HD void
  March(const double o[3], const double d[3], double tStart, double tExit, double step, Sample && sample) const
  {
    double perSample[3];
    for (int a = 0; a < 3; ++a)
      perSample[a] = d[a] == 0.0 ? 0.0 : 1.0 / (step * d[a]);
    for (long long k = static_cast<long long>(ceil(tStart / step)), next; k * step <= tExit; k = next)
    {
      next = k + 1;
      const double t = k * step;
      const double c[3] = { o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2] };
      if (distances)
        if (const int empty = Distance(c))
        {
          next = NextOutside(o, perSample, c, k, empty);
          continue;
        }
      if (!sample(c, k))
        return;
    }
  }
};
} // namespace obscura::kernels
#endif
