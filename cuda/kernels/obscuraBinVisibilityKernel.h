// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraBinVisibilityKernel_h
#define obscuraBinVisibilityKernel_h
/** \file
 * \brief The transfer-function optimiser's caster (thesis ch. 8, eqs. 8.16-8.26): the one source of
 * obscura::BinVisibilityRayCaster::Cast (Logic/RayCasting) on every device. Per ray (BinRayCast): the ray origin,
 * clipping, the depth grid, each sample's bin (SampleBinner), front-to-back compositing with early termination, and
 * the adjoint's occlusion sums accumulated from the back of the ray.
 *
 * Two launches of that ray differ in where its bins come from, how it keeps its samples for the adjoint and how
 * the sums are added. On the CPU (BinCastBlockKernel, RunBinCastBlocks) one thread casts a block of rows of rays,
 * walked through the volume or replayed from a cache of their bins, keeps every sample (GrowingTape: rays of any
 * length) and adds into double partials per block, which the host sums in block order. On the GPU (BinCastKernel,
 * RunBinCast) one thread casts one ray, keeps the transparency at every kChunk-th sample and replays one chunk at a
 * time from the back (CheckpointTape: the same operations from the same checkpoint give the same bits; rays of up
 * to kChunk * kCheckpoints samples), and adds e_b and O_b in 128-bit fixed point through integer atomics
 * (AddVisibilityFixed), order-independent, within FixedPointSumBound of the CPU's doubles; O_b can be negative
 * (signed weights), so it is two non-negative sums, O+ and O-. Per ray (absorbed energy, whether it met a sample,
 * samples) both give the same bits, and the host sums them in the CPU's order (SumBinCastRays). */
