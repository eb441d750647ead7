// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraGaussianKernel_h
#define obscuraGaussianKernel_h
/** \file
 * \brief The clamped Gaussian's passes (ClampedGaussianImageFilter, SpatialImportanceImageFilter), the one source
 * of the CPU and the GPU: x and y in one kernel per column (the x taps of the column's rows kept in its thread
 * scratch), then z in place per z column. Each voxel is w0 c + w1 (a1 + b1) + ... in float, neighbours clamped.
 * \sa obscuraSeparableLines.h */
#include "obscuraSeparableLines.h"

#include <cstring>

namespace obscura::kernels
{
/** o[l] = w[0] c[l] + w[1] (a1[l] + b1[l]) + ... + w[r] (ar[l] + br[l]), summed left to right in float, minus
 * subtract[l] when given, for l in [0, lanes); rows(k, a, b) sets the rows of the neighbours at -k and +k. On the
 * host sixteen lanes at a time stay in registers across all taps; every lane sees the same operations as the
 * scalar tail (all that nvcc compiles), so the result does not depend on where a lane falls. */
template <class Rows>
OBSCURA_HD void
SymmetricTaps(const float * c, const Rows & rows, const float * w, int r, int lanes, const float * subtract, float * o)
{
  int l = 0;
#if !defined(__CUDACC__)
  typedef float Float4 __attribute__((vector_size(16)));
  auto          load = [](const float * p) {
    Float4 v;
    std::memcpy(&v, p, sizeof v);
    return v;
  };
  for (; l + 16 <= lanes; l += 16)
  {
    const Float4 w0 = { w[0], w[0], w[0], w[0] };
    Float4 s0 = w0 * load(c + l), s1 = w0 * load(c + l + 4), s2 = w0 * load(c + l + 8), s3 = w0 * load(c + l + 12);
    for (int k = 1; k <= r; ++k)
    {
      const Float4  wk = { w[k], w[k], w[k], w[k] };
      const float * pa;
      const float * pb;
      rows(k, pa, pb);
      pa += l;
      pb += l;
      s0 += wk * (load(pa) + load(pb));
      s1 += wk * (load(pa + 4) + load(pb + 4));
      s2 += wk * (load(pa + 8) + load(pb + 8));
      s3 += wk * (load(pa + 12) + load(pb + 12));
    }
    if (subtract)
    {
      s0 -= load(subtract + l);
      s1 -= load(subtract + l + 4);
      s2 -= load(subtract + l + 8);
      s3 -= load(subtract + l + 12);
    }
    std::memcpy(o + l, &s0, sizeof s0);
    std::memcpy(o + l + 4, &s1, sizeof s1);
    std::memcpy(o + l + 8, &s2, sizeof s2);
    std::memcpy(o + l + 12, &s3, sizeof s3);
  }
#endif
  for (; l < lanes; ++l)
  {
    float sum = w[0] * c[l];
    for (int k = 1; k <= r; ++k)
    {
      const float * pa;
      const float * pb;
      rows(k, pa, pb);
      sum += w[k] * (pa[l] + pb[l]);
    }
    o[l] = subtract ? sum - subtract[l] : sum;
  }
}

/** Index \p q clamped to [0, n). */
OBSCURA_HD inline int
ClampIndex(int q, int n)
{
  return q < 0 ? 0 : q > n - 1 ? n - 1 : q;
}

/** The taps along a column of \p n rows of \p lanes values, row i at column + (r + i) stride with r = \p radius rows
 * of room on each side: the room filled with copies of the end rows (the clamp), then row i's taps into
 * out + i outStride, minus subtract + i outStride when given. */
OBSCURA_HD inline void
ColumnTaps(float * column, int n, std::size_t stride, int lanes, const float * w, int radius, const float * subtract,
           float * out, std::size_t outStride)
{
  for (int i = 0; i < radius; ++i)
    for (int l = 0; l < lanes; ++l)
    {
      column[i * stride + l] = column[radius * stride + l];
      column[(radius + n + i) * stride + l] = column[(radius + n - 1) * stride + l];
    }
  for (int i = 0; i < n; ++i)
  {
    const float * c = column + (radius + i) * stride;
    auto          rows = [c, stride](int k, const float *& a, const float *& b) {
      a = c - k * stride;
      b = c + k * stride;
    };
    SymmetricTaps(c, rows, w, radius, lanes, subtract ? subtract + i * outStride : nullptr, out + i * outStride);
  }
}

/** The clamped Gaussian's x and y passes, one thread per column (x, z) of the volume (LineThreads of axis 1): the
 * x taps of every row of the column into its thread scratch (ny values), then the y taps from there into
 * \p output (minus \p subtract's voxel when given: the spatial importance, when z is not filtered). Lanes read each
 * row's clamped values once into thread scratch (2R + 1 values per thread after the column). */
struct GaussianXYKernel : LineKernel<GaussianXYKernel>
{
  static constexpr int kLanes = 64;
  const float *        input = nullptr;
  const float *        weights[2] = { nullptr, nullptr }; ///< the half kernels of x and y, radius + 1 taps
  const float *        subtract = nullptr;
  float *              output = nullptr;
  ThreadScratch<float> scratch; ///< ny + 2 Ry + 2 Rx + 1 values per column
  LineThreads          lines;   ///< axis 1
  int                  radius[2] = { 0, 0 };

