// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraBinRayCast_h
#define obscuraBinRayCast_h
/** \file
 * \brief One ray of the transfer-function optimiser's caster (thesis ch. 8, eqs. 8.16-8.26), for every launch of it
 * (obscuraBinVisibilityKernel.h): the ray origin, clipping, the depth grid, each sample's bin (SampleBinner),
 * front-to-back compositing with early termination, and the adjoint's occlusion sums accumulated from the back of
 * the ray (BinRayCast), whatever the source of the bins (walked through the volume, or cached), the adjoint's tape
 * and the sums' sink. */
#include "obscuraVisibilityKernel.h"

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
  SampleBinner binner; ///< a copy: the sums' stores cannot alias its fields
  double       o[3] = {}, direction[3] = {};
  double       step = 1.0, tExit = 0.0;
  long         k0 = 0;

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
    return binner(ci);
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

  /** Sample s, its bin and the transparency T in front of it, in the forward pass; false: the ray is too long. */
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
    bins.binner = binner;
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
    const double * a = alpha; // locals: the sums' stores cannot alias them
    const double   threshold = p.threshold;
    BinRay         ray;
    double         T = 1.0;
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
      T *= 1.0 - a[bin];
      if (T < threshold)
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
} // namespace obscura::kernels
#endif
