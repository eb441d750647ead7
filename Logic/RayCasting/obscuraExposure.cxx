// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraExposure.h"
#include "obscuraError.h"
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace obscura
{
std::vector<std::uint8_t>
ExposedSurface(const VolumeGeometry & g, const std::vector<std::uint8_t> & shown)
{
  if (shown.size() != g.VoxelCount())
    throw Error("exposed surface",
                std::to_string(shown.size()) + " voxels for a volume of " + std::to_string(g.VoxelCount()));
  const int                 nx = g.size[0], ny = g.size[1], nz = g.size[2];
  const std::size_t         sx = 1, sy = std::size_t(nx), sz = std::size_t(nx) * ny;
  std::vector<std::uint8_t> surface(shown.size(), 0);
  std::size_t               i = 0;
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < nx; ++x, ++i)
        if (shown[i])
          surface[i] = x == 0 || y == 0 || z == 0 || x == nx - 1 || y == ny - 1 || z == nz - 1 || !shown[i - sx] ||
                       !shown[i + sx] || !shown[i - sy] || !shown[i + sy] || !shown[i - sz] || !shown[i + sz];
  return surface;
}

namespace
{
std::vector<float>
ValuesOver(const float * values, const std::vector<std::uint8_t> & voxels)
{
  std::vector<float> v;
  for (std::size_t i = 0; i < voxels.size(); ++i)
    if (voxels[i])
      v.push_back(values[i]);
  return v;
}
} // namespace

double
QuantileOver(const float * values, const std::vector<std::uint8_t> & voxels, double q)
{
  if (!(q >= 0.0 && q <= 1.0))
    throw Error("quantile", "q must be in [0, 1]");
  std::vector<float> v = ValuesOver(values, voxels);
  if (v.empty())
    return std::numeric_limits<double>::quiet_NaN();
  const auto k = v.begin() + static_cast<std::ptrdiff_t>(std::floor(q * double(v.size() - 1)));
  std::nth_element(v.begin(), k, v.end());
  return *k;
}

double
ObscuranceHighFromSurface(const float * obscurance, const std::vector<std::uint8_t> & surface)
{
  const double quartile = QuantileOver(obscurance, surface, 0.25);
  return quartile > 0.0 ? std::min(1.0, quartile) : 1.0;
}

double
StippleDensityForCoverage(const float * importance, const std::vector<std::uint8_t> & surface, double threshold,
                          double coverage)
{
  if (!(coverage > 0.0 && coverage < 1.0))
    throw Error("stipple density", "the target coverage must be in (0, 1)");
  const std::vector<float> n = ValuesOver(importance, surface);
  if (n.empty())
    return 1.0;
  auto share = [&](double f) {
    double sum = 0.0;
    for (float x : n)
      sum += x >= threshold ? 1.0 : std::min(1.0, f * double(x));
    return sum / double(n.size());
  };
  double smallest = std::numeric_limits<double>::infinity();
  for (float x : n)
    if (x > 0.0f)
      smallest = std::min(smallest, double(x));
  if (!std::isfinite(smallest))
    return 1.0;               // no importance anywhere on the surface: f changes nothing
  double hi = 1.0 / smallest; // every sample with n > 0 is white from here on
  if (share(hi) <= coverage)
    return hi;
  if (share(0.0) >= coverage)
    return 0.0; // the threshold alone whitens enough: no random dots
  double lo = 0.0;
  while (hi - lo > 1e-12 * hi)
  {
    const double mid = 0.5 * (lo + hi);
    (share(mid) < coverage ? lo : hi) = mid;
  }
  return hi;
}
} // namespace obscura
