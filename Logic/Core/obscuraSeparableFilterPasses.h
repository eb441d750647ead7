// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraSeparableFilterPasses_h
#define obscuraSeparableFilterPasses_h
/** \file
 * \brief The volume passes of Obscura's separable filters (ClampedGaussianImageFilter and
 * SpatialImportanceImageFilter, BoxMeanVarianceImageFilter, BoxMinimumMaximumImageFilter), built on the 1D passes
 * of obscuraSeparablePasses.h, for the filters and for code that needs them on its own buffers (the box moments of
 * an indicator in VolumetricAmbientOcclusionImageFilter, benchmarks).
 *
 * Each runs its passes for a process object (obscuraFilterThreading.h): the filter's threads and work units, each
 * pass a share of its progress, stopped by its AbortGenerateData. Every voxel is computed by the same operations in
 * the same order whatever the partition into work units, so the results are bit-identical for any count. */
#include "obscuraFilterThreading.h"
#include "obscuraSeparablePasses.h"
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

namespace obscura
{
namespace separable
{
/** The three passes of ClampedGaussianImageFilter over a volume of \p size with the half kernels \p kx, \p ky,
 * \p kz (GaussianHalfKernel): out = G*in, or G*in - in when \p subtractInput (the spatial importance of eq. 7.1,
 * subtracted as each voxel's last pass writes it, which saves a pass over two volumes). \p out is allocated, of
 * the same size, and is the only volume written. The passes run for \p filter (obscura::ParallelizeArray): on its
 * threads, each pass a share of its progress, stopped by its AbortGenerateData. */
template <class TIn, class TSize>
void
ClampedGaussianPasses(const TIn * in, const TSize & size, const std::vector<float> & kx, const std::vector<float> & ky,
                      const std::vector<float> & kz, float * out, itk::ProcessObject * filter, bool subtractInput)
{
  const std::size_t nx = size[0], ny = size[1], nz = size[2], slice = nx * ny;
  const std::size_t padding = kx.size() - 1;
  const bool        lastPassXY = kz.size() == 1;
  // x then y on each slice, in thread-local buffers that stay in cache.
  ParallelizeArray(ProgressShare::New(filter, 0.0f, lastPassXY ? 1.0f : 0.5f), 0, nz, [&](itk::SizeValueType z) {
    thread_local std::vector<float> lines, padded;
    lines.resize(slice);
    padded.resize(nx + 2 * padding);
    for (std::size_t y = 0; y < ny; ++y)
      ConvolveLine(in + z * slice + y * nx, nx, kx, lines.data() + y * nx, padded.data());
    float * o = out + z * slice;
    ConvolveRows(lines.data(), nx, ny, nx, ky, o, nx);
    if (lastPassXY && subtractInput)
      for (std::size_t i = 0; i < slice; ++i)
        o[i] -= static_cast<float>(in[z * slice + i]);
  });
  if (lastPassXY)
    return;
  // z in place, one y-row of the volume (nz rows of nx voxels) at a time.
  ParallelizeArray(ProgressShare::New(filter, 0.5f, 1.0f), 0, ny, [&](itk::SizeValueType y) {
    thread_local std::vector<float> column;
    column.resize(nz * nx);
    ConvolveRows(out + y * nx, slice, nz, nx, kz, column.data(), nx);
    for (std::size_t z = 0; z < nz; ++z)
    {
      const float * c = column.data() + z * nx;
      float *       o = out + z * slice + y * nx;
      if (subtractInput)
      {
        const TIn * v = in + z * slice + y * nx;
        for (std::size_t x = 0; x < nx; ++x)
          o[x] = c[x] - static_cast<float>(v[x]);
      }
      else
        std::copy(c, c + nx, o);
    }
  });
}
/** The same on \p threader, with its number of work units, without progress (callers outside a filter). */
template <class TIn, class TSize>
void
ClampedGaussianPasses(const TIn * in, const TSize & size, const std::vector<float> & kx, const std::vector<float> & ky,
                      const std::vector<float> & kz, float * out, itk::MultiThreaderBase * threader, bool subtractInput)
{
  ClampedGaussianPasses(in, size, kx, ky, kz, out, ProgressShare::ForThreader(threader).GetPointer(), subtractInput);
}

/** The passes of BoxMeanVarianceImageFilter over a volume of \p size whose voxel i has the value value(i)
 * (double): the box mean into \p meanOut and, when \p varOut is not null, the box variance into it. The passes run
 * for \p filter (obscura::ParallelizeArray), each a half of its progress. */
template <class Value, class TRadius, class TSize>
void
BoxMomentPasses(Value && value, const TSize & size, const TRadius & r, float * meanOut, float * varOut,
                itk::ProcessObject * filter)
{
  const bool          variance = varOut != nullptr;
  const std::size_t   nx = size[0], ny = size[1], nz = size[2], slice = nx * ny;
  std::vector<double> countX(nx), countY(ny), countZ(nz);
  for (std::size_t i = 0; i < nx; ++i)
    countX[i] = static_cast<double>(WindowCount(i, nx, r[0]));
  for (std::size_t i = 0; i < ny; ++i)
    countY[i] = static_cast<double>(WindowCount(i, ny, r[1]));
  for (std::size_t i = 0; i < nz; ++i)
    countZ[i] = static_cast<double>(WindowCount(i, nz, r[2]));

  // Pass 1, per slice: xy-box sums of d = v - slice mean and d^2 in double.
  ParallelizeArray(ProgressShare::New(filter, 0.0f, 0.5f), 0, nz, [&](itk::SizeValueType z) {
    thread_local std::vector<double>   s1, s2, block1, block2;
    thread_local WindowScratch<double> scratch;
    s1.resize(slice);
    block1.resize(nx * kLineBlock);
    if (variance)
    {
      s2.resize(slice);
      block2.resize(nx * kLineBlock);
    }
    const std::size_t first = z * slice;
    double            total = 0.0;
    for (std::size_t i = 0; i < slice; ++i)
      total += value(first + i);
    const double reference = total / static_cast<double>(slice);
    // x lines eight at a time, interleaved.
    for (std::size_t y0 = 0; y0 < ny; y0 += kLineBlock)
    {
      const std::size_t count = LinesInBlock(y0, ny);
      const std::size_t row0 = first + y0 * nx;
      auto              shifted = [&](std::size_t j, std::size_t x) { return value(row0 + j * nx + x) - reference; };
      GatherLineBlock(nx, count, shifted, block1.data());
      WindowReduceRows<SumOp, kLineBlock>(
        block1.data(), kLineBlock, nx, kLineBlock, r[0], block1.data(), kLineBlock, scratch);
      ScatterLineBlock(block1.data(), nx, count, s1.data() + y0 * nx, nx);
      if (variance)
      {
        GatherLineBlock(
          nx,
          count,
          [&](std::size_t j, std::size_t x) {
            const double d = shifted(j, x);
            return d * d;
          },
          block2.data());
        WindowReduceRows<SumOp, kLineBlock>(
          block2.data(), kLineBlock, nx, kLineBlock, r[0], block2.data(), kLineBlock, scratch);
        ScatterLineBlock(block2.data(), nx, count, s2.data() + y0 * nx, nx);
      }
    }
    WindowReduceRows<SumOp>(s1.data(), nx, ny, nx, r[1], s1.data(), nx, scratch);
    if (variance)
      WindowReduceRows<SumOp>(s2.data(), nx, ny, nx, r[1], s2.data(), nx, scratch);
    for (std::size_t y = 0; y < ny; ++y)
      for (std::size_t x = 0; x < nx; ++x)
      {
        const std::size_t i = y * nx + x;
        const double      n = countX[x] * countY[y];
        const double      m = s1[i] / n; // mean of d
        meanOut[first + i] = static_cast<float>(reference + m - value(first + i));
        if (variance)
          varOut[z * slice + i] = static_cast<float>(std::max(0.0, s2[i] / n - m * m));
      }
  });

  // Pass 2, per y-row, in blocks of x so that the columns being combined stay in cache: combine the xy-boxes
  // along z in double, shifted by each column's mean.
  constexpr std::size_t kBlock = 32;
  ParallelizeArray(ProgressShare::New(filter, 0.5f, 1.0f), 0, ny, [&](itk::SizeValueType y) {
    thread_local std::vector<double>   b, c, a, reference;
    thread_local WindowScratch<double> scratch;
    for (std::size_t x0 = 0; x0 < nx; x0 += kBlock)
    {
      const std::size_t w = std::min(kBlock, nx - x0);
      b.resize(nz * w);
      reference.assign(w, 0.0);
      if (variance)
      {
        a.resize(nz * w);
        c.resize(nz * w);
      }
      for (std::size_t z = 0; z < nz; ++z)
      {
        const std::size_t o = z * slice + y * nx + x0;
        for (std::size_t x = 0; x < w; ++x)
        {
          b[z * w + x] = value(o + x) + static_cast<double>(meanOut[o + x]);
          reference[x] += b[z * w + x];
          if (variance)
            a[z * w + x] = varOut[o + x];
        }
      }
      for (std::size_t x = 0; x < w; ++x)
        reference[x] /= static_cast<double>(nz);
      for (std::size_t z = 0; z < nz; ++z)
        for (std::size_t x = 0; x < w; ++x)
        {
          const double d = b[z * w + x] - reference[x];
          b[z * w + x] = d;
          if (variance)
            c[z * w + x] = d * d;
        }
      WindowReduceRows<SumOp>(b.data(), w, nz, w, r[2], b.data(), w, scratch);
      if (variance)
      {
        WindowReduceRows<SumOp>(a.data(), w, nz, w, r[2], a.data(), w, scratch);
        WindowReduceRows<SumOp>(c.data(), w, nz, w, r[2], c.data(), w, scratch);
      }
      for (std::size_t z = 0; z < nz; ++z)
      {
        const std::size_t o = z * slice + y * nx + x0;
        const double      n = countZ[z];
        for (std::size_t x = 0; x < w; ++x)
        {
          const double m = b[z * w + x] / n;
          meanOut[o + x] = static_cast<float>(reference[x] + m);
          if (variance)
            varOut[o + x] = static_cast<float>(std::max(0.0, a[z * w + x] / n + (c[z * w + x] / n - m * m)));
        }
      }
    }
  });
}
/** The passes of BoxMinimumMaximumImageFilter over a volume \p in of \p size: the minimum over the (2R+1)^3 box
 * (truncated to the volume) into \p lo, the maximum into \p hi, for \p filter (obscura::ParallelizeArray).
 * Voxels equal to \p excluded (none when NaN) are left out: a box of them only gives lo = +inf, hi = -inf (the
 * ends of the rest of a box beside a tie mass, VolumetricAmbientOcclusionImageFilter). */
template <class TIn, class TRadius, class TSize>
void
BoxMinimumMaximumPasses(const TIn * in, const TSize & size, const TRadius & r, float * lo, float * hi,
                        itk::ProcessObject * filter, double excluded = std::numeric_limits<double>::quiet_NaN())
{
  const bool        exclude = !std::isnan(excluded);
  const std::size_t nx = size[0], ny = size[1], nz = size[2], slice = nx * ny;
  // x lines, eight at a time (interleaved), then y rows of each slice; the x results go straight into the
  // outputs, then y runs in place there.
  ParallelizeArray(ProgressShare::New(filter, 0.0f, r[2] == 0 ? 1.0f : 0.5f), 0, nz, [&](itk::SizeValueType z) {
    thread_local std::vector<float>   block, blockHigh, blockMin, blockMax;
    thread_local WindowScratch<float> scratch;
    block.resize(nx * kLineBlock);
    if (exclude)
      blockHigh.resize(nx * kLineBlock);
    blockMin.resize(nx * kLineBlock);
    blockMax.resize(nx * kLineBlock);
    float * smin = lo + z * slice;
    float * smax = hi + z * slice;
    for (std::size_t y0 = 0; y0 < ny; y0 += kLineBlock)
    {
      const std::size_t count = LinesInBlock(y0, ny);
      const auto *      src = in + z * slice + y0 * nx;
      // An excluded voxel is the identity of each reduction: +inf for the minimum, -inf for the maximum.
      auto valueOr = [&](float identity) {
        return [&, identity](std::size_t j, std::size_t x) {
          const auto v = src[j * nx + x];
          return exclude && static_cast<double>(v) == excluded ? identity : static_cast<float>(v);
        };
      };
      constexpr float inf = std::numeric_limits<float>::infinity();
      GatherLineBlock(nx, count, valueOr(inf), block.data());
      const float * high = block.data();
      if (exclude)
      {
        GatherLineBlock(nx, count, valueOr(-inf), blockHigh.data());
        high = blockHigh.data();
      }
      WindowReduceRows<MinOp, kLineBlock>(
        block.data(), kLineBlock, nx, kLineBlock, r[0], blockMin.data(), kLineBlock, scratch);
      WindowReduceRows<MaxOp, kLineBlock>(high, kLineBlock, nx, kLineBlock, r[0], blockMax.data(), kLineBlock, scratch);
      ScatterLineBlock(blockMin.data(), nx, count, smin + y0 * nx, nx);
      ScatterLineBlock(blockMax.data(), nx, count, smax + y0 * nx, nx);
    }
    WindowReduceRows<MinOp>(smin, nx, ny, nx, r[1], smin, nx, scratch);
    WindowReduceRows<MaxOp>(smax, nx, ny, nx, r[1], smax, nx, scratch);
  });
  if (r[2] == 0)
    return;
  ParallelizeArray(ProgressShare::New(filter, 0.5f, 1.0f), 0, ny, [&](itk::SizeValueType y) {
    thread_local WindowScratch<float> scratch;
    WindowReduceRows<MinOp>(lo + y * nx, slice, nz, nx, r[2], lo + y * nx, slice, scratch);
    WindowReduceRows<MaxOp>(hi + y * nx, slice, nz, nx, r[2], hi + y * nx, slice, scratch);
  });
}
} // namespace separable
} // namespace obscura
#endif
