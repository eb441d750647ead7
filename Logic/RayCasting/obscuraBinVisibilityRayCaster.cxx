// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraBinVisibilityRayCaster.h"
#include "obscuraBinVisibility.h"
#include "obscuraError.h"
#include "obscuraVisibilityRayCaster.h" // SetKernelRays
#include "itkMultiThreaderBase.h"
#include <cmath>

namespace obscura
{
void
BinVisibilityRayCaster::SetVolume(const VolumeType * volume)
{
  m_Volume = volume;
  m_Geometry = VolumeGeometry::FromImage(volume);
  ClearCache();
}

void
BinVisibilityRayCaster::ClearCache()
{
  m_Cache.clear();
  m_CachedBytes = 0;
}

BinVisibilityRayCaster::Rays
BinVisibilityRayCaster::Prepare(const glm::dvec3 & viewDirection) const
{
  if (!m_Volume)
    throw Error("bin visibility ray caster", "no volume set");
  const BinLayout & L = m_Layout;
  if (L.gradientBins > 1 && !m_Gradient)
    throw Error("bin visibility ray caster", "gradient bins need a gradient magnitude volume");
  if (L.slotCount > 1 && (!m_Slots || m_Slots->size() != m_Geometry.VoxelCount()))
    throw Error("bin visibility ray caster", "slots need a slot map on the volume's grid");
  Rays r;
  r.frame = ViewFrame(viewDirection);
  r.spacing = GetRaySpacing();
  r.n = std::max(1, static_cast<int>(std::ceil(2.0 * m_Geometry.radius / r.spacing)));
  r.blocks = (r.n + kRowsPerBlock - 1) / kRowsPerBlock;
  return r;
}

template <class Visit>
void
BinVisibilityRayCaster::WalkBlock(const Rays & rays, int block, Visit && visit) const
{
  const VolumeGeometry & g = m_Geometry;
  const BinLayout &      L = m_Layout;
  const double           spacing = rays.spacing, step = GetSampleDistance();
  const float *          values = m_Volume->GetBufferPointer();
  const float *          gradient = L.gradientBins > 1 ? m_Gradient->GetBufferPointer() : nullptr;
  const std::uint8_t *   slots = L.slotCount > 1 ? m_Slots->data() : nullptr;
  const glm::dvec3       dIndex = g.physicalToIndex * (-rays.frame.view);
  const glm::dvec3       front = g.centre + g.radius * rays.frame.view;
  const double           half = 0.5 * rays.n * spacing;
  // The sample's bin: the kernel's arithmetic (BinCastKernel), hence its bits.
  const kernels::SampleBinner binOf{ { g.size[0], g.size[1], g.size[2] },
                                     values,
                                     gradient,
                                     slots,
                                     L.intensityBins,
                                     L.gradientBins,
                                     L.intensityLow,
                                     1.0 / L.intensityWidth,
                                     1.0 / L.gradientWidth };
  const int                   j0 = block * kRowsPerBlock, j1 = std::min(rays.n, j0 + kRowsPerBlock);
  for (int j = j0; j < j1; ++j)
    for (int i = 0; i < rays.n; ++i)
    {
      const glm::dvec3 o = g.DiscRayOrigin(front, rays.frame.u, rays.frame.w, spacing, half, i, j);
      double           tEnter, tExit;
      if (!g.ClipRay(o, dIndex, tEnter, tExit))
        continue;
      const long k0 = static_cast<long>(std::ceil(tEnter / step));
      if (k0 * step > tExit)
        continue; // grazes the box between two sample planes
      visit.BeginRay();
      for (long k = k0; k * step <= tExit; ++k)
      {
        const glm::dvec3 ci = o + (k * step) * dIndex;
        const double     c[3] = { ci.x, ci.y, ci.z };
        const int        b = binOf(c);
        if (!visit.Sample(b))
          break;
      }
      visit.EndRay();
    }
}

void
BinVisibilityRayCaster::CacheBins(const std::vector<glm::dvec3> & directions, std::size_t maximumBytes)
{
  ClearCache();
  if (m_Layout.BinCount() > 65536)
    return; // the bins do not fit 16 bits: every cast walks the volume
  for (const glm::dvec3 & direction : directions)
  {
    const Rays             rays = Prepare(direction);
    std::vector<BlockBins> blocks(rays.blocks);
    auto                   threader = itk::MultiThreaderBase::New();
    threader->ParallelizeArray(
      0,
      rays.blocks,
      [&](itk::SizeValueType b) {
        struct Record // every sample to the box's far side: the cast's own early termination still applies
        {
          BlockBins & out;
          void
          BeginRay()
          {}
          bool
          Sample(int bin)
          {
            out.bins.push_back(static_cast<std::uint16_t>(bin));
            return true;
          }
          void
          EndRay()
          {
            out.rayEnds.push_back(out.bins.size());
          }
        } record{ blocks[b] };
        WalkBlock(rays, static_cast<int>(b), record);
        blocks[b].bins.shrink_to_fit();
      },
      nullptr);
    std::size_t bytes = 0;
    for (const BlockBins & b : blocks)
      bytes += b.bins.size() * sizeof(std::uint16_t) + b.rayEnds.size() * sizeof(std::size_t);
    if (m_CachedBytes + bytes > maximumBytes)
      return; // the directions cached so far stay; the others walk the volume
    m_CachedBytes += bytes;
    m_Cache.push_back({ direction, std::move(blocks) });
  }
}

void
BinVisibilityRayCaster::Cast(const glm::dvec3 & viewDirection, const std::vector<double> & alpha, Result & result,
                             const std::vector<double> * weights) const
{
  const Rays rays = Prepare(viewDirection);
  const int  binCount = m_Layout.BinCount();
  if (static_cast<int>(alpha.size()) != binCount)
    throw Error("bin visibility ray caster",
                "the opacity vector has " + std::to_string(alpha.size()) + " entries for " + std::to_string(binCount) +
                  " bins");
  if (weights && static_cast<int>(weights->size()) != binCount)
    throw Error("bin visibility ray caster", "the weight vector does not match the bins");
  if (m_Device.kernels)
  {
    CastOnKernel(viewDirection, alpha, result, weights);
    return;
  }
  const std::vector<BlockBins> * cached = nullptr;
  for (const CachedDirection & c : m_Cache)
    if (c.direction == viewDirection)
      cached = &c.blocks;

  // Fixed blocks of rows, whatever the thread count: the reduction order never changes.
  const int                        blocks = rays.blocks;
  std::vector<std::vector<double>> partial(blocks), partialOcclusion(weights ? blocks : 0);
  const double *                   w = weights ? weights->data() : nullptr;
  std::vector<double>              blockEnergy(blocks, 0.0), blockRays(blocks, 0.0);
  std::vector<std::size_t>         blockSamples(blocks, 0);
  const double                     threshold = m_EarlyTermination;
  const double *                   a = alpha.data();

  // Front-to-back compositing of one block's rays, sample by sample; the same arithmetic whether the bins come
  // from the volume or from the cache, so a cached cast is bit-identical to a walked one.
  struct Composite
  {
    double *                              e;
    double *                              occ;
    const double *                        w;
    const double *                        a;
    double                                threshold;
    std::vector<std::pair<int, double>> & ray; // the adjoint's samples: bin, w_b alpha_b T
    double                                energy = 0.0, rays = 0.0, T = 1.0;
    std::size_t                           samples = 0;
    void
    BeginRay()
    {
      rays += 1.0;
      T = 1.0;
      ray.clear();
    }
    bool
    Sample(int b)
    {
      ++samples;
      e[b] += T;
      if (occ)
        ray.emplace_back(b, w[b] * a[b] * T);
      T *= 1.0 - a[b];
      return !(T < threshold);
    }
    void
    EndRay()
    {
      energy += 1.0 - T;
      // sum over the samples m behind sample l of w_b(m) alpha T_m, accumulated per bin of l: summed from the
      // back, so no suffix is a difference of two large prefixes.
      double behind = 0.0;
      for (std::size_t m = ray.size(); m-- > 0;)
      {
        occ[ray[m].first] += behind;
        behind += ray[m].second;
      }
    }
  };
  auto castBlock = [&](int block) {
    partial[block].assign(binCount, 0.0);
    double * occ = nullptr;
    if (w)
    {
      partialOcclusion[block].assign(binCount, 0.0);
      occ = partialOcclusion[block].data();
    }
    std::vector<std::pair<int, double>> ray;
    Composite                           c{ partial[block].data(), occ, w, a, threshold, ray };
    if (cached)
    {
      const BlockBins & bins = (*cached)[block];
      std::size_t       begin = 0;
      for (const std::size_t end : bins.rayEnds)
      {
        c.BeginRay();
        for (std::size_t k = begin; k < end && c.Sample(bins.bins[k]); ++k)
        {}
        c.EndRay();
        begin = end;
      }
    }
    else
      WalkBlock(rays, block, c);
    blockEnergy[block] = c.energy;
    blockRays[block] = c.rays;
    blockSamples[block] = c.samples;
  };
  auto threader = itk::MultiThreaderBase::New();
  threader->ParallelizeArray(
    0, blocks, [&](itk::SizeValueType b) { castBlock(static_cast<int>(b)); }, nullptr);

  result.coverage.assign(binCount, 0.0);
  result.occlusion.assign(w ? binCount : 0, 0.0);
  result.energy = result.maximumEnergy = 0.0;
  result.samples = 0;
  for (int b = 0; b < blocks; ++b)
  {
    for (int i = 0; i < binCount; ++i)
      result.coverage[i] += partial[b][i];
    if (w)
      for (int i = 0; i < binCount; ++i)
        result.occlusion[i] += partialOcclusion[b][i];
    result.energy += blockEnergy[b];
    result.maximumEnergy += blockRays[b];
    result.samples += blockSamples[b];
  }
}

kernels::BinCastParameters
BinVisibilityRayCaster::PrepareKernelCast(const glm::dvec3 & viewDirection, double largestWeight) const
{
  // WalkBlock's host quantities, computed the same way.
  const Rays                 rays = Prepare(viewDirection);
  const VolumeGeometry &     g = m_Geometry;
  const BinLayout &          L = m_Layout;
  kernels::BinCastParameters p;
  SetKernelRays(p, g, rays.frame, rays.spacing, rays.n, GetSampleDistance(), m_EarlyTermination);
  p.intensityBins = L.intensityBins;
  p.gradientBins = L.gradientBins;
  p.slotCount = L.slotCount;
  p.intensityLow = L.intensityLow;
  p.invWidth = 1.0 / L.intensityWidth;
  p.invGradientWidth = 1.0 / L.gradientWidth;
  // e_b adds T <= 1 per sample; O_b adds at most max |w| per sample (a ray's sum of alpha T is at most 1).
  const double samples = double(rays.n) * rays.n * (std::floor(2.0 * g.radius / p.step) + 2.0);
  p.coverageScale = kernels::VisibilityFixedScale(samples);
  p.occlusionScale = kernels::VisibilityFixedScale(samples * std::max(largestWeight, 1e-300));
  return p;
}

void
BinVisibilityRayCaster::CastOnKernel(const glm::dvec3 & viewDirection, const std::vector<double> & alpha,
                                     Result & result, const std::vector<double> * weights) const
{
  double largestWeight = 0.0;
  if (weights)
    for (double w : *weights)
      largestWeight = std::max(largestWeight, std::abs(w));
  const kernels::BinCastParameters p = PrepareKernelCast(viewDirection, largestWeight);
  const std::size_t                rays = std::size_t(p.rays) * p.rays;
  const int                        binCount = m_Layout.BinCount();
  std::vector<double>              absorbed(rays);
  std::vector<unsigned char>       met(rays);
  std::vector<unsigned int>        samples(rays);
  result.coverage.assign(binCount, 0.0);
  result.occlusion.assign(weights ? binCount : 0, 0.0);
  kernels::BinCastArrays a;
  a.volume = m_Volume->GetBufferPointer();
  a.gradientMagnitude = m_Layout.gradientBins > 1 ? m_Gradient->GetBufferPointer() : nullptr;
  a.slots = m_Layout.slotCount > 1 ? m_Slots->data() : nullptr;
  a.alpha = alpha.data();
  a.weight = weights ? weights->data() : nullptr;
  a.coverage = result.coverage.data();
  a.occlusion = weights ? result.occlusion.data() : nullptr;
  a.absorbed = absorbed.data();
  a.met = met.data();
  a.samples = samples.data();
  kernels::BinVisibilityCast(KernelBackendOf(m_Device), p, a);

  // The CPU's reduction: per block of rows in ray order, then the blocks in order.
  result.energy = result.maximumEnergy = 0.0;
  result.samples = 0;
  for (int j0 = 0; j0 < p.rays; j0 += kRowsPerBlock)
  {
    double energy = 0.0, hit = 0.0;
    for (int j = j0; j < std::min(p.rays, j0 + kRowsPerBlock); ++j)
      for (int i = 0; i < p.rays; ++i)
      {
        const std::size_t r = std::size_t(j) * p.rays + i;
        if (!met[r])
          continue;
        energy += absorbed[r];
        hit += 1.0;
        result.samples += samples[r];
      }
    result.energy += energy;
    result.maximumEnergy += hit;
  }
}
} // namespace obscura
