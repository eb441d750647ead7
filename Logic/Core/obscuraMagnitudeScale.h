// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraMagnitudeScale_h
#define obscuraMagnitudeScale_h
/** \file
 * \brief The power-of-two scale that brings a volume's intensities into float's comfortable range before a filter
 * sums, squares or interpolates them (the separable filters, volumetric AO, obscurance saliency, the entropy-rate
 * probe and the slab grid), and back. */
#include "obscuraFilterThreading.h"

#include <cfloat>
#include <cmath>
#include <algorithm>
#include <cstddef>
#include <limits>
#include <type_traits>
#include <vector>

namespace obscura
{
/** The largest finite magnitude among \p n values (0 for none): sixteen running maxima side by side, in T (they
 * vectorise; a maximum is exact in any order). */
template <class T>
double
LargestFiniteMagnitude(const T * values, std::size_t n)
{
  const T     top = std::numeric_limits<T>::max();
  T           lanes[16] = {};
  std::size_t i = 0;
  for (; i + 16 <= n; i += 16)
    for (int k = 0; k < 16; ++k)
    {
      const T a = std::fabs(values[i + k]);
      lanes[k] = a > lanes[k] && a <= top ? a : lanes[k]; // NaN and +-inf left out
    }
  for (; i < n; ++i)
  {
    const T a = std::fabs(values[i]);
    lanes[0] = a > lanes[0] && a <= top ? a : lanes[0];
  }
  double largest = 0.0;
  for (T a : lanes)
    largest = std::max(largest, static_cast<double>(a));
  return largest;
}

/** The power of two that brings the largest finite magnitude among \p n values below 2^maxExponent when it lies at
 * or above it, or into [1/2, 1) when it lies below 2^-64 (a denormal volume, whose products and squares fall below
 * float's range); 1 otherwise (all ordinary data: the filters then run unchanged), for a volume of zeros and for
 * integer pixels (at most 2^63, whose squares double and float hold). Scaling by a power of two is exact, so the
 * box statistics and the blur of the scaled values are those of the values, scaled, and the estimators' ratios are
 * the same bits. Non-finite values are left out: they make their own neighbourhoods non-finite anyway. The scan
 * runs on ITK's threads in chunks (the maximum of the chunks' maxima: the same for any partition). */
template <class T>
double
MagnitudeScale(const T * values, std::size_t n, int maxExponent)
{
  if constexpr (!std::is_floating_point<T>::value)
    return 1.0;
  else
  {
    constexpr std::size_t kChunk = std::size_t(1) << 18;
    const std::size_t     chunks = (n + kChunk - 1) / kChunk;
    std::vector<double>   largest(chunks, 0.0);
    ParallelizeArray(nullptr, 0, chunks, [&](itk::SizeValueType c) {
      largest[c] = LargestFiniteMagnitude(values + c * kChunk, std::min(kChunk, n - c * kChunk));
    });
    const double top = chunks ? *std::max_element(largest.begin(), largest.end()) : 0.0;
    int          exponent = 0;
    std::frexp(top, &exponent); // top = f 2^exponent, f in [1/2, 1)
    if (top >= std::ldexp(1.0, maxExponent))
      return std::ldexp(1.0, maxExponent - exponent);
    if (top > 0.0 && top < 0x1p-64)
      return std::ldexp(1.0, -exponent);
    return 1.0;
  }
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
} // namespace obscura
#endif
