// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraSlabPartition.h"
#include "obscuraMagnitudeScale.h"
#include "obscuraEntropyRate.h"
#include "obscuraError.h"
#include "itkMultiThreaderBase.h"
#include <glm/geometric.hpp>
#include <algorithm>
#include <cmath>
#include <limits>

namespace obscura
{
namespace
{
/** The voxels ResampleAlongAxis counts (all, or the selected labels'): their index box and intensity range. */
struct CountedRegion
{
  int    lo[3], hi[3];
  double vmin, vmax;
};

CountedRegion
CountedRegionOf(const VolumeGeometry & g, const float * values, const unsigned short * label,
                const std::vector<bool> & selected)
{
  int         lo[3] = { g.size[0], g.size[1], g.size[2] }, hi[3] = { -1, -1, -1 };
  double      vmin = std::numeric_limits<double>::infinity(), vmax = -vmin;
  std::size_t i = 0;
  for (int z = 0; z < g.size[2]; ++z)
    for (int y = 0; y < g.size[1]; ++y)
      for (int x = 0; x < g.size[0]; ++x, ++i)
        if (!label || selected[label[i]])
        {
          const int c[3] = { x, y, z };
          for (int a = 0; a < 3; ++a)
          {
            lo[a] = std::min(lo[a], c[a]);
            hi[a] = std::max(hi[a], c[a]);
          }
          vmin = std::isfinite(values[i]) ? std::min(vmin, double(values[i])) : vmin;
          vmax = std::isfinite(values[i]) ? std::max(vmax, double(values[i])) : vmax;
        }
  if (!(vmin <= vmax)) // the bins span the finite values (a NaN sample is bin 0, +-inf the last or the first)
    vmin = vmax = 0.0;
  return { { lo[0], lo[1], lo[2] }, { hi[0], hi[1], hi[2] }, vmin, vmax };
}

/** The grid's cells across and along the axis, covering the region's box; returns the region's centre. */
glm::dvec3
SizeGrid(const VolumeGeometry & g, const CountedRegion & r, SlabGrid & grid)
{
  const int(&lo)[3] = r.lo;
  const int(&hi)[3] = r.hi;
  const glm::dvec3 regionCentre = g.IndexToPhysical(0.5 * glm::dvec3(lo[0] + hi[0], lo[1] + hi[1], lo[2] + hi[2]));
  double           extent[3] = { 0, 0, 0 };
  for (int c = 0; c < 8; ++c)
  {
    const glm::dvec3 corner(
      (c & 1 ? hi[0] + 0.5 : lo[0] - 0.5), (c & 2 ? hi[1] + 0.5 : lo[1] - 0.5), (c & 4 ? hi[2] + 0.5 : lo[2] - 0.5));
    const glm::dvec3 d = g.IndexToPhysical(corner) - regionCentre;
    extent[0] = std::max(extent[0], std::abs(glm::dot(d, grid.u)));
    extent[1] = std::max(extent[1], std::abs(glm::dot(d, grid.w)));
    extent[2] = std::max(extent[2], std::abs(glm::dot(d, grid.axis)));
  }
  // Cells of `spacing` centred on the region cover it; a region of n voxels along a volume axis gives n cells. When
  // the extent is not a whole number of cells the count is made odd, so the region's centre is a grid point and
  // even a one-voxel region is seen from an oblique axis.
  auto cells = [&](double e) {
    const double c = 2.0 * e / grid.spacing;
    const int    n = std::max(1, static_cast<int>(std::ceil(c - 1e-9)));
    return std::abs(c - std::round(c)) < 1e-9 || n % 2 == 1 ? n : n + 1;
  };
  grid.nu = cells(extent[0]);
  grid.nw = cells(extent[1]);
  grid.slices = cells(extent[2]);
  grid.firstOffset = glm::dot(regionCentre - g.centre, grid.axis) - 0.5 * (grid.slices - 1) * grid.spacing;
  grid.symbols.assign(std::size_t(grid.slices) * grid.PixelsPerSlice(), grid.Excluded());

  return regionCentre;
}

/** Each grid point's symbol: its trilinear intensity binned over the region's range, Excluded() outside the box
 * or the mask (nearest voxel's label). */
void
FillSymbols(const VolumeGeometry & g, const CountedRegion & r, const glm::dvec3 & regionCentre, const float * values,
            const unsigned short * label, const std::vector<bool> & selected, SlabGrid & grid)
{
  const double      vmin = r.vmin, vmax = r.vmax;
  const int         bins = grid.bins;
  const double      scale = vmax > vmin ? bins / (vmax - vmin) : 0.0;
  const std::size_t sy = std::size_t(g.size[0]), sz = sy * g.size[1];
  itk::MultiThreaderBase::New()->ParallelizeArray(
    0,
    grid.slices,
    [&](itk::SizeValueType k) {
      std::uint8_t *   out = grid.symbols.data() + k * grid.PixelsPerSlice();
      const glm::dvec3 sliceCentre = regionCentre + (double(k) - 0.5 * (grid.slices - 1)) * grid.spacing * grid.axis;
      const glm::dvec3 du = g.physicalToIndex * (grid.spacing * grid.u); // one pixel along a row, in index space
      for (int j = 0; j < grid.nw; ++j, out += grid.nu)
      {
        const glm::dvec3 rowStart =
          sliceCentre - 0.5 * (grid.nu - 1) * grid.spacing * grid.u + (j - 0.5 * (grid.nw - 1)) * grid.spacing * grid.w;
        const glm::dvec3 o = g.PhysicalToIndex(rowStart);
        // The row's pixels inside the sampled box, clipped once instead of tested one by one.
        double t0, t1;
        if (!g.ClipRay(o, du, t0, t1))
          continue;
        const int i0 = std::max(0, static_cast<int>(std::ceil(t0))),
                  i1 = std::min(grid.nu - 1, static_cast<int>(std::floor(t1)));
        for (int i = i0; i <= i1; ++i)
        {
          const glm::dvec3 ci = o + double(i) * du;
          if (label)
          {
            std::size_t n[3];
            for (int a = 0; a < 3; ++a)
              n[a] = std::size_t(kernels::NearestIndex(ci[a], g.size[a]));
            if (!selected[label[n[0] + n[1] * sy + n[2] * sz]])
              continue;
          }
          const double t = (double(SampleTrilinear(values, g.size, ci)) - vmin) * scale;
          out[i] = static_cast<std::uint8_t>(kernels::BinIndex(t, bins));
        }
      }
    },
    nullptr);
}
} // namespace

SlabGrid
ResampleAlongAxis(const VolumeType * volume, const glm::dvec3 & axis, int bins, double spacing,
                  const LabelMapType * labels, const std::vector<unsigned short> & selection)
{
  if (bins < 2 || bins > 255)
    throw Error("slab partition", "bins must lie in [2, 255], not " + std::to_string(bins));
  if (!(glm::length(axis) > 0.0))
    throw Error("slab partition", "the axis is the zero vector");
  if (!(spacing >= 0.0))
    throw Error("slab partition", "the spacing must be non-negative");
  const VolumeGeometry g = VolumeGeometry::FromImage(volume);
  std::vector<bool>    selected(65536, selection.empty());
  selected[0] = false;
  for (unsigned short s : selection)
    selected[s] = true;
  // Beyond 2^125 or below 2^-64 the volume is sampled scaled by a power of two (as in EntropyRateEstimator).
  std::vector<float> scaled;
  const double       scale = MagnitudeScale(volume->GetBufferPointer(), g.VoxelCount(), 125);
  const float *      values =
    scale != 1.0 ? ScaledCopy(volume->GetBufferPointer(), g.VoxelCount(), scale, scaled) : volume->GetBufferPointer();
  const unsigned short * label = labels ? labels->GetBufferPointer() : nullptr;

  const CountedRegion region = CountedRegionOf(g, values, label, selected);
  if (region.hi[0] < 0)
    throw Error("slab partition", "the mask selects no voxel");

  SlabGrid        grid;
  const ViewFrame frame(axis);
  grid.axis = frame.view;
  grid.u = frame.u;
  grid.w = frame.w;
  grid.volumeCentre = g.centre;
  grid.spacing = spacing > 0.0 ? spacing : g.MinSpacing();
  grid.bins = bins;
  grid.intensityMin = region.vmin / scale;
  grid.intensityMax = region.vmax / scale;
  const glm::dvec3 regionCentre = SizeGrid(g, region, grid);
  FillSymbols(g, region, regionCentre, values, label, selected, grid);
  if (std::all_of(grid.symbols.begin(), grid.symbols.end(), [&](std::uint8_t s) { return s == grid.Excluded(); }))
    throw Error("slab partition", "the mask covers no point of the resampled grid");
  return grid;
}

std::vector<std::uint64_t>
SliceHistograms(const SlabGrid & grid)
{
  std::vector<std::uint64_t> h(std::size_t(grid.slices) * grid.bins, 0);
  for (int k = 0; k < grid.slices; ++k)
  {
    const std::uint8_t * s = grid.Slice(k);
    std::uint64_t *      hk = h.data() + std::size_t(k) * grid.bins;
    for (std::size_t p = 0; p < grid.PixelsPerSlice(); ++p)
      if (s[p] != grid.Excluded())
        ++hk[s[p]];
  }
  return h;
}

namespace
{
std::uint64_t
Total(const std::uint64_t * h, int bins)
{
  std::uint64_t t = 0;
  for (int b = 0; b < bins; ++b)
    t += h[b];
  return t;
}
} // namespace

double
JensenShannonOfCounts(const std::uint64_t * h1, const std::uint64_t * h2, int bins)
{
  const std::uint64_t v1 = Total(h1, bins), v2 = Total(h2, bins);
  if (!v1 || !v2)
    return 0.0;
  std::vector<std::uint64_t> mix(bins);
  for (int b = 0; b < bins; ++b)
    mix[b] = h1[b] + h2[b];
  const double pi1 = double(v1) / double(v1 + v2), pi2 = double(v2) / double(v1 + v2);
  const double js =
    EntropyOfCounts(mix.data(), bins) - pi1 * EntropyOfCounts(h1, bins) - pi2 * EntropyOfCounts(h2, bins);
  return std::max(0.0, js); // JS >= 0; rounding may leave -1e-16
}

double
InformationGain(const std::uint64_t * h1, const std::uint64_t * h2, int bins, std::uint64_t total)
{
  if (!total)
    return 0.0;
  const std::uint64_t v = Total(h1, bins) + Total(h2, bins);
  return double(v) / double(total) * JensenShannonOfCounts(h1, h2, bins);
}

template <class T>
double
NormalizedMutualInformation(const T * joint, int bins)
{
  // Cells (x, y) and (y, x) are summed as a pair and the marginals' entropies are added, so NMI(J) and NMI(J^T)
  // are bit-identical: reversing the slice order never changes a merge.
  double              total = 0.0;
  std::vector<double> rows(bins, 0.0), cols(bins, 0.0);
  for (int x = 0; x < bins; ++x)
    for (int y = 0; y < bins; ++y)
    {
      const double c = double(joint[std::size_t(x) * bins + y]);
      rows[x] += c;
      cols[y] += c;
      total += c;
    }
  if (!(total > 0.0))
    return 0.0;
  auto   clog = [](double c) { return c > 0.0 ? c * std::log2(c) : 0.0; };
  double cells = 0.0;
  for (int x = 0; x < bins; ++x)
    for (int y = x; y < bins; ++y)
      cells += x == y ? clog(double(joint[std::size_t(x) * bins + x]))
                      : clog(double(joint[std::size_t(x) * bins + y])) + clog(double(joint[std::size_t(y) * bins + x]));
  double sr = 0.0, sc = 0.0;
  for (int b = 0; b < bins; ++b)
  {
    sr += clog(rows[b]);
    sc += clog(cols[b]);
  }
  const double logT = std::log2(total);
  const double hxy = logT - cells / total;
  const double hx = logT - sr / total, hy = logT - sc / total;
  if (!(hxy > 1e-12))
    return 1.0;
  return std::min(1.0, std::max(0.0, ((hx + hy) - hxy) / hxy));
}
template double
NormalizedMutualInformation<std::uint32_t>(const std::uint32_t *, int);
template double
NormalizedMutualInformation<std::uint64_t>(const std::uint64_t *, int);

std::vector<bool>
CrossingBoundaries(const SlabGrid & grid)
{
  std::vector<bool> counted(grid.slices);
  for (int k = 0; k < grid.slices; ++k)
  {
    const std::uint8_t * s = grid.Slice(k);
    counted[k] = std::any_of(s, s + grid.PixelsPerSlice(), [&](std::uint8_t v) { return v != grid.Excluded(); });
  }
  std::vector<bool> crossing(std::size_t(grid.slices) + 1, false);
  for (int k = 1; k < grid.slices; ++k)
    crossing[k] = counted[k - 1] && counted[k];
  return crossing;
}

SlabPartition
TopDownPartition(const std::vector<std::uint64_t> & histograms, int bins, int slabs, double minGain,
                 const std::vector<bool> & cuttable)
{
  if (bins < 1 || histograms.size() % std::size_t(bins) != 0 || histograms.empty())
    throw Error("top-down partition", "slice histograms do not match the bin count");
  if (slabs < 1)
    throw Error("top-down partition", "the slab count must be at least 1, not " + std::to_string(slabs));
  const int n = static_cast<int>(histograms.size() / bins);
  if (!cuttable.empty() && cuttable.size() != std::size_t(n) + 1)
    throw Error("top-down partition",
                "the allowed cuts cover " + std::to_string(cuttable.size()) + " boundaries, not " +
                  std::to_string(n + 1));
  std::vector<std::uint64_t> prefix(std::size_t(n + 1) * bins, 0);
  for (int k = 0; k < n; ++k)
    for (int b = 0; b < bins; ++b)
      prefix[std::size_t(k + 1) * bins + b] = prefix[std::size_t(k) * bins + b] + histograms[std::size_t(k) * bins + b];
  SlabPartition result;
  result.counted = Total(&prefix[std::size_t(n) * bins], bins);
  std::vector<std::uint64_t> h1(bins), h2(bins);
  struct Cut
  {
    int    at = -1;
    double gain = 0.0;
  };
  auto bestCut = [&](int s, int e) {
    Cut best;
    for (int c = s + 1; c < e; ++c)
    {
      if (!cuttable.empty() && !cuttable[c])
        continue;
      for (int b = 0; b < bins; ++b)
      {
        h1[b] = prefix[std::size_t(c) * bins + b] - prefix[std::size_t(s) * bins + b];
        h2[b] = prefix[std::size_t(e) * bins + b] - prefix[std::size_t(c) * bins + b];
      }
      const double gain = InformationGain(h1.data(), h2.data(), bins, result.counted);
      if (gain > best.gain)
        best = { c, gain };
    }
    return best;
  };
  std::vector<int>                    starts{ 0 };
  std::vector<Cut>                    cuts{ bestCut(0, n) };
  std::vector<std::pair<int, double>> made; // (slice, gain) in the order cuts were made
  while (static_cast<int>(starts.size()) < slabs)
  {
    std::size_t pick = 0;
    for (std::size_t i = 1; i < cuts.size(); ++i)
      if (cuts[i].gain > cuts[pick].gain)
        pick = i;
    if (cuts[pick].at < 0 || !(cuts[pick].gain > minGain))
      break;
    const int s = starts[pick], c = cuts[pick].at;
    const int e = pick + 1 < starts.size() ? starts[pick + 1] : n;
    made.emplace_back(c, cuts[pick].gain);
    starts.insert(starts.begin() + pick + 1, c);
    cuts[pick] = bestCut(s, c);
    cuts.insert(cuts.begin() + pick + 1, bestCut(c, e));
  }
  result.starts = starts;
  for (std::size_t i = 1; i < starts.size(); ++i)
    for (std::size_t m = 0; m < made.size(); ++m)
      if (made[m].first == starts[i])
      {
        result.score.push_back(made[m].second);
        result.order.push_back(static_cast<int>(m));
      }
  return result;
}

namespace
{
/** Slice-pair joint histograms summed over the pairs of two unit ranges. */
class PairCounter
{
public:
  PairCounter(const SlabGrid & grid, const std::vector<int> & units)
    : m_N(grid.bins)
    , m_Stride(grid.bins + 1)
  {
    // Pixels counted in no slice never pair: drop them.
    const std::size_t          pixels = grid.PixelsPerSlice();
    std::vector<std::uint32_t> kept;
    for (std::size_t p = 0; p < pixels; ++p)
      for (int u : units)
        if (grid.Slice(u)[p] != grid.Excluded())
        {
          kept.push_back(static_cast<std::uint32_t>(p));
          break;
        }
    m_P = kept.size();
    m_Symbols.resize(units.size() * m_P);
    for (std::size_t a = 0; a < units.size(); ++a)
      for (std::size_t q = 0; q < m_P; ++q)
        m_Symbols[a * m_P + q] = grid.Slice(units[a])[kept[q]];
  }
  std::size_t
  Cells() const
  {
    return std::size_t(m_N) * m_N;
  }

