// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraVisibilityKernel_h
#define obscuraVisibilityKernel_h
/** \file
 * \brief The visibility ray caster (thesis sec. 2.9, ch. 3 and the per-bin channel V -> B of ch. 8), one thread
 * per ray: the per-thread work of obscura::VisibilityRayCaster::Cast (Logic/RayCasting), the same operations in
 * the same order for each ray (ray origin, clipping to the sampled box, the global depth grid with its leaps over
 * empty 4^3 blocks, trilinear sampling, post-classification, front-to-back compositing, early termination).
 *
 * Per ray (absorbed energy, remaining transparency, samples) the results are the CPU's bits. The CPU splats each
 * contribution alpha_i T_i w_q into voxels (and bins) in double, in an order fixed by its strips of rays; here
 * rays run concurrently, so each addend is rounded to 128-bit fixed point (two 64-bit words: a high word at
 * VisibilityFixedScale, the finest power of two at which the sum provably fits, and a low word 2^-64 of that) and
 * added with integer atomics: the sum is exact, hence independent of thread order, and the emulated and device
 * runs agree bit for bit.
 * Against the CPU's double sums the difference is bounded by FixedPointSumBound(). */
#include "obscuraKernelLaunch.h"
#include "obscuraBinIndex.h"
#include "obscuraEmptySpaceMarch.h"
#include "obscuraRayPrimitives.h"
#include "obscuraTableIndex.h"
#include "obscuraTrilinearStencil.h"

#include <cmath>
#include <cstdint>

