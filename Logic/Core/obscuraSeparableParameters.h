// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraSeparableParameters_h
#define obscuraSeparableParameters_h
/** \file
 * \brief The parameters of Obscura's separable filters as the kernels take them (cuda/kernels/
 * obscuraSeparableKernel.h): the Gaussian's half kernel, a radius in millimetres as whole voxels per axis, and the
 * power-of-two scale that keeps their sums and squares of intensities near the float range finite. */
#include <algorithm>
#include <cfloat>
#include <cmath>
#include <type_traits>
#include <vector>

namespace obscura
{
namespace separable
{
/** Half of a sampled Gaussian of standard deviation \p sigma voxels truncated at \p radius voxels: w[0] is the
 * centre tap, w[k] the weight at +-k, taps sampled at voxel centres and normalised so that w[0] + 2 sum w[k] = 1.
 * Radius 0 is the identity {1}. */
inline std::vector<float>
GaussianHalfKernel(unsigned int radius, double sigma)
{
  if (radius == 0)
    return { 1.0f };
  std::vector<double> w(radius + 1);
  double              sum = 0.0;
  for (unsigned int k = 0; k <= radius; ++k)
  {
    w[k] = std::exp(-0.5 * (k * k) / (sigma * sigma));
    sum += k == 0 ? w[k] : 2.0 * w[k];
  }
  std::vector<float> out(radius + 1);
  for (unsigned int k = 0; k <= radius; ++k)
    out[k] = static_cast<float>(w[k] / sum);
  return out;
}
/** The thesis' kernel of radius \p radius voxels: sigma = radius / 3, truncated at 3 sigma (sec. 7.3.2). */
inline std::vector<float>
GaussianHalfKernel(unsigned int radius)
{
  return GaussianHalfKernel(radius, radius / 3.0);
}

/** Per-axis radius in voxels for a radius of \p millimetres on a grid of \p spacing: the nearest whole number of
 * voxels on each axis (a sphere in mm is an ellipsoid in voxels when the spacing is not cubic). */
template <class TRadius, class TSpacing>
inline TRadius
RadiusFromMillimetres(const TSpacing & spacing, double millimetres)
{
  TRadius radius;
  for (unsigned int d = 0; d < TRadius::Dimension; ++d)
    radius[d] = static_cast<typename TRadius::SizeValueType>(std::lround(std::max(0.0, millimetres / spacing[d])));
  return radius;
}

/** The power of two that brings the largest finite magnitude among \p n values below 2^maxExponent when it lies at
 * or above it, or into [1/2, 1) when it lies below 2^-64 (a denormal volume, whose products and squares fall below
 * float's range); 1 otherwise (all ordinary data: the filters then run unchanged), for a volume of zeros and for
 * integer pixels (at most 2^63, whose squares double and float hold). Scaling by a power of two is exact, so the
 * box statistics and the blur of the scaled values are those of the values, scaled, and the estimators' ratios are
 * the same bits. Non-finite values are left out: they make their own neighbourhoods non-finite anyway. */
template <class T>
double
MagnitudeScale(const T * values, std::size_t n, int maxExponent)
{
  if constexpr (!std::is_floating_point<T>::value)
    return 1.0;
  double largest = 0.0;
  for (std::size_t i = 0; i < n; ++i)
  {
    const double a = std::fabs(static_cast<double>(values[i]));
    largest = a > largest && a <= DBL_MAX ? a : largest;
  }
  int exponent = 0;
  std::frexp(largest, &exponent); // largest = f 2^exponent, f in [1/2, 1)
  if (largest >= std::ldexp(1.0, maxExponent))
    return std::ldexp(1.0, maxExponent - exponent);
  if (largest > 0.0 && largest < 0x1p-64)
    return std::ldexp(1.0, -exponent);
  return 1.0;
}
/** \p n values times \p scale (a power of two from MagnitudeScale) into \p copy; returns its data. */
template <class T>
const T *
ScaledCopy(const T * values, std::size_t n, double scale, std::vector<T> & copy)
{
  copy.resize(n);
  for (std::size_t i = 0; i < n; ++i)
    copy[i] = static_cast<T>(static_cast<double>(values[i]) * scale);
  return copy.data();
}
/** \p v / \p scale as float, saturated at +-FLT_MAX (a finite statistic of finite values stays finite; NaN stays
 * NaN). */
inline float
Unscaled(double v, double scale)
{
  const double u = v / scale;
  return static_cast<float>(u > FLT_MAX ? FLT_MAX : u < -FLT_MAX ? -FLT_MAX : u);
}
} // namespace separable
} // namespace obscura
#endif
