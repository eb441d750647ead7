// SPDX-License-Identifier: BSD-3-Clause
/** \file
 * \brief Check of the entropy-rate block counting: the rates of every evaluated viewpoint bit-identical to
 * obscura::EntropyRateEstimator::Sphere (integer counts through 64-bit atomics, the same sampling operations in
 * the same order, the entropies computed on the host from the counts by the estimator's own function) and the
 * same sample count, on CT_AVM at half resolution without and with a mask. The device run also times the
 * counting on the ch2better slab tiled along z to ch2better's 316 slices (kernel_ms_ch2better). */
#include "obscuraCheckSupport.h"
#include "obscuraEntropyRateCounts.h"

#include <algorithm>

namespace obscura::check
{
namespace
{
struct Problem
{
  kernels::EntropyRateGrid                grid;
  kernels::EntropyRateProbe               probe;
  std::vector<kernels::EntropyRateBundle> bundles;
  std::vector<int>                        evaluated;
};

void
Copy(const std::vector<double> & from, double * to, std::size_t n, const std::string & what)
{
  if (from.size() != n)
    throw std::runtime_error(what + ": " + std::to_string(n) + " numbers expected");
  std::copy(from.begin(), from.end(), to);
}

Problem
ReadProblem(const CheckContext & c, const CaseFile & cs, const Extent3 & extent)
{
  Problem p;
  p.grid.extent = extent;
  Copy(cs.Numbers("origin"), p.grid.origin, 3, cs.name + ".case: origin");
  Copy(cs.Numbers("centre"), p.grid.centre, 3, cs.name + ".case: centre");
  Copy(cs.Numbers("physical_to_index"), p.grid.physicalToIndex, 9, cs.name + ".case: physical_to_index");
  p.probe.bins = cs.Integer("bins");
  p.probe.blockLength = cs.Integer("block_length");
  p.probe.raySpacing = cs.Number("ray_spacing");
  p.probe.rays = cs.Integer("rays");
  p.probe.half = cs.Number("half");
  p.probe.kMax = cs.Integer("k_max");
  p.probe.low = cs.Number("low");
  p.probe.scale = cs.Number("scale");
  for (double v : cs.Numbers("evaluated"))
    p.evaluated.push_back(int(v));
  const auto b = c.Doubles(cs.Get("bundles"), 9 * p.evaluated.size());
  p.bundles.resize(p.evaluated.size());
  for (std::size_t d = 0; d < p.bundles.size(); ++d)
  {
    std::copy(b.begin() + 9 * d, b.begin() + 9 * d + 3, p.bundles[d].u);
    std::copy(b.begin() + 9 * d + 3, b.begin() + 9 * d + 6, p.bundles[d].w);
    std::copy(b.begin() + 9 * d + 6, b.begin() + 9 * d + 9, p.bundles[d].step);
  }
  return p;
}

/** Counts every evaluated direction; returns the rates (by evaluated direction) and the sample total. */
std::vector<double>
Rates(const CheckContext & c, const Problem & p, const float * volume, std::uint64_t & samples,
      kernels::KernelTiming * timing)
{
  std::uint64_t longSpace, shortSpace;
  kernels::BlockSpaces(p.probe.bins, p.probe.blockLength, longSpace, shortSpace);
  const std::size_t          d = p.bundles.size();
  std::vector<std::uint64_t> longCounts(longSpace * d), shortCounts(shortSpace * d), perDirection(d);
  kernels::EntropyRateCounts(c.backend,
                             p.grid,
                             p.probe,
                             volume,
                             int(d),
                             p.bundles.data(),
                             longCounts.data(),
                             shortCounts.data(),
                             perDirection.data(),
                             timing);
  std::vector<double> rates(d);
  samples = 0;
  for (std::size_t i = 0; i < d; ++i)
  {
    rates[i] = kernels::EntropyRateOfCounts(
      longCounts.data() + i * longSpace, shortCounts.data() + i * shortSpace, p.probe.bins, p.probe.blockLength);
    samples += perDirection[i];
  }
  return rates;
}

CaseResult
CheckCase(const CheckContext & c, const std::string & name)
{
  const CaseFile    cs = c.Case(name);
  const Grid        g = c.ReadGrid(cs.Get("input"));
  const std::size_t n = g.extent.Count();
  const auto        volume = c.Floats(cs.Get("input"), n);
  Problem           p = ReadProblem(c, cs, g.extent);
  // The reference holds the whole sphere: every evaluated viewpoint and its antipode.
  const auto                 sphereRates = c.Doubles(cs.Get("reference"), 2 * p.evaluated.size());
  std::vector<std::uint16_t> labels;
  std::vector<std::uint8_t>  selected;
  if (cs.values.count("labels"))
  {
    const auto bytes = c.Bytes(cs.Get("labels"), n);
    labels.assign(bytes.begin(), bytes.end());
    selected.assign(65536, 0);
    selected[std::size_t(cs.Integer("selected"))] = 1;
    p.probe.labels = labels.data();
    p.probe.selected = selected.data();
  }
  std::vector<double> rates;
  std::uint64_t       samples = 0;
  CaseResult          r;
  r.kernelMs = c.Time([&](kernels::KernelTiming & t) { rates = Rates(c, p, volume.data(), samples, &t); });
  r.cpuMs = cs.Number("cpu_ms");
  r.extra["voxels"] = std::to_string(n);
  r.extra["directions"] = std::to_string(p.evaluated.size());
  r.extra["samples"] = std::to_string(samples);
  std::vector<double> expected;
  for (int v : p.evaluated)
    expected.push_back(sphereRates.at(std::size_t(v)));
  if (name == "entropy-rate" && c.backend == Backend::Device)
  {
    // The size-scaled timing: the ch2better slab repeated along z to 316 slices (35 M voxels).
    const CaseFile     ts = c.Case("entropy-rate-tiled");
    const Grid         s = c.ReadGrid(cs.Get("tile"));
    const std::size_t  plane = std::size_t(s.extent.x) * s.extent.y;
    const auto         slab = c.Floats(cs.Get("tile"), plane * s.extent.z);
    const int          slices = ts.Integer("slices");
    std::vector<float> tiled(plane * slices);
    for (int z = 0; z < slices; ++z)
      std::copy(slab.begin() + plane * (z % s.extent.z),
                slab.begin() + plane * (z % s.extent.z + 1),
                tiled.begin() + plane * z);
    const Problem         tp = ReadProblem(c, ts, { s.extent.x, s.extent.y, slices });
    kernels::KernelTiming t;
    std::uint64_t         tiledSamples = 0;
    Rates(c, tp, tiled.data(), tiledSamples, &t);
    r.extra["kernel_ms_ch2better"] = std::to_string(t.kernelMs);
  }
  const bool samplesAgree = samples == std::stoull(cs.Get("samples"));
  Judge(r, "entropy rates", MaxAbsDifference(rates.data(), expected.data(), rates.size()), 0.0);
  if (!samplesAgree)
  {
    r.pass = false;
    r.detail += "; samples " + std::to_string(samples) + " against the CPU's " + cs.Get("samples");
  }
  return r;
}

CaseResult
CheckEntropyRate(const CheckContext & c)
{
  return CheckCase(c, "entropy-rate");
}
CaseResult
CheckEntropyRateMask(const CheckContext & c)
{
  return CheckCase(c, "entropy-rate-mask");
}
} // namespace
OBSCURA_KERNEL_CHECK("entropy-rate", CheckEntropyRate);
OBSCURA_KERNEL_CHECK("entropy-rate-mask", CheckEntropyRateMask);
} // namespace obscura::check
