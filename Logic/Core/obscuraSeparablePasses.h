// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraSeparablePasses_h
#define obscuraSeparablePasses_h
/** \file
 * \brief The 1D passes behind Obscura's separable filters (Gaussian, box minimum/maximum, box moments).
 *
 * Every pass works on n "rows" of `lanes` contiguous values, row i at `in + i * inStride`: a line along x is n
 * rows of one lane; a slice filtered along y is ny rows of nx lanes; a y-row of a volume filtered along z is nz
 * rows of nx lanes (stride nx * ny). The inner loops run over lanes, contiguous in memory, so they vectorise and
 * stream. Each output value is computed by the same operations in the same order whatever the partition of the
 * work, so filters built on these passes are bit-identical for any thread count.
 *
 * Borders: the Gaussian clamps (replicates the edge voxel, thesis sec. 7.3.2); windowed reductions truncate the
 * window to the volume (a box statistic is over the voxels of the box that exist). */
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <limits>
#include <vector>

namespace obscura
{
namespace separable
{
/** Half of a sampled Gaussian of standard deviation \p sigma voxels truncated at \p radius voxels: w[0] is the
 * centre tap, w[k] the weight at +-k, taps sampled at voxel centres and normalised so that w[0] + 2 sum w[k] = 1.
 * Radius 0 is the identity {1}. */
inline std::vector<float>
GaussianHalfKernel(unsigned int radius, double sigma)
{
  if (radius == 0)
    return { 1.0f };
  std::vector<double> w(radius + 1);
  double              sum = 0.0;
  for (unsigned int k = 0; k <= radius; ++k)
  {
    w[k] = std::exp(-0.5 * (k * k) / (sigma * sigma));
    sum += k == 0 ? w[k] : 2.0 * w[k];
  }
  std::vector<float> out(radius + 1);
  for (unsigned int k = 0; k <= radius; ++k)
    out[k] = static_cast<float>(w[k] / sum);
  return out;
}
/** The thesis' kernel of radius \p radius voxels: sigma = radius / 3, truncated at 3 sigma (sec. 7.3.2). */
inline std::vector<float>
GaussianHalfKernel(unsigned int radius)
{
  return GaussianHalfKernel(radius, radius / 3.0);
}

namespace detail
{
using Float4 = float __attribute__((vector_size(16)));
inline Float4
Load4(const float * p)
{
  Float4 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline void
Store4(float * p, Float4 v)
{
  std::memcpy(p, &v, sizeof v);
}

/** o[l] = w[0] c[l] + w[1] (a[1][l] + b[1][l]) + ... + w[r] (a[r][l] + b[r][l]), summed left to right in float, for
 * l in [0, lanes). Sixteen lanes at a time stay in registers across all taps (one load per tap and lane, one
 * store per lane); every lane sees the same operations in the same order as the scalar tail, so the result does
 * not depend on where a lane falls. */
inline void
SymmetricTaps(const float * c, const float * const * a, const float * const * b, const float * w, std::size_t r,
              std::size_t lanes, float * o)
{
  std::size_t l = 0;
  for (; l + 16 <= lanes; l += 16)
  {
    const Float4 w0 = { w[0], w[0], w[0], w[0] };
    Float4 s0 = w0 * Load4(c + l), s1 = w0 * Load4(c + l + 4), s2 = w0 * Load4(c + l + 8), s3 = w0 * Load4(c + l + 12);
    for (std::size_t k = 1; k <= r; ++k)
    {
      const Float4  wk = { w[k], w[k], w[k], w[k] };
      const float * pa = a[k] + l;
      const float * pb = b[k] + l;
      s0 += wk * (Load4(pa) + Load4(pb));
      s1 += wk * (Load4(pa + 4) + Load4(pb + 4));
      s2 += wk * (Load4(pa + 8) + Load4(pb + 8));
      s3 += wk * (Load4(pa + 12) + Load4(pb + 12));
    }
    Store4(o + l, s0);
    Store4(o + l + 4, s1);
    Store4(o + l + 8, s2);
    Store4(o + l + 12, s3);
  }
  for (; l < lanes; ++l)
  {
    float sum = w[0] * c[l];
    for (std::size_t k = 1; k <= r; ++k)
      sum += w[k] * (a[k][l] + b[k][l]);
    o[l] = sum;
  }
}
} // namespace detail

/** Convolves one line of \p n values with a symmetric kernel, clamped borders. \p padded is scratch of at least
 * n + 2R floats; \p in may be of any arithmetic type. */
template <class TIn>
inline void
ConvolveLine(const TIn * in, std::size_t n, const std::vector<float> & half, float * out, float * padded)
{
  const std::size_t r = half.size() - 1;
  for (std::size_t i = 0; i < r; ++i)
  {
    padded[i] = static_cast<float>(in[0]);
    padded[r + n + i] = static_cast<float>(in[n - 1]);
  }
  for (std::size_t i = 0; i < n; ++i)
    padded[r + i] = static_cast<float>(in[i]);
  const float *              c = padded + r;
  std::vector<const float *> a(r + 1), b(r + 1);
  for (std::size_t k = 1; k <= r; ++k)
  {
    a[k] = c - k;
    b[k] = c + k;
  }
  detail::SymmetricTaps(c, a.data(), b.data(), half.data(), r, n, out);
}

/** Convolves across rows (see the file comment) with a symmetric kernel, clamped borders. \p out must not
 * alias \p in. */
inline void
ConvolveRows(const float * in, std::ptrdiff_t inStride, std::size_t n, std::size_t lanes,
             const std::vector<float> & half, float * out, std::ptrdiff_t outStride)
{
  const std::ptrdiff_t       r = static_cast<std::ptrdiff_t>(half.size()) - 1;
  const std::ptrdiff_t       last = static_cast<std::ptrdiff_t>(n) - 1;
  std::vector<const float *> a(r + 1), b(r + 1);
  for (std::ptrdiff_t i = 0; i <= last; ++i)
  {
    for (std::ptrdiff_t k = 1; k <= r; ++k)
    {
      a[k] = in + std::max<std::ptrdiff_t>(i - k, 0) * inStride;
      b[k] = in + std::min<std::ptrdiff_t>(i + k, last) * inStride;
    }
    detail::SymmetricTaps(in + i * inStride, a.data(), b.data(), half.data(), r, lanes, out + i * outStride);
  }
}

struct MinOp
{
  template <class T>
  static T
  Identity()
  {
    return std::numeric_limits<T>::infinity();
  }
  template <class T>
  static T
  Apply(T a, T b)
  {
    return std::min(a, b);
  }
};
struct MaxOp
{
  template <class T>
  static T
  Identity()
  {
    return -std::numeric_limits<T>::infinity();
  }
  template <class T>
  static T
  Apply(T a, T b)
  {
    return std::max(a, b);
  }
};
struct SumOp
{
  template <class T>
  static T
  Identity()
  {
    return T(0);
  }
  template <class T>
  static T
  Apply(T a, T b)
  {
    return a + b;
  }
};

/** Scratch for WindowReduceRows: two buffers of (n + 2R) * lanes values. */
template <class T>
struct WindowScratch
{
  std::vector<T> g, h;
  void
  Reserve(std::size_t n, std::size_t lanes, unsigned int radius)
  {
    const std::size_t size = (n + 2 * radius) * lanes;
    if (g.size() < size)
    {
      g.resize(size);
      h.resize(size);
    }
  }
};

/** Reduces every window [i - R, i + R] (truncated to [0, n)) of rows with Op (min, max or sum), in O(1) per value
 * whatever R: van Herk / Gil-Werman. The padded sequence (R identity rows on each side) is cut into blocks of
 * w = 2R + 1 rows; g holds running reductions from each block's start, h from each block's end, and a window
 * starting at padded row j is h[j] (+) g[j + 2R] (one block only when j starts a block, which keeps sums exact
 * for a non-idempotent Op). A sum thus adds at most 2w terms, each partial sum over one block: the rounding
 * of a long running or prefix sum never arises. g and h are complete before any output is written, so \p out
 * may be \p in (in-place). Each lane sees the same operations whatever the number of lanes; \p FixedLanes, when
 * not 0, is the lane count known at compile time (the interleaved line blocks of GatherLineBlock vectorise then). */
template <class Op, std::size_t FixedLanes = 0, class T>
inline void
WindowReduceRows(const T * in, std::ptrdiff_t inStride, std::size_t n, std::size_t laneCount, unsigned int radius,
                 T * out, std::ptrdiff_t outStride, WindowScratch<T> & scratch)
{
  const std::size_t lanes = FixedLanes ? FixedLanes : laneCount;
  if (radius == 0)
  {
    if (out != in)
      for (std::size_t i = 0; i < n; ++i)
        std::copy(in + i * inStride, in + i * inStride + lanes, out + i * outStride);
    return;
  }
  scratch.Reserve(n, lanes, radius);
  const std::size_t w = 2 * radius + 1, m = n + 2 * radius;
  T *               g = scratch.g.data();
  T *               h = scratch.h.data();
  const T           identity = Op::template Identity<T>();
  auto              padding = [&](std::size_t j) { return j < radius || j >= radius + n; };
  auto              rowOf = [&](std::size_t j) { return in + (j - radius) * inStride; };
  for (std::size_t j = 0, phase = 0; j < m; ++j, phase = phase + 1 == w ? 0 : phase + 1)
  {
    T * gj = g + j * lanes;
    if (phase == 0)
    {
      if (padding(j))
        std::fill(gj, gj + lanes, identity);
      else
        std::copy(rowOf(j), rowOf(j) + lanes, gj);
    }
    else
    {
      const T * gp = gj - lanes;
      if (padding(j))
        std::copy(gp, gp + lanes, gj);
      else
      {
        const T * a = rowOf(j);
        for (std::size_t l = 0; l < lanes; ++l)
          gj[l] = Op::Apply(gp[l], a[l]);
      }
    }
  }
  for (std::size_t j = m, phase = (m - 1) % w; j-- > 0; phase = phase == 0 ? w - 1 : phase - 1)
  {
    T * hj = h + j * lanes;
    if (phase == w - 1 || j == m - 1)
    {
      if (padding(j))
        std::fill(hj, hj + lanes, identity);
      else
        std::copy(rowOf(j), rowOf(j) + lanes, hj);
    }
    else
    {
      const T * hn = hj + lanes;
      if (padding(j))
        std::copy(hn, hn + lanes, hj);
      else
      {
        const T * a = rowOf(j);
        for (std::size_t l = 0; l < lanes; ++l)
          hj[l] = Op::Apply(a[l], hn[l]);
      }
    }
  }
  for (std::size_t i = 0, phase = 0; i < n; ++i, phase = phase + 1 == w ? 0 : phase + 1) // padded window [i, i + 2R]
  {
    T *       o = out + i * outStride;
    const T * hi = h + i * lanes;
    const T * gi = g + (i + 2 * radius) * lanes;
    if (phase == 0)
      std::copy(hi, hi + lanes, o);
    else
      for (std::size_t l = 0; l < lanes; ++l)
        o[l] = Op::Apply(hi[l], gi[l]);
  }
}

/** Lines along x processed kLineBlock at a time: rows y0 ... y0 + 7 of a slice interleaved as t[x * 8 + j], so
 * a pass along x becomes a pass across rows of 8 lanes (vectorised) instead of 8 scalar lines. Past the last
 * row the block repeats it (those lanes are computed and dropped). */
constexpr std::size_t kLineBlock = 8;
inline std::size_t
LinesInBlock(std::size_t y0, std::size_t ny)
{
  return std::min(kLineBlock, ny - y0);
}
/** t[x * 8 + j] = value(min(j, count - 1), x) for x < nx. */
template <class T, class Value>
inline void
GatherLineBlock(std::size_t nx, std::size_t count, Value && value, T * t)
{
  for (std::size_t x = 0; x < nx; ++x)
    for (std::size_t j = 0; j < kLineBlock; ++j)
      t[x * kLineBlock + j] = value(std::min(j, count - 1), x);
}
/** rows[j * rowStride + x] = t[x * 8 + j] for j < count. */
template <class T, class TOut>
inline void
ScatterLineBlock(const T * t, std::size_t nx, std::size_t count, TOut * rows, std::size_t rowStride)
{
  for (std::size_t j = 0; j < count; ++j)
    for (std::size_t x = 0; x < nx; ++x)
      rows[j * rowStride + x] = static_cast<TOut>(t[x * kLineBlock + j]);
}

/** Per-axis radius in voxels for a radius of \p millimetres on a grid of \p spacing: the nearest whole number of
 * voxels on each axis (a sphere in mm is an ellipsoid in voxels when the spacing is not cubic). */
template <class TRadius, class TSpacing>
inline TRadius
RadiusFromMillimetres(const TSpacing & spacing, double millimetres)
{
  TRadius radius;
  for (unsigned int d = 0; d < TRadius::Dimension; ++d)
    radius[d] = static_cast<typename TRadius::SizeValueType>(std::lround(std::max(0.0, millimetres / spacing[d])));
  return radius;
}

/** Number of indices of [i - R, i + R] inside [0, n). */
inline std::size_t
WindowCount(std::size_t i, std::size_t n, unsigned int radius)
{
  const std::size_t lo = i > radius ? i - radius : 0;
  const std::size_t hi = std::min(i + radius, n - 1);
  return hi - lo + 1;
}
} // namespace separable
} // namespace obscura
#endif
