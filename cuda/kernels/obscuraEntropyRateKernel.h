// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraEntropyRateKernel_h
#define obscuraEntropyRateKernel_h
/** \file
 * \brief The entropy-rate block counting of the most structured view (thesis sec. 4.3-4.4, eq. 4.4): the one
 * source of obscura::EntropyRateEstimator's counts on every device. A ray (EntropyRateRay) is sampled with the
 * same double and float operations in the same order wherever it runs (nvcc builds with --fmad=false, and ceil,
 * floor and lround are exact on both sides) and its L-blocks and (L-1)-blocks are coded by BlockCoder. On the CPU
 * one thread counts one direction's bundle into its own counter (EntropyRateDirectionKernel); on the GPU one
 * thread per ray adds each block to its direction's dense histogram through 64-bit integer atomics
 * (EntropyRateKernel). Counts are integers, so the histograms, and the entropies the host computes from them in
 * code order, are the same bits for any thread order. */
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

/** \brief One ray of a direction's bundle: its origin on the centre plane, clipping, the samples k = k0 ... k1
 * (trilinear, quantised to the probe's bins; with a mask, a sample whose nearest voxel is not selected breaks the
 * sequence), coded into blocks by a BlockCoder of its own and handed to `sink` (AddLong, AddShort). */
struct EntropyRateRay
{
  const float *         values = nullptr;
  const std::uint16_t * labels = nullptr;
  const std::uint8_t *  selected = nullptr;
  EntropyRateGrid       grid;
  EntropyRateProbe      probe;
  std::uint64_t         shortSpace = 1; ///< N^(L-1)

  /** The samples of ray (i, j) of bundle b. */
  template <class Sink>
  OBSCURA_HD unsigned long long
  Count(const EntropyRateBundle & b, int i, int j, Sink & sink) const
  {
    const double s = i * probe.raySpacing - probe.half, r = j * probe.raySpacing - probe.half;
    double       v[3], o[3];
    for (int c = 0; c < 3; ++c)
      v[c] = grid.centre[c] + s * b.u[c] + r * b.w[c] - grid.origin[c];
    for (int row = 0; row < 3; ++row)
      o[row] = grid.physicalToIndex[3 * row] * v[0] + grid.physicalToIndex[3 * row + 1] * v[1] +
               grid.physicalToIndex[3 * row + 2] * v[2];
    const int size[3] = { grid.extent.x, grid.extent.y, grid.extent.z };
    double    t0 = 0.0, t1 = 0.0;
    if (!ClipRayToSampledBox(size, o, b.step, t0, t1))
      return 0;
    // Samples k step from the centre plane inside the box [t0, t1]: clipped exactly, so no per-sample box test.
    const int          ceil0 = static_cast<int>(ceil(t0)), floor1 = static_cast<int>(floor(t1));
    const int          k0 = ceil0 > -probe.kMax ? ceil0 : -probe.kMax;
    const int          k1 = floor1 < probe.kMax ? floor1 : probe.kMax;
    const std::size_t  sy = std::size_t(size[0]), sz = sy * size[1];
    BlockCoder         coder;
    unsigned long long samples = 0;
    coder.bins = std::uint64_t(probe.bins);
    coder.shortSpace = shortSpace;
    coder.length = probe.blockLength;
    // The loop's inputs as locals: the sink's stores cannot alias them, so they stay in registers.
    const float *         volume = values;
    const std::uint16_t * mask = labels;
    const std::uint8_t *  keep = selected;
    const double          low = probe.low, scale = probe.scale, step[3] = { b.step[0], b.step[1], b.step[2] };
    const int             bins = probe.bins;
    for (int k = k0; k <= k1; ++k)
    {
      const double ci[3] = { o[0] + double(k) * step[0], o[1] + double(k) * step[1], o[2] + double(k) * step[2] };
      if (mask)
      {
        std::size_t at[3];
        for (int a = 0; a < 3; ++a)
          at[a] = std::size_t(NearestIndex(ci[a], size[a]));
        if (!keep[mask[at[0] + at[1] * sy + at[2] * sz]])
        {
          coder.Break();
          continue;
        }
      }
      const double value = (double(SampleTrilinear(volume, size, ci)) - low) * scale;
      coder.Push(BinIndex(value, bins), sink);
      ++samples;
    }
    return samples;
  }

