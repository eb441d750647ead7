// SPDX-License-Identifier: BSD-3-Clause
/** \file
 * \brief Check of the gradient kernel: bit-identical to itk::CentralDifferenceGradientImageFilter (same
 * operations in the same order; nvcc builds with --fmad=false). */
#include "obscuraCheckSupport.h"
#include "obscuraGradient.h"

namespace obscura::check
{
namespace
{
CaseResult
CheckGradient(const CheckContext & c)
{
  const CaseFile        cs = c.Case("gradient");
  const Grid            g = c.ReadGrid(cs.Get("input"));
  const std::size_t     n = g.extent.Count();
  const auto            volume = c.Floats(cs.Get("input"), n);
  const auto            reference = c.Floats(cs.Get("reference"), 3 * n);
  std::vector<float>    gradient(3 * n);
  kernels::GradientGrid grid;
  grid.extent = g.extent;
  std::copy(g.spacing, g.spacing + 3, grid.spacing);
  std::copy(g.direction, g.direction + 9, grid.direction);
  CaseResult r;
  r.kernelMs = c.Time([&](kernels::KernelTiming & t) {
    kernels::CentralDifferenceGradient(c.backend, grid, volume.data(), gradient.data(), &t);
  });
  r.cpuMs = cs.Number("cpu_ms");
  r.extra["voxels"] = std::to_string(n);
  Judge(r, "gradient", MaxAbsDifference(gradient.data(), reference.data(), 3 * n), 0.0);
  return r;
}
} // namespace
OBSCURA_KERNEL_CHECK("gradient", CheckGradient);
} // namespace obscura::check