#include "obscuraVisibilityKernel.h"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace obscura::kernels
{
struct BinCastParameters
{
  Extent3 extent;
  double  physicalToIndex[9] = {}; ///< column-major as glm: [3 * column + row]
  double  origin[3] = {}, front[3] = {}, u[3] = {}, w[3] = {}, direction[3] = {};
  double  raySpacing = 1.0, half = 0.0, step = 1.0, threshold = 1e-12;
  int     rays = 1;
  int     intensityBins = 1, gradientBins = 1, slotCount = 1;
  double  intensityLow = 0.0, invWidth = 1.0, invGradientWidth = 1.0;
  double  coverageScale = 1.0, occlusionScale = 1.0; ///< VisibilityFixedScale of the sums' bounds
};

/** \brief The bin of a sample of the per-bin caster (BinRayCast, the cache of BinVisibilityRayCaster::CacheBins):
 * BinLayout::Bin of the trilinear intensity (and gradient magnitude) and the nearest voxel's slot, the divisions
 * hoisted. Inside the voxel-centre lattice (nearly every sample) the eight corners are read without clamping, as
 * nested lerps; at its border through the clamped stencil. */
struct SampleBinner
{
  int                   size[3] = { 1, 1, 1 };
  const float *         values = nullptr;
  const float *         gradient = nullptr; ///< with gradient bins
  const unsigned char * slots = nullptr;    ///< with slots
  int                   intensityBins = 1, gradientBins = 1;
  double                intensityLow = 0.0, invWidth = 1.0, invGradientWidth = 1.0;

  OBSCURA_HD int
  operator()(const double ci[3]) const
  {
    const std::size_t sy = std::size_t(size[0]), sz = sy * size[1];
    const double      lastX = size[0] - 1, lastY = size[1] - 1, lastZ = size[2] - 1;
    double            v, gm = 0.0;
    int               slot = 0;
    if (ci[0] >= 0.0 && ci[1] >= 0.0 && ci[2] >= 0.0 && ci[0] < lastX && ci[1] < lastY && ci[2] < lastZ)
    {
      const int         ix = static_cast<int>(ci[0]), iy = static_cast<int>(ci[1]), iz = static_cast<int>(ci[2]);
      const double      fx = ci[0] - ix, fy = ci[1] - iy, fz = ci[2] - iz;
      const std::size_t base = ix + iy * sy + iz * sz;
      auto              trilinear = [&](const float * f) {
        const float * c = f + base;
        const double  x00 = c[0] + fx * (c[1] - c[0]), x10 = c[sy] + fx * (c[sy + 1] - c[sy]);
        const double  x01 = c[sz] + fx * (c[sz + 1] - c[sz]), x11 = c[sz + sy] + fx * (c[sz + sy + 1] - c[sz + sy]);
        const double  y0 = x00 + fy * (x10 - x00), y1 = x01 + fy * (x11 - x01);
        return y0 + fz * (y1 - y0);
      };
      v = trilinear(values);
      if (gradient)
        gm = trilinear(gradient);
      if (slots) // nearest voxel (ties to the lower corner)
        slot = slots[base + (fx > 0.5 ? 1 : 0) + (fy > 0.5 ? sy : 0) + (fz > 0.5 ? sz : 0)];
    }
    else
    {
      TrilinearStencil st;
      st.Set(ci, size);
      v = st.Interpolate(values);
      if (gradient)
        gm = st.Interpolate(gradient);
      if (slots)
        slot = slots[st.NearestOffset()];
    }
    int b = (slot * intensityBins + BinIndex((v - intensityLow) * invWidth, intensityBins)) * gradientBins;
    if (gradient)
      b += BinIndex(gm * invGradientWidth, gradientBins);
    return b;
  }
};

/** \brief The bins of one ray's samples front to back, walked through the volume: sample s at depth (k0 + s) * step
 * along o + t direction, while the depth is at most tExit; its bin is SampleBinner's. */
struct WalkedRayBins
{
  const SampleBinner * binner = nullptr;
  double               o[3] = {}, direction[3] = {};
  double               step = 1.0, tExit = 0.0;
  long                 k0 = 0;

  OBSCURA_HD bool
  Has(int s) const
  {
    return (k0 + s) * step <= tExit;
  }
  OBSCURA_HD int
  operator[](int s) const
  {
    const long k = k0 + s;
    double     ci[3];
    for (int c = 0; c < 3; ++c)
      ci[c] = o[c] + (k * step) * direction[c];
    return (*binner)(ci);
  }
};

/** \brief The bins of one ray's samples as a cache recorded them (front to back, to the box's far side). */
struct CachedRayBins
{
  const unsigned short * bins = nullptr;
  int                    count = 0;

  OBSCURA_HD bool
  Has(int s) const
  {
    return s < count;
  }
  OBSCURA_HD int
  operator[](int s) const
  {
    return bins[s];
  }
};

/** \brief The adjoint's tape on the GPU: the transparency at every kChunk-th sample of the forward pass; the samples
 * are replayed one chunk at a time from the back, the same operations from the same checkpoint giving the same bits.
 * Rays of up to kChunk * kCheckpoints samples (Record() refuses the next). */
struct CheckpointTape
{
  static constexpr int kChunk = 32, kCheckpoints = 256;
  double               checkpoint[kCheckpoints];

  OBSCURA_HD bool
  Record(int s, int, double T)
  {
    if (s % kChunk == 0)
    {
      if (s / kChunk >= kCheckpoints)
        return false;
      checkpoint[s / kChunk] = T;
    }
    return true;
  }
  /** visit(bin, T in front of the sample) for samples count - 1 down to 0. */
  template <class Bins, class Visit>
  OBSCURA_HD void
  BackToFront(const Bins & bins, const double * alpha, int count, Visit && visit) const
  {
    for (int chunk = (count - 1) / kChunk; chunk >= 0; --chunk)
    {
      const int first = chunk * kChunk, last = first + kChunk < count ? first + kChunk : count;
      int       bin[kChunk];
      double    front[kChunk];
      double    T = checkpoint[chunk];
      for (int s = first; s < last; ++s)
      {
        bin[s - first] = bins[s];
        front[s - first] = T;
        T *= 1.0 - alpha[bin[s - first]];
      }
      for (int s = last; s-- > first;)
        visit(bin[s - first], front[s - first]);
    }
  }
};

/** \brief The GPU's sums: 128-bit fixed point through integer atomics (AddVisibilityFixed), order-independent; the
 * signed occlusion as two non-negative sums, O+ and O-. */
struct BinFixedSums
{
  unsigned long long * coverage = nullptr; ///< two words per bin
  unsigned long long * occlusionPlus = nullptr, *occlusionMinus = nullptr;
  double               coverageScale = 1.0, occlusionScale = 1.0;

  OBSCURA_HD void
  AddCoverage(int bin, double value) const
  {
    AddVisibilityFixed(coverage + 2 * bin, value, coverageScale);
  }
  OBSCURA_HD void
  AddOcclusion(int bin, double value) const
  {
    if (value > 0.0)
      AddVisibilityFixed(occlusionPlus + 2 * bin, value, occlusionScale);
    else if (value < 0.0)
      AddVisibilityFixed(occlusionMinus + 2 * bin, -value, occlusionScale);
  }
};

/** \brief The CPU's sums: doubles, each added by one thread in an order the launch fixes (BinCastBlockKernel). */
struct BinDoubleSums
{
  double * coverage = nullptr;
  double * occlusion = nullptr;

  OBSCURA_HD void
  AddCoverage(int bin, double value) const
  {
    coverage[bin] += value;
  }
  OBSCURA_HD void
  AddOcclusion(int bin, double value) const
  {
    occlusion[bin] += value;
  }
};

/** What one ray leaves besides its sums. */
struct BinRay
{
  double transparency = 1.0; ///< T where the ray stopped
  int    samples = 0;
  bool   taped = true; ///< false: the tape could not hold the ray (no adjoint, no result)
};

/** \brief One ray of the cast, whatever its bins' source (WalkedRayBins, CachedRayBins), its adjoint's tape and its
 * sums' sink (BinFixedSums, BinDoubleSums): the ray's origin, clipping and depth grid (Walk), front-to-back
 * compositing with early termination, and the adjoint's occlusion sums accumulated from the back (Composite). */
struct BinRayCast
{
  BinCastParameters     p;
  const float *         values = nullptr;
  const float *         gradient = nullptr; ///< with gradient bins
  const unsigned char * slots = nullptr;    ///< with slots
  const double *        alpha = nullptr;    ///< per bin, per sample step
  const double *        weight = nullptr;   ///< per bin; null: no occlusion

  OBSCURA_HD SampleBinner
  Binner() const
  {
    return { { p.extent.x, p.extent.y, p.extent.z },
             values,
             gradient,
             slots,
             p.intensityBins,
             p.gradientBins,
             p.intensityLow,
             p.invWidth,
             p.invGradientWidth };
  }

  /** Ray (i, j) of the grid: false when it meets no sample (it misses the box, or grazes it between two sample
   * planes). */
  OBSCURA_HD bool
  Walk(int i, int j, const SampleBinner & binner, WalkedRayBins & bins) const
  {
    DiscRayOrigin(p.front, p.u, p.w, p.physicalToIndex, p.origin, p.raySpacing, p.half, i, j, bins.o);
    double    tEnter;
    const int size[3] = { p.extent.x, p.extent.y, p.extent.z };
    if (!ClipRayToSampledBox(size, bins.o, p.direction, tEnter, bins.tExit))
      return false;
    bins.k0 = static_cast<long>(ceil(tEnter / p.step));
    if (bins.k0 * p.step > bins.tExit)
      return false;
    bins.binner = &binner;
    bins.step = p.step;
    for (int c = 0; c < 3; ++c)
      bins.direction[c] = p.direction[c];
    return true;
  }

  /** visit(bins) for each ray of rows [j0, j1) that meets a sample, in ray order (row by row): the CPU's blocks
   * (host only). */
  template <class Visit>
  void
  WalkRows(int j0, int j1, Visit && visit) const
  {
    const SampleBinner binner = Binner();
    for (int j = j0; j < j1 && j < p.rays; ++j)
      for (int i = 0; i < p.rays; ++i)
      {
        WalkedRayBins bins;
        if (Walk(i, j, binner, bins))
          visit(bins);
      }
  }

  /** e_b += T for each sample, T *= 1 - alpha_b after it, until T < threshold; with weights, O_b += the sum of
   * w alpha T over the samples behind, from the back of the ray, so that no suffix is a difference of two large
   * prefixes. */
  template <class Bins, class Tape, class Sums>
  OBSCURA_HD BinRay
  Composite(const Bins & bins, Tape & tape, const Sums & sums) const
  {
    BinRay ray;
    double T = 1.0;
    for (int s = 0; bins.Has(s); ++s)
    {
      const int bin = bins[s];
      if (!tape.Record(s, bin, T))
      {
        ray.taped = false;
        return ray;
      }
      ++ray.samples;
      sums.AddCoverage(bin, T);
      T *= 1.0 - alpha[bin];
      if (T < p.threshold)
        break;
    }
    ray.transparency = T;
    if (!weight)
      return ray;
    double behind = 0.0;
    tape.BackToFront(bins, alpha, ray.samples, [&](int bin, double front) {
      sums.AddOcclusion(bin, behind);
      behind += weight[bin] * alpha[bin] * front;
    });
    return ray;
  }
};

/** One thread per ray, the sums in fixed point, the tape checkpoints: the GPU's cast. */
struct BinCastKernel
{
  BinRayCast      ray;
  BinFixedSums    sums;
  double *        absorbed = nullptr; ///< per ray: 1 - T at its end (0 for a ray that meets no sample)
  unsigned char * met = nullptr;      ///< per ray: 1 when it met a sample
  unsigned int *  samples = nullptr;  ///< per ray
  unsigned char * tooLong = nullptr;  ///< set when a ray has more samples than the checkpoints cover

  OBSCURA_HD void
  operator()(const Index3 & id) const
  {
    if (id.x >= ray.p.rays || id.y >= ray.p.rays || id.z > 0)
      return;
    const std::size_t r = std::size_t(id.y) * ray.p.rays + id.x;
    absorbed[r] = 0.0;
    met[r] = 0;
    samples[r] = 0;
    const SampleBinner binner = ray.Binner();
    WalkedRayBins      bins;
    if (!ray.Walk(id.x, id.y, binner, bins))
      return;
    met[r] = 1;
    CheckpointTape tape;
    const BinRay   result = ray.Composite(bins, tape, sums);
    if (!result.taped)
    {
      *tooLong = 1;
      return;
    }
    absorbed[r] = 1.0 - result.transparency;
    samples[r] = static_cast<unsigned int>(result.samples);
  }
};

/** \brief The adjoint's tape on the CPU: every sample's bin and transparency in a buffer that grows with the ray, so
 * rays of any length (host only). Inactive without weights. */
struct GrowingTape
{
  std::vector<std::pair<int, double>> & samples;
  bool                                  active = true;

  bool
  Record(int s, int bin, double T)
  {
    if (active)
    {
      if (s == 0)
        samples.clear();
      samples.emplace_back(bin, T);
    }
    return true;
  }
  template <class Bins, class Visit>
  void
  BackToFront(const Bins &, const double *, int count, Visit && visit) const
  {
    for (int s = count; s-- > 0;)
      visit(samples[s].first, samples[s].second);
  }
};

/** One block's rays as a cache recorded them: the bins of each ray that meets a sample, one ray after the other,
 * and where each ray's bins end. */
struct CachedBinBlock
{
  const unsigned short * bins = nullptr;
  const std::size_t *    rayEnds = nullptr;
  std::size_t            rays = 0;
};

/** What a cast sums over its rays besides the bins. */
struct BinCastTotals
{
  double      energy = 0.0;        ///< sum over the rays of 1 - T
  double      maximumEnergy = 0.0; ///< the rays that meet a sample
  std::size_t samples = 0;
};

/** \brief One thread per block of kRowsPerBlock rows of rays, the sums in double per block: the CPU's cast. The host
 * reduces the blocks in order, so the bits do not depend on the thread count. A block's rays are walked through the
 * volume, or replayed from the bins a cache recorded (the same bins, hence the same bits). Host only: the tape
 * grows (GrowingTape), each worker's own. */
struct BinCastBlockKernel
{
  static constexpr int   kRowsPerBlock = 4;
  BinRayCast             ray;
  const CachedBinBlock * cached = nullptr;    ///< per block; null: the rays are walked
  double *               coverage = nullptr;  ///< per block, binCount partials
  double *               occlusion = nullptr; ///< per block, binCount partials; null: no adjoint
  BinCastTotals *        totals = nullptr;    ///< per block
  int                    binCount = 0;

  static int
  Blocks(int rays)
  {
    return (rays + kRowsPerBlock - 1) / kRowsPerBlock;
  }

  /** Composites rays into one block's sums and totals. */
  struct BlockRays
  {
    const BinRayCast &  ray;
    GrowingTape &       tape;
    const BinDoubleSums sums;
    BinCastTotals &     total;

    template <class Bins>
    void
    operator()(const Bins & bins) const
    {
      const BinRay r = ray.Composite(bins, tape, sums);
      total.energy += 1.0 - r.transparency;
      total.maximumEnergy += 1.0;
      total.samples += std::size_t(r.samples);
    }
  };

  void
  operator()(const Index3 & id) const
  {
    const int block = id.x, j0 = block * kRowsPerBlock;
    if (j0 >= ray.p.rays || id.y > 0 || id.z > 0)
      return;
    thread_local std::vector<std::pair<int, double>> taped;
    GrowingTape                                      tape{ taped, ray.weight != nullptr };
    const std::size_t                                first = std::size_t(block) * binCount;
    const BlockRays add{ ray, tape, { coverage + first, occlusion ? occlusion + first : nullptr }, totals[block] };
    if (!cached)
    {
      ray.WalkRows(j0, j0 + kRowsPerBlock, add);
      return;
    }
    const CachedBinBlock & c = cached[block];
    std::size_t            begin = 0;
    for (std::size_t r = 0; r < c.rays; ++r)
    {
      add(CachedRayBins{ c.bins + begin, static_cast<int>(c.rayEnds[r] - begin) });
      begin = c.rayEnds[r];
    }
  }
};

/** The arrays of one cast (host memory); `weight` and `occlusion` null without the adjoint. */
struct BinCastArrays
{
  const float *         volume = nullptr;
  const float *         gradientMagnitude = nullptr;
  const unsigned char * slots = nullptr;
  const double *        alpha = nullptr;
  const double *        weight = nullptr;
  double *              coverage = nullptr;  ///< bins
  double *              occlusion = nullptr; ///< bins
  double *              absorbed = nullptr;  ///< rays^2
  unsigned char *       met = nullptr;       ///< rays^2
  unsigned int *        samples = nullptr;   ///< rays^2
};

/** O+ - O- per bin (the signed occlusion). */
struct BinOcclusionKernel
{
  const unsigned long long *plus = nullptr, *minus = nullptr;
  double *                  output = nullptr;
  int                       count = 0;
  double                    scale = 1.0;
  OBSCURA_HD void
  operator()(const Index3 & i) const
  {
    if (i.x < count)
      output[i.x] = FromVisibilityFixed(plus + 2 * i.x, scale) - FromVisibilityFixed(minus + 2 * i.x, scale);
  }
};

/** The inputs of a cast on one executor (uploaded). */
template <class Executor>
BinRayCast
BinRayInputs(Executor & ex, const BinCastParameters & p, const BinCastArrays & a)
{
  const std::size_t voxels = p.extent.Count();
  const int         binCount = p.intensityBins * p.gradientBins * p.slotCount;
  BinRayCast        ray;
  ray.p = p;
  ray.values = ex.Input(a.volume, voxels);
  ray.gradient = a.gradientMagnitude ? ex.Input(a.gradientMagnitude, voxels) : nullptr;
  ray.slots = a.slots ? ex.Input(a.slots, voxels) : nullptr;
  ray.alpha = ex.Input(a.alpha, binCount);
  ray.weight = a.weight ? ex.Input(a.weight, binCount) : nullptr;
  return ray;
}

/** The whole cast on one executor, one thread per ray (the GPU's): per ray its absorbed energy, whether it met a
 * sample and its samples; per bin e_b (and O_b with weights) in fixed point, converted to doubles. */
template <class Executor>
void
RunBinCast(Executor & ex, const BinCastParameters & p, const BinCastArrays & a)
{
  const std::size_t rays = std::size_t(p.rays) * p.rays;
  const int         binCount = p.intensityBins * p.gradientBins * p.slotCount;
  BinCastKernel     k;
  k.ray = BinRayInputs(ex, p, a);
  k.sums.coverage = ex.template Scratch<unsigned long long>(2 * std::size_t(binCount));
  if (a.weight)
  {
    k.sums.occlusionPlus = ex.template Scratch<unsigned long long>(2 * std::size_t(binCount));
    k.sums.occlusionMinus = ex.template Scratch<unsigned long long>(2 * std::size_t(binCount));
  }
  k.sums.coverageScale = p.coverageScale;
  k.sums.occlusionScale = p.occlusionScale;
  k.absorbed = ex.OutputFor(a.absorbed, rays);
  k.met = ex.OutputFor(a.met, rays);
  k.samples = ex.OutputFor(a.samples, rays);
  k.tooLong = ex.template Scratch<unsigned char>(1);
  ex.Launch(LaunchShape::Cover({ p.rays, p.rays, 1 }, { 32, 4, 1 }), k);
  unsigned char tooLong = 0;
  ex.Download(&tooLong, k.tooLong, 1);
  if (tooLong)
    throw std::runtime_error("bin visibility kernel: a ray has more than " +
                             std::to_string(CheckpointTape::kChunk * CheckpointTape::kCheckpoints) +
                             " samples (a larger sample distance fits)");
  ex.Download(a.absorbed, k.absorbed, rays);
  ex.Download(a.met, k.met, rays);
  ex.Download(a.samples, k.samples, rays);
  VisibilityFromFixedKernel c;
  c.fixed = k.sums.coverage;
  c.output = ex.OutputFor(a.coverage, binCount);
  c.count = std::size_t(binCount);
  c.scale = p.coverageScale;
  ex.Launch(FixedToDoubleShape(std::size_t(binCount)), c);
  ex.Download(a.coverage, c.output, binCount);
  if (a.weight)
  {
    BinOcclusionKernel o;
    o.plus = k.sums.occlusionPlus;
    o.minus = k.sums.occlusionMinus;
    o.output = ex.OutputFor(a.occlusion, binCount);
    o.count = binCount;
    o.scale = p.occlusionScale;
    ex.Launch(LaunchShape::Cover({ binCount, 1, 1 }, { 128, 1, 1 }), o);
    ex.Download(a.occlusion, o.output, binCount);
  }
}

/** RunBinCast's per-ray results summed in the CPU cast's order: the rays of each block of rows in ray order, then
 * the blocks in order (BinCastBlockKernel), so that both launches give the same bits. */
inline BinCastTotals
SumBinCastRays(const BinCastParameters & p, const BinCastArrays & a)
{
  BinCastTotals total;
  const int     rows = BinCastBlockKernel::kRowsPerBlock;
  for (int j0 = 0; j0 < p.rays; j0 += rows)
  {
    BinCastTotals block;
    for (int j = j0; j < j0 + rows && j < p.rays; ++j)
      for (int i = 0; i < p.rays; ++i)
      {
        const std::size_t r = std::size_t(j) * p.rays + i;
        if (!a.met[r])
          continue;
        block.energy += a.absorbed[r];
        block.maximumEnergy += 1.0;
        block.samples += a.samples[r];
      }
    total.energy += block.energy;
    total.maximumEnergy += block.maximumEnergy;
    total.samples += block.samples;
  }
  return total;
}

/** \brief The whole cast on one executor in blocks of rows (the CPU's, BinCastBlockKernel), from `cached` (one
 * CachedBinBlock per block) or walking the volume: a.coverage (and a.occlusion) are the blocks' double partials
 * summed in block order, as are the totals returned. The per-ray arrays of `a` are not used. A CPU executor's:
 * the partials are host memory. */
template <class Executor>
BinCastTotals
RunBinCastBlocks(Executor & ex, const BinCastParameters & p, const BinCastArrays & a,
                 const CachedBinBlock * cached = nullptr)
{
  const int                  binCount = p.intensityBins * p.gradientBins * p.slotCount;
  const int                  blocks = BinCastBlockKernel::Blocks(p.rays);
  const std::size_t          partials = std::size_t(blocks) * binCount;
  std::vector<double>        coverage(partials, 0.0), occlusion(a.weight ? partials : 0, 0.0);
  std::vector<BinCastTotals> totals(blocks);
  BinCastBlockKernel         k;
  k.ray = BinRayInputs(ex, p, a);
  k.cached = cached;
  k.binCount = binCount;
  k.coverage = coverage.data();
  k.occlusion = a.weight ? occlusion.data() : nullptr;
  k.totals = totals.data();
  ex.Launch(LaunchShape::Cover({ blocks, 1, 1 }, { 1, 1, 1 }), k);
  BinCastTotals total;
  std::fill(a.coverage, a.coverage + binCount, 0.0);
  if (a.weight)
    std::fill(a.occlusion, a.occlusion + binCount, 0.0);
  for (int b = 0; b < blocks; ++b)
  {
    const std::size_t first = std::size_t(b) * binCount;
    for (int i = 0; i < binCount; ++i)
      a.coverage[i] += coverage[first + i];
    if (a.weight)
      for (int i = 0; i < binCount; ++i)
        a.occlusion[i] += occlusion[first + i];
    total.energy += totals[b].energy;
    total.maximumEnergy += totals[b].maximumEnergy;
    total.samples += totals[b].samples;
  }
  return total;
}
} // namespace obscura::kernels
#endif