  /** out (N x N, rows from units [a0, a1), columns from [b0, b1)) = the sum of the slice-pair histograms. Rows run
   * in parallel into their own buffers, summed in row order: integers, so the same for any thread count. */
  void
  Sum(int a0, int a1, int b0, int b1, std::uint64_t * out, std::vector<std::uint64_t> & rows,
      bool parallel = true) const
  {
    if (a1 - a0 < b1 - b0) // hand out the longer range: count J^T and transpose
    {
      Sum(b0, b1, a0, a1, out, rows, parallel);
      for (int x = 0; x < m_N; ++x)
        for (int y = x + 1; y < m_N; ++y)
          std::swap(out[std::size_t(x) * m_N + y], out[std::size_t(y) * m_N + x]);
      return;
    }
    const int na = a1 - a0;
    rows.assign(std::size_t(na) * Cells(), 0);
    auto row = [&](itk::SizeValueType r) {
      std::vector<std::uint32_t> h(4 * std::size_t(m_Stride) * m_Stride);
      std::vector<std::uint16_t> code(m_P);
      const std::uint8_t *       sa = &m_Symbols[std::size_t(a0 + r) * m_P];
      for (std::size_t q = 0; q < m_P; ++q)
        code[q] = static_cast<std::uint16_t>(sa[q] * m_Stride);
      std::uint64_t *   acc = &rows[r * Cells()];
      const std::size_t plane = std::size_t(m_Stride) * m_Stride;
      for (int b = b0; b < b1; ++b)
      {
        std::fill(h.begin(), h.end(), 0u);
        const std::uint8_t * sb = &m_Symbols[std::size_t(b) * m_P];
        std::uint32_t *      h0 = h.data(), *h1 = h0 + plane, *h2 = h1 + plane, *h3 = h2 + plane;
        std::size_t          q = 0;
        // Four histograms: runs of equal pairs (background) would otherwise serialise on one counter.
        for (; q + 4 <= m_P; q += 4)
        {
          ++h0[code[q] + sb[q]];
          ++h1[code[q + 1] + sb[q + 1]];
          ++h2[code[q + 2] + sb[q + 2]];
          ++h3[code[q + 3] + sb[q + 3]];
        }
        for (; q < m_P; ++q)
          ++h0[code[q] + sb[q]];
        // The excluded symbol N has its own row and column, dropped here.
        for (int x = 0; x < m_N; ++x)
          for (int y = 0; y < m_N; ++y)
          {
            const std::size_t c = std::size_t(x) * m_Stride + y;
            acc[std::size_t(x) * m_N + y] += std::uint64_t(h0[c]) + h1[c] + h2[c] + h3[c];
          }
      }
    };
    if (!parallel || na == 1 || std::size_t(na) * (b1 - b0) * m_P < (std::size_t(1) << 20)) // little work
      for (int r = 0; r < na; ++r)
        row(r);
    else
      itk::MultiThreaderBase::New()->ParallelizeArray(0, na, row, nullptr);
    std::fill(out, out + Cells(), 0);
    for (int r = 0; r < na; ++r)
      for (std::size_t c = 0; c < Cells(); ++c)
        out[c] += rows[std::size_t(r) * Cells() + c];
  }

private:
  int                       m_N, m_Stride;
  std::size_t               m_P = 0;
  std::vector<std::uint8_t> m_Symbols; ///< units x kept pixels
};
/** Units are the slices with counted pixels; an empty slice joins the unit before it (the first unit starts at 0).
 * Returns the counted pixels. */
std::uint64_t
CountedUnits(const SlabGrid & grid, std::vector<int> & units, std::vector<int> & unitStart)
{
  std::uint64_t counted = 0;
  for (int k = 0; k < grid.slices; ++k)
  {
    const std::uint8_t * s = grid.Slice(k);
    const std::uint64_t  c = grid.PixelsPerSlice() - std::count(s, s + grid.PixelsPerSlice(), grid.Excluded());
    if (!c)
      continue;
    counted += c;
    unitStart.push_back(units.empty() ? 0 : k);
    units.push_back(k);
  }
  return counted;
}

/** The slabs of the bottom-up grouping as a linked list of units, with the joint histogram and NMI of each slab and
 * the slab after it. Only the joint histograms of adjacent slabs are kept. Merging A and B (P before, C after) needs
 * J(P, A u B) = J(P, A) + J(P, B) and J(A u B, C) = J(A, C) + J(B, C); the slice pairs of J(P, B) and J(A, C) have
 * just become neighbours and are counted now. Slabs only grow, so a slice pair becomes neighbours once: no pair is
 * counted twice, and memory stays O(slabs N^2) instead of O(slices^2 N^2). */
struct SlabChain
{
  std::vector<std::vector<std::uint64_t>> joint; ///< joint[a]: J(slab a, the slab after it)
  std::vector<int>                        next, prev, last;
  std::vector<double>                     nmi;

