#ifndef obscuraObscuranceBruteForce_h
#define obscuraObscuranceBruteForce_h
// The obscurance integral of thesis eq. 5.1 (and the colour bleeding of eq. 5.3) by its definition: the reference
// the stack sweep is tested against (ObscuranceTest) and timed against (ObscuraBenchObscurances).
#include "itkVolumetricObscuranceImageFilter.h"
#include "obscuraRayGeometry.h"
#include "obscuraViewpointSphere.h"
#include "obscuraVoxelLines.h"
#include <algorithm>
#include <array>
#include <vector>

namespace obscura_test
{
using Rho = itk::ObscuranceEnums::Rho;
using Density = itk::ObscuranceEnums::Density;

struct ObscuranceSettings
{
  unsigned int            directions = 42;
  double                  dmax = 4.0;
  Rho                     rho = Rho::SquareRoot;
  Density                 density = Density::Intensity;
  bool                    color = false;
  obscura::Classification classification;
  int                     threads = 0;
};

struct ObscuranceResult
{
  std::vector<float> o;
  std::vector<float> rgb;
};

/** The definition, marched: for every voxel and direction, step along the same line until the first denser voxel
 * or until d_max; O(d_max) per voxel and direction instead of the stack's O(1) amortised. */
inline ObscuranceResult
BruteForce(const obscura::VolumeType * volume, const ObscuranceSettings & s)
{
  const auto               g = obscura::VolumeGeometry::FromImage(volume);
  const std::array<int, 3> size{ g.size[0], g.size[1], g.size[2] };
  const std::size_t        n = std::size_t(size[0]) * size[1] * size[2];
  const float *            in = volume->GetBufferPointer();
  const auto               indexer =
    s.classification.Size() >= 2 ? s.classification.Indexer() : obscura::Classification::ScalarIndexer{ 0, 0, 0 };
  std::vector<float> density(in, in + n);
  if (s.density == Density::Opacity)
    for (std::size_t i = 0; i < n; ++i)
      density[i] = s.classification.opacity[indexer(in[i])];
  const uint32_t                 scale = itk::VolumetricObscuranceImageFilter<>::FixedPointScale(s.directions);
  std::vector<uint32_t>          sum(n, 0), csum(3 * n, 0);
  const double                   dmax = s.dmax * std::min({ g.spacing.x, g.spacing.y, g.spacing.z });
  const obscura::ViewpointSphere sphere{ int(s.directions) };
  for (int d = 0; d < sphere.Size(); ++d)
  {
    const obscura::VoxelLines lines(size, g.physicalToIndex * sphere.Direction(d));
    const auto table = itk::VolumetricObscuranceImageFilter<>::MakeDistanceTable(lines, g.spacing, dmax, s.rho, scale);
    for (std::size_t l = 0; l < lines.LineCount(); ++l)
    {
      const auto line = lines.GetLine(l);
      for (int i = line.begin; i < line.end; ++i)
      {
        const std::ptrdiff_t p = line.base + lines.StepOffset(i);
        int                  found = 0;
        for (int k = 1; i + k < line.end && table.within[k]; ++k)
          if (density[line.base + lines.StepOffset(i + k)] > density[p])
          {
            found = k;
            break;
          }
        sum[p] += found ? table.rhoQ[found] : scale;
        if (s.color)
        {
          const float * occluder =
            found ? &s.classification.rgb[3 * indexer(in[line.base + lines.StepOffset(i + found)])] : nullptr;
          for (int c = 0; c < 3; ++c)
            csum[3 * p + c] +=
              found ? itk::VolumetricObscuranceImageFilter<>::Quantize(double(occluder[c]) * table.rho[found], scale)
                    : itk::VolumetricObscuranceImageFilter<>::Quantize(1.0, scale);
        }
      }
    }
  }
  ObscuranceResult r;
  const double     total = double(scale) * s.directions;
  for (std::size_t i = 0; i < n; ++i)
    r.o.push_back(float(sum[i] / total));
  if (s.color)
    for (std::size_t i = 0; i < 3 * n; ++i)
      r.rgb.push_back(float(csum[i] / total));
  return r;
}

} // namespace obscura_test
#endif
