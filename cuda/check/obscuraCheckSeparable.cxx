// SPDX-License-Identifier: BSD-3-Clause
/** \file
 * \brief Checks of the separable and volumetric-AO kernels against the production filters' outputs
 * (Testing/Device/obscuraVectorsSeparable.cxx). The Gaussian, the box minimum and maximum and the box moments do
 * the filters' operations in their order: bit-identical (bound 0) emulated and on the device (--fmad=false). The AO
 * estimate is the filter's own estimator code: bit-identical emulated; on a GPU CUDA's pow, erf and expm1 (1-2 ulp
 * in double) may move the float result by one rounding, at most 2^-24 in [0, 1]: the bound is 2^-23. */
#include "obscuraAmbientOcclusion.h"
#include "obscuraCheckSupport.h"
#include "obscuraSeparable.h"

#include <algorithm>

namespace obscura::check
{
namespace
{
/** ch2better's extent (301 x 370 x 316) from the 12-slice slab, repeated along z: the size-scaled timing. */
std::vector<float>
Ch2betterSized(const CheckContext & c, const CaseFile & cs, Extent3 & extent)
{
  const Grid         g = c.ReadGrid(cs.Get("slab"));
  const std::size_t  slice = static_cast<std::size_t>(g.extent.x) * g.extent.y;
  const auto         slab = c.Floats(cs.Get("slab"), g.extent.Count());
  std::vector<float> volume(slice * 316);
  for (std::size_t z = 0; z < 316; ++z)
    std::copy_n(slab.data() + (z % g.extent.z) * slice, slice, volume.data() + z * slice);
  extent = { g.extent.x, g.extent.y, 316 };
  return volume;
}

double
Median(std::vector<double> v)
{
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

CaseResult
CheckSpatialImportance(const CheckContext & c)
{
  const CaseFile     cs = c.Case("spatial-importance");
  const Grid         g = c.ReadGrid(cs.Get("input"));
  const std::size_t  n = g.extent.Count();
  const int          r = cs.Integer("radius");
  const auto         volume = c.Floats(cs.Get("input"), n);
  const auto         reference = c.Floats(cs.Get("reference"), n);
  const auto         taps = c.Floats(cs.Get("taps"), static_cast<std::size_t>(r) + 1);
  const float *      half[3] = { taps.data(), taps.data(), taps.data() };
  const int          radius[3] = { r, r, r };
  std::vector<float> delta(n);
  CaseResult         res;
  res.kernelMs = c.Time([&](kernels::KernelTiming & t) {
    kernels::ClampedGaussian(c.backend, g.extent, volume.data(), half, radius, true, delta.data(), &t);
  });
  res.cpuMs = cs.Number("cpu_ms");
  res.extra["voxels"] = std::to_string(n);
  if (c.backend == Backend::Device)
  {
    Extent3                  big;
    const std::vector<float> ch2 = Ch2betterSized(c, cs, big);
    std::vector<float>       out(ch2.size());
    res.extra["kernel_ms_ch2better"] = std::to_string(Median(c.Time([&](kernels::KernelTiming & t) {
      kernels::ClampedGaussian(c.backend, big, ch2.data(), half, radius, true, out.data(), &t);
    })));
  }
  Judge(res, "G*V - V", MaxAbsDifference(delta.data(), reference.data(), n), 0.0);
  return res;
}

/** A filter with two outputs (the box minimum and maximum, the box mean and variance), both bit-identical. */
using TwoOutputKernel = void (*)(Backend, const Extent3 &, const float *, const int[3], float *, float *,
                                 kernels::KernelTiming *);
CaseResult
CheckTwoOutputs(const CheckContext & c, const std::string & name, const std::string & first, const std::string & second,
                const std::string & what, TwoOutputKernel kernel)
{
  const CaseFile     cs = c.Case(name);
  const Grid         g = c.ReadGrid(cs.Get("input"));
  const std::size_t  n = g.extent.Count();
  const int          r = cs.Integer("radius");
  const int          radius[3] = { r, r, r };
  const auto         volume = c.Floats(cs.Get("input"), n);
  const auto         firstRef = c.Floats(cs.Get(first), n);
  const auto         secondRef = c.Floats(cs.Get(second), n);
  std::vector<float> a(n), b(n);
  CaseResult         res;
  res.kernelMs = c.Time(
    [&](kernels::KernelTiming & t) { kernel(c.backend, g.extent, volume.data(), radius, a.data(), b.data(), &t); });
  res.cpuMs = cs.Number("cpu_ms");
  res.extra["voxels"] = std::to_string(n);
  Judge(res,
        what,
        std::max(MaxAbsDifference(a.data(), firstRef.data(), n), MaxAbsDifference(b.data(), secondRef.data(), n)),
        0.0);
  return res;
}
CaseResult
CheckBoxMinMax(const CheckContext & c)
{
  return CheckTwoOutputs(c, "box-min-max", "minimum", "maximum", "box minimum and maximum", kernels::BoxMinimumMaximum);
}
CaseResult
CheckBoxMeanVariance(const CheckContext & c)
{
  return CheckTwoOutputs(c, "box-mean-variance", "mean", "variance", "box mean and variance", kernels::BoxMeanVariance);
}

/** One volumetric-AO case: the estimate and the tie value against the filter's. */
CaseResult
CheckAmbientOcclusion(const CheckContext & c, const std::string & name)
{
  using kernels::AmbientOcclusionMethod;
  const CaseFile                      cs = c.Case(name);
  const Grid                          g = c.ReadGrid(cs.Get("input"));
  const std::size_t                   n = g.extent.Count();
  const auto                          volume = c.Floats(cs.Get("input"), n);
  const auto                          reference = c.Floats(cs.Get("reference"), n);
  const std::string                   method = cs.Get("method");
  kernels::AmbientOcclusionParameters p;
  p.method = method == "gaussian"    ? AmbientOcclusionMethod::GaussianCDF
             : method == "chebyshev" ? AmbientOcclusionMethod::Chebyshev
                                     : AmbientOcclusionMethod::CDFReconstruction;
  std::fill(p.radius, p.radius + 3, cs.Integer("radius"));
  p.tangent = cs.Integer("tangent") != 0;
  std::copy(g.spacing, g.spacing + 3, p.spacing);
  p.approximateErf = cs.Get("erf") == "approx";
  std::vector<float> occlusion(n);
  double             tie = 0.0;
  CaseResult         res;
  res.kernelMs = c.Time([&](kernels::KernelTiming & t) {
    tie = kernels::VolumetricAmbientOcclusion(c.backend, g.extent, volume.data(), p, occlusion.data(), &t);
  });
  res.cpuMs = cs.Number("cpu_ms");
  res.extra["voxels"] = std::to_string(n);
  res.extra["method"] = method;
  if (c.backend == Backend::Device && name == "ao-cdf")
  {
    Extent3                  big;
    const std::vector<float> ch2 = Ch2betterSized(c, cs, big);
    std::vector<float>       out(ch2.size());
    res.extra["kernel_ms_ch2better"] = std::to_string(Median(c.Time([&](kernels::KernelTiming & t) {
      kernels::VolumetricAmbientOcclusion(c.backend, big, ch2.data(), p, out.data(), &t);
    })));
  }
  const double expectedTie = cs.Number("tie_value");
  const bool   tieAgrees = tie == expectedTie || (std::isnan(tie) && std::isnan(expectedTie));
  // 2^-23: one float rounding of a value in [0, 1], with a factor 2 to spare (the file comment).
  const double bound = c.backend == Backend::Device ? 1.0 / 8388608.0 : 0.0;
  Judge(res, "VAO", tieAgrees ? MaxAbsDifference(occlusion.data(), reference.data(), n) : INFINITY, bound);
  if (!tieAgrees)
    res.detail += " (tie value " + std::to_string(tie) + ", the filter's " + std::to_string(expectedTie) + ")";
  return res;
}
CaseResult
CheckAoCdf(const CheckContext & c)
{
  return CheckAmbientOcclusion(c, "ao-cdf");
}
CaseResult
CheckAoGaussian(const CheckContext & c)
{
  return CheckAmbientOcclusion(c, "ao-gaussian");
}
CaseResult
CheckAoChebyshev(const CheckContext & c)
{
  return CheckAmbientOcclusion(c, "ao-chebyshev");
}
CaseResult
CheckAoTangent(const CheckContext & c)
{
  return CheckAmbientOcclusion(c, "ao-tangent");
}
} // namespace
OBSCURA_KERNEL_CHECK("spatial-importance", CheckSpatialImportance);
OBSCURA_KERNEL_CHECK("box-min-max", CheckBoxMinMax);
OBSCURA_KERNEL_CHECK("box-mean-variance", CheckBoxMeanVariance);
OBSCURA_KERNEL_CHECK("ao-cdf", CheckAoCdf);
OBSCURA_KERNEL_CHECK("ao-gaussian", CheckAoGaussian);
OBSCURA_KERNEL_CHECK("ao-chebyshev", CheckAoChebyshev);
OBSCURA_KERNEL_CHECK("ao-tangent", CheckAoTangent);
} // namespace obscura::check