  static std::size_t
  ScratchValues(const Extent3 & extent, int radiusX, int radiusY)
  {
    return static_cast<std::size_t>(extent.y) + 2 * radiusY + 2 * radiusX + 1;
  }
  template <int W>
  OBSCURA_HD void
  Chunk(const Index3 & first, int lanes) const
  {
    const std::size_t threads = scratch.threads;
    const Extent3 &   e = lines.extent;
    const int         x0 = first.x, z = first.y, nx = e.x, ny = e.y, rx = radius[0], ry = radius[1];
    // Lane values side by side on the CPU (threads == W), a GPU thread's interleaved.
    const std::size_t stride = W == 1 ? threads : W, step = W == 1 ? threads : 1;
    float *           column = scratch.For(first.y * lines.RowThreads() + first.x);       // ny + 2 Ry rows
    float *           padded = column + (static_cast<std::size_t>(ny) + 2 * ry) * stride; // lanes + 2 Rx values
    const float *     c = padded + rx * step;
    auto              xTaps = [c, step](int k, const float *& a, const float *& b) {
      a = c - k * step;
      b = c + k * step;
    };
    const int inside = x0 - rx < 0 ? rx - x0 : 0, past = x0 + lanes + rx - nx, count = lanes + 2 * rx;
    const int end = past > 0 ? count - past : count; // padded[i] for i in [inside, end) is row[x0 - rx + i]
    for (int y = 0; y < ny; ++y)
    {
      const float * row = input + e.Offset(0, y, z);
      for (int i = 0; i < inside; ++i)
        padded[i * step] = row[0];
      for (int i = inside; i < end; ++i)
        padded[i * step] = row[x0 - rx + i];
      for (int i = end; i < count; ++i)
        padded[i * step] = row[nx - 1];
      SymmetricTaps(c, xTaps, weights[0], rx, lanes, nullptr, column + (ry + y) * stride);
    }
    const std::size_t self = e.Offset(x0, 0, z);
    ColumnTaps(column,
               ny,
               stride,
               lanes,
               weights[1],
               ry,
               subtract ? subtract + self : nullptr,
               output + self,
               static_cast<std::size_t>(nx));
  }
};

/** The clamped Gaussian's z pass in place in \p values, one thread per z column (x, y) (LineThreads of axis 2): the
 * column into its thread scratch (nz values), then its taps back, minus \p subtract's voxel when given (the
 * spatial importance). */
struct GaussianZKernel : LineKernel<GaussianZKernel>
{
  static constexpr int kLanes = 64;
  float *              values = nullptr;
  const float *        weights = nullptr; ///< the half kernel of z, radius + 1 taps
  const float *        subtract = nullptr;
  ThreadScratch<float> scratch; ///< nz + 2 Rz values per column
  LineThreads          lines;   ///< axis 2
  int                  radius = 0;

