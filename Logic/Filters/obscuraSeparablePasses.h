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
#include <limits>
#include <vector>

namespace obscura
{
namespace separable
{
/** Half of a Gaussian kernel of radius \p radius voxels: w[0] is the centre tap, w[k] the weight at +-k.
 * sigma = radius / 3, taps sampled at voxel centres and normalised so that w[0] + 2 sum w[k] = 1 (sec. 7.3.2).
 * Radius 0 is the identity {1}. */
inline std::vector<float>
GaussianHalfKernel(unsigned int radius)
{
  if (radius == 0)
    return { 1.0f };
  const double sigma = radius / 3.0;
  std::vector<double> w(radius + 1);
  double sum = 0.0;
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
  const float * c = padded + r;
  const float w0 = half[0];
  for (std::size_t i = 0; i < n; ++i)
    out[i] = w0 * c[i];
  for (std::size_t k = 1; k <= r; ++k) // k outer, i inner: a vector loop per tap, same order for every voxel
  {
    const float wk = half[k];
    for (std::size_t i = 0; i < n; ++i)
      out[i] += wk * (c[i - k] + c[i + k]);
  }
}

/** Convolves across rows (see the file comment) with a symmetric kernel, clamped borders. \p out must not
 * alias \p in. */
inline void
ConvolveRows(const float * in, std::ptrdiff_t inStride, std::size_t n, std::size_t lanes,
             const std::vector<float> & half, float * out, std::ptrdiff_t outStride)
{
  const std::ptrdiff_t r = static_cast<std::ptrdiff_t>(half.size()) - 1;
  const std::ptrdiff_t last = static_cast<std::ptrdiff_t>(n) - 1;
  for (std::ptrdiff_t i = 0; i <= last; ++i)
  {
    float * o = out + i * outStride;
    const float * c = in + i * inStride;
    const float w0 = half[0];
    for (std::size_t l = 0; l < lanes; ++l)
      o[l] = w0 * c[l];
    for (std::ptrdiff_t k = 1; k <= r; ++k)
    {
      const float * a = in + std::max<std::ptrdiff_t>(i - k, 0) * inStride;
      const float * b = in + std::min<std::ptrdiff_t>(i + k, last) * inStride;
      const float wk = half[k];
      for (std::size_t l = 0; l < lanes; ++l)
        o[l] += wk * (a[l] + b[l]);
    }
  }
}

struct MinOp
{
  template <class T>
  static T Identity() { return std::numeric_limits<T>::infinity(); }
  template <class T>
  static T Apply(T a, T b) { return std::min(a, b); }
};
struct MaxOp
{
  template <class T>
  static T Identity() { return -std::numeric_limits<T>::infinity(); }
  template <class T>
  static T Apply(T a, T b) { return std::max(a, b); }
};
struct SumOp
{
  template <class T>
  static T Identity() { return T(0); }
  template <class T>
  static T Apply(T a, T b) { return a + b; }
};

/** Scratch for WindowReduceRows: two buffers of (n + 2R) * lanes values. */
template <class T>
struct WindowScratch
{
  std::vector<T> g, h;
  void Reserve(std::size_t n, std::size_t lanes, unsigned int radius)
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
 * may be \p in (in-place). */
template <class Op, class T>
inline void
WindowReduceRows(const T * in, std::ptrdiff_t inStride, std::size_t n, std::size_t lanes, unsigned int radius,
                 T * out, std::ptrdiff_t outStride, WindowScratch<T> & scratch)
{
  if (radius == 0)
  {
    if (out != in)
      for (std::size_t i = 0; i < n; ++i)
        std::copy(in + i * inStride, in + i * inStride + lanes, out + i * outStride);
    return;
  }
  scratch.Reserve(n, lanes, radius);
  const std::size_t w = 2 * radius + 1, m = n + 2 * radius;
  T * g = scratch.g.data();
  T * h = scratch.h.data();
  const T identity = Op::template Identity<T>();
  auto row = [&](std::size_t j, std::size_t l) -> T {
    return (j < radius || j >= radius + n) ? identity : in[(j - radius) * inStride + l];
  };
  for (std::size_t j = 0; j < m; ++j)
  {
    T * gj = g + j * lanes;
    if (j % w == 0)
      for (std::size_t l = 0; l < lanes; ++l)
        gj[l] = row(j, l);
    else
    {
      const T * gp = gj - lanes;
      if (j < radius || j >= radius + n)
        for (std::size_t l = 0; l < lanes; ++l)
          gj[l] = gp[l];
      else
      {
        const T * a = in + (j - radius) * inStride;
        for (std::size_t l = 0; l < lanes; ++l)
          gj[l] = Op::Apply(gp[l], a[l]);
      }
    }
  }
  for (std::size_t j = m; j-- > 0;)
  {
    T * hj = h + j * lanes;
    if (j % w == w - 1 || j == m - 1)
      for (std::size_t l = 0; l < lanes; ++l)
        hj[l] = row(j, l);
    else
    {
      const T * hn = hj + lanes;
      if (j < radius || j >= radius + n)
        for (std::size_t l = 0; l < lanes; ++l)
          hj[l] = hn[l];
      else
      {
        const T * a = in + (j - radius) * inStride;
        for (std::size_t l = 0; l < lanes; ++l)
          hj[l] = Op::Apply(a[l], hn[l]);
      }
    }
  }
  for (std::size_t i = 0; i < n; ++i) // output i: padded window [i, i + 2R]
  {
    T * o = out + i * outStride;
    const T * hi = h + i * lanes;
    const T * gi = g + (i + 2 * radius) * lanes;
    if (i % w == 0)
      for (std::size_t l = 0; l < lanes; ++l)
        o[l] = hi[l];
    else
      for (std::size_t l = 0; l < lanes; ++l)
        o[l] = Op::Apply(hi[l], gi[l]);
  }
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
