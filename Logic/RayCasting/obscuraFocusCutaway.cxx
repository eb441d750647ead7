// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraFocusCutaway.h"
#include "obscuraError.h"
#include <cmath>
#include <limits>
#include <string>

namespace obscura
{
FocusCutaway
FocusCutaway::Build(const std::vector<double> & entryDepth, int width, int height, double contextOpacity,
                    double marginPixels)
{
  if (width <= 0 || height <= 0 || entryDepth.size() != std::size_t(width) * std::size_t(height))
    throw Error("cutaway",
                std::to_string(entryDepth.size()) + " entry depths for a " + std::to_string(width) + " x " +
                  std::to_string(height) + " image");
  if (!(contextOpacity >= 0.0 && contextOpacity <= 1.0))
    throw Error("cutaway", "contextOpacity " + std::to_string(contextOpacity) + " is outside [0, 1]");
  if (!(marginPixels >= 0.0 && std::isfinite(marginPixels)))
    throw Error("cutaway", "the margin must be a finite number of pixels >= 0, not " + std::to_string(marginPixels));
  const double inf = std::numeric_limits<double>::infinity();
  const auto   at = [width](int row, int col) { return std::size_t(row) * width + col; };
  auto         inside = [&](int row, int col) { return entryDepth[at(row, col)] < inf; };

  // Pass 1, per column: the nearest silhouette row (the upper one on a tie), -1 when the column has none.
  std::vector<int> nearestRow(entryDepth.size(), -1);
  for (int col = 0; col < width; ++col)
  {
    int last = -1;
    for (int row = 0; row < height; ++row)
    {
      if (inside(row, col))
        last = row;
      nearestRow[at(row, col)] = last;
    }
    last = -1;
    for (int row = height - 1; row >= 0; --row)
    {
      if (inside(row, col))
        last = row;
      int & best = nearestRow[at(row, col)];
      if (last >= 0 && (best < 0 || last - row < row - best))
        best = last;
    }
  }

  // Pass 2, per row: the lower envelope of the parabolas (x - v)^2 + g(v), g the column pass' squared distance.
  FocusCutaway c;
  c.width = width;
  c.height = height;
  c.limit.assign(entryDepth.size(), 1.0);
  c.depth.assign(entryDepth.size(), inf);
  c.distance.assign(entryDepth.size(), inf);
  std::vector<double> g(width), z(width + 1);
  std::vector<int>    v(width);
  for (int row = 0; row < height; ++row)
  {
    int k = -1;
    for (int q = 0; q < width; ++q)
    {
      const int r = nearestRow[at(row, q)];
      if (r < 0)
        continue;
      g[q] = double(r - row) * double(r - row);
      double s = -inf;
      while (k >= 0)
      {
        const int p = v[k];
        s = ((g[q] + double(q) * q) - (g[p] + double(p) * p)) / (2.0 * (q - p));
        if (s > z[k])
          break;
        --k; // parabola p is nowhere lowest any more
      }
      ++k;
      v[k] = q;
      z[k] = k == 0 ? -inf : s;
      z[k + 1] = inf;
    }
    if (k < 0)
      continue; // no silhouette pixel in any column: no cut on this row
    for (int q = 0, j = 0; q < width; ++q)
    {
      while (z[j + 1] < q)
        ++j;
      const int         p = v[j];
      const std::size_t i = at(row, q);
      c.distance[i] = std::sqrt(double(q - p) * (q - p) + g[p]);
      c.depth[i] = entryDepth[at(nearestRow[at(row, p)], p)];
    }
  }

  // The funnel: contextOpacity on the silhouette, rising smoothly to exactly 1 at the margin.
  for (std::size_t i = 0; i < c.limit.size(); ++i)
  {
    const double r = c.distance[i];
    if (r > 0.0 && r >= marginPixels)
      continue; // beyond the margin (or no silhouette at all): the context is untouched
    const double x = marginPixels > 0.0 ? r / marginPixels : 0.0;
    c.limit[i] = contextOpacity + (1.0 - contextOpacity) * x * x * (3.0 - 2.0 * x);
  }
  return c;
}
} // namespace obscura
