// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraVisibilityKernel_h
#define obscuraVisibilityKernel_h
/** \file
 * \brief The visibility ray caster (thesis sec. 2.9, ch. 3 and the per-bin channel V -> B of ch. 8): the one
 * source of obscura::VisibilityRayCaster::Cast (Logic/RayCasting) on every device. Per ray (VisibilityRayCast):
 * ray origin, clipping to the sampled box, the global depth grid with its leaps over empty 4^3 blocks, trilinear
 * sampling, post-classification, front-to-back compositing, early termination.
 *
 * Two launches of that ray differ only in how the splats alpha_i T_i w_q into voxels (and bins) are summed. On the
 * CPU (VisibilityStripKernel, RunVisibilityStrips) one thread casts a strip of columns, strips that share no voxel
 * in parallel, into double sums in an order fixed by the strips. On the GPU (VisibilityCastKernel,
 * RunVisibilityCast) one thread casts one ray, rays concurrently, so each addend is rounded to 128-bit fixed point
 * (two 64-bit words: a high word at VisibilityFixedScale, the finest power of two at which the sum provably fits,
 * and a low word 2^-64 of that) and added with integer atomics: the sum is exact, hence independent of thread
 * order, and the emulated and device runs agree bit for bit. Per-ray results are the same bits in both; the sums
 * differ by at most FixedPointSumBound(). */
#include "obscuraKernelLaunch.h"
#include "obscuraBinIndex.h"
#include "obscuraEmptySpaceMarch.h"
#include "obscuraRayPrimitives.h"
#include "obscuraTableIndex.h"
#include "obscuraTrilinearStencil.h"

#include <cmath>
#include <cstdint>
#include <vector>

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

/** \brief Where the contributions of the GPU's cast go: 128-bit fixed-point sums through integer atomics
 * (AddVisibilityFixed), exact, so any thread order gives the same bits. Null arrays are not computed. */
struct VisibilityFixedSums
{
  unsigned long long * voxels = nullptr; ///< two words per voxel
  unsigned long long * bins = nullptr;   ///< two words per bin
  double               voxelScale = 1.0, binScale = 1.0;

  OBSCURA_HD void
  AddVoxel(std::size_t v, double value) const
  {
    AddVisibilityFixed(voxels + 2 * v, value, voxelScale);
  }
  OBSCURA_HD void
  AddBin(int b, double value) const
  {
    AddVisibilityFixed(bins + 2 * b, value, binScale);
  }
};

/** \brief Where the contributions of the CPU's cast go: double sums, each added in an order the launch fixes
 * (VisibilityStripKernel), so no two threads add to one sum. Null arrays are not computed. */
struct VisibilityDoubleSums
{
  double * voxels = nullptr;
  double * bins = nullptr;

  OBSCURA_HD void
  AddVoxel(std::size_t v, double value) const
  {
    voxels[v] += value;
  }
  OBSCURA_HD void
  AddBin(int b, double value) const
  {
    bins[b] += value;
  }
};

/** \brief One ray of the cast: its origin, clipping, the march over non-empty blocks, sampling, classification and
 * front-to-back compositing, each contribution alpha_i T_i added to the sample's voxels (trilinear weights) and
 * bin through `sums` (VisibilityFixedSums or VisibilityDoubleSums), and the ray's energy, transparency and samples. */
struct VisibilityRayCast
{
  VisibilityCastParameters p;
  const float *            values = nullptr;
  const float *            gradient = nullptr; ///< interpolated only when set (gradient opacity or gradient bins)
  const double *           alphaTable = nullptr;
  const float *            gradientOpacity = nullptr;
  const unsigned char *    blockDistance = nullptr;
  const unsigned char *    slots = nullptr; ///< nearest voxel's slot, with bins and slotCount > 1
  double *                 rayEnergy = nullptr;
  double *                 rayTransparency = nullptr;
  unsigned int *           raySamples = nullptr;