  template <int W>
  OBSCURA_HD void
  Chunk(const Index3 & first, int lanes) const
  {
    const std::size_t threads = scratch.threads;
    const std::size_t stride = W == 1 ? threads : W; // lane values side by side on the CPU, interleaved on a GPU
    const int         nz = lines.extent.z;
    const std::size_t start = lines.Start(first.x, first.y), slice = lines.Stride();
    float *           column = scratch.For(first.y * lines.RowThreads() + first.x); // nz + 2 Rz rows
    for (int z = 0; z < nz; ++z)
      for (int l = 0; l < lanes; ++l)
        column[(radius + z) * stride + l] = values[start + z * slice + l];
    ColumnTaps(
      column, nz, stride, lanes, weights, radius, subtract ? subtract + start : nullptr, values + start, slice);
  }
};

/** The launches of ClampedGaussianOn for \p radius (a share of progress each). */
inline int
ClampedGaussianLaunches(const int radius[3])
{
  return radius[2] == 0 ? 1 : 2;
}

/** The clamped Gaussian (minus the input when \p subtractInput) of \p volume (a device buffer of the executor)
 * into \p output (a device buffer), with the half kernels \p half[a] of radius[a] + 1 taps (device buffers):
 * x and y per column into \p output, then z (when its radius is not 0) in place, the difference on the last
 * pass. */
template <class Executor>
void
ClampedGaussianOn(Executor & ex, const Extent3 & extent, const float * volume, const float * const half[3],
                  const int radius[3], bool subtractInput, float * output)
{
  const bool               lastPassXY = radius[2] == 0;
  const LineThreads        columns[2] = { { extent, 1 }, { extent, 2 } };
  const std::size_t        xyValues = GaussianXYKernel::ScratchValues(extent, radius[0], radius[1]);
  const LineScratch<float> memory =
    LineScratchMemory<float>(ex, columns, lastPassXY ? 1 : 2, [&](const LineThreads & c) {
      return c.axis == 1 ? xyValues : std::size_t(c.Length() + 2 * radius[2]);
    });
  GaussianXYKernel xy;
  xy.input = volume;
  xy.weights[0] = half[0];
  xy.weights[1] = half[1];
  xy.radius[0] = radius[0];
  xy.radius[1] = radius[1];
  xy.lines = columns[0];
  xy.scratch = memory.For(columns[0], xyValues);
  xy.subtract = subtractInput && lastPassXY ? volume : nullptr;
  xy.output = output;
  LaunchLines(ex, xy);
  if (lastPassXY)
  {
    ReleaseLineScratch(ex, memory);
    return;
  }
  GaussianZKernel z;
  z.values = output;
  z.weights = half[2];
  z.radius = radius[2];
  z.lines = columns[1];
  z.scratch = memory.For(columns[1], static_cast<std::size_t>(extent.z + 2 * radius[2]));
  z.subtract = subtractInput ? volume : nullptr;
  LaunchLines(ex, z);
  ReleaseLineScratch(ex, memory);
}

/** The whole Gaussian on one executor: uploads, the passes, download into \p output (host memory). */
template <class Executor>
void
RunClampedGaussian(Executor & ex, const Extent3 & extent, const float * volume, const float * const half[3],
                   const int radius[3], bool subtractInput, float * output)
{
  const std::size_t n = extent.Count();
  const float *     in = ex.Input(volume, n);
  const float *     taps[3];
  for (int a = 0; a < 3; ++a)
    taps[a] = ex.Input(half[a], static_cast<std::size_t>(radius[a]) + 1);
  float * out = ex.OutputFor(output, n);
  ClampedGaussianOn(ex, extent, in, taps, radius, subtractInput, out);
  ex.Download(output, out, n);
}
} // namespace obscura::kernels
#endif
