// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraEmptySpaceMap.h"
#include "obscuraFilterThreading.h"
#include <cmath>
#include <cstdint>
#include <limits>

namespace obscura
{
void
EmptySpaceMap::Build(const VolumeType * volume, const itk::ProcessObject * filter)
{
  const auto size = volume->GetLargestPossibleRegion().GetSize();
  for (int a = 0; a < 3; ++a)
  {
    m_Size[a] = int(size[a]);
    m_Blocks[a] = (m_Size[a] + kBlock - 1) / kBlock;
  }
  const int *       n = m_Size;
  const std::size_t count = std::size_t(m_Blocks[0]) * m_Blocks[1] * m_Blocks[2];
  m_Min.assign(count, std::numeric_limits<float>::infinity());
  m_Max.assign(count, -std::numeric_limits<float>::infinity());
  const float * v = volume->GetBufferPointer();
  m_Values = v;
  // One slab of blocks per work item: slabs write disjoint entries, so any thread count gives the same map.
  FilterThreader(filter)->ParallelizeArray(
    0,
    m_Blocks[2],
    [&](itk::SizeValueType bz) {
      for (int by = 0; by < m_Blocks[1]; ++by)
        for (int bx = 0; bx < m_Blocks[0]; ++bx)
        {
          float     lo = std::numeric_limits<float>::infinity(), hi = -lo;
          const int z0 = std::max(0, int(bz) * kBlock - 1), z1 = std::min(n[2], int(bz + 1) * kBlock + 1);
          const int y0 = std::max(0, by * kBlock - 1), y1 = std::min(n[1], (by + 1) * kBlock + 1);
          const int x0 = std::max(0, bx * kBlock - 1), x1 = std::min(n[0], (bx + 1) * kBlock + 1);
          for (int z = z0; z < z1; ++z)
            for (int y = y0; y < y1; ++y)
            {
              const float * row = v + (std::size_t(z) * n[1] + y) * n[0];
              for (int x = x0; x < x1; ++x)
              {
                lo = std::min(lo, row[x]);
                hi = std::max(hi, row[x]);
              }
            }
          const std::size_t b = (std::size_t(bz) * m_Blocks[1] + by) * m_Blocks[0] + bx;
          m_Min[b] = lo;
          m_Max[b] = hi;
        }
    },
    nullptr);
}

EmptySpaceMap::BlockDistances
EmptySpaceMap::Classify(const Classification & cls, const std::vector<double> & alphaTable) const
{
  // firstOpaqueFrom[i]: the first table entry at or after i with any opacity.
  const int        n = int(alphaTable.size());
  std::vector<int> firstOpaqueFrom(n + 1, n);
  for (int i = n - 1; i >= 0; --i)
    firstOpaqueFrom[i] = alphaTable[i] > 0.0 ? i : firstOpaqueFrom[i + 1];
  const int      bx = m_Blocks[0], by = m_Blocks[1], bz = m_Blocks[2];
  BlockDistances dist(m_Min.size());
  for (std::size_t b = 0; b < dist.size(); ++b)
    dist[b] = firstOpaqueFrom[cls.ScalarIndex(m_Min[b])] <= int(cls.ScalarIndex(m_Max[b])) ? 0 : 255;
  // Chessboard distance transform: a forward pass over the 13 neighbours already visited, a backward pass over
  // the other 13. Exact for the chessboard metric.
  auto pass = [&](int sign) {
    const int z0 = sign > 0 ? 0 : bz - 1, y0 = sign > 0 ? 0 : by - 1, x0 = sign > 0 ? 0 : bx - 1;
    for (int z = z0; z >= 0 && z < bz; z += sign)
      for (int y = y0; y >= 0 && y < by; y += sign)
        for (int x = x0; x >= 0 && x < bx; x += sign)
        {
          unsigned char & d = dist[(std::size_t(z) * by + y) * bx + x];
          if (d == 0)
            continue;
          int best = d;
          for (int dz = -1; dz <= 0; ++dz)
            for (int dy = -1; dy <= 1; ++dy)
              for (int dx = -1; dx <= 1; ++dx)
              {
                // The half of the neighbourhood that precedes (x, y, z) in this pass's order.
                if (dz == 0 && (dy > 0 || (dy == 0 && dx >= 0)))
                  continue;
                const int nx = x + sign * dx, ny = y + sign * dy, nz = z + sign * dz;
                if (nx < 0 || ny < 0 || nz < 0 || nx >= bx || ny >= by || nz >= bz)
                  continue;
                best = std::min(best, dist[(std::size_t(nz) * by + ny) * bx + nx] + 1);
              }
          d = static_cast<unsigned char>(std::min(best, 255));
        }
  };
  pass(+1);
  pass(-1);
  return dist;
}
EmptySpaceMap::CellMask
EmptySpaceMap::VisibleCells(const Classification::ScalarIndexer & index, const std::vector<double> & alphaTable) const
{
  // opaqueUpTo[i]: how many entries up to and including i have opacity, so a range holds one when the counts differ.
  const std::size_t        n = alphaTable.size();
  std::vector<std::size_t> opaqueUpTo(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i)
    opaqueUpTo[i + 1] = opaqueUpTo[i] + (alphaTable[i] > 0.0);
  const int         nx = m_Size[0], ny = m_Size[1], nz = m_Size[2];
  const std::size_t sliceSize = std::size_t(nx) * ny;
  CellMask          cells(sliceSize * nz);
  // One slice of cells per work item: disjoint writes, the same mask for any thread count.
  FilterThreader(nullptr)->ParallelizeArray(
    0,
    nz,
    [&](itk::SizeValueType z) {
      const std::size_t         z1 = std::min<std::size_t>(z + 1, nz - 1);
      std::vector<float>        lo(nx), hi(nx);
      std::vector<std::uint8_t> odd(nx); // a corner that is not finite: its samples may be NaN, index 0

      for (int y = 0; y < ny; ++y)
      {
        const int     y1 = std::min(y + 1, ny - 1);
        const float * rows[4] = { m_Values + (z * ny + y) * nx,
                                  m_Values + (z * ny + y1) * nx,
                                  m_Values + (z1 * ny + y) * nx,
                                  m_Values + (z1 * ny + y1) * nx };
        // The four rows' extremes per x, then each cell's over x and x + 1.
        for (int x = 0; x < nx; ++x)
        {
          lo[x] = std::min(std::min(rows[0][x], rows[1][x]), std::min(rows[2][x], rows[3][x]));
          hi[x] = std::max(std::max(rows[0][x], rows[1][x]), std::max(rows[2][x], rows[3][x]));
          odd[x] = !std::isfinite(rows[0][x] + rows[1][x] + rows[2][x] + rows[3][x]);
        }
        std::uint8_t * out = cells.data() + z * sliceSize + std::size_t(y) * nx;
        for (int x = 0; x < nx; ++x)
        {
          const int         x1 = std::min(x + 1, nx - 1);
          const std::size_t first = index(std::min(lo[x], lo[x1])), last = index(std::max(hi[x], hi[x1]));
          const std::size_t from = first > 0 ? first - 1 : 0, to = std::min(last + 1, n - 1);
          out[x] = odd[x] || odd[x1] || opaqueUpTo[to + 1] != opaqueUpTo[from];
        }
      }
    },
    nullptr);
  return cells;
}
} // namespace obscura
