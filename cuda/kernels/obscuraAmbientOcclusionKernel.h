// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraAmbientOcclusionKernel_h
#define obscuraAmbientOcclusionKernel_h
/** \file
 * \brief The volumetric-AO estimators of thesis ch. 6 (eqs. 6.4-6.11) as functions both compilers build, and the
 * kernels of itk::VolumetricAmbientOcclusionImageFilter: the box statistics by the separable kernels
 * (obscuraSeparableKernel.h), then one thread per voxel for the estimate.
 *
 * The estimators are the production code: Logic/VolumetricAO/obscuraAmbientOcclusionEstimators.h declares these
 * functions as obscura::CdfReconstructionOcclusion etc., so the CPU filter and the kernels run one source. The
 * emulated launch is therefore bit-identical to the filter. On a GPU, pow, erf and expm1 are CUDA's (within 1-2
 * ulp in double, not glibc's correctly rounded or 1 ulp results): the double estimate may differ by a few ulp, so
 * its float may differ by one float rounding (at most 2^-24 for a value in [0, 1]; the check allows 2^-23). The
 * box statistics and sqrt (IEEE on both) are bit-identical. */
#include "obscuraBinIndex.h"
#include "obscuraSeparableKernel.h"

#include <cmath>
#include <vector>

namespace obscura::kernels
{
/** The share \a fraction of the neighbourhood whose value is exactly \a value (none when fraction is 0), and the
 * least and greatest value of the other voxels (restMinimum > restMaximum when there are none). With the rest's ends
 * NaN, t^beta's remainder spans the whole box [v_min, v_max]: the biased estimate before issue #15, kept for the
 * accuracy report. */
struct TieMass
{
  double value = 0.0;
  double fraction = 0.0;
  double restMinimum = NAN;
  double restMaximum = NAN;
};

/** Winitzki's approximation of erf (eqs. 6.10-6.11), relative error below 4e-4; guarded against the overflow of
 * x^4 for large |x|, where it is +-1 anyway. */
OBSCURA_HD inline double
WinitzkiErf(double x)
{
  constexpr double a = 8.0 * (M_PI - 3.0) / (3.0 * M_PI * (4.0 - M_PI));
  if (!(::fabs(x) < 8.0))
    return x != x ? 0.0 : (x > 0 ? 1.0 : -1.0);
  const double x2 = x * x;
  const double e = ::sqrt(-::expm1(-x2 * (4.0 / M_PI + a * x2) / (1.0 + a * x2)));
  return x < 0 ? -e : e;
}

namespace estimators
{
OBSCURA_HD inline bool
IsNaN(double v)
{
  return v != v;
}
OBSCURA_HD inline double
Clamp01(double v)
{
  return v > 0.0 ? (v < 1.0 ? v : 1.0) : 0.0; // NaN -> 0
}
/** t^beta with beta = (E - min) / (max - E) (eqs. 6.5-6.8); point masses at min (beta = 0) and max (infinite). */
OBSCURA_HD inline double
PowerCdf(double vp, double vmin, double vmax, double mean)
{
  const double range = vmax - vmin;
  if (!(range > 0.0))
    return vp >= vmin ? 1.0 : 0.0; // flat: one value (v_p's own in a box; a tie mass's rest may lie above v_p)
  if (vp >= vmax)
    return 1.0;
  if (vp < vmin)
    return 0.0;
  mean = MinOf::Apply(MaxOf::Apply(mean, vmin), vmax);
  const double above = vmax - mean, below = mean - vmin;
  if (!(above > 0.0))
    return 0.0; // all mass at v_max > v_p
  if (!(below > 0.0))
    return 1.0; // all mass at v_min <= v_p
  const double t = (vp - vmin) / range;
  return Clamp01(::pow(t, below / above));
}
OBSCURA_HD inline double
GaussianCdf(double vp, double mean, double variance, bool approximateErf)
{
  if (!(variance > 0.0))
    return vp >= mean ? 1.0 : 0.0;
  const double x = (vp - mean) / ::sqrt(2.0 * variance);
  return Clamp01(0.5 * (1.0 + (approximateErf ? WinitzkiErf(x) : ::erf(x))));
}
/** Mean and variance of the voxels that are not the point mass (shifted by its value: no cancellation). */
OBSCURA_HD inline void
RestMoments(double mean, double variance, const TieMass & tie, double & restMean, double & restVariance)
{
  const double q = 1.0 - tie.fraction, d = mean - tie.value;
  restMean = tie.value + d / q;
  restVariance = MaxOf::Apply(0.0, (variance + d * d) / q - (d / q) * (d / q));
}
OBSCURA_HD inline bool
HasTie(const TieMass & tie)
{
  return tie.fraction > 0.0;
}
OBSCURA_HD inline bool
AllTied(const TieMass & tie)
{
  return tie.fraction >= 1.0 - 1e-6; // float box means of an indicator round near 1
}
} // namespace estimators

/** (a) CDF reconstruction F(v_p) = t^beta from v_min, v_max and E[v] (eqs. 6.5-6.8). With a tie mass whose rest
 * ends are known, the remainder's t^beta runs over [restMinimum, restMaximum] (see
 * obscuraAmbientOcclusionEstimators.h). */
OBSCURA_HD inline double
CdfReconstructionOcclusion(double vp, double vmin, double vmax, double mean, const TieMass & tie = {})
{
  using namespace estimators;
  const bool restKnown = !IsNaN(tie.restMinimum) && !IsNaN(tie.restMaximum);
  if (!HasTie(tie) || (!restKnown && (tie.value < vmin || tie.value > vmax)))
    return PowerCdf(vp, vmin, vmax, mean);
  const double step = tie.value <= vp ? 1.0 : 0.0;
  if (AllTied(tie) || (restKnown && !(tie.restMinimum <= tie.restMaximum)))
    return step;
  const double lo = restKnown ? tie.restMinimum : vmin, hi = restKnown ? tie.restMaximum : vmax;
  const double restMean = MinOf::Apply(MaxOf::Apply(tie.value + (mean - tie.value) / (1.0 - tie.fraction), lo), hi);
  return Clamp01(tie.fraction * step + (1.0 - tie.fraction) * PowerCdf(vp, lo, hi, restMean));
}

/** (b) Gaussian CDF from E[v] and the variance (eq. 6.9), erf by Winitzki (eq. 6.10) or erf. */
OBSCURA_HD inline double
GaussianOcclusion(double vp, double mean, double variance, bool approximateErf, const TieMass & tie = {})
{
  using namespace estimators;
  if (!HasTie(tie))
    return GaussianCdf(vp, mean, variance, approximateErf);
  const double step = tie.value <= vp ? 1.0 : 0.0;
  if (AllTied(tie))
    return step;
  double restMean, restVariance;
  RestMoments(mean, variance, tie, restMean, restVariance);
  return Clamp01(tie.fraction * step + (1.0 - tie.fraction) * GaussianCdf(vp, restMean, restVariance, approximateErf));
}

/** (c) Penner's variance occlusion: one-sided Chebyshev (Cantelli) bound, v_p <= E[v] counted unoccluded. */
OBSCURA_HD inline double
ChebyshevOcclusion(double vp, double mean, double variance)
{
  const double d = vp - mean;
  if (!(d > 0.0))
    return 1.0;
  variance = MaxOf::Apply(variance, 0.0);
  return estimators::Clamp01(d * d / (variance + d * d));
}

/** The factor min(sigma^2 / sigma^2_max, 1) of eq. 6.13 (alpha' = alpha * factor); 1 when sigma^2_max <= 0. */
OBSCURA_HD inline double
VarianceOpacityFactor(double variance, double maximumVariance)
{
  if (!(maximumVariance > 0.0))
    return 1.0;
  return estimators::Clamp01(variance / maximumVariance);
}

/** How VAO(p) is estimated: the one definition of the option (itk::VolumetricAmbientOcclusionEnums::Method, the
 * logic's and vtkObscuraLogic's are this one). Exact has no kernel: the filter counts it on its threads. */
enum class AmbientOcclusionMethod : int
{
  CDFReconstruction, ///< t^beta from the box minimum, maximum and mean (eqs. 6.5-6.8)
  GaussianCDF,       ///< Phi((v_p - E[v]) / sigma) from the box mean and variance (eq. 6.9)
  Chebyshev,         ///< Penner's one-sided Chebyshev estimate
  Exact              ///< the count of eq. 6.4 over the sphere
};

/** What the filter's settings become on a grid: the box radius per axis and, for the tangent sphere, the
 * sphere's radius (the box is round(R/2) around its centre) and the spacing of the gradient. */
struct AmbientOcclusionParameters
{
  AmbientOcclusionMethod method = AmbientOcclusionMethod::CDFReconstruction;
  int                    radius[3] = { 1, 1, 1 }; ///< the sphere's radius in voxels (the filter's effective radius)
  bool                   tangent = false;
  double                 spacing[3] = { 1, 1, 1 };
  bool                   approximateErf = true;
  bool                   tieCorrection = true;
  double                 tieValue = NAN; ///< NaN: the input's minimum
};

/** The minimum and the largest magnitude of the finite values of each x row (one thread per row), then of each
 * slice over its rows (one thread per slice), in buffer order. min and max keep the earlier operand on ties, so the two
 * levels pick the value the filter's one pass over the slice picks (the first of the least, signed zeros included). */
struct RowExtentKernel
{
  const float * input = nullptr;
  double *      minimum = nullptr;
  double *      magnitude = nullptr;
  Extent3       extent;
  OBSCURA_HD void
  operator()(const Index3 & t) const
  {
    if (static_cast<std::size_t>(t.x) >= static_cast<std::size_t>(extent.y) * extent.z)
      return;
    const std::size_t first = static_cast<std::size_t>(t.x) * extent.x;
    double            lo = INFINITY, big = 0.0;
    for (std::size_t i = first; i < first + extent.x; ++i)
    {
      const double v = static_cast<double>(input[i]);
      if (v - v != 0.0) // NaN or +-inf: neither the background nor the scale of the flat test (all boxes flat)
        continue;
      lo = MinOf::Apply(lo, v);
      big = MaxOf::Apply(big, ::fabs(v));
    }
    minimum[t.x] = lo;
    magnitude[t.x] = big;
  }
};
struct SliceExtentKernel
{
  const double * rowMinimum = nullptr;
  const double * rowMagnitude = nullptr;
  double *       minimum = nullptr;
  double *       magnitude = nullptr;
  Extent3        extent;
  OBSCURA_HD void
  operator()(const Index3 & t) const
  {
    if (t.x >= extent.z)
      return;
    double lo = INFINITY, big = 0.0;
    for (std::size_t r = static_cast<std::size_t>(t.x) * extent.y; r < static_cast<std::size_t>(t.x + 1) * extent.y;
         ++r)
    {
      lo = MinOf::Apply(lo, rowMinimum[r]);
      big = MaxOf::Apply(big, rowMagnitude[r]);
    }
    minimum[t.x] = lo;
    magnitude[t.x] = big;
  }
};

/** \brief The centre of the tangent sphere of voxel p in continuous voxel indices: p + (radius / 2) n, `radius` per
 * axis in voxels, n = -grad v / |grad v| from central differences (one-sided at the border, `spacing` in mm); p
 * itself where the gradient is 0. `values` holds n[0] x n[1] x n[2] voxels, x fastest. */
template <class T>
OBSCURA_HD inline void
TangentSphereCentre(const T * values, const long n[3], const double spacing[3], const double radius[3], const long p[3],
                    double c[3])
{
  auto   at = [&](const long * q) { return static_cast<double>(values[(q[2] * n[1] + q[1]) * n[0] + q[0]]); };
  double g[3], norm2 = 0.0;
  for (int d = 0; d < 3; ++d)
  {
    long lo[3] = { p[0], p[1], p[2] }, hi[3] = { p[0], p[1], p[2] };
    lo[d] = p[d] - 1 > 0 ? p[d] - 1 : 0;
    hi[d] = p[d] + 1 < n[d] - 1 ? p[d] + 1 : n[d] - 1;
    g[d] = hi[d] > lo[d] ? (at(hi) - at(lo)) / (double(hi[d] - lo[d]) * spacing[d]) : 0.0;
    norm2 += g[d] * g[d];
  }
  for (int d = 0; d < 3; ++d)
    c[d] = double(p[d]);
  if (!(norm2 > 0.0))
    return;
  const double norm = ::sqrt(norm2);
  for (int d = 0; d < 3; ++d)
    c[d] -= g[d] / norm * (radius[d] / 2.0);
}

/** The estimate, one thread per voxel, from the box statistics at the voxel (centred) or at the voxel nearest the
 * tangent sphere's centre (VolumetricAmbientOcclusionImageFilter::GenerateData and TangentCentre). */
struct AmbientOcclusionEstimateKernel
{
  const float *              input = nullptr;
  const float *              mean = nullptr;
  const float *              variance = nullptr;
  const float *              minimum = nullptr;
  const float *              maximum = nullptr;
  const float *              tieShare = nullptr;
  float *                    output = nullptr;
  Extent3                    extent;
  AmbientOcclusionParameters p;
  double                     tie = 0.0, rounding = 0.0, flatVariance = 0.0;

