// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraBinVisibilityKernel_h
#define obscuraBinVisibilityKernel_h
/** \file
 * \brief The transfer-function optimiser's caster (thesis ch. 8, eqs. 8.16-8.26): the one source of
 * obscura::BinVisibilityRayCaster::Cast (Logic/RayCasting) on every device, one ray's code (BinRayCast,
 * obscuraBinRayCast.h) in two launches.
 *
 * The two launches differ in where its bins come from, how it keeps its samples for the adjoint and how
 * the sums are added. On the CPU (BinCastBlockKernel, RunBinCastBlocks) one thread casts a block of rows of rays,
 * walked through the volume or replayed from a cache of their bins, keeps every sample (GrowingTape: rays of any
 * length) and adds into double partials per block, which the host sums in block order. On the GPU (BinCastKernel,
 * RunBinCast) one thread casts one ray, keeps the transparency at every kChunk-th sample and replays one chunk at a
 * time from the back (CheckpointTape: the same operations from the same checkpoint give the same bits; rays of up
 * to kChunk * kCheckpoints samples), and adds e_b and O_b in 128-bit fixed point through integer atomics
 * (AddVisibilityFixed), order-independent, within FixedPointSumBound of the CPU's doubles; O_b can be negative
 * (signed weights), so it is two non-negative sums, O+ and O-. Per ray (absorbed energy, whether it met a sample,
 * samples) both give the same bits, and the host sums them in the CPU's order (SumBinCastRays). */
#include "obscuraBinRayCast.h"
#include "obscuraKernelLimit.h"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace obscura::kernels
{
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
    throw KernelLimit("bin visibility kernel: a ray has more than " +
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
