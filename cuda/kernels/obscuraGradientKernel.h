// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraGradientKernel_h
#define obscuraGradientKernel_h
/** \file
 * \brief The renderer's central-difference gradient, one thread per voxel: the per-thread work of
 * itk::CentralDifferenceGradientImageFilter (Logic/RayCasting), the same operations in the same order, so the
 * emulated and the device runs give its bits (nvcc builds with --fmad=false). */
#include "obscuraKernelLaunch.h"

namespace obscura::kernels
{
/** A volume's grid as the gradient needs it: extent, spacing (mm) and the direction matrix (row-major). */
struct GradientGrid
{
  Extent3 extent;
  double  spacing[3] = { 1.0, 1.0, 1.0 };
  double  direction[9] = { 1, 0, 0, 0, 1, 0, 0, 0, 1 };
};

struct CentralDifferenceGradientKernel
{
  const float * input = nullptr;
  float *       output = nullptr; ///< 3 floats per voxel (x, y, z), buffer order
  Extent3       extent;
  double        minus[3] = {}, plus[3] = {};
  double        direction[9] = {};
  bool          identity = true;

  OBSCURA_HD void
  operator()(const Index3 & i) const
  {
    if (!extent.Contains(i))
      return;
    // Neighbours clamped to the image (zero-flux Neumann), as the filter does.
    const int xm = i.x > 0 ? i.x - 1 : i.x, xp = i.x + 1 < extent.x ? i.x + 1 : i.x;
    const int ym = i.y > 0 ? i.y - 1 : i.y, yp = i.y + 1 < extent.y ? i.y + 1 : i.y;
    const int zm = i.z > 0 ? i.z - 1 : i.z, zp = i.z + 1 < extent.z ? i.z + 1 : i.z;
    double    gx = 0.0, gy = 0.0, gz = 0.0;
    gx += minus[0] * input[extent.Offset(xm, i.y, i.z)];
    gx += plus[0] * input[extent.Offset(xp, i.y, i.z)];
    gy += minus[1] * input[extent.Offset(i.x, ym, i.z)];
    gy += plus[1] * input[extent.Offset(i.x, yp, i.z)];
    gz += minus[2] * input[extent.Offset(i.x, i.y, zm)];
    gz += plus[2] * input[extent.Offset(i.x, i.y, zp)];
    const float g[3] = { static_cast<float>(gx), static_cast<float>(gy), static_cast<float>(gz) };
    float *     out = output + 3 * extent.Offset(i.x, i.y, i.z);
    for (int a = 0; a < 3; ++a)
    {
      if (identity) // ITK's rotation by the identity, from +0: a difference rounded to -0 (denormals) becomes +0
        out[a] = g[a] + 0.0f;
      else
      {
        double sum = 0.0;
        for (int j = 0; j < 3; ++j)
          sum += direction[3 * a + j] * g[j];
        out[a] = static_cast<float>(sum);
      }
    }
  }
};

/** The whole job on one executor: upload, one launch, download into `gradient` (3 floats per voxel). */
template <class Executor>
void
RunCentralDifferenceGradient(Executor & ex, const GradientGrid & grid, const float * volume, float * gradient)
{
  const std::size_t               n = grid.extent.Count();
  CentralDifferenceGradientKernel k;
  k.input = ex.Input(volume, n);
  k.output = ex.OutputFor(gradient, 3 * n);
  k.extent = grid.extent;
  for (int a = 0; a < 3; ++a)
  {
    // The filter's coefficients: DerivativeOperator's (-0.5, 0, 0.5) scaled in double, stored as float.
    const double scale = 1.0 / grid.spacing[a];
    k.minus[a] = static_cast<float>(-0.5f * scale);
    k.plus[a] = static_cast<float>(0.5f * scale);
  }
  for (int j = 0; j < 9; ++j)
  {
    k.direction[j] = grid.direction[j];
    k.identity = k.identity && grid.direction[j] == (j % 4 == 0 ? 1.0 : 0.0);
  }
  ex.Launch(LaunchShape::Cover(grid.extent, { 128, 1, 1 }), k);
  ex.Download(gradient, k.output, 3 * n);
}
} // namespace obscura::kernels
#endif
