// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraSeparableParameters_h
#define obscuraSeparableParameters_h
/** \file
 * \brief The parameters of Obscura's separable filters as the kernels take them (cuda/kernels/
 * obscuraSeparableKernel.h): the Gaussian's half kernel, and a radius in millimetres as whole voxels per axis. */
#include <algorithm>
#include <cmath>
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
} // namespace separable
} // namespace obscura
#endif
