// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraEntropyRate.h"
#include "obscuraMagnitudeScale.h"
#include "obscuraEntropyRateCounts.h"
#include "obscuraError.h"
#include "obscuraFilterDevice.h"
#include "obscuraThreaderExecutor.h"
#include <glm/geometric.hpp>
#include <algorithm>
#include <cmath>
#include <limits>

namespace obscura
{
namespace
{
constexpr std::uint64_t kDenseLimit = std::uint64_t(1) << 22; // 16 MiB of 32-bit counts

template <class T>
double
EntropyOfCountsT(const T * counts, std::size_t n)
{
  return kernels::EntropyOfCounts(counts, n);
}

/** Entropy of a multiset of codes: sort, then count runs. */
double
EntropyOfCodes(std::vector<std::uint64_t> & codes)
{
  std::sort(codes.begin(), codes.end());
  std::vector<std::uint64_t> counts;
  for (std::size_t i = 0; i < codes.size();)
  {
    std::size_t j = i;
    while (j < codes.size() && codes[j] == codes[i])
      ++j;
    counts.push_back(j - i);
    i = j;
  }
  return EntropyOfCountsT(counts.data(), counts.size());
}
} // namespace

double
EntropyOfCounts(const std::uint64_t * counts, std::size_t n)
{
  return EntropyOfCountsT(counts, n);
}

BlockEntropyCounter::BlockEntropyCounter(int bins, int blockLength)
  : m_Bins(bins)
  , m_Length(blockLength)
{
  if (bins < 1)
    throw Error("entropy rate", "the bin count must be at least 1, not " + std::to_string(bins));
  if (blockLength < 1 || blockLength > 64)
    throw Error("entropy rate", "the block length must lie in [1, 64], not " + std::to_string(blockLength));
  std::uint64_t space = 1;
  m_ShortSpace = 1;
  for (int i = 0; i < blockLength; ++i)
  {
    if (space > (std::uint64_t(1) << 62) / std::uint64_t(bins))
      throw Error("entropy rate",
                  std::to_string(bins) + "^" + std::to_string(blockLength) + " block codes do not fit in 63 bits");
    if (i < blockLength - 1)
      m_ShortSpace *= std::uint64_t(bins);
    space *= std::uint64_t(bins);
  }
  m_Dense = space <= kDenseLimit;
  m_Coder.bins = m_Bins;
  m_Coder.shortSpace = m_ShortSpace;
  m_Coder.length = m_Length;
  if (m_Dense)
  {
    m_LongCounts.assign(space, 0);
    m_ShortCounts.assign(m_ShortSpace, 0);
  }
}

void
BlockEntropyCounter::Merge(const BlockEntropyCounter & o)
{
  if (o.m_Bins != m_Bins || o.m_Length != m_Length)
    throw Error("entropy rate", "cannot merge counters of different bins or block lengths");
  m_LongTotal += o.m_LongTotal;
  m_ShortTotal += o.m_ShortTotal;
  if (m_Dense)
  {
    for (std::size_t i = 0; i < m_LongCounts.size(); ++i)
      m_LongCounts[i] += o.m_LongCounts[i];
    for (std::size_t i = 0; i < m_ShortCounts.size(); ++i)
      m_ShortCounts[i] += o.m_ShortCounts[i];
  }
  else
  {
    m_LongCodes.insert(m_LongCodes.end(), o.m_LongCodes.begin(), o.m_LongCodes.end());
    m_ShortCodes.insert(m_ShortCodes.end(), o.m_ShortCodes.begin(), o.m_ShortCodes.end());
  }
}

double
BlockEntropyCounter::LongBlockEntropy() const
{
  return m_Dense ? EntropyOfCountsT(m_LongCounts.data(), m_LongCounts.size()) : EntropyOfCodes(m_LongCodes);
}

double
BlockEntropyCounter::ShortBlockEntropy() const
{
  if (m_Length == 1)
    return 0.0; // H(X^0) = 0
  return m_Dense ? EntropyOfCountsT(m_ShortCounts.data(), m_ShortCounts.size()) : EntropyOfCodes(m_ShortCodes);
}

void
EntropyRateEstimator::SetVolume(const VolumeType * volume)
{
  m_Volume = volume;
  m_Geometry = VolumeGeometry::FromImage(volume);
  // Beyond 2^125 the float trilinear differences overflow, below 2^-64 (denormals) they lose their bits: the probe
  // then samples the volume scaled by a power of two, exactly, and the bins scale with it (the same symbols).
  const std::size_t n = m_Geometry.VoxelCount();
  m_Scale = MagnitudeScale(volume->GetBufferPointer(), n, 125);
  m_Values = m_Scale != 1.0 ? ScaledCopy(volume->GetBufferPointer(), n, m_Scale, m_Scaled) : volume->GetBufferPointer();
  UpdateRange();
}

void
EntropyRateEstimator::SetMask(const LabelMapType * labels, const std::vector<unsigned short> & selection)
{
  m_Labels = labels;
  m_Selected.assign(65536, selection.empty());
  m_Selected[0] = false;
  for (unsigned short s : selection)
    m_Selected[s] = true;
  m_SelectedBytes.assign(m_Selected.begin(), m_Selected.end());
  UpdateRange();
}

void
EntropyRateEstimator::SetParameters(const EntropyRateParameters & p)
{
  if (!(p.raySpacing >= 0.0) || !(p.sampleDistance >= 0.0))
    throw Error("entropy rate", "ray spacing and sample distance must be non-negative");
  if (p.bins < 1 || p.bins > 65536)
    throw Error("entropy rate", "bins must lie in [1, 65536], not " + std::to_string(p.bins));
  BlockEntropyCounter validate(p.bins, p.blockLength); // throws when N^L block codes do not fit
  m_Parameters = p;
}

double
EntropyRateEstimator::GetRaySpacing() const
{
  // Default: two smallest spacings. The benchmark's sweep (ch2, CT_AVM) keeps the chosen axis and the rates within
  // a few per cent of half-spacing rays at a quarter of the rays; the sample distance, unlike x, changes the rates.
  return m_Parameters.raySpacing > 0.0 ? m_Parameters.raySpacing : 2.0 * m_Geometry.MinSpacing();
}

double
EntropyRateEstimator::GetSampleDistance() const
{
  return m_Parameters.sampleDistance > 0.0 ? m_Parameters.sampleDistance : m_Geometry.MinSpacing();
}

void
EntropyRateEstimator::UpdateRange()
{
  if (!m_Volume)
    return;
  const float *          v = m_Values;
  const unsigned short * l = m_Labels ? m_Labels->GetBufferPointer() : nullptr;
  double                 lo = std::numeric_limits<double>::infinity(), hi = -lo;
  const std::size_t      n = m_Geometry.VoxelCount();
  bool                   any = false;
  for (std::size_t i = 0; i < n; ++i)
    if (!l || m_Selected[l[i]])
    {
      any = true;
      if (!std::isfinite(v[i])) // a NaN sample is bin 0, +-inf the last or the first: the bins span the rest
        continue;
      lo = std::min(lo, double(v[i]));
      hi = std::max(hi, double(v[i]));
    }
  if (!any)
    throw Error("entropy rate", "the mask selects no voxel");
  m_Min = lo <= hi ? lo : 0.0;
  m_Max = lo <= hi ? hi : 0.0;
}

BlockEntropyCounter
EntropyRateEstimator::Count(const glm::dvec3 & direction, std::size_t * sampleCount) const
{
  if (!m_Volume)
    throw Error("entropy rate", "no volume set");
  if (!(glm::length(direction) > 0.0))
    throw Error("entropy rate", "the direction is the zero vector");
  BlockEntropyCounter      counter(m_Parameters.bins, m_Parameters.blockLength);
  const unsigned long long samples = KernelRay().CountBundle(KernelBundle(direction), counter);
  if (sampleCount)
    *sampleCount = std::size_t(samples);
  return counter;
}

kernels::EntropyRateRay
EntropyRateEstimator::KernelRay() const
{
  kernels::EntropyRateRay ray;
  ray.values = m_Values;
  ray.grid = KernelGrid();
  ray.probe = KernelProbe();
  ray.labels = ray.probe.labels;
  ray.selected = ray.probe.selected;
  std::uint64_t longSpace;
  kernels::BlockSpaces(ray.probe.bins, ray.probe.blockLength, longSpace, ray.shortSpace);
  return ray;
}

kernels::EntropyRateGrid
EntropyRateEstimator::KernelGrid() const
{
  const VolumeGeometry &   g = m_Geometry;
  kernels::EntropyRateGrid k;
  k.extent = { g.size[0], g.size[1], g.size[2] };
  for (int r = 0; r < 3; ++r)
  {
    k.origin[r] = g.origin[r];
    k.centre[r] = g.centre[r];
    for (int c = 0; c < 3; ++c)
      k.physicalToIndex[3 * r + c] = g.physicalToIndex[c][r]; // glm is column-major
  }
  return k;
}

kernels::EntropyRateProbe
EntropyRateEstimator::KernelProbe() const
{
  const VolumeGeometry &    g = m_Geometry;
  const double              x = GetRaySpacing(), y = GetSampleDistance();
  kernels::EntropyRateProbe k;
  k.bins = m_Parameters.bins;
  k.blockLength = m_Parameters.blockLength;
  k.raySpacing = x;
  // The ray grid and the sample planes are symmetric about the centre: v and -v see the same points.
  k.rays = std::max(1, static_cast<int>(std::ceil(2.0 * g.radius / x)));
  k.half = 0.5 * (k.rays - 1) * x;
  k.kMax = static_cast<int>(std::ceil(g.radius / y));
  k.low = m_Min;
  k.scale = m_Max > m_Min ? m_Parameters.bins / (m_Max - m_Min) : 0.0;
  k.labels = m_Labels ? m_Labels->GetBufferPointer() : nullptr;
  k.selected = m_Labels ? m_SelectedBytes.data() : nullptr;
  return k;
}

kernels::EntropyRateBundle
EntropyRateEstimator::KernelBundle(const glm::dvec3 & direction) const
{
  const ViewFrame            frame(direction);
  const glm::dvec3           step = m_Geometry.physicalToIndex * frame.view * GetSampleDistance();
  kernels::EntropyRateBundle b;
  for (int c = 0; c < 3; ++c)
  {
    b.u[c] = frame.u[c];
    b.w[c] = frame.w[c];
    b.step[c] = step[c];
  }
  return b;
}

void
EntropyRateEstimator::SphereWithKernels(const ViewpointSphere & sphere, const std::vector<int> & firsts,
                                        SphereRates & r) const
{
  const kernels::EntropyRateProbe         probe = KernelProbe();
  std::vector<kernels::EntropyRateBundle> bundles;
  for (int v : firsts)
    bundles.push_back(KernelBundle(sphere.Direction(v)));
  std::uint64_t longSpace, shortSpace;
  kernels::BlockSpaces(probe.bins, probe.blockLength, longSpace, shortSpace);
  const std::size_t          d = firsts.size();
  std::vector<std::uint64_t> longCounts(longSpace * d), shortCounts(shortSpace * d), samples(d);
  kernels::EntropyRateCounts(KernelBackendOf(m_Device),
                             KernelGrid(),
                             probe,
                             m_Values,
                             int(d),
                             bundles.data(),
                             longCounts.data(),
                             shortCounts.data(),
                             samples.data());
  for (std::size_t i = 0; i < d; ++i)
  {
    // BlockEntropyCounter's rate on the same counts: the same function in the same code order.
    const int v = firsts[i];
    r.rate[v] = kernels::EntropyRateOfCounts(
      longCounts.data() + i * longSpace, shortCounts.data() + i * shortSpace, probe.bins, probe.blockLength);
    r.rate[sphere.Antipode(v)] = r.rate[v];
    r.samples += samples[i];
  }
}

EntropyRateEstimator::SphereRates
EntropyRateEstimator::Sphere(const ViewpointSphere & sphere) const
{
  SphereRates r;
  r.rate.assign(sphere.Size(), 0.0);
  std::vector<int> firsts;
  for (int v = 0; v < sphere.Size(); ++v)
    if (sphere.Antipode(v) > v)
      firsts.push_back(v);
  r.evaluated = static_cast<int>(firsts.size());
  if (!m_Volume)
    throw Error("entropy rate", "no volume set");
  std::uint64_t longSpace, shortSpace;
  kernels::BlockSpaces(m_Parameters.bins, m_Parameters.blockLength, longSpace, shortSpace);
  auto onCpu = [&] {
    // One direction per thread, each with a counter of its own (any block space).
    std::vector<kernels::EntropyRateBundle> bundles;
    for (int v : firsts)
      bundles.push_back(KernelBundle(sphere.Direction(v)));
    std::vector<double>                                      rates(firsts.size());
    std::vector<unsigned long long>                          samples(firsts.size());
    kernels::EntropyRateDirectionKernel<BlockEntropyCounter> k;
    k.ray = KernelRay();
    k.bundles = bundles.data();
    k.rates = rates.data();
    k.samples = samples.data();
    k.directions = static_cast<int>(firsts.size());
    ThreaderExecutor executor;
    executor.SetWorkUnitPerBlock(true); // directions differ in cost by their path through memory
    executor.Launch(kernels::LaunchShape::Cover({ k.directions, 1, 1 }, { 1, 1, 1 }), k);
    r.samples = 0;
    for (std::size_t i = 0; i < firsts.size(); ++i)
    {
      r.rate[firsts[i]] = rates[i];
      r.rate[sphere.Antipode(firsts[i])] = rates[i];
      r.samples += samples[i];
    }
  };
  r.device = RunKernelsOrCpu(
    longSpace <= kDenseLimit ? m_Device : CpuChoice(m_Device),
    "entropy-rate counting",
    [&] { SphereWithKernels(sphere, firsts, r); },
    onCpu);
  r.kernels = r.device.kernels;
  for (int v = 1; v < sphere.Size(); ++v)
    if (r.rate[v] < r.rate[r.best])
      r.best = v;
  return r;
}
} // namespace obscura
