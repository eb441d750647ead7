// SPDX-License-Identifier: BSD-3-Clause
// The statistics of every voxel's box by their definition, the reference of the separable filters' and the volumetric
// ambient occlusion's extreme-numerics tests.
#pragma once
#include "obscuraImageTypes.h"
#include <algorithm>
#include <vector>

namespace obscura_test
{
struct Box
{
  double minimum, maximum, mean, variance;
};
/** The statistics of the box of radius r around every voxel, truncated to the volume, by their definition (two
 * passes in double: the variance is E[(v - mean)^2]). */
inline std::vector<Box>
BruteForceBoxes(const obscura::VolumeType * v, int r)
{
  const auto          s = v->GetLargestPossibleRegion().GetSize();
  const long          n[3] = { long(s[0]), long(s[1]), long(s[2]) };
  const float *       in = v->GetBufferPointer();
  std::vector<Box>    out;
  std::vector<double> box;
  for (long z = 0; z < n[2]; ++z)
    for (long y = 0; y < n[1]; ++y)
      for (long x = 0; x < n[0]; ++x)
      {
        box.clear();
        for (long c = std::max(0L, z - r); c <= std::min(n[2] - 1, z + r); ++c)
          for (long b = std::max(0L, y - r); b <= std::min(n[1] - 1, y + r); ++b)
            for (long a = std::max(0L, x - r); a <= std::min(n[0] - 1, x + r); ++a)
              box.push_back(in[(c * n[1] + b) * n[0] + a]);
        double sum = 0, squares = 0;
        for (double q : box)
          sum += q;
        const double mean = sum / box.size();
        for (double q : box)
          squares += (q - mean) * (q - mean);
        out.push_back({ *std::min_element(box.begin(), box.end()),
                        *std::max_element(box.begin(), box.end()),
                        mean,
                        squares / box.size() });
      }
  return out;
}
} // namespace obscura_test