  /** Every ray of bundle b, in tiles of kTile x kTile rays: neighbouring rays read the same cache lines, and a
   * tile's lines stay in cache between its rays (row by row, a ray's lines are gone by the time the next row
   * passes). Block counts do not depend on the order rays are visited. Returns the samples. */
  template <class Sink>
  OBSCURA_HD unsigned long long
  CountBundle(const EntropyRateBundle & b, Sink & sink) const
  {
    constexpr int      kTile = 16;
    const int          n = probe.rays;
    unsigned long long samples = 0;
    for (int tj = 0; tj < n; tj += kTile)
      for (int ti = 0; ti < n; ti += kTile)
        for (int j = tj; j < (tj + kTile < n ? tj + kTile : n); ++j)
          for (int i = ti; i < (ti + kTile < n ? ti + kTile : n); ++i)
            samples += Count(b, i, j, sink);
    return samples;
  }
};

/** One thread per ray (x, y) of direction z of the batch, into dense histograms through integer atomics: the
 * GPU's launch. */
struct EntropyRateKernel
{
  EntropyRateRay            ray;
  const EntropyRateBundle * bundles = nullptr;     ///< the batch's directions
  unsigned long long *      longCounts = nullptr;  ///< longSpace per direction
  unsigned long long *      shortCounts = nullptr; ///< shortSpace per direction
  unsigned long long *      samples = nullptr;     ///< one per direction
  std::uint64_t             longSpace = 1;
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
    if (t.x >= ray.probe.rays || t.y >= ray.probe.rays || t.z >= directions)
      return;
    Sink                     sink{ longCounts + longSpace * t.z, shortCounts + ray.shortSpace * t.z };
    const unsigned long long raySamples = ray.Count(bundles[t.z], t.x, t.y, sink);
    if (raySamples)
      AtomicAdd(samples + t.z, raySamples);
  }
};

/** \brief One thread per direction, each counting its whole bundle into a `Counter` of its own (a host class,
 * obscura::BlockEntropyCounter: dense counts or sorted codes, any block space): the CPU's launch. Host code only,
 * as the Counter allocates; the rays are EntropyRateRay's, the GPU's. */
template <class Counter>
struct EntropyRateDirectionKernel
{
  EntropyRateRay            ray;
  const EntropyRateBundle * bundles = nullptr;
  double *                  rates = nullptr;   ///< one per direction: H(X^L) - H(X^{L-1})
  unsigned long long *      samples = nullptr; ///< one per direction
  int                       directions = 0;

  void
  operator()(const Index3 & t) const
  {
    if (t.x >= directions || t.y > 0 || t.z > 0)
      return;
    Counter counter(ray.probe.bins, ray.probe.blockLength);
    samples[t.x] = ray.CountBundle(bundles[t.x], counter);
    rates[t.x] = counter.EntropyRate();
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
  k.ray.grid = grid;
  k.ray.probe = probe;
  BlockSpaces(probe.bins, probe.blockLength, k.longSpace, k.ray.shortSpace);
  k.ray.values = ex.Input(volume, n);
  k.ray.labels = probe.labels ? ex.Input(probe.labels, n) : nullptr;
  k.ray.selected = probe.labels ? ex.Input(probe.selected, std::size_t(65536)) : nullptr;
  const std::size_t perDirection = (k.longSpace + k.ray.shortSpace + 1) * sizeof(unsigned long long);
  const int         batch = int(std::max<std::size_t>(1, std::min<std::size_t>(directions, batchBytes / perDirection)));
  k.bundles = ex.Input(bundles, std::size_t(directions));
  k.longCounts = ex.template Scratch<unsigned long long>(k.longSpace * batch);
  k.shortCounts = ex.template Scratch<unsigned long long>(k.ray.shortSpace * batch);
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
      ex.Fill(k.shortCounts, 0ull, k.ray.shortSpace * batch);
      ex.Fill(k.samples, 0ull, std::size_t(batch));
    }
    ex.Launch(LaunchShape::Cover({ probe.rays, probe.rays, k.directions }, { 32, 4, 1 }), k);
    ex.Download(reinterpret_cast<unsigned long long *>(longCounts) + k.longSpace * first,
                k.longCounts,
                k.longSpace * k.directions);
    ex.Download(reinterpret_cast<unsigned long long *>(shortCounts) + k.ray.shortSpace * first,
                k.shortCounts,
                k.ray.shortSpace * k.directions);
    ex.Download(reinterpret_cast<unsigned long long *>(samples) + first, k.samples, std::size_t(k.directions));
  }
}
} // namespace obscura::kernels
#endif
