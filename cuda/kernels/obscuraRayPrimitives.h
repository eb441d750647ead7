// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraRayPrimitives_h
#define obscuraRayPrimitives_h
/** \file
 * \brief What the ray casters do per ray before they sample, for the CPU engines (VolumeGeometry, Logic/RayCasting)
 * and the kernels alike: the origin of a ray of the viewing disc and the ray clipped to a box (the slab method).
 * One definition, so every caster starts and clips its rays with the same bits. */
#include "obscuraKernelLaunch.h"

#include <cmath>

namespace obscura::kernels
{
/** \brief The origin, in continuous index space, of ray (i, j) of a disc of parallel rays `raySpacing` mm apart
 * around `front` in the plane spanned by the unit vectors u and w: p = front + a u + b w with
 * a = (i + 0.5) raySpacing - half, b likewise for j, then o = physicalToIndex (p - origin) (column-major, as glm
 * stores it), in glm's order of operations. */
OBSCURA_HD inline void
DiscRayOrigin(const double front[3], const double u[3], const double w[3], const double physicalToIndex[9],
              const double origin[3], double raySpacing, double half, int i, int j, double o[3])
{
  const double a = (i + 0.5) * raySpacing - half, b = (j + 0.5) * raySpacing - half;
  double       v[3];
  for (int c = 0; c < 3; ++c)
    v[c] = (front[c] + a * u[c] + b * w[c]) - origin[c];
  for (int row = 0; row < 3; ++row)
    o[row] = physicalToIndex[row] * v[0] + physicalToIndex[3 + row] * v[1] + physicalToIndex[6 + row] * v[2];
}

/** \brief Narrows [tEnter, tExit] to where the ray o + t d lies in the box lo <= x <= hi, axis by axis (x, y, z).
 * An axis with |d| < `parallel` (or d = 0; parallel 0: only d = 0) runs along its slab: the ray misses when o lies
 * outside the slab, and the interval keeps its bounds. Returns false on such a miss and for an empty interval. */
OBSCURA_HD inline bool
ClipRayToBox(const double o[3], const double d[3], const double lo[3], const double hi[3], double parallel,
             double & tEnter, double & tExit)
{
  for (int a = 0; a < 3; ++a)
  {
    if (fabs(d[a]) < parallel || d[a] == 0.0)
    {
      if (o[a] < lo[a] || o[a] > hi[a])
        return false;
      continue;
    }
    double t0 = (lo[a] - o[a]) / d[a], t1 = (hi[a] - o[a]) / d[a];
    if (t0 > t1)
    {
      const double t = t0;
      t0 = t1;
      t1 = t;
    }
    tEnter = tEnter < t0 ? t0 : tEnter; // std::max(tEnter, t0)
    tExit = t1 < tExit ? t1 : tExit;    // std::min(tExit, t1)
  }
  return tEnter <= tExit;
}

/** \brief The index-space ray o + t d of a size[0] x size[1] x size[2] volume clipped to its sampled box
 * [-0.5, n - 0.5] per axis (a voxel is the cell of extent 1 around its centre); false when it misses. A direction
 * component below 1e-300 counts as parallel to its faces. */
OBSCURA_HD inline bool
ClipRayToSampledBox(const int size[3], const double o[3], const double d[3], double & tEnter, double & tExit)
{
  const double lo[3] = { -0.5, -0.5, -0.5 }, hi[3] = { size[0] - 0.5, size[1] - 0.5, size[2] - 0.5 };
  tEnter = -INFINITY;
  tExit = INFINITY;
  return ClipRayToBox(o, d, lo, hi, 1e-300, tEnter, tExit);
}
} // namespace obscura::kernels
#endif