  /** Where voxel i reads the box statistics: the voxel nearest p + (R/2) n, n = -grad v / |grad v|. */
  OBSCURA_HD std::size_t
             TangentSource(const Index3 & i) const
  {
    const long   n[3] = { extent.x, extent.y, extent.z };
    const long   q0[3] = { i.x, i.y, i.z };
    const double radius[3] = { double(p.radius[0]), double(p.radius[1]), double(p.radius[2]) };
    double       c[3];
    TangentSphereCentre(input, n, p.spacing, radius, q0, c);
    long q[3];
    for (int d = 0; d < 3; ++d)
      q[d] = NearestIndex(c[d], n[d]);
    return extent.Offset(int(q[0]), int(q[1]), int(q[2]));
  }

  OBSCURA_HD void
  operator()(const Index3 & i) const
  {
    if (!extent.Contains(i))
      return;
    const std::size_t self = extent.Offset(i.x, i.y, i.z);
    const std::size_t j = p.tangent ? TangentSource(i) : self;
    const double      vp = static_cast<double>(input[self]);
    TieMass           t;
    if (tieShare)
    {
      t.value = tie;
      t.fraction = static_cast<double>(tieShare[j]);
      if (minimum)
      {
        t.restMinimum = minimum[j];
        t.restMaximum = maximum[j];
      }
    }
    double ao = 1.0;
    if (p.method == AmbientOcclusionMethod::CDFReconstruction)
      ao = CdfReconstructionOcclusion(vp, minimum[j], maximum[j], mean[j], t);
    else
    {
      // A box whose variance is below the rounding of its passes is flat (the filter's comment says why).
      const bool   flat = variance[j] <= flatVariance;
      const double boxMean = flat && ::fabs(mean[j] - vp) <= rounding ? vp : mean[j];
      const double boxVariance = flat ? 0.0 : variance[j];
      ao = p.method == AmbientOcclusionMethod::GaussianCDF
             ? GaussianOcclusion(vp, boxMean, boxVariance, p.approximateErf, t)
             : ChebyshevOcclusion(vp, boxMean, boxVariance);
    }
    output[self] = static_cast<float>(ao);
  }
};

/** What RunVolumetricAmbientOcclusion computes for \p p: the box radius per axis (R, or round(R/2) around the
 * tangent sphere's centre), whether the tie mass, the moments and the input's extent (minimum, magnitude) run. */
struct AmbientOcclusionPlan
{
  int  box[3];
  bool ties, moments, extent;
  explicit AmbientOcclusionPlan(const AmbientOcclusionParameters & p)
    : ties(p.tieCorrection && p.method != AmbientOcclusionMethod::Chebyshev)
    , moments(p.method != AmbientOcclusionMethod::CDFReconstruction)
    , extent((ties && estimators::IsNaN(p.tieValue)) || moments)
  {
    for (int d = 0; d < 3; ++d)
      box[d] = p.tangent ? static_cast<int>(::lround(p.radius[d] / 2.0)) : p.radius[d];
  }
  /** Its launches (a share of progress each, obscura::ThreaderExecutor::ShareProgress): the extent, the tie share,
   * the minimum and maximum, the moments, the estimate. */
  int
  Launches() const
  {
    return (extent ? 2 : 0) + (ties ? kBoxMomentsLaunches : 0) + (moments ? 0 : BoxMinimumMaximumLaunches(box)) +
           kBoxMomentsLaunches + 1;
  }
};

/** The whole filter on one executor: the input's extent when needed, the tie share (a box mean of the
 * indicator), the box minimum and maximum (CDF reconstruction; the tied voxels left out), the box moments, the
 * estimate; download into \p occlusion (host memory). Returns the tie value used (NaN: none). */
template <class Executor>
double
RunVolumetricAmbientOcclusion(Executor & ex, const Extent3 & extent, const float * volume,
                              const AmbientOcclusionParameters & p, float * occlusion)
{
  using Method = AmbientOcclusionMethod;
  const std::size_t          n = extent.Count();
  const float *              in = ex.Input(volume, n);
  const AmbientOcclusionPlan plan(p);
  const int * const          box = plan.box;
  const bool                 ties = plan.ties, moments = plan.moments;

  double minimum = 0.0, magnitude = 0.0;
  if (plan.extent)
  {
    const int       rows = extent.y * extent.z;
    RowExtentKernel r;
    r.input = in;
    r.minimum = ex.template Scratch<double>(rows);
    r.magnitude = ex.template Scratch<double>(rows);
    r.extent = extent;
    ex.Launch(LaunchShape::Cover({ rows, 1, 1 }, { 128, 1, 1 }), r);
    SliceExtentKernel k;
    k.rowMinimum = r.minimum;
    k.rowMagnitude = r.magnitude;
    k.minimum = ex.template Scratch<double>(extent.z);
    k.magnitude = ex.template Scratch<double>(extent.z);
    k.extent = extent;
    ex.Launch(LaunchShape::Cover({ extent.z, 1, 1 }, { 32, 1, 1 }), k);
    std::vector<double> lo(extent.z), big(extent.z);
    ex.Download(lo.data(), k.minimum, lo.size());
    ex.Download(big.data(), k.magnitude, big.size());
    // std::min_element's and std::max_element's picks, as the filter reduces the slices.
    minimum = lo[0];
    magnitude = big[0];
    for (int z = 1; z < extent.z; ++z)
    {
      minimum = lo[z] < minimum ? lo[z] : minimum;
      magnitude = magnitude < big[z] ? big[z] : magnitude;
    }
  }
  AmbientOcclusionEstimateKernel e;
  e.input = in;
  e.extent = extent;
  e.p = p;
  double tieUsed = NAN;
  if (ties)
  {
    tieUsed = estimators::IsNaN(p.tieValue) ? minimum : p.tieValue;
    float *       share = WorkspaceOf<float>(ex, n);
    MomentValue<> indicator;
    indicator.input = in;
    indicator.indicator = true;
    indicator.tie = tieUsed;
    BoxMomentsOn(ex, extent, indicator, box, share, nullptr);
    e.tieShare = share;
    e.tie = tieUsed;
  }
  if (p.method == Method::CDFReconstruction)
  {
    float * lo = WorkspaceOf<float>(ex, n);
    float * hi = WorkspaceOf<float>(ex, n);
    BoxMinimumMaximumOn(ex, extent, in, box, lo, hi, ties, tieUsed);
    e.minimum = lo;
    e.maximum = hi;
  }
  // Centred, voxel p reads the statistics at p alone: the estimate overwrites the mean there, in the output.
  e.output = ex.OutputFor(occlusion, n);
  float *       mean = p.tangent ? WorkspaceOf<float>(ex, n) : e.output;
  float *       variance = moments ? WorkspaceOf<float>(ex, n) : nullptr;
  MomentValue<> value;
  value.input = in;
  BoxMomentsOn(ex, extent, value, box, mean, variance);
  e.mean = mean;
  e.variance = variance;
  e.rounding = 1e-7 * magnitude;
  e.flatVariance = e.rounding * e.rounding;
  ex.Launch(LaunchShape::Cover(extent, { 128, 1, 1 }), e);
  ex.Download(occlusion, e.output, n);
  return tieUsed;
}
} // namespace obscura::kernels
#endif
