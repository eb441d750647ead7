// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraEntropyRateKernel_h
#define obscuraEntropyRateKernel_h
/** \file
 * \brief The entropy-rate block counting of the most structured view (thesis sec. 4.3-4.4, eq. 4.4): the per-ray
 * work of obscura::EntropyRateEstimator::Count (Logic/ExplodedViews), one thread per ray of one direction's
 * bundle, every direction of a batch in one launch. A thread samples its ray as Count() does (the same double
 * and float operations in the same order; nvcc builds with --fmad=false, and ceil, floor and lround are exact on
 * both sides), codes its L-blocks and (L-1)-blocks with the BlockCoder the CPU counter uses, and adds each to its
 * direction's dense histogram through 64-bit integer atomics: counts are integers, so the histograms, and the
 * entropies the host computes from them in code order, are bit-identical to the CPU's for any thread order. */
#include "obscuraKernelLaunch.h"
#include "obscuraBinIndex.h"
#include "obscuraRayPrimitives.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace obscura::kernels
{
/** Trilinear interpolation in float at a continuous index inside the sampled box [-0.5, n - 0.5], edge voxels
 * extended to the box's faces: the inner loop of the chapter-4 probes (obscura::SampleTrilinear). */
OBSCURA_HD inline float
SampleTrilinear(const float * values, const int size[3], const double ci[3])
{
  const std::size_t sy = std::size_t(size[0]), sz = sy * size[1];
  // floor(ci) for ci > -1 without a libm call: truncation of a positive number.
  int x0 = static_cast<int>(ci[0] + 1.0) - 1, y0 = static_cast<int>(ci[1] + 1.0) - 1,
      z0 = static_cast<int>(ci[2] + 1.0) - 1;
  const float fx = float(ci[0] - x0), fy = float(ci[1] - y0), fz = float(ci[2] - z0);
  const int   x1 = x0 + 1 < size[0] - 1 ? x0 + 1 : size[0] - 1, y1 = y0 + 1 < size[1] - 1 ? y0 + 1 : size[1] - 1,
            z1 = z0 + 1 < size[2] - 1 ? z0 + 1 : size[2] - 1;
  x0 = x0 > 0 ? x0 : 0;
  y0 = y0 > 0 ? y0 : 0;
  z0 = z0 > 0 ? z0 : 0;
  const float *p00 = values + z0 * sz + y0 * sy, *p01 = values + z0 * sz + y1 * sy;
  const float *p10 = values + z1 * sz + y0 * sy, *p11 = values + z1 * sz + y1 * sy;
  const float  c00 = p00[x0] + fx * (p00[x1] - p00[x0]), c01 = p01[x0] + fx * (p01[x1] - p01[x0]);
  const float  c10 = p10[x0] + fx * (p10[x1] - p10[x0]), c11 = p11[x0] + fx * (p11[x1] - p11[x0]);
  const float  c0 = c00 + fy * (c01 - c00), c1 = c10 + fy * (c11 - c10);
  return c0 + fz * (c1 - c0);
}

/** \brief Codes a symbol sequence into base-N block codes: every run of consecutive symbols gives all its L-blocks
 * and (L-1)-blocks (fig. 4.1c), handed to `sink.AddLong(code)` and `sink.AddShort(code)`. The last L-1 symbols are
 * kept as a code and in a ring, so dropping the oldest is a multiply, not a division. */
struct BlockCoder
{
  std::uint64_t bins = 1, shortSpace = 1; ///< N and N^(L-1)
  int           length = 1;
  int           run = 0, pos = 0;
  std::uint64_t shortCode = 0;
  int           ring[64] = {};

  OBSCURA_HD void
  Break()
  {
    run = 0;
    shortCode = 0;
    pos = 0;
  }
  template <class Sink>
  OBSCURA_HD void
  Push(int symbol, Sink & sink)
  {
    const std::uint64_t code = shortCode * bins + std::uint64_t(symbol);
    ++run;
    if (length == 1)
    {
      sink.AddLong(code);
      return;
    }
    std::uint64_t next = code;
    if (run >= length)
    {
      sink.AddLong(code);
      next = code - std::uint64_t(ring[pos]) * shortSpace;
    }
    ring[pos] = symbol;
    pos = pos + 1 == length - 1 ? 0 : pos + 1;
    if (run >= length - 1)
      sink.AddShort(next);
    shortCode = next;
  }
};

/** The volume's grid as the probe needs it (obscura::VolumeGeometry's fields). */
struct EntropyRateGrid
{
  Extent3 extent;
  double  origin[3] = { 0, 0, 0 };
  double  physicalToIndex[9] = { 1, 0, 0, 0, 1, 0, 0, 0, 1 }; ///< row-major
  double  centre[3] = { 0, 0, 0 };                            ///< physical centre of the sampled box
};

/** One direction's bundle: the frame's u and w (physical) and one sample step in index space. */
struct EntropyRateBundle
{
  double u[3] = {}, w[3] = {}, step[3] = {};
};

/** The probe's parameters, resolved as Count() resolves them. */
struct EntropyRateProbe
{
  int                   bins = 32, blockLength = 3;
  double                raySpacing = 1.0;       ///< x, mm
  int                   rays = 1;               ///< n: the bundle is n x n rays
  double                half = 0.0;             ///< 0.5 (n - 1) x
  int                   kMax = 0;               ///< samples k = -kMax ... kMax from the centre plane
  double                low = 0.0, scale = 0.0; ///< symbol = min(N - 1, int((value - low) * scale)), 0 below
  const std::uint16_t * labels = nullptr;       ///< optional mask on the volume's grid (host)
  const std::uint8_t *  selected = nullptr;     ///< 65536 flags by label value (with labels)
};

/** N^L and N^(L-1), the dense histograms' sizes (the caller checks they fit). */
inline void
BlockSpaces(int bins, int length, std::uint64_t & longSpace, std::uint64_t & shortSpace)
{
  longSpace = 1;
  shortSpace = 1;
  for (int i = 0; i < length; ++i)
  {
    if (i < length - 1)
      shortSpace *= std::uint64_t(bins);
    longSpace *= std::uint64_t(bins);
  }
}

/** Shannon entropy in bits of a histogram of integer counts (0 log 0 = 0; 0 for an empty histogram), summed in
 * bin order (host code: log2 is glibc's on both paths, so the rates of equal counts are equal bits). */
template <class T>
double
EntropyOfCounts(const T * counts, std::size_t n)
{
  double total = 0.0;
  for (std::size_t i = 0; i < n; ++i)
    total += double(counts[i]);
  if (!(total > 0.0))
    return 0.0;
  // -sum p log p with p = c / T: a single occupied bin gives exactly 0 (log2 1), never a rounding residue that
  // would make a constant region look divisible.
  double h = 0.0;
  for (std::size_t i = 0; i < n; ++i)
    if (counts[i])
    {
      const double p = double(counts[i]) / total;
      h -= p * std::log2(p);
    }
  return h;
}

/** h = H(X^L) - H(X^{L-1}) of one direction's dense histograms (eq. 4.4); 0 when no L-block was seen. */
inline double
EntropyRateOfCounts(const std::uint64_t * longCounts, const std::uint64_t * shortCounts, int bins, int length)
{
  std::uint64_t longSpace, shortSpace, longTotal = 0;
  BlockSpaces(bins, length, longSpace, shortSpace);
  for (std::uint64_t c = 0; c < longSpace; ++c)
    longTotal += longCounts[c];
  if (!longTotal)
    return 0.0;
  return EntropyOfCounts(longCounts, longSpace) - (length == 1 ? 0.0 : EntropyOfCounts(shortCounts, shortSpace));
}

/** One thread per ray (x, y) of direction z of the batch. */
struct EntropyRateKernel
{
  const float *             values = nullptr;
  const std::uint16_t *     labels = nullptr;
  const std::uint8_t *      selected = nullptr;
  const EntropyRateBundle * bundles = nullptr;     ///< the batch's directions
  unsigned long long *      longCounts = nullptr;  ///< longSpace per direction
  unsigned long long *      shortCounts = nullptr; ///< shortSpace per direction
  unsigned long long *      samples = nullptr;     ///< one per direction
  EntropyRateGrid           grid;
  EntropyRateProbe          probe;
  std::uint64_t             longSpace = 1, shortSpace = 1;
  int                       directions = 0;

  struct Sink
  {
    unsigned long long * longCounts;
    unsigned long long * shortCounts;
    OBSCURA_HD void
    AddLong(std::uint64_t code)
    {
      AtomicAdd(longCounts + code, 1ull);
    }
    OBSCURA_HD void
    AddShort(std::uint64_t code)
    {
      AtomicAdd(shortCounts + code, 1ull);
    }
  };

  OBSCURA_HD void
  operator()(const Index3 & t) const
  {
    if (t.x >= probe.rays || t.y >= probe.rays || t.z >= directions)
      return;
    const EntropyRateBundle & b = bundles[t.z];
    const double              s = t.x * probe.raySpacing - probe.half, r = t.y * probe.raySpacing - probe.half;
    double                    v[3], o[3];
    for (int c = 0; c < 3; ++c)
      v[c] = grid.centre[c] + s * b.u[c] + r * b.w[c] - grid.origin[c];
    for (int row = 0; row < 3; ++row)
      o[row] = grid.physicalToIndex[3 * row] * v[0] + grid.physicalToIndex[3 * row + 1] * v[1] +
               grid.physicalToIndex[3 * row + 2] * v[2];
    const int size[3] = { grid.extent.x, grid.extent.y, grid.extent.z };
    double    t0 = 0.0, t1 = 0.0;
    if (!ClipRayToSampledBox(size, o, b.step, t0, t1))
      return;
    const int          ceil0 = static_cast<int>(ceil(t0)), floor1 = static_cast<int>(floor(t1));
    const int          k0 = ceil0 > -probe.kMax ? ceil0 : -probe.kMax;
    const int          k1 = floor1 < probe.kMax ? floor1 : probe.kMax;
    const std::size_t  sy = std::size_t(size[0]), sz = sy * size[1];
    Sink               sink{ longCounts + longSpace * t.z, shortCounts + shortSpace * t.z };
    BlockCoder         coder;
    unsigned long long raySamples = 0;
    coder.bins = std::uint64_t(probe.bins);
    coder.shortSpace = shortSpace;
    coder.length = probe.blockLength;
    for (int k = k0; k <= k1; ++k)
    {
      const double ci[3] = { o[0] + double(k) * b.step[0], o[1] + double(k) * b.step[1], o[2] + double(k) * b.step[2] };
      if (labels)
      {
        std::size_t at[3];
        for (int a = 0; a < 3; ++a)
          at[a] = std::size_t(NearestIndex(ci[a], size[a]));
        if (!selected[labels[at[0] + at[1] * sy + at[2] * sz]])
        {
          coder.Break();
          continue;
        }
      }
      const double value = (double(SampleTrilinear(values, size, ci)) - probe.low) * probe.scale;
      coder.Push(BinIndex(value, probe.bins), sink);
      ++raySamples;
    }
    if (raySamples)
      AtomicAdd(samples + t.z, raySamples);
  }
};

/** Counts every direction's blocks: `longCounts` (longSpace per direction), `shortCounts` (shortSpace per
 * direction) and `samples` (one per direction), host memory. Directions go in batches whose histograms fit
 * `batchBytes` of scratch. */
template <class Executor>
void
RunEntropyRateCounts(Executor & ex, const EntropyRateGrid & grid, const EntropyRateProbe & probe, const float * volume,
                     int directions, const EntropyRateBundle * bundles, std::uint64_t * longCounts,
                     std::uint64_t * shortCounts, std::uint64_t * samples,
                     std::size_t batchBytes = std::size_t(256) << 20)
{
  const std::size_t n = grid.extent.Count();
  EntropyRateKernel k;
  k.grid = grid;
  k.probe = probe;
  BlockSpaces(probe.bins, probe.blockLength, k.longSpace, k.shortSpace);
  k.values = ex.Input(volume, n);
  k.labels = probe.labels ? ex.Input(probe.labels, n) : nullptr;
  k.selected = probe.labels ? ex.Input(probe.selected, std::size_t(65536)) : nullptr;
  const std::size_t perDirection = (k.longSpace + k.shortSpace + 1) * sizeof(unsigned long long);
  const int         batch = int(std::max<std::size_t>(1, std::min<std::size_t>(directions, batchBytes / perDirection)));
  k.bundles = ex.Input(bundles, std::size_t(directions));
  k.longCounts = ex.template Scratch<unsigned long long>(k.longSpace * batch);
  k.shortCounts = ex.template Scratch<unsigned long long>(k.shortSpace * batch);
  k.samples = ex.template Scratch<unsigned long long>(batch);
  const EntropyRateBundle * all = k.bundles;
  static_assert(sizeof(unsigned long long) == sizeof(std::uint64_t), "64-bit counters");
  for (int first = 0; first < directions; first += batch)
  {
    k.directions = std::min(batch, directions - first);
    k.bundles = all + first;
    if (first > 0)
    {
      ex.Fill(k.longCounts, 0ull, k.longSpace * batch);
      ex.Fill(k.shortCounts, 0ull, k.shortSpace * batch);
      ex.Fill(k.samples, 0ull, std::size_t(batch));
    }
    ex.Launch(LaunchShape::Cover({ probe.rays, probe.rays, k.directions }, { 32, 4, 1 }), k);
    ex.Download(reinterpret_cast<unsigned long long *>(longCounts) + k.longSpace * first,
                k.longCounts,
                k.longSpace * k.directions);
    ex.Download(reinterpret_cast<unsigned long long *>(shortCounts) + k.shortSpace * first,
                k.shortCounts,
                k.shortSpace * k.directions);
    ex.Download(reinterpret_cast<unsigned long long *>(samples) + first, k.samples, std::size_t(k.directions));
  }
}
} // namespace obscura::kernels
#endif
