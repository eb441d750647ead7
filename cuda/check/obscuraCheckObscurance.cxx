// SPDX-License-Identifier: BSD-3-Clause
/** \file
 * \brief Check of the obscurance sweep: bit-identical to itk::VolumetricObscuranceImageFilter (the filter's
 * operations in its order, fixed-point sums in modular uint32; nvcc builds with --fmad=false, and the only libm
 * calls on the device, sqrt and lround, are correctly rounded there too), on CT_AVM at half resolution and on a
 * crop with opacity density and colour bleeding; the voxel saliency (eq. 5.4) of the crop's obscurance, likewise
 * bit-identical to itk::ObscuranceSaliencyImageFilter. The device run also times the sweep on the ch2better slab tiled
 * along z to ch2better's 301 x 370 x 316 voxels (kernel_ms_ch2better). */
#include "obscuraCheckSupport.h"
#include "obscuraObscurance.h"

#include <algorithm>

namespace obscura::check
{
namespace
{
void
Copy(const std::vector<double> & from, double * to, std::size_t n, const std::string & what)
{
  if (from.size() != n)
    throw std::runtime_error(what + ": " + std::to_string(n) + " numbers expected");
  std::copy(from.begin(), from.end(), to);
}

/** The case's grid and parameters (its directions read into `omega`). */
void
ReadProblem(const CheckContext & c, const CaseFile & cs, const Grid & g, kernels::ObscuranceGrid & grid,
            kernels::ObscuranceParameters & p, std::vector<double> & omega)
{
  grid.extent = g.extent;
  std::copy(g.spacing, g.spacing + 3, grid.spacing);
  Copy(cs.Numbers("physical_to_index"), grid.physicalToIndex, 9, cs.name + ".case: physical_to_index");
  Copy(cs.Numbers("to_physical"), grid.toPhysical, 9, cs.name + ".case: to_physical");
  p.directions = cs.Integer("directions");
  omega = c.Doubles(cs.Get("omega"), 3 * std::size_t(p.directions));
  p.omega = omega.data();
  p.dmax = cs.Number("dmax_mm");
  p.rho = kernels::ObscuranceRho(cs.Integer("rho"));
  p.hemisphere = cs.Integer("hemisphere") != 0;
}

CaseResult
CheckObscurance(const CheckContext & c)
{
  const CaseFile                cs = c.Case("obscurance");
  const Grid                    g = c.ReadGrid(cs.Get("input"));
  const std::size_t             n = g.extent.Count();
  const auto                    volume = c.Floats(cs.Get("input"), n);
  const auto                    reference = c.Floats(cs.Get("reference"), n);
  kernels::ObscuranceGrid       grid;
  kernels::ObscuranceParameters p;
  std::vector<double>           omega;
  ReadProblem(c, cs, g, grid, p, omega);
  std::vector<float> obscurance(n);
  CaseResult         r;
  r.kernelMs = c.Time([&](kernels::KernelTiming & t) {
    kernels::Obscurance(c.backend, grid, p, volume.data(), obscurance.data(), nullptr, &t);
  });
  r.cpuMs = cs.Number("cpu_ms");
  r.extra["voxels"] = std::to_string(n);
  r.extra["directions"] = std::to_string(p.directions);
  if (c.backend == Backend::Device)
  {
    // The size-scaled timing: the ch2better slab repeated along z to 316 slices (35 M voxels).
    const Grid         s = c.ReadGrid(cs.Get("tile"));
    const std::size_t  plane = std::size_t(s.extent.x) * s.extent.y, slab = plane * s.extent.z;
    const auto         slabValues = c.Floats(cs.Get("tile"), slab);
    std::vector<float> tiled(plane * 316);
    for (int z = 0; z < 316; ++z)
      std::copy(slabValues.begin() + plane * (z % s.extent.z),
                slabValues.begin() + plane * (z % s.extent.z + 1),
                tiled.begin() + plane * z);
    kernels::ObscuranceGrid tg;
    tg.extent = { s.extent.x, s.extent.y, 316 };
    std::copy(s.spacing, s.spacing + 3, tg.spacing);
    Copy(cs.Numbers("tile_physical_to_index"), tg.physicalToIndex, 9, "obscurance.case: tile_physical_to_index");
    Copy(cs.Numbers("tile_to_physical"), tg.toPhysical, 9, "obscurance.case: tile_to_physical");
    kernels::ObscuranceParameters tp = p;
    tp.dmax = cs.Number("tile_dmax_mm");
    std::vector<float>    out(tiled.size());
    kernels::KernelTiming t;
    kernels::Obscurance(c.backend, tg, tp, tiled.data(), out.data(), nullptr, &t);
    r.extra["kernel_ms_ch2better"] = std::to_string(t.kernelMs);
  }
  Judge(r, "obscurance", MaxAbsDifference(obscurance.data(), reference.data(), n), 0.0);
  return r;
}

CaseResult
CheckObscuranceColor(const CheckContext & c)
{
  const CaseFile                cs = c.Case("obscurance-color");
  const Grid                    g = c.ReadGrid(cs.Get("input"));
  const std::size_t             n = g.extent.Count();
  const auto                    volume = c.Floats(cs.Get("input"), n);
  const auto                    reference = c.Floats(cs.Get("reference"), n);
  const auto                    rgbReference = c.Floats(cs.Get("rgb_reference"), 3 * n);
  const std::size_t             entries = std::size_t(cs.Integer("table_size"));
  const auto                    opacity = c.Floats(cs.Get("opacity"), entries);
  const auto                    table = c.Floats(cs.Get("table"), 3 * entries);
  kernels::ObscuranceGrid       grid;
  kernels::ObscuranceParameters p;
  std::vector<double>           omega;
  ReadProblem(c, cs, g, grid, p, omega);
  const std::vector<double> indexer = cs.Numbers("indexer");
  if (indexer.size() != 3)
    throw std::runtime_error("obscurance-color.case: indexer needs 3 numbers");
  p.indexer = { indexer[0], indexer[1], std::size_t(indexer[2]) };
  Copy(cs.Numbers("ambient"), p.ambient, 3, "obscurance-color.case: ambient");
  p.opacityDensity = true;
  p.color = true;
  p.opacity = opacity.data();
  p.rgb = table.data();
  p.tableSize = entries;
  std::vector<float> obscurance(n), color(3 * n);
  CaseResult         r;
  r.kernelMs = c.Time([&](kernels::KernelTiming & t) {
    kernels::Obscurance(c.backend, grid, p, volume.data(), obscurance.data(), color.data(), &t);
  });
  r.cpuMs = cs.Number("cpu_ms");
  r.extra["voxels"] = std::to_string(n);
  r.extra["directions"] = std::to_string(p.directions);
  const double colorError = MaxAbsDifference(color.data(), rgbReference.data(), 3 * n);
  r.extra["color_max_abs_error"] = std::to_string(colorError);
  Judge(r,
        "obscurance and colour bleeding",
        std::max(MaxAbsDifference(obscurance.data(), reference.data(), n), colorError),
        0.0);
  return r;
}
CaseResult
CheckObscuranceSaliency(const CheckContext & c)
{
  const CaseFile                     cs = c.Case("obscurance-saliency");
  const Grid                         g = c.ReadGrid(cs.Get("input"));
  const std::size_t                  n = g.extent.Count();
  const auto                         obscurance = c.Floats(cs.Get("obscurance"), n);
  const auto                         reference = c.Floats(cs.Get("reference"), n);
  const int                          count = cs.Integer("pair_count");
  const auto                         pairValues = c.Doubles(cs.Get("pairs"), 6 * std::size_t(count));
  std::vector<kernels::SaliencyPair> pairs(count);
  for (int p = 0; p < count; ++p)
  {
    const double * v = pairValues.data() + 6 * p;
    pairs[p] = { int(v[0]), int(v[1]), int(v[2]), v[3], v[4], v[5] };
  }
  double radiusValues[3];
  Copy(cs.Numbers("radius"), radiusValues, 3, "obscurance-saliency.case: radius");
  const int          radius[3] = { int(radiusValues[0]), int(radiusValues[1]), int(radiusValues[2]) };
  std::vector<float> saliency(n);
  CaseResult         r;
  r.kernelMs = c.Time([&](kernels::KernelTiming & t) {
    kernels::ObscuranceSaliency(
      c.backend, g.extent, radius, pairs.data(), count, obscurance.data(), saliency.data(), &t);
  });
  // The filter's scaling by the maximum (host code in the filter too, AfterThreadedGenerateData).
  double maximum = 0.0;
  for (float s : saliency)
    maximum = std::max(maximum, double(s));
  if (maximum > 0.0)
    for (float & s : saliency)
      s = float(double(s) / maximum);
  r.cpuMs = cs.Number("cpu_ms");
  r.extra["voxels"] = std::to_string(n);
  r.extra["maximum_gradient"] = std::to_string(maximum);
  Judge(r, "saliency", MaxAbsDifference(saliency.data(), reference.data(), n), 0.0);
  if (maximum != cs.Number("maximum_gradient"))
  {
    r.pass = false;
    r.detail += "; maximum gradient differs from the CPU's " + cs.Get("maximum_gradient");
  }
  return r;
}
} // namespace
OBSCURA_KERNEL_CHECK("obscurance", CheckObscurance);
OBSCURA_KERNEL_CHECK("obscurance-saliency", CheckObscuranceSaliency);
OBSCURA_KERNEL_CHECK("obscurance-color", CheckObscuranceColor);
} // namespace obscura::check
