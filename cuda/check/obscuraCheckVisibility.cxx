// SPDX-License-Identifier: BSD-3-Clause
/** \file
 * \brief Checks of the visibility ray caster kernel against obscura::VisibilityRayCaster (the CPU cast):
 * per ray energy and transparency, the total energy and the sample count bit-identical (the same operations in
 * the same order per ray; nvcc builds with --fmad=false); vis(z|v) and vis(b|v) within the fixed-point bound
 * (kernels::FixedPointSumBound: half a fixed-point unit per addend, plus the CPU's own double rounding). */
#include "obscuraCheckSupport.h"
#include "obscuraBinVisibility.h"
#include "obscuraVisibility.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>

namespace obscura::check
{
namespace
{
using kernels::VisibilityCastParameters;

/** A cast's parameters and host tables, as the CPU caster prepared them (obscuraVectorsVisibility.cxx). */
struct CastInputs
{
  VisibilityCastParameters  parameters;
  std::vector<double>       alpha;
  std::vector<std::uint8_t> blocks;
};

CastInputs
ReadCast(const CheckContext & c, const std::string & name, std::size_t table, std::size_t blocks)
{
  CastInputs                      in;
  const std::vector<std::uint8_t> raw = c.Bytes(name + "-parameters", sizeof(VisibilityCastParameters));
  std::memcpy(&in.parameters, raw.data(), raw.size());
  in.alpha = c.Doubles(name + "-alpha", table);
  in.blocks = c.Bytes(name + "-blocks", blocks);
  if (std::size_t(in.parameters.tableLast) + 1 != table || in.parameters.blocks.Count() != blocks)
    throw std::runtime_error(name + "-parameters: do not match its tables (vectors from another build?)");
  return in;
}

/** What a cast writes. */
struct CastOutputs
{
  std::vector<double>       voxels, bins, energy, transparency;
  std::vector<unsigned int> samples;
  kernels::VisibilityCastArrays
  Arrays(const CastInputs & in, const float * volume, const std::uint8_t * slots)
  {
    const std::size_t rays = std::size_t(in.parameters.rays) * in.parameters.rays;
    energy.assign(rays, 0.0);
    transparency.assign(rays, 1.0);
    samples.assign(rays, 0);
    kernels::VisibilityCastArrays a;
    a.volume = volume;
    a.alphaTable = in.alpha.data();
    a.blockDistances = in.blocks.data();
    a.slots = slots;
    a.voxelVisibility = voxels.empty() ? nullptr : voxels.data();
    a.binVisibility = bins.empty() ? nullptr : bins.data();
    a.rayEnergy = energy.data();
    a.rayTransparency = transparency.data();
    a.raySamples = samples.data();
    return a;
  }
};

/** The per-ray outputs and their reductions: bit-identical. */
void
JudgeRays(CaseResult & r, const CheckContext & c, const CaseFile & cs, const std::string & name,
          const CastOutputs & out)
{
  const std::size_t rays = out.energy.size();
  Judge(r, "ray energy", MaxAbsDifference(out.energy.data(), c.Doubles(name + "-energy", rays).data(), rays), 0.0);
  Judge(r,
        "ray transparency",
        MaxAbsDifference(out.transparency.data(), c.Doubles(name + "-transparency", rays).data(), rays),
        0.0);
  double total = 0.0; // in ray order, as the caster reduces it
  for (double e : out.energy)
    total += e;
  Judge(r, "total energy", std::abs(total - cs.Number("total_energy")), 0.0);
  std::size_t samples = 0;
  for (unsigned int s : out.samples)
    samples += s;
  Judge(r, "samples", std::abs(double(samples) - cs.Number("samples")), 0.0);
  r.extra["rays"] = std::to_string(rays);
  r.extra["samples"] = std::to_string(samples);
}

CaseResult
CheckVoxelVisibility(const CheckContext & c)
{
  const CaseFile    cs = c.Case("visibility-voxel");
  const Grid        g = c.ReadGrid(cs.Get("input"));
  const std::size_t n = g.extent.Count();
  const auto        volume = c.Floats(cs.Get("input"), n);
  const CastInputs  in = ReadCast(c, "visibility-voxel", cs.Integer("table"), cs.Integer("blocks"));
  const auto        reference = c.Doubles("visibility-voxel-reference", n);
  CastOutputs       out;
  out.voxels.resize(n);
  CaseResult r;
  r.kernelMs = c.Time([&](kernels::KernelTiming & t) {
    kernels::VisibilityCast(c.backend, in.parameters, out.Arrays(in, volume.data(), nullptr), &t);
  });
  r.cpuMs = cs.Number("cpu_ms");
  r.extra["voxels"] = std::to_string(n);
  JudgeRays(r, c, cs, "visibility-voxel", out);
  const double largest = *std::max_element(reference.begin(), reference.end());
  const double bound = kernels::FixedPointSumBound(
    kernels::VoxelContributionsBound(g.spacing, in.parameters.raySpacing, in.parameters.step),
    largest,
    in.parameters.voxelScale);
  Judge(r, "vis(z|v)", MaxAbsDifference(out.voxels.data(), reference.data(), n), bound);
  return r;
}

CaseResult
CheckBinVisibility(const CheckContext & c)
{
  const CaseFile    cs = c.Case("visibility-bins");
  const Grid        g = c.ReadGrid(cs.Get("input"));
  const std::size_t n = g.extent.Count(), binCount = cs.Integer("bins");
  const auto        volume = c.Floats(cs.Get("input"), n);
  const auto        slots = c.Bytes("visibility-bins-slots", n);
  const CastInputs  in = ReadCast(c, "visibility-bins", cs.Integer("table"), cs.Integer("blocks"));
  const auto        reference = c.Doubles("visibility-bins-reference", binCount);
  CastOutputs       out;
  out.bins.resize(binCount);
  CaseResult r;
  r.kernelMs = c.Time([&](kernels::KernelTiming & t) {
    kernels::VisibilityCast(c.backend, in.parameters, out.Arrays(in, volume.data(), slots.data()), &t);
  });
  r.cpuMs = cs.Number("cpu_ms");
  r.extra["bins"] = std::to_string(binCount);
  JudgeRays(r, c, cs, "visibility-bins", out);
  // A bin receives at most every sample of the cast.
  const double largest = *std::max_element(reference.begin(), reference.end());
  const double bound = kernels::FixedPointSumBound(cs.Number("samples"), largest, in.parameters.binScale);
  Judge(r, "vis(b|v)", MaxAbsDifference(out.bins.data(), reference.data(), binCount), bound);

  if (c.backend == Backend::Device)
  {
    // Size-scaled: the slab tiled along z to ch2better's 316 slices (35 M voxels), vis(z|v) as VOMI and AO cast it.
    const CastInputs   big = ReadCast(c, "visibility-ch2better", cs.Integer("table"), cs.Integer("tiled_blocks"));
    const std::size_t  slice = std::size_t(g.extent.x) * g.extent.y, voxels = big.parameters.extent.Count();
    std::vector<float> tiled(voxels);
    for (int z = 0; z < big.parameters.extent.z; ++z)
      std::copy_n(volume.data() + (z % g.extent.z) * slice, slice, tiled.data() + z * slice);
    CastOutputs whole;
    whole.voxels.resize(voxels);
    const auto          ms = c.Time([&](kernels::KernelTiming & t) {
      kernels::VisibilityCast(c.backend, big.parameters, whole.Arrays(big, tiled.data(), nullptr), &t);
    });
    std::vector<double> sorted = ms;
    std::sort(sorted.begin(), sorted.end());
    r.extra["kernel_ms_ch2better"] = std::to_string(sorted[sorted.size() / 2]);
  }
  return r;
}
/** The optimiser's cast: energies and samples reduced in the CPU's order (bit-identical), e_b and O_b within the
 * fixed-point bound. */
CaseResult
CheckDesignBins(const CheckContext & c)
{
  const CaseFile    cs = c.Case("design-bins");
  const Grid        g = c.ReadGrid(cs.Get("input"));
  const std::size_t n = g.extent.Count(), binCount = cs.Integer("bins");
  const auto        volume = c.Floats(cs.Get("input"), n);
  const auto        slots = c.Bytes(cs.Get("slots"), n);
  const auto        alpha = c.Doubles("design-bins-alpha", binCount);
  const auto        weights = c.Doubles("design-bins-weights", binCount);
  const auto        coverageReference = c.Doubles("design-bins-coverage", binCount);
  const auto        occlusionReference = c.Doubles("design-bins-occlusion", binCount);
  auto              readParameters = [&](const std::string & name) {
    kernels::BinCastParameters      p;
    const std::vector<std::uint8_t> raw = c.Bytes(name, sizeof(p));
    std::memcpy(&p, raw.data(), raw.size());
    return p;
  };
  const kernels::BinCastParameters p = readParameters("design-bins-parameters");
  if (p.extent.Count() != n || std::size_t(p.intensityBins) * p.gradientBins * p.slotCount != binCount)
    throw std::runtime_error("design-bins-parameters: do not match its volume and bins (vectors from another build?)");
  const std::size_t          rays = std::size_t(p.rays) * p.rays;
  std::vector<double>        coverage(binCount), occlusion(binCount), absorbed(rays);
  std::vector<unsigned char> met(rays);
  std::vector<unsigned int>  samples(rays);
  auto                       arrays = [&](const float * v, const std::uint8_t * s) {
    kernels::BinCastArrays a;
    a.volume = v;
    a.slots = s;
    a.alpha = alpha.data();
    a.weight = weights.data();
    a.coverage = coverage.data();
    a.occlusion = occlusion.data();
    a.absorbed = absorbed.data();
    a.met = met.data();
    a.samples = samples.data();
    return a;
  };
  CaseResult r;
  r.kernelMs = c.Time([&](kernels::KernelTiming & t) {
    kernels::BinVisibilityCast(c.backend, p, arrays(volume.data(), slots.data()), &t);
  });
  r.cpuMs = cs.Number("cpu_ms");
  // BinVisibilityRayCaster's reduction: blocks of 4 rows in ray order, then the blocks in order.
  double      energy = 0.0, maximumEnergy = 0.0;
  std::size_t total = 0;
  for (int j0 = 0; j0 < p.rays; j0 += 4)
  {
    double e = 0.0, hit = 0.0;
    for (int j = j0; j < std::min(p.rays, j0 + 4); ++j)
      for (int i = 0; i < p.rays; ++i)
        if (const std::size_t q = std::size_t(j) * p.rays + i; met[q])
        {
          e += absorbed[q];
          hit += 1.0;
          total += samples[q];
        }
    energy += e;
    maximumEnergy += hit;
  }
  Judge(r, "energy", std::abs(energy - cs.Number("energy")), 0.0);
  Judge(r, "maximum energy", std::abs(maximumEnergy - cs.Number("maximum_energy")), 0.0);
  Judge(r, "samples", std::abs(double(total) - cs.Number("samples")), 0.0);
  const double m = double(total);
  const double largest = *std::max_element(coverageReference.begin(), coverageReference.end());
  Judge(r,
        "e_b",
        MaxAbsDifference(coverage.data(), coverageReference.data(), binCount),
        kernels::FixedPointSumBound(m, largest, p.coverageScale));
  // Each sample adds one suffix sum of w alpha T (|w| <= 1 here, so at most 1); O+ and O- are each within the
  // sum bound, the CPU's signed sum within (m - 1) 2^-53 of the sum of |terms| <= m.
  Judge(r,
        "O_b",
        MaxAbsDifference(occlusion.data(), occlusionReference.data(), binCount),
        2.0 * kernels::FixedPointSumBound(m, m, p.occlusionScale));
  r.extra["bins"] = std::to_string(binCount);
  r.extra["samples"] = std::to_string(total);

  if (c.backend == Backend::Device)
  {
    // Size-scaled: the slab and its slots tiled along z to ch2better's 316 slices (35 M voxels).
    const kernels::BinCastParameters big = readParameters("design-ch2better-parameters");
    const std::size_t                slice = std::size_t(g.extent.x) * g.extent.y, voxels = big.extent.Count();
    std::vector<float>               tiled(voxels);
    std::vector<std::uint8_t>        tiledSlots(voxels);
    for (int z = 0; z < big.extent.z; ++z)
    {
      std::copy_n(volume.data() + (z % g.extent.z) * slice, slice, tiled.data() + z * slice);
      std::copy_n(slots.data() + (z % g.extent.z) * slice, slice, tiledSlots.data() + z * slice);
    }
    const std::size_t bigRays = std::size_t(big.rays) * big.rays;
    absorbed.resize(bigRays);
    met.resize(bigRays);
    samples.resize(bigRays);
    auto ms = c.Time([&](kernels::KernelTiming & t) {
      kernels::BinVisibilityCast(c.backend, big, arrays(tiled.data(), tiledSlots.data()), &t);
    });
    std::sort(ms.begin(), ms.end());
    r.extra["kernel_ms_ch2better"] = std::to_string(ms[ms.size() / 2]);
  }
  return r;
}
} // namespace
OBSCURA_KERNEL_CHECK("design-bins", CheckDesignBins);
OBSCURA_KERNEL_CHECK("visibility-voxel", CheckVoxelVisibility);
OBSCURA_KERNEL_CHECK("visibility-bins", CheckBinVisibility);
} // namespace obscura::check