  template <class Sums>
  OBSCURA_HD void
  Cast(int i, int j, const Sums & sums) const
  {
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
        if (sums.voxels)
          for (int q = 0; q < 8; ++q)
            sums.AddVoxel(st.offset[q], contribution * st.weight[q]);
        if (sums.bins)
        {
          int slot = 0;
          if (slots)
            slot = slots[st.NearestOffset()];
          const int bin =
            (slot * p.intensityBins + BinIndex((value - p.intensityLow) / p.intensityWidth, p.intensityBins)) *
              p.gradientBins +
            (p.gradientBins > 1 ? BinIndex(gm / p.gradientWidth, p.gradientBins) : 0);
          sums.AddBin(bin, contribution);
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

/** One thread per ray, the sums in fixed point: the GPU's cast. */
struct VisibilityCastKernel
{
  VisibilityRayCast   ray;
  VisibilityFixedSums sums;

  OBSCURA_HD void
  operator()(const Index3 & id) const
  {
    if (id.x < ray.p.rays && id.y < ray.p.rays && id.z == 0)
      ray.Cast(id.x, id.y, sums);
  }
};

/** \brief The width, in rays, of the CPU's strips of image-plane columns: a sample touches voxels whose centres lie
 * within one cell diagonal of it, so strips wider than two diagonals never share a voxel with the strip after
 * next. */
inline int
VisibilityStripWidth(const double spacing[3], double raySpacing)
{
  const double diagonal = std::sqrt(spacing[0] * spacing[0] + spacing[1] * spacing[1] + spacing[2] * spacing[2]);
  return static_cast<int>(std::ceil(2.0 * diagonal / raySpacing)) + 1;
}

/** \brief One thread per strip of `stripWidth` image-plane columns of one phase (strips 2 s + phase), the sums in
 * double: the CPU's cast. Strips of one phase share no voxel, and each adds its rays row by row, so every voxel
 * receives its contributions in the same order whatever the thread count; each strip has its own bin partials
 * (`stripBins`, binCount per strip), which the host reduces in strip order. Rows outer, the strip's few columns
 * inner: consecutive rays are neighbours, so the voxels one ray splats into are still in cache for the next. */
struct VisibilityStripKernel
{
  VisibilityRayCast ray;
  double *          voxels = nullptr;    ///< vis(z|v), null: not computed
  double *          stripBins = nullptr; ///< per strip, binCount partials of vis(b|v); null: not computed
  int               binCount = 0, stripWidth = 1, phase = 0;

  OBSCURA_HD void
  operator()(const Index3 & id) const
  {
    const int strip = 2 * id.x + phase, n = ray.p.rays;
    const int i0 = strip * stripWidth, i1 = i0 + stripWidth < n ? i0 + stripWidth : n;
    if (i0 >= n || id.y > 0 || id.z > 0)
      return;
    VisibilityDoubleSums sums;
    sums.voxels = voxels;
    sums.bins = stripBins ? stripBins + std::size_t(strip) * binCount : nullptr;
    for (int j = 0; j < n; ++j)
      for (int i = i0; i < i1; ++i)
        ray.Cast(i, j, sums);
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

/** The per-ray inputs and outputs of a cast on one executor (uploaded inputs, per-ray output buffers). */
template <class Executor>
VisibilityRayCast
VisibilityRayBuffers(Executor & ex, const VisibilityCastParameters & p, const VisibilityCastArrays & a)
{
  const std::size_t voxels = p.extent.Count(), rays = std::size_t(p.rays) * p.rays;
  VisibilityRayCast k;
  k.p = p;
  k.values = ex.Input(a.volume, voxels);
  k.gradient = a.gradientMagnitude ? ex.Input(a.gradientMagnitude, voxels) : nullptr;
  k.alphaTable = ex.Input(a.alphaTable, std::size_t(p.tableLast) + 1);
  k.gradientOpacity =
    p.gradientOpacityLast >= 0 ? ex.Input(a.gradientOpacity, std::size_t(p.gradientOpacityLast) + 1) : nullptr;
  k.blockDistance = ex.Input(a.blockDistances, p.blocks.Count());
  k.slots = a.binVisibility && a.slots ? ex.Input(a.slots, voxels) : nullptr;
  k.rayEnergy = ex.OutputFor(a.rayEnergy, rays);
  k.rayTransparency = ex.OutputFor(a.rayTransparency, rays);
  k.raySamples = ex.OutputFor(a.raySamples, rays);
  return k;
}

template <class Executor>
void
DownloadVisibilityRays(Executor & ex, const VisibilityRayCast & k, const VisibilityCastArrays & a)
{
  const std::size_t rays = std::size_t(k.p.rays) * k.p.rays;
  ex.Download(a.rayEnergy, k.rayEnergy, rays);
  ex.Download(a.rayTransparency, k.rayTransparency, rays);
  ex.Download(a.raySamples, k.raySamples, rays);
}

/** The whole cast on one executor, one thread per ray (the GPU's): upload, the ray launch, the fixed-point
 * conversions, download. */
template <class Executor>
void
RunVisibilityCast(Executor & ex, const VisibilityCastParameters & p, const VisibilityCastArrays & a)
{
  const std::size_t    voxels = p.extent.Count();
  const std::size_t    binCount = std::size_t(p.intensityBins) * p.gradientBins * p.slotCount;
  VisibilityCastKernel k;
  k.ray = VisibilityRayBuffers(ex, p, a);
  k.sums.voxels = a.voxelVisibility ? ex.template Scratch<unsigned long long>(2 * voxels) : nullptr;
  k.sums.bins = a.binVisibility ? ex.template Scratch<unsigned long long>(2 * binCount) : nullptr;
  k.sums.voxelScale = p.voxelScale;
  k.sums.binScale = p.binScale;
  // 32 x 4 neighbouring rays per block: their samples touch neighbouring voxels.
  ex.Launch(LaunchShape::Cover({ p.rays, p.rays, 1 }, { 32, 4, 1 }), k);
  DownloadVisibilityRays(ex, k.ray, a);
  auto convert = [&](const unsigned long long * fixed, double * host, std::size_t count, double scale) {
    VisibilityFromFixedKernel c;
    c.fixed = fixed;
    c.scale = scale;
    c.output = ex.OutputFor(host, count);
    c.count = count;
    ex.Launch(FixedToDoubleShape(count), c);
    ex.Download(host, c.output, count);
  };
  if (k.sums.voxels)
    convert(k.sums.voxels, a.voxelVisibility, voxels, p.voxelScale);
  if (k.sums.bins)
    convert(k.sums.bins, a.binVisibility, binCount, p.binScale);
}

/** \brief The whole cast on one executor in strips of `stripWidth` columns (the CPU's, VisibilityStripKernel): even
 * strips, then odd strips, each phase half of the executor's progress (all of it for a single strip); vis(b|v) is
 * the strips' partials summed in strip order. The double sums are the same bits for any number of threads.
 * vis(z|v) is added to a.voxelVisibility, which the caller zeroes (a CPU executor adds in place, so a cast over a
 * reused buffer clears it once). */
template <class Executor>
void
RunVisibilityStrips(Executor & ex, const VisibilityCastParameters & p, const VisibilityCastArrays & a, int stripWidth)
{
  const std::size_t     voxels = p.extent.Count();
  const int             binCount = p.intensityBins * p.gradientBins * p.slotCount;
  const int             strips = (p.rays + stripWidth - 1) / stripWidth;
  VisibilityStripKernel k;
  k.ray = VisibilityRayBuffers(ex, p, a);
  k.stripWidth = stripWidth;
  k.binCount = binCount;
  if (a.voxelVisibility)
    k.voxels = ex.OutputFor(a.voxelVisibility, voxels);
  k.stripBins = a.binVisibility ? ex.template Scratch<double>(std::size_t(strips) * binCount) : nullptr;
  const float share = strips > 1 ? 0.5f : 1.0f;
  for (k.phase = 0; k.phase < 2 && k.phase < strips; ++k.phase)
  {
    ex.ShareProgress(share * k.phase, share * (k.phase + 1));
    ex.Launch(LaunchShape::Cover({ (strips - k.phase + 1) / 2, 1, 1 }, { 1, 1, 1 }), k);
  }
  DownloadVisibilityRays(ex, k.ray, a);
  if (a.voxelVisibility)
    ex.Download(a.voxelVisibility, k.voxels, voxels);
  if (!a.binVisibility)
    return;
  std::vector<double> partials(std::size_t(strips) * binCount);
  ex.Download(partials.data(), k.stripBins, partials.size());
  for (int b = 0; b < binCount; ++b)
    a.binVisibility[b] = 0.0;
  for (int s = 0; s < strips; ++s)
    for (int b = 0; b < binCount; ++b)
      a.binVisibility[b] += partials[std::size_t(s) * binCount + b];
}
} // namespace obscura::kernels
#endif