namespace obscura::kernels
{
/** \brief The fixed-point scale (units per 1, a power of two) for sums of non-negative addends that cannot exceed
 * `largestSum`: the largest 2^k with largestSum * 2^k <= 2^62, so the 64-bit counter cannot overflow (the addends'
 * roundings add at most half a unit each) and the resolution 2^-k is as fine as that allows. */
inline double
VisibilityFixedScale(double largestSum)
{
  int exponent = 0;
  std::frexp(largestSum > 1.0 ? largestSum : 1.0, &exponent); // largestSum <= 2^exponent
  return std::ldexp(1.0, 62 - exponent);
}

/** 2^64: the low word of a 128-bit fixed-point sum counts units of 2^-64 of the high word's unit. */
constexpr double kVisibilityLowWord = 18446744073709551616.0;

OBSCURA_HD inline unsigned long long
VisibilityFetchAdd(unsigned long long * target, unsigned long long value)
{
#if defined(__CUDA_ARCH__)
  return atomicAdd(target, value);
#else
  return __atomic_fetch_add(target, value, __ATOMIC_RELAXED);
#endif
}

/** \brief Adds a non-negative addend to a 128-bit fixed-point sum (pair[0]: units of 1 / scale; pair[1]: units of
 * 2^-64 of those) with integer atomics. value * scale splits exactly into its integer part and its fraction; the
 * fraction rounds to nearest at 2^-64 of a unit (the same integer on host and device); a wrap of the low word is
 * carried into the high word. Integer sums with their carries are exact, so the total does not depend on the
 * order of the additions. 128 bits rather than 64: the smallest contributions (a far corner's trilinear weight
 * times a ray's last transparency, 1e-20 and less) keep their relative precision, so the voxels seen only that
 * faintly keep their VOMI. */
OBSCURA_HD inline void
AddVisibilityFixed(unsigned long long * pair, double value, double scale)
{
  const double v = value * scale; // exact: a power of two
  const double whole = floor(v);
#if defined(__CUDA_ARCH__)
  const unsigned long long high = __double2ull_rz(whole);
  const unsigned long long low = __double2ull_rn((v - whole) * kVisibilityLowWord);
#else
  const unsigned long long high = static_cast<unsigned long long>(whole);
  const unsigned long long low = static_cast<unsigned long long>(std::nearbyint((v - whole) * kVisibilityLowWord));
#endif
  if (high)
    AtomicAdd(pair, high);
  if (low && VisibilityFetchAdd(pair + 1, low) + low < low)
    AtomicAdd(pair, 1ull); // the low word wrapped
}

/** The sum as a double (a few roundings: high word, low word, their sum; the same on host and device). */
OBSCURA_HD inline double
FromVisibilityFixed(const unsigned long long * pair, double scale)
{
  return (static_cast<double>(pair[0]) + static_cast<double>(pair[1]) / kVisibilityLowWord) / scale;
}

/** \brief Largest |fixed-point sum - CPU double sum| of at most `addends` non-negative terms whose sum is at most
 * `largestSum`: each addend is rounded to within half a low-word unit (2^-65 / scale), the conversion back to
 * double rounds three times, and a double sum of m non-negative terms in any order is within (m - 1) 2^-53 of
 * its exact value times the sum. */
inline double
FixedPointSumBound(double addends, double largestSum, double scale)
{
  return addends * (0.5 / scale / kVisibilityLowWord) + (addends + 3.0) * largestSum * std::ldexp(1.0, -53);
}

/** \brief The most rays whose samples can reach one voxel: its trilinear support, the 2-cell cube around it, lies in
 * a sphere of radius d (the cell diagonal, mm), which rays `raySpacing` apart meet at most (2d / raySpacing + 1)^2
 * times. Each ray's contributions sum to at most 1 (a telescoping sum), so this also bounds a voxel's vis(z|v). */
inline double
RaysPerVoxelBound(const double spacing[3], double raySpacing)
{
  const double d = std::sqrt(spacing[0] * spacing[0] + spacing[1] * spacing[1] + spacing[2] * spacing[2]);
  const double across = std::floor(2.0 * d / raySpacing) + 1.0;
  return across * across;
}

/** The most contributions one voxel can receive in one cast: RaysPerVoxelBound rays, each with at most
 * 2d / step + 1 samples inside the voxel's support. */
inline double
VoxelContributionsBound(const double spacing[3], double raySpacing, double step)
{
  const double d = std::sqrt(spacing[0] * spacing[0] + spacing[1] * spacing[1] + spacing[2] * spacing[2]);
  return RaysPerVoxelBound(spacing, raySpacing) * (std::floor(2.0 * d / step) + 1.0);
}

/** Everything one cast needs besides the arrays (host doubles, as VisibilityRayCaster computes them). */
struct VisibilityCastParameters
{
  Extent3 extent;                  ///< volume voxels
  double  physicalToIndex[9] = {}; ///< column-major as glm: [3 * column + row]
  double  origin[3] = {};          ///< physical position of voxel 0
  double  front[3] = {};           ///< centre of the ray disc: the bounding sphere's point facing the viewer
  double  u[3] = {}, w[3] = {};    ///< image-plane axes (ViewFrame)
  double  direction[3] = {};       ///< index units per mm along the rays
  double  raySpacing = 1.0, half = 0.0, step = 0.5, threshold = 1e-4;
  int     rays = 1; ///< the ray grid is rays x rays; ray (i, j) at j * rays + i
  /** Fixed-point scales (VisibilityFixedScale): of vis(z|v), for RaysPerVoxelBound; of vis(b|v), for rays^2. */
  double voxelScale = 1.0, binScale = 1.0;
  // Classification: the per-step opacity table and its indexer, the optional gradient opacity.
  int    tableLast = 0;
  double scalarMinimum = 0.0, scalarScale = 1.0;
  int    gradientOpacityLast = -1; ///< -1: no gradient opacity
  double gradientMaximum = 1.0;
  // Empty-space leaping over 4^3 blocks (EmptySpaceMap): the block grid.
  Extent3 blocks;
  // Bins (BinLayout).
  int    intensityBins = 1, gradientBins = 1, slotCount = 1;
  double intensityLow = 0.0, intensityWidth = 1.0, gradientWidth = 1.0;
};

struct VisibilityCastKernel
{
  VisibilityCastParameters p;
  const float *            values = nullptr;
  const float *            gradient = nullptr; ///< interpolated only when set (gradient opacity or gradient bins)
  const double *           alphaTable = nullptr;
  const float *            gradientOpacity = nullptr;
  const unsigned char *    blockDistance = nullptr;
  const unsigned char *    slots = nullptr;  ///< nearest voxel's slot, with bins and slotCount > 1
  unsigned long long *     voxels = nullptr; ///< 128-bit fixed point: two words per voxel (AddVisibilityFixed)
  unsigned long long *     bins = nullptr;   ///< two words per bin
  double *                 rayEnergy = nullptr;
  double *                 rayTransparency = nullptr;
  unsigned int *           raySamples = nullptr;

