#ifndef obscuraAmbientOcclusionEstimators_h
#define obscuraAmbientOcclusionEstimators_h
/** \file
 * \brief Per-voxel estimators of volumetric ambient occlusion VAO(p) = Pr[v <= v_p] (thesis sec. 6.3, eq. 6.4)
 * from box statistics of the neighbourhood, and the variance opacity factor of eq. 6.13.
 *
 * All return a value in [0, 1] and never NaN, whatever their (finite) inputs: flat neighbourhoods, E[v] at v_min
 * or v_max, zero variance, moments a rounding outside their range.
 *
 * Ties. Eq. 6.4 counts a neighbour whose value equals v_p as unoccluded (eps(0) = 1), and so does every
 * estimator at its point masses: a flat neighbourhood gives 1, the Gaussian of variance 0 is the step
 * [v_p >= mean]. Real data put a point mass at one value (CT air, MRI background), where a continuous estimate
 * is far off: t^beta gives 0 at v_p = v_min while the count gives the share of tied neighbours. TieMass carries
 * the exact share p0 of the box at one value b (a separable box mean of [v == b]); the CDF reconstruction and the
 * Gaussian then estimate the mixture p0 [b <= v_p] + (1 - p0) F_rest(v_p), F_rest fitted to the moments of the
 * other voxels. For t^beta these include the rest's own lower and upper ends (the box minimum and maximum without
 * the tied voxels): with the box minimum, which is b itself, as its lower end, F_rest spans [b, v_max] although no
 * rest voxel lies near b, and its beta and t are those of the wrong interval. Penner's Chebyshev estimate is kept
 * as published (the thesis' baseline). */
#include <algorithm>
#include <cmath>
#include <limits>

namespace obscura
{
/** The share \a fraction of the neighbourhood whose value is exactly \a value (none when fraction is 0), and the
 * least and greatest value of the other voxels (restMinimum > restMaximum when there are none). With the rest's ends
 * NaN, t^beta's remainder spans the whole box [v_min, v_max]: the biased estimate before issue #15, kept for the
 * accuracy report. */
struct TieMass
{
  double value = 0.0;
  double fraction = 0.0;
  double restMinimum = std::numeric_limits<double>::quiet_NaN();
  double restMaximum = std::numeric_limits<double>::quiet_NaN();
};

/** Winitzki's approximation of erf (eqs. 6.10-6.11), relative error below 4e-4; guarded against the overflow of
 * x^4 for large |x|, where it is +-1 anyway. */
inline double
WinitzkiErf(double x)
{
  constexpr double a = 8.0 * (M_PI - 3.0) / (3.0 * M_PI * (4.0 - M_PI));
  if (!(std::abs(x) < 8.0))
    return std::isnan(x) ? 0.0 : (x > 0 ? 1.0 : -1.0);
  const double x2 = x * x;
  const double e = std::sqrt(-std::expm1(-x2 * (4.0 / M_PI + a * x2) / (1.0 + a * x2)));
  return x < 0 ? -e : e;
}

namespace detail
{
inline double
Clamp01(double v)
{
  return v > 0.0 ? (v < 1.0 ? v : 1.0) : 0.0; // NaN -> 0
}
/** t^beta with beta = (E - min) / (max - E) (eqs. 6.5-6.8); point masses at min (beta = 0) and max (infinite). */
inline double
PowerCdf(double vp, double vmin, double vmax, double mean)
{
  const double range = vmax - vmin;
  if (!(range > 0.0))
    return vp >= vmin ? 1.0 : 0.0; // flat: one value (v_p's own in a box; a tie mass's rest may lie above v_p)
  if (vp >= vmax)
    return 1.0;
  if (vp < vmin)
    return 0.0;
  mean = std::min(std::max(mean, vmin), vmax);
  const double above = vmax - mean, below = mean - vmin;
  if (!(above > 0.0))
    return 0.0; // all mass at v_max > v_p
  if (!(below > 0.0))
    return 1.0; // all mass at v_min <= v_p
  const double t = (vp - vmin) / range;
  return Clamp01(std::pow(t, below / above));
}
inline double
GaussianCdf(double vp, double mean, double variance, bool approximateErf)
{
  if (!(variance > 0.0))
    return vp >= mean ? 1.0 : 0.0;
  const double x = (vp - mean) / std::sqrt(2.0 * variance);
  return Clamp01(0.5 * (1.0 + (approximateErf ? WinitzkiErf(x) : std::erf(x))));
}
/** Mean and variance of the voxels that are not the point mass (shifted by its value: no cancellation). */
inline void
RestMoments(double mean, double variance, const TieMass & tie, double & restMean, double & restVariance)
{
  const double q = 1.0 - tie.fraction, d = mean - tie.value;
  restMean = tie.value + d / q;
  restVariance = std::max(0.0, (variance + d * d) / q - (d / q) * (d / q));
}
inline bool
HasTie(const TieMass & tie)
{
  return tie.fraction > 0.0;
}
inline bool
AllTied(const TieMass & tie)
{
  return tie.fraction >= 1.0 - 1e-6; // float box means of an indicator round near 1
}
} // namespace detail

/** (a) CDF reconstruction F(v_p) = t^beta from v_min, v_max and E[v] (eqs. 6.5-6.8). With a tie mass whose rest
 * ends are known, the remainder's t^beta runs over [restMinimum, restMaximum] (see the file comment). */
inline double
CdfReconstructionOcclusion(double vp, double vmin, double vmax, double mean, const TieMass & tie = {})
{
  using namespace detail;
  const bool restKnown = !std::isnan(tie.restMinimum) && !std::isnan(tie.restMaximum);
  if (!HasTie(tie) || (!restKnown && (tie.value < vmin || tie.value > vmax)))
    return PowerCdf(vp, vmin, vmax, mean);
  const double step = tie.value <= vp ? 1.0 : 0.0;
  if (AllTied(tie) || (restKnown && !(tie.restMinimum <= tie.restMaximum)))
    return step;
  const double lo = restKnown ? tie.restMinimum : vmin, hi = restKnown ? tie.restMaximum : vmax;
  const double restMean = std::min(std::max(tie.value + (mean - tie.value) / (1.0 - tie.fraction), lo), hi);
  return Clamp01(tie.fraction * step + (1.0 - tie.fraction) * PowerCdf(vp, lo, hi, restMean));
}

/** (b) Gaussian CDF from E[v] and the variance (eq. 6.9), erf by Winitzki (eq. 6.10) or std::erf. */
inline double
GaussianOcclusion(double vp, double mean, double variance, bool approximateErf, const TieMass & tie = {})
{
  using namespace detail;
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
inline double
ChebyshevOcclusion(double vp, double mean, double variance)
{
  const double d = vp - mean;
  if (!(d > 0.0))
    return 1.0;
  variance = std::max(variance, 0.0);
  return detail::Clamp01(d * d / (variance + d * d));
}

/** The factor min(sigma^2 / sigma^2_max, 1) of eq. 6.13 (alpha' = alpha * factor); 1 when sigma^2_max <= 0. */
inline double
VarianceOpacityFactor(double variance, double maximumVariance)
{
  if (!(maximumVariance > 0.0))
    return 1.0;
  return detail::Clamp01(variance / maximumVariance);
}
} // namespace obscura
#endif
