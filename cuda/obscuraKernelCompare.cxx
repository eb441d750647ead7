// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraKernelCompare.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace obscura::kernels
{
namespace
{
template <class T>
double
MaxAbs(const T * a, const T * b, std::size_t count)
{
  double worst = 0.0;
  for (std::size_t i = 0; i < count; ++i)
  {
    const bool na = std::isnan(a[i]), nb = std::isnan(b[i]);
    if (na || nb)
    {
      if (na != nb)
        return std::numeric_limits<double>::infinity();
      continue;
    }
    if (a[i] == b[i]) // equal infinities too
      continue;
    worst = std::max(worst, std::abs(static_cast<double>(a[i]) - static_cast<double>(b[i])));
  }
  return worst;
}
} // namespace

double
MaxAbsDifference(const float * a, const float * b, std::size_t count)
{
  return MaxAbs(a, b, count);
}
double
MaxAbsDifference(const double * a, const double * b, std::size_t count)
{
  return MaxAbs(a, b, count);
}
} // namespace obscura::kernels