  OBSCURA_HD void
  operator()(const Index3 & id) const
  {
    if (id.x >= p.rays || id.y >= p.rays || id.z > 0)
      return;
    const int         i = id.x, j = id.y;
    const std::size_t r = std::size_t(j) * p.rays + i;
    double            o[3];
    DiscRayOrigin(p.front, p.u, p.w, p.physicalToIndex, p.origin, p.raySpacing, p.half, i, j, o);
    double       T = 1.0, energy = 0.0;
    unsigned int samples = 0;
    double       tEnter, tExit;
    const int    size[3] = { p.extent.x, p.extent.y, p.extent.z };
    if (ClipRayToSampledBox(size, o, p.direction, tEnter, tExit))
    {
      EmptySpaceMarch march;
      march.distances = blockDistance;
      const int blocks[3] = { p.blocks.x, p.blocks.y, p.blocks.z };
      for (int a = 0; a < 3; ++a)
      {
        march.size[a] = size[a];
        march.blocks[a] = blocks[a];
      }
      march.March(o, p.direction, tEnter, tExit, p.step, [&](const double ci[3], long long) {
        TrilinearStencil st;
        st.Set(ci, size);
        ++samples;
        const double value = st.Interpolate(values);
        double alpha = alphaTable[TableIndex((value - p.scalarMinimum) * p.scalarScale, std::size_t(p.tableLast))];
        double gm = 0.0;
        if (gradient)
        {
          gm = st.Interpolate(gradient);
          if (gradientOpacity)
            alpha *= gradientOpacity[TableIndex(gm / p.gradientMaximum * double(p.gradientOpacityLast),
                                                std::size_t(p.gradientOpacityLast))];
        }
        if (alpha <= 0.0)
          return true;
        const double contribution = alpha * T;
        energy += contribution;
        if (voxels)
          for (int q = 0; q < 8; ++q)
            AddVisibilityFixed(voxels + 2 * st.offset[q], contribution * st.weight[q], p.voxelScale);
        if (bins)
        {
          int slot = 0;
          if (slots)
            slot = slots[st.NearestOffset()];
          const int bin =
            (slot * p.intensityBins + BinIndex((value - p.intensityLow) / p.intensityWidth, p.intensityBins)) *
              p.gradientBins +
            (p.gradientBins > 1 ? BinIndex(gm / p.gradientWidth, p.gradientBins) : 0);
          AddVisibilityFixed(bins + 2 * bin, contribution, p.binScale);
        }
        T *= 1.0 - alpha;
        return T >= p.threshold;
      });
    }
    rayEnergy[r] = energy;
    rayTransparency[r] = T;
    raySamples[r] = samples;
  }
};

/** One thread per voxel (or bin): the fixed-point sums (two words each) as doubles. */
struct VisibilityFromFixedKernel
{
  const unsigned long long * fixed = nullptr;
  double *                   output = nullptr;
  std::size_t                count = 0;
  double                     scale = 1.0;
  OBSCURA_HD void
  operator()(const Index3 & i) const
  {
    const std::size_t v = std::size_t(i.y) * 65536 + std::size_t(i.x);
    if (v < count)
      output[v] = FromVisibilityFixed(fixed + 2 * v, scale);
  }
};

/** The arrays of one cast (host memory). Optional inputs and outputs are null when not used. */
struct VisibilityCastArrays
{
  const float *         volume = nullptr;
  const float *         gradientMagnitude = nullptr; ///< with gradient opacity or gradient bins
  const double *        alphaTable = nullptr;        ///< tableLast + 1 per-step opacities
  const float *         gradientOpacity = nullptr;   ///< gradientOpacityLast + 1 entries, or null
  const unsigned char * blockDistances = nullptr;    ///< EmptySpaceMap::Classify, blocks.Count() entries
  const unsigned char * slots = nullptr;             ///< one per voxel, with bins and slotCount > 1
  double *              voxelVisibility = nullptr;   ///< vis(z|v), extent.Count() (null: not computed)
  double *              binVisibility = nullptr;     ///< vis(b|v), BinCount() (null: not computed)
  double *              rayEnergy = nullptr;         ///< rays^2
  double *              rayTransparency = nullptr;   ///< rays^2
  unsigned int *        raySamples = nullptr;        ///< rays^2
};

inline LaunchShape
FixedToDoubleShape(std::size_t count)
{
  const int rows = static_cast<int>((count + 65535) / 65536);
  return LaunchShape::Cover({ static_cast<int>(count < 65536 ? count : 65536), rows, 1 }, { 256, 1, 1 });
}

/** The whole cast on one executor: upload, the ray launch, the fixed-point conversions, download. */
template <class Executor>
void
RunVisibilityCast(Executor & ex, const VisibilityCastParameters & p, const VisibilityCastArrays & a)
{
  const std::size_t    voxels = p.extent.Count(), rays = std::size_t(p.rays) * p.rays;
  const std::size_t    binCount = std::size_t(p.intensityBins) * p.gradientBins * p.slotCount;
  VisibilityCastKernel k;
  k.p = p;
  k.values = ex.Input(a.volume, voxels);
  k.gradient = a.gradientMagnitude ? ex.Input(a.gradientMagnitude, voxels) : nullptr;
  k.alphaTable = ex.Input(a.alphaTable, std::size_t(p.tableLast) + 1);
  k.gradientOpacity =
    p.gradientOpacityLast >= 0 ? ex.Input(a.gradientOpacity, std::size_t(p.gradientOpacityLast) + 1) : nullptr;
  k.blockDistance = ex.Input(a.blockDistances, p.blocks.Count());
  k.slots = a.binVisibility && a.slots ? ex.Input(a.slots, voxels) : nullptr;
  k.voxels = a.voxelVisibility ? ex.template Scratch<unsigned long long>(2 * voxels) : nullptr;
  k.bins = a.binVisibility ? ex.template Scratch<unsigned long long>(2 * binCount) : nullptr;
  k.rayEnergy = ex.OutputFor(a.rayEnergy, rays);
  k.rayTransparency = ex.OutputFor(a.rayTransparency, rays);
  k.raySamples = ex.OutputFor(a.raySamples, rays);
  // 32 x 4 neighbouring rays per block: their samples touch neighbouring voxels.
  ex.Launch(LaunchShape::Cover({ p.rays, p.rays, 1 }, { 32, 4, 1 }), k);
  ex.Download(a.rayEnergy, k.rayEnergy, rays);
  ex.Download(a.rayTransparency, k.rayTransparency, rays);
  ex.Download(a.raySamples, k.raySamples, rays);
  auto convert = [&](const unsigned long long * fixed, double * host, std::size_t count, double scale) {
    VisibilityFromFixedKernel c;
    c.fixed = fixed;
    c.scale = scale;
    c.output = ex.OutputFor(host, count);
    c.count = count;
    ex.Launch(FixedToDoubleShape(count), c);
    ex.Download(host, c.output, count);
  };
  if (k.voxels)
    convert(k.voxels, a.voxelVisibility, voxels, p.voxelScale);
  if (k.bins)
    convert(k.bins, a.binVisibility, binCount, p.binScale);
}
} // namespace obscura::kernels
#endif
