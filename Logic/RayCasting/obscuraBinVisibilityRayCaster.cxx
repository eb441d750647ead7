// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraBinVisibilityRayCaster.h"
#include "obscuraBinVisibility.h"
#include "obscuraError.h"
#include "obscuraVisibilityRayCaster.h" // SetKernelRays
#include "obscuraThreaderExecutor.h"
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

void
BinVisibilityRayCaster::CheckInputs() const
{
  if (!m_Volume)
    throw Error("bin visibility ray caster", "no volume set");
  const BinLayout & L = m_Layout;
  if (L.gradientBins > 1 && !m_Gradient)
    throw Error("bin visibility ray caster", "gradient bins need a gradient magnitude volume");
  if (L.slotCount > 1 && (!m_Slots || m_Slots->size() != m_Geometry.VoxelCount()))
    throw Error("bin visibility ray caster", "slots need a slot map on the volume's grid");
}

kernels::BinCastArrays
BinVisibilityRayCaster::VolumeArrays() const
{
  kernels::BinCastArrays a;
  a.volume = m_Volume->GetBufferPointer();
  a.gradientMagnitude = m_Layout.gradientBins > 1 ? m_Gradient->GetBufferPointer() : nullptr;
  a.slots = m_Layout.slotCount > 1 ? m_Slots->data() : nullptr;
  return a;
}

kernels::BinCastArrays
BinVisibilityRayCaster::CastArrays(const std::vector<double> & alpha, const std::vector<double> * weights,
                                   Result & result) const
{
  const int binCount = m_Layout.BinCount();
  result.coverage.resize(binCount);
  result.occlusion.resize(weights ? binCount : 0);
  kernels::BinCastArrays a = VolumeArrays();
  a.alpha = alpha.data();
  a.weight = weights ? weights->data() : nullptr;
  a.coverage = result.coverage.data();
  a.occlusion = weights ? result.occlusion.data() : nullptr;
  return a;
}

std::vector<BinVisibilityRayCaster::BlockBins>
BinVisibilityRayCaster::RecordBins(const kernels::BinCastParameters & p) const
{
  using Kernel = kernels::BinCastBlockKernel;
  ThreaderExecutor          executor;
  const kernels::BinRayCast ray = kernels::BinRayInputs(executor, p, VolumeArrays());
  std::vector<BlockBins>    blocks(Kernel::Blocks(p.rays));
  // Every sample to the box's far side: the cast's own early termination still applies.
  executor.Launch(kernels::LaunchShape::Cover({ static_cast<int>(blocks.size()), 1, 1 }, { 1, 1, 1 }),
                  [&](const kernels::Index3 & id) {
                    BlockBins & out = blocks[id.x];
                    ray.WalkRows(
                      id.x * Kernel::kRowsPerBlock, (id.x + 1) * Kernel::kRowsPerBlock, [&](const auto & bins) {
                        for (int s = 0; bins.Has(s); ++s)
                          out.bins.push_back(static_cast<std::uint16_t>(bins[s]));
                        out.rayEnds.push_back(out.bins.size());
                      });
                    out.bins.shrink_to_fit();
                  });
  return blocks;
}

void
BinVisibilityRayCaster::CacheBins(const std::vector<glm::dvec3> & directions, std::size_t maximumBytes)
{
  ClearCache();
  if (m_Layout.BinCount() > 65536)
    return; // the bins do not fit 16 bits: every cast walks the volume
  for (const glm::dvec3 & direction : directions)
  {
    std::vector<BlockBins> blocks = RecordBins(PrepareKernelCast(direction));
    std::size_t            bytes = 0;
    for (const BlockBins & b : blocks)
      bytes += b.bins.size() * sizeof(std::uint16_t) + b.rayEnds.size() * sizeof(std::size_t);
    if (m_CachedBytes + bytes > maximumBytes)
      return; // the directions cached so far stay; the others walk the volume
    m_CachedBytes += bytes;
    m_Cache.push_back({ direction, std::move(blocks) });
  }
}

