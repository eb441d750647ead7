// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraObscuranceSaliencyKernel_h
#define obscuraObscuranceSaliencyKernel_h
/** \file
 * \brief Obscurance saliency (thesis eq. 5.4): the raw gradient magnitude |grad O| per voxel by a regression over a
 * box, itk::ObscuranceSaliencyImageFilter's computation on every executor. \sa itk::ObscuranceSaliencyImageFilter */
#include "obscuraKernelLaunch.h"

#include <cmath>
#include <cstdint>

namespace obscura::kernels
{
/** One antisymmetric pair (k, -k) of the saliency's regression box (itk::ObscuranceSaliencyImageFilter). */
struct SaliencyPair
{
  int    dx, dy, dz; ///< the neighbour k; its partner is -k
  double cx, cy, cz; ///< w(k) c_i(k) / sum w c_i^2
};

/** The raw obscurance gradient |grad O| per voxel (eq. 5.4) over the regression box's pairs, the edge voxel
 * repeated outside the image: the filter's per-voxel loop (it then scales by the maximum on the host). */
struct ObscuranceSaliencyKernel
{
  const float *          in = nullptr;
  float *                out = nullptr;
  const SaliencyPair *   pairs = nullptr;
  const std::ptrdiff_t * offsets = nullptr; ///< per pair: the linear offset of its neighbour k
  int                    pairCount = 0;
  int                    radius[3] = { 1, 1, 1 };
  Extent3                extent;
  OBSCURA_HD static int
  Clamp(int v, int hi)
  {
    return v < 0 ? 0 : (v >= hi ? hi - 1 : v);
  }
  OBSCURA_HD void
  operator()(const Index3 & i) const
  {
    if (!extent.Contains(i))
      return;
    const int            n[3] = { extent.x, extent.y, extent.z };
    const std::ptrdiff_t sy = n[0], sz = std::ptrdiff_t(n[0]) * n[1];
    const std::ptrdiff_t centre = i.x + i.y * sy + i.z * sz;
    const bool interior = i.x >= radius[0] && i.y >= radius[1] && i.z >= radius[2] && i.x < n[0] - radius[0] &&
                          i.y < n[1] - radius[1] && i.z < n[2] - radius[2];
    double g[3] = { 0.0, 0.0, 0.0 };
    if (interior) // the common case, a loop of its own: the border's clamping needs many more registers
    {
      const float * c = in + centre;
      for (int p = 0; p < pairCount; ++p)
      {
        const double diff = double(c[offsets[p]]) - double(c[-offsets[p]]);
        g[0] += diff * pairs[p].cx;
        g[1] += diff * pairs[p].cy;
        g[2] += diff * pairs[p].cz;
      }
    }
    else
      for (int p = 0; p < pairCount; ++p)
      {
        const SaliencyPair & k = pairs[p];
        const double         diff =
          double(in[Clamp(i.x + k.dx, n[0]) + Clamp(i.y + k.dy, n[1]) * sy + Clamp(i.z + k.dz, n[2]) * sz]) -
          double(in[Clamp(i.x - k.dx, n[0]) + Clamp(i.y - k.dy, n[1]) * sy + Clamp(i.z - k.dz, n[2]) * sz]);
        g[0] += diff * k.cx;
        g[1] += diff * k.cy;
        g[2] += diff * k.cz;
      }
    out[centre] = float(sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]));
  }
};

/** `magnitude` = the raw |grad O| of `obscurance` (host memory, one float per voxel). */
template <class Executor>
void
RunObscuranceSaliency(Executor & ex, const Extent3 & extent, const int radius[3], const SaliencyPair * pairs,
                      int pairCount, const float * obscurance, float * magnitude)
{
  const std::size_t        n = extent.Count();
  ObscuranceSaliencyKernel k;
  k.in = ex.Input(obscurance, n);
  k.out = ex.OutputFor(magnitude, n);
  k.pairs = ex.Input(pairs, std::size_t(pairCount));
  std::vector<std::ptrdiff_t> offsets;
  for (int p = 0; p < pairCount; ++p)
    offsets.push_back(pairs[p].dx + pairs[p].dy * std::ptrdiff_t(extent.x) +
                      pairs[p].dz * std::ptrdiff_t(extent.x) * extent.y);
  k.offsets = ex.Input(offsets.data(), offsets.size());
  k.pairCount = pairCount;
  for (int a = 0; a < 3; ++a)
    k.radius[a] = radius[a];
  k.extent = extent;
  ex.Launch(LaunchShape::Cover(extent, { 128, 1, 1 }), k);
  ex.Download(magnitude, k.out, n);
}
} // namespace obscura::kernels
#endif