  /** Every unit its own slab; adjacent slices: one pair each, the pairs in parallel. */
  SlabChain(const PairCounter & counter, int m, int bins)
    : joint(m)
    , next(m)
    , prev(m)
    , last(m)
    , nmi(m, 0.0)
  {
    const std::size_t cells = counter.Cells();
    for (int a = 0; a < m; ++a)
    {
      next[a] = a + 1 < m ? a + 1 : -1;
      prev[a] = a - 1;
      last[a] = a + 1;
    }
    itk::MultiThreaderBase::New()->ParallelizeArray(
      0,
      std::max(0, m - 1),
      [&](itk::SizeValueType a) {
        std::vector<std::uint64_t> r;
        joint[a].resize(cells);
        counter.Sum(int(a), int(a) + 1, int(a) + 1, int(a) + 2, joint[a].data(), r, false);
        nmi[a] = NormalizedMutualInformation(joint[a].data(), bins);
      },
      nullptr);
  }

  /** Merges slab \a pick with the slab after it. */
  void
  MergeWithNext(const PairCounter & counter, int pick, int bins, std::vector<std::uint64_t> & scratch,
                std::vector<std::uint64_t> & rows)
  {
    const std::size_t cells = counter.Cells();
    const int         b = next[pick], c = next[b], p = prev[pick];
    if (p >= 0) // J(P, A u B) = J(P, A) + J(P, B)
    {
      counter.Sum(p, last[p], b, last[b], scratch.data(), rows);
      for (std::size_t k = 0; k < cells; ++k)
        joint[p][k] += scratch[k];
      nmi[p] = NormalizedMutualInformation(joint[p].data(), bins);
    }
    if (c >= 0) // J(A u B, C) = J(A, C) + J(B, C)
    {
      counter.Sum(pick, last[pick], c, last[c], scratch.data(), rows);
      for (std::size_t k = 0; k < cells; ++k)
        joint[b][k] += scratch[k];
      joint[pick].swap(joint[b]);
      nmi[pick] = NormalizedMutualInformation(joint[pick].data(), bins);
      prev[c] = pick;
    }
    else
      nmi[pick] = 0.0;
    std::vector<std::uint64_t>().swap(joint[b]);
    next[pick] = c;
    last[pick] = last[b];
  }
};
} // namespace

SlabPartition
BottomUpGrouping(const SlabGrid & grid, int slabs, double threshold, bool crossingOnly)
{
  if (slabs < 1)
    throw Error("bottom-up grouping", "the slab count must be at least 1, not " + std::to_string(slabs));
  if (grid.bins < 2 || grid.bins > 255 || grid.slices < 1)
    throw Error("bottom-up grouping", "the slab grid is empty");
  std::vector<int>    units, unitStart;
  const std::uint64_t counted = CountedUnits(grid, units, unitStart);
  if (units.empty())
    throw Error("bottom-up grouping", "no slice has a counted voxel");
  // The slabs merged pairwise (SlabChain), the gaps first, then the most similar neighbours.
  const PairCounter           counter(grid, units);
  const int                   m = static_cast<int>(units.size());
  const std::size_t           cells = counter.Cells();
  std::vector<std::uint64_t>  rows, scratch(cells);
  SlabChain                   chain(counter, m, grid.bins);
  const std::vector<int> &    next = chain.next;
  const std::vector<double> & nmi = chain.nmi;
  std::size_t                 peakBytes = 0;
  int                         alive = m;
  // A boundary lies at the start of a slab's first unit; it is in a gap when the slice before that unit is empty.
  auto gapBefore = [&](int a) { return crossingOnly && a > 0 && units[a] - units[a - 1] > 1; };
  int  gaps = 0;
  for (int a = 1; a < m; ++a)
    gaps += gapBefore(a) ? 1 : 0;
  while (alive > slabs || gaps > 0)
  {
    int pick = -1;
    for (int a = 0; a >= 0 && pick < 0; a = next[a])
      if (next[a] >= 0 && gapBefore(next[a]))
        pick = a;
    if (pick >= 0)
      --gaps;
    else
    {
      for (int a = 0; a >= 0; a = next[a])
        if (next[a] >= 0 && (pick < 0 || nmi[a] > nmi[pick]))
          pick = a;
      if (pick < 0 || !(nmi[pick] > threshold))
        break;
    }
    chain.MergeWithNext(counter, pick, grid.bins, scratch, rows);
    --alive;
    peakBytes = std::max(peakBytes, rows.capacity() * sizeof(std::uint64_t));
  }
  SlabPartition r;
  for (int a = 0; a >= 0; a = next[a])
  {
    r.starts.push_back(unitStart[a]);
    if (next[a] >= 0)
    {
      r.score.push_back(nmi[a]);
      r.order.push_back(0);
    }
  }
  r.histogramBytes = std::size_t(m) * cells * sizeof(std::uint64_t) + peakBytes;
  r.counted = counted;
  return r;
}
} // namespace obscura