std::vector<kernels::CachedBinBlock>
BinVisibilityRayCaster::CachedBlocks(const glm::dvec3 & viewDirection) const
{
  std::vector<kernels::CachedBinBlock> views;
  for (const CachedDirection & c : m_Cache)
    if (c.direction == viewDirection)
    {
      views.clear(); // a direction listed twice: its last entry
      for (const BlockBins & b : c.blocks)
        views.push_back({ b.bins.data(), b.rayEnds.data(), b.rayEnds.size() });
    }
  return views;
}

void
BinVisibilityRayCaster::Cast(const glm::dvec3 & viewDirection, const std::vector<double> & alpha, Result & result,
                             const std::vector<double> * weights) const
{
  CheckInputs();
  const int binCount = m_Layout.BinCount();
  if (static_cast<int>(alpha.size()) != binCount)
    throw Error("bin visibility ray caster",
                "the opacity vector has " + std::to_string(alpha.size()) + " entries for " + std::to_string(binCount) +
                  " bins");
  if (weights && static_cast<int>(weights->size()) != binCount)
    throw Error("bin visibility ray caster", "the weight vector does not match the bins");
  // The GPU's tape holds rays of up to 8192 samples (a kernels::KernelLimit beyond); the CPU's grows with the ray.
  auto onCpu = [&] {
    const kernels::BinCastParameters           p = PrepareKernelCast(viewDirection);
    const kernels::BinCastArrays               a = CastArrays(alpha, weights, result);
    const std::vector<kernels::CachedBinBlock> cached = CachedBlocks(viewDirection);
    ThreaderExecutor                           executor;
    const kernels::BinCastTotals               totals =
      kernels::RunBinCastBlocks(executor, p, a, cached.empty() ? nullptr : cached.data());
    result.energy = totals.energy;
    result.maximumEnergy = totals.maximumEnergy;
    result.samples = totals.samples;
  };
  m_DeviceUsed = RunKernelsOrCpu(
    m_Device, "bin visibility cast", [&] { CastOnKernel(viewDirection, alpha, result, weights); }, onCpu);
}

kernels::BinCastParameters
BinVisibilityRayCaster::PrepareKernelCast(const glm::dvec3 & viewDirection, double largestWeight) const
{
  CheckInputs();
  const VolumeGeometry &     g = m_Geometry;
  const BinLayout &          L = m_Layout;
  const double               spacing = GetRaySpacing();
  const int                  n = std::max(1, static_cast<int>(std::ceil(2.0 * g.radius / spacing)));
  kernels::BinCastParameters p;
  SetKernelRays(p, g, ViewFrame(viewDirection), spacing, n, GetSampleDistance(), m_EarlyTermination);
  p.intensityBins = L.intensityBins;
  p.gradientBins = L.gradientBins;
  p.slotCount = L.slotCount;
  p.intensityLow = L.intensityLow;
  p.invWidth = 1.0 / L.intensityWidth;
  p.invGradientWidth = 1.0 / L.gradientWidth;
  // e_b adds T <= 1 per sample; O_b adds at most max |w| per sample (a ray's sum of alpha T is at most 1).
  const double samples = double(n) * n * (std::floor(2.0 * g.radius / p.step) + 2.0);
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
  std::vector<double>              absorbed(rays);
  std::vector<unsigned char>       met(rays);
  std::vector<unsigned int>        samples(rays);
  kernels::BinCastArrays           a = CastArrays(alpha, weights, result);
  a.absorbed = absorbed.data();
  a.met = met.data();
  a.samples = samples.data();
  kernels::BinVisibilityCast(KernelBackendOf(m_Device), p, a);
  const kernels::BinCastTotals totals = kernels::SumBinCastRays(p, a);
  result.energy = totals.energy;
  result.maximumEnergy = totals.maximumEnergy;
  result.samples = totals.samples;
}
} // namespace obscura
