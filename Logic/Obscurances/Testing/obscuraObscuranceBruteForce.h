// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraObscuranceBruteForce_h
#define obscuraObscuranceBruteForce_h
// The obscurance integral of thesis eq. 5.1 (and the colour bleeding of eq. 5.3) by its definition: the reference
// the stack sweep is tested against (ObscuranceTest) and timed against (ObscuraBenchObscurances). It shares no code
// with the filter: its own line stepping (the line through a voxel as obscura::VoxelLines documents it, walked
// from that voxel), its own distances, rho, normals and weights, in double precision without fixed point.
#include "itkVolumetricObscuranceImageFilter.h"
#include "obscuraViewpointSphere.h"
#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

namespace obscura_test
{
using Rho = itk::ObscuranceEnums::Rho;
using Density = itk::ObscuranceEnums::Density;
using Domain = itk::ObscuranceEnums::Domain;

struct ObscuranceSettings
{
  unsigned int            directions = 42;
  double                  dmax = 4.0;
  Rho                     rho = Rho::SquareRoot;
  Density                 density = Density::Intensity;
  Domain                  domain = Domain::Hemisphere;
  bool                    color = false;
  obscura::Classification classification;
  int                     threads = 0;
  bool                    tiesOcclude = false; ///< the authors' rule (equal density occludes), for measurements
  bool                    kernels = false;     ///< the filter runs the CUDA sweep, emulated on the CPU
};

struct ObscuranceResult
{
  std::vector<float> o;
  std::vector<float> rgb;
};

/** rho(x), x = d / d_max, as sec. 5.3.2 writes it. */
inline double
ReferenceRho(Rho rho, double x)
{
  switch (rho)
  {
    case Rho::AllOrNothing:
      return 0.0;
    case Rho::Linear:
      return x;
    case Rho::Exponential:
      return 1.0 - std::exp(-x);
    default:
      return std::sqrt(x);
  }
}

/** For every voxel and direction, walk from the voxel along its line until the first denser voxel, the volume's
 * end or d_max; weight each direction by max(0, n . w) around the normal n = -grad D / |grad D| (stored as the
 * filter documents: int16 components n * 32767), by 1 where grad D = 0 or for the sphere. O(d_max) per voxel and
 * direction. Index directions and gradients use the image's direction matrix, which must be orthonormal. */
inline ObscuranceResult
BruteForce(const obscura::VolumeType * volume, const ObscuranceSettings & s)
{
  const auto    region = volume->GetLargestPossibleRegion().GetSize();
  const int     n[3] = { int(region[0]), int(region[1]), int(region[2]) };
  const auto    spacing = volume->GetSpacing();
  const auto    dir = volume->GetDirection();
  const float * in = volume->GetBufferPointer();
  const auto    indexer =
    s.classification.Size() >= 2 ? s.classification.Indexer() : obscura::Classification::ScalarIndexer{ 0, 0, 0 };
  const std::size_t  count = std::size_t(n[0]) * n[1] * n[2];
  std::vector<float> density(in, in + count);
  if (s.density == Density::Opacity)
    for (std::size_t i = 0; i < count; ++i)
      density[i] = s.classification.opacity[indexer(in[i])];
  auto index = [&](int x, int y, int z) { return std::size_t(x) + std::size_t(n[0]) * (y + std::size_t(n[1]) * z); };
  const double                   dmax = s.dmax * std::min({ spacing[0], spacing[1], spacing[2] });
  const obscura::ViewpointSphere sphere{ int(s.directions) };

  ObscuranceResult r;
  r.o.resize(count);
  if (s.color)
    r.rgb.resize(3 * count);
  for (int z = 0; z < n[2]; ++z)
    for (int y = 0; y < n[1]; ++y)
      for (int x = 0; x < n[0]; ++x)
      {
        const int    p[3] = { x, y, z };
        const double dp = density[index(x, y, z)];
        // The normal: central differences per index axis (one-sided at the border) in physical units, rotated.
        double grad[3] = { 0, 0, 0 };
        for (int a = 0; a < 3; ++a)
        {
          int lo[3] = { x, y, z }, hi[3] = { x, y, z };
          lo[a] = std::max(0, p[a] - 1);
          hi[a] = std::min(n[a] - 1, p[a] + 1);
          if (hi[a] == lo[a])
            continue;
          const double derivative = (density[index(hi[0], hi[1], hi[2])] - density[index(lo[0], lo[1], lo[2])]) /
                                    ((hi[a] - lo[a]) * spacing[a]);
          for (int row = 0; row < 3; ++row)
            grad[row] += dir[row][a] * derivative;
        }
        const double length = std::sqrt(grad[0] * grad[0] + grad[1] * grad[1] + grad[2] * grad[2]);
        const bool   hemisphere = s.domain == Domain::Hemisphere && length > 0.0;
        double       normal[3] = { 0, 0, 0 };
        if (hemisphere)
          for (int a = 0; a < 3; ++a)
            normal[a] = double(std::lround(-grad[a] / length * 32767.0)) / 32767.0;

        double sumW = 0, sumO = 0, sumC[3] = { 0, 0, 0 };
        for (int d = 0; d < sphere.Size(); ++d)
        {
          const glm::dvec3 w = sphere.Direction(d);
          const double weight = hemisphere ? std::max(0.0, normal[0] * w.x + normal[1] * w.y + normal[2] * w.z) : 1.0;
          if (weight == 0.0)
            continue;
          // The direction in index space, scaled so that its major component is +-1: one step.
          double e[3];
          for (int a = 0; a < 3; ++a)
            e[a] = (dir[0][a] * w.x + dir[1][a] * w.y + dir[2][a] * w.z) / spacing[a];
          int major = 0;
          for (int a = 1; a < 3; ++a)
            if (std::abs(e[a]) > std::abs(e[major]))
              major = a;
          const double m = std::abs(e[major]);
          for (double & c : e)
            c /= m;
          const double stepMM =
            std::sqrt(std::pow(e[0] * spacing[0], 2) + std::pow(e[1] * spacing[1], 2) + std::pow(e[2] * spacing[2], 2));
          // p is at step t of its line; the line's minor coordinates at step t + k are offset + round((t + k) e).
          const int t = e[major] > 0 ? p[major] : n[major] - 1 - p[major];
          auto      roundHalfUp = [](double v) { return int(std::floor(v + 0.5)); };
          int       offset[3];
          for (int a = 0; a < 3; ++a)
            offset[a] = p[a] - roundHalfUp(t * e[a]);
          double term = 1.0;
          int    occluder = -1;
          for (int k = 1; k * stepMM <= dmax; ++k)
          {
            int q[3];
            for (int a = 0; a < 3; ++a)
              q[a] =
                a == major ? (e[major] > 0 ? t + k : n[major] - 1 - (t + k)) : offset[a] + roundHalfUp((t + k) * e[a]);
            if (q[0] < 0 || q[1] < 0 || q[2] < 0 || q[0] >= n[0] || q[1] >= n[1] || q[2] >= n[2])
              break;
            const double dq = density[index(q[0], q[1], q[2])];
            if (dq > dp || (s.tiesOcclude && dq == dp))
            {
              term = ReferenceRho(s.rho, k * stepMM / dmax);
              occluder = int(index(q[0], q[1], q[2]));
              break;
            }
          }
          sumW += weight;
          sumO += weight * term;
          if (s.color)
            for (int c = 0; c < 3; ++c)
              sumC[c] += weight * (occluder >= 0 ? s.classification.rgb[3 * indexer(in[occluder]) + c] * term : 1.0);
        }
        r.o[index(x, y, z)] = float(sumO / sumW);
        if (s.color)
          for (int c = 0; c < 3; ++c)
            r.rgb[3 * index(x, y, z) + c] = float(sumC[c] / sumW);
      }
  return r;
}

} // namespace obscura_test
#endif
