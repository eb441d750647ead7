// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraBinVisibilityKernel_h
#define obscuraBinVisibilityKernel_h
/** \file
 * \brief The transfer-function optimiser's caster (thesis ch. 8, eqs. 8.16-8.26), one thread per ray: the
 * per-thread work of obscura::BinVisibilityRayCaster::Cast (Logic/RayCasting), the same operations in the same
 * order per ray: the ray origin, clipping, the depth grid, both trilinear paths (the lattice interior without
 * clamping, the clamped stencil at the border), the bin, front-to-back compositing with early termination, and the
 * adjoint's occlusion sums accumulated from the back of the ray.
 *
 * Per ray (absorbed energy, whether it met a sample, samples) the results are the CPU's bits, and the host reduces
 * them in the CPU's order. The per-bin coverage e_b and occlusion O_b are sums over all rays: 128-bit fixed point
 * through integer atomics (AddVisibilityFixed), order-independent, within FixedPointSumBound of the CPU's doubles.
 * O_b can be negative (signed weights), so it is two non-negative sums, O+ and O-.
 *
 * The adjoint needs each ray's samples back to front. Instead of a whole ray in local memory, a thread keeps the
 * transparency at every kChunk-th sample of its forward pass and replays one chunk at a time from the back: the
 * same operations from the same checkpoint give the same bits. Rays of up to kChunk * kCheckpoints samples. */
#include "obscuraVisibilityKernel.h"

#include <stdexcept>
#include <string>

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

