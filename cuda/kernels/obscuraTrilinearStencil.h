// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraTrilinearStencil_h
#define obscuraTrilinearStencil_h
/** \file
 * \brief The trilinear stencil every ray caster samples with, CPU and kernels alike (one definition, so the
 * renderers, the visibility casters and their kernels cannot drift apart by a rounding). */
#include "obscuraKernelLaunch.h"

#include <cstddef>

namespace obscura::kernels
{
/** \brief The eight voxels around a continuous index and their trilinear weights: offsets into a buffer of
 * size[0] x size[1] x size[2] (x fastest), the edge voxels extending to the faces of the sampled box. */
struct TrilinearStencil
{
  std::size_t offset[8];
  double      weight[8];

  /** (x, y, z) must lie in the sampled box [-0.5, n - 0.5] (the engines clip rays to it). */
  OBSCURA_HD void
  Set(double x, double y, double z, const int size[3])
  {
    const double ci[3] = { x, y, z };
    int          i0[3], i1[3];
    double       f[3];
    for (int a = 0; a < 3; ++a)
    {
      // floor(ci) for ci > -1 without a libm call: truncation of a positive number.
      int lo = static_cast<int>(ci[a] + 1.0) - 1;
      f[a] = ci[a] - lo;
      int hi = lo + 1;
      lo = lo < 0 ? 0 : lo; // the edge voxels extend to the box faces
      hi = hi > size[a] - 1 ? size[a] - 1 : hi;
      lo = lo > size[a] - 1 ? size[a] - 1 : lo;
      i0[a] = lo;
      i1[a] = hi;
    }
    const std::size_t sy = std::size_t(size[0]), sz = std::size_t(size[0]) * size[1];
    const std::size_t xo[2] = { std::size_t(i0[0]), std::size_t(i1[0]) }, yo[2] = { i0[1] * sy, i1[1] * sy },
                      zo[2] = { i0[2] * sz, i1[2] * sz };
    const double wx[2] = { 1.0 - f[0], f[0] }, wy[2] = { 1.0 - f[1], f[1] }, wz[2] = { 1.0 - f[2], f[2] };
    int          k = 0;
    for (int c = 0; c < 2; ++c)
      for (int b = 0; b < 2; ++b)
      {
        const double      wyz = wy[b] * wz[c];
        const std::size_t oyz = yo[b] + zo[c];
        for (int a = 0; a < 2; ++a, ++k)
        {
          offset[k] = xo[a] + oyz;
          weight[k] = wx[a] * wyz;
        }
      }
  }
  /** The offset of the lower corner (offset[0]) of the stencil Set(x, y, z, size) would make, without its weights:
   * the trilinear cell the point lies in (EmptySpaceMap::VisibleCells). */
  OBSCURA_HD static std::size_t
  LowerCorner(double x, double y, double z, const int size[3])
  {
    const double ci[3] = { x, y, z };
    std::size_t  i[3];
    for (int a = 0; a < 3; ++a)
    {
      const int lo = static_cast<int>(ci[a] + 1.0) - 1; // as Set: floor for ci > -1, clamped to the volume
      i[a] = std::size_t(lo < 0 ? 0 : lo > size[a] - 1 ? size[a] - 1 : lo);
    }
    return (i[2] * std::size_t(size[1]) + i[1]) * std::size_t(size[0]) + i[0];
  }
  OBSCURA_HD void
  Set(const double ci[3], const int size[3])
  {
    Set(ci[0], ci[1], ci[2], size);
  }

  template <class T>
  OBSCURA_HD double
  Interpolate(const T * data) const
  {
    double v = 0.0;
    for (int k = 0; k < 8; ++k)
      v += weight[k] * static_cast<double>(data[offset[k]]);
    return v;
  }

  /** The corner (0..7) of the nearest voxel: the largest weight, ties to the lowest corner. */
  OBSCURA_HD int
  NearestCorner() const
  {
    int nearest = 0;
    for (int q = 1; q < 8; ++q)
      if (weight[q] > weight[nearest])
        nearest = q;
    return nearest;
  }
  /** The nearest voxel's offset. */
  OBSCURA_HD std::size_t
             NearestOffset() const
  {
    return offset[NearestCorner()];
  }
};
} // namespace obscura::kernels
#endif