/** \brief The bin of a sample of the per-bin caster, for BinVisibilityRayCaster::WalkBlock and BinCastKernel alike:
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

struct BinCastKernel
{
  static constexpr int  kChunk = 32, kCheckpoints = 256;
  BinCastParameters     p;
  const float *         values = nullptr;
  const float *         gradient = nullptr; ///< with gradient bins
  const unsigned char * slots = nullptr;    ///< with slots
  const double *        alpha = nullptr;    ///< per bin, per sample step
  const double *        weight = nullptr;   ///< per bin; null: no occlusion
  unsigned long long *  coverage = nullptr; ///< two words per bin
  unsigned long long *  occlusionPlus = nullptr, *occlusionMinus = nullptr;
  double *              absorbed = nullptr; ///< per ray: 1 - T at its end (0 for a ray that meets no sample)
  unsigned char *       met = nullptr;      ///< per ray: 1 when it met a sample
  unsigned int *        samples = nullptr;  ///< per ray
  unsigned char *       tooLong = nullptr;  ///< set when a ray has more samples than the checkpoints cover

  /** The bin of sample k (SampleBinner). */
  OBSCURA_HD int
  BinOf(const double o[3], long k) const
  {
    double ci[3];
    for (int c = 0; c < 3; ++c)
      ci[c] = o[c] + (k * p.step) * p.direction[c];
    const SampleBinner binner{ { p.extent.x, p.extent.y, p.extent.z },
                               values,
                               gradient,
                               slots,
                               p.intensityBins,
                               p.gradientBins,
                               p.intensityLow,
                               p.invWidth,
                               p.invGradientWidth };
    return binner(ci);
  }

  OBSCURA_HD void
  AddOcclusion(int bin, double value) const
  {
    if (value > 0.0)
      AddVisibilityFixed(occlusionPlus + 2 * bin, value, p.occlusionScale);
    else if (value < 0.0)
      AddVisibilityFixed(occlusionMinus + 2 * bin, -value, p.occlusionScale);
  }

  OBSCURA_HD void
  operator()(const Index3 & id) const
  {
    if (id.x >= p.rays || id.y >= p.rays || id.z > 0)
      return;
    const std::size_t r = std::size_t(id.y) * p.rays + id.x;
    absorbed[r] = 0.0;
    met[r] = 0;
    samples[r] = 0;
    double o[3];
    DiscRayOrigin(p.front, p.u, p.w, p.physicalToIndex, p.origin, p.raySpacing, p.half, id.x, id.y, o);
    double    tEnter, tExit;
    const int size[3] = { p.extent.x, p.extent.y, p.extent.z };
    if (!ClipRayToSampledBox(size, o, p.direction, tEnter, tExit))
      return;
    const long k0 = static_cast<long>(ceil(tEnter / p.step));
    if (k0 * p.step > tExit)
      return; // grazes the box between two sample planes
    met[r] = 1;
    double checkpoint[kCheckpoints];
    double T = 1.0;
    int    count = 0;
    for (long k = k0; k * p.step <= tExit; ++k)
    {
      if (count % kChunk == 0)
      {
        if (count / kChunk >= kCheckpoints)
        {
          *tooLong = 1;
          return;
        }
        checkpoint[count / kChunk] = T;
      }
      const int bin = BinOf(o, k);
      ++count;
      AddVisibilityFixed(coverage + 2 * bin, T, p.coverageScale);
      T *= 1.0 - alpha[bin];
      if (T < p.threshold)
        break;
    }
    absorbed[r] = 1.0 - T;
    samples[r] = static_cast<unsigned int>(count);
    if (!weight)
      return;
    // The adjoint from the back: sum over the samples m behind l of w_b(m) alpha T_m, added to the bin of l.
    double behind = 0.0;
    for (int chunk = (count - 1) / kChunk; chunk >= 0; --chunk)
    {
      const int first = chunk * kChunk, last = first + kChunk < count ? first + kChunk : count;
      double    share[kChunk];
      int       bins[kChunk];
      double    t = checkpoint[chunk];
      for (int s = first; s < last; ++s)
      {
        const int bin = BinOf(o, k0 + s);
        bins[s - first] = bin;
        share[s - first] = weight[bin] * alpha[bin] * t;
        t *= 1.0 - alpha[bin];
      }
      for (int s = last; s-- > first;)
      {
        AddOcclusion(bins[s - first], behind);
        behind += share[s - first];
      }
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

template <class Executor>
void
RunBinCast(Executor & ex, const BinCastParameters & p, const BinCastArrays & a)
{
  const std::size_t voxels = p.extent.Count(), rays = std::size_t(p.rays) * p.rays;
  const int         binCount = p.intensityBins * p.gradientBins * p.slotCount;
  BinCastKernel     k;
  k.p = p;
  k.values = ex.Input(a.volume, voxels);
  k.gradient = a.gradientMagnitude ? ex.Input(a.gradientMagnitude, voxels) : nullptr;
  k.slots = a.slots ? ex.Input(a.slots, voxels) : nullptr;
  k.alpha = ex.Input(a.alpha, binCount);
  k.weight = a.weight ? ex.Input(a.weight, binCount) : nullptr;
  k.coverage = ex.template Scratch<unsigned long long>(2 * std::size_t(binCount));
  if (a.weight)
  {
    k.occlusionPlus = ex.template Scratch<unsigned long long>(2 * std::size_t(binCount));
    k.occlusionMinus = ex.template Scratch<unsigned long long>(2 * std::size_t(binCount));
  }
  k.absorbed = ex.OutputFor(a.absorbed, rays);
  k.met = ex.OutputFor(a.met, rays);
  k.samples = ex.OutputFor(a.samples, rays);
  k.tooLong = ex.template Scratch<unsigned char>(1);
  ex.Launch(LaunchShape::Cover({ p.rays, p.rays, 1 }, { 32, 4, 1 }), k);
  unsigned char tooLong = 0;
  ex.Download(&tooLong, k.tooLong, 1);
  if (tooLong)
    throw std::runtime_error("bin visibility kernel: a ray has more than " +
                             std::to_string(BinCastKernel::kChunk * BinCastKernel::kCheckpoints) +
                             " samples (a larger sample distance fits)");
  ex.Download(a.absorbed, k.absorbed, rays);
  ex.Download(a.met, k.met, rays);
  ex.Download(a.samples, k.samples, rays);
  VisibilityFromFixedKernel c;
  c.fixed = k.coverage;
  c.output = ex.OutputFor(a.coverage, binCount);
  c.count = std::size_t(binCount);
  c.scale = p.coverageScale;
  ex.Launch(FixedToDoubleShape(std::size_t(binCount)), c);
  ex.Download(a.coverage, c.output, binCount);
  if (a.weight)
  {
    BinOcclusionKernel o;
    o.plus = k.occlusionPlus;
    o.minus = k.occlusionMinus;
    o.output = ex.OutputFor(a.occlusion, binCount);
    o.count = binCount;
    o.scale = p.occlusionScale;
    ex.Launch(LaunchShape::Cover({ binCount, 1, 1 }, { 128, 1, 1 }), o);
    ex.Download(a.occlusion, o.output, binCount);
  }
}
} // namespace obscura::kernels
#endif
