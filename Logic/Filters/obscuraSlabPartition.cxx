#include "obscuraSlabPartition.h"
#include "obscuraEntropyRate.h"
#include "obscuraError.h"
#include "itkMultiThreaderBase.h"
#include <glm/geometric.hpp>
#include <algorithm>
#include <cmath>
#include <limits>

namespace obscura
{
SlabGrid ResampleAlongAxis(const VolumeType * volume, const glm::dvec3 & axis, int bins, double spacing,
                           const LabelMapType * labels, const std::vector<unsigned short> & selection)
{
  if (bins < 2 || bins > 255)
    throw Error("slab partition", "bins must lie in [2, 255], not " + std::to_string(bins));
  if (!(glm::length(axis) > 0.0))
    throw Error("slab partition", "the axis is the zero vector");
  if (!(spacing >= 0.0))
    throw Error("slab partition", "the spacing must be non-negative");
  const VolumeGeometry g = VolumeGeometry::FromImage(volume);
  std::vector<bool> selected(65536, selection.empty());
  selected[0] = false;
  for (unsigned short s : selection)
    selected[s] = true;
  const float * values = volume->GetBufferPointer();
  const unsigned short * label = labels ? labels->GetBufferPointer() : nullptr;

  // The counted region: its index box and intensity range.
  int lo[3] = { g.size[0], g.size[1], g.size[2] }, hi[3] = { -1, -1, -1 };
  double vmin = std::numeric_limits<double>::infinity(), vmax = -vmin;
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
          vmin = std::min(vmin, double(values[i]));
          vmax = std::max(vmax, double(values[i]));
        }
  if (hi[0] < 0)
    throw Error("slab partition", "the mask selects no voxel");

  SlabGrid grid;
  const ViewFrame frame(axis);
  grid.axis = frame.view;
  grid.u = frame.u;
  grid.w = frame.w;
  grid.volumeCentre = g.centre;
  grid.spacing = spacing > 0.0 ? spacing : g.MinSpacing();
  grid.bins = bins;
  grid.intensityMin = vmin;
  grid.intensityMax = vmax;
  const glm::dvec3 regionCentre = g.IndexToPhysical(0.5 * glm::dvec3(lo[0] + hi[0], lo[1] + hi[1], lo[2] + hi[2]));
  double extent[3] = { 0, 0, 0 };
  for (int c = 0; c < 8; ++c)
  {
    const glm::dvec3 corner((c & 1 ? hi[0] + 0.5 : lo[0] - 0.5), (c & 2 ? hi[1] + 0.5 : lo[1] - 0.5),
                            (c & 4 ? hi[2] + 0.5 : lo[2] - 0.5));
    const glm::dvec3 d = g.IndexToPhysical(corner) - regionCentre;
    extent[0] = std::max(extent[0], std::abs(glm::dot(d, grid.u)));
    extent[1] = std::max(extent[1], std::abs(glm::dot(d, grid.w)));
    extent[2] = std::max(extent[2], std::abs(glm::dot(d, grid.axis)));
  }
  // Cells of `spacing` centred on the region cover it; a region of n voxels along a volume axis gives n cells.
  auto cells = [&](double e) { return std::max(1, static_cast<int>(std::ceil(2.0 * e / grid.spacing - 1e-9))); };
  grid.nu = cells(extent[0]);
  grid.nw = cells(extent[1]);
  grid.slices = cells(extent[2]);
  grid.firstOffset = glm::dot(regionCentre - g.centre, grid.axis) - 0.5 * (grid.slices - 1) * grid.spacing;
  grid.symbols.assign(std::size_t(grid.slices) * grid.PixelsPerSlice(), grid.Excluded());

  const double scale = vmax > vmin ? bins / (vmax - vmin) : 0.0;
  const std::size_t sy = std::size_t(g.size[0]), sz = sy * g.size[1];
  itk::MultiThreaderBase::New()->ParallelizeArray(
    0, grid.slices,
    [&](itk::SizeValueType k) {
      TrilinearStencil st;
      std::uint8_t * out = grid.symbols.data() + k * grid.PixelsPerSlice();
      const glm::dvec3 sliceCentre = regionCentre + (double(k) - 0.5 * (grid.slices - 1)) * grid.spacing * grid.axis;
      for (int j = 0; j < grid.nw; ++j)
        for (int i = 0; i < grid.nu; ++i, ++out)
        {
          const glm::dvec3 p = sliceCentre + (i - 0.5 * (grid.nu - 1)) * grid.spacing * grid.u +
                               (j - 0.5 * (grid.nw - 1)) * grid.spacing * grid.w;
          const glm::dvec3 ci = g.PhysicalToIndex(p);
          bool inside = true;
          for (int a = 0; a < 3; ++a)
            inside = inside && ci[a] >= -0.5 && ci[a] <= g.size[a] - 0.5;
          if (!inside)
            continue;
          if (label)
          {
            std::size_t n[3];
            for (int a = 0; a < 3; ++a)
              n[a] = std::size_t(std::min(g.size[a] - 1, std::max(0, int(std::lround(ci[a])))));
            if (!selected[label[n[0] + n[1] * sy + n[2] * sz]])
              continue;
          }
          st.Set(ci, g.size);
          const double t = (st.Interpolate(values) - vmin) * scale;
          *out = static_cast<std::uint8_t>(t > 0.0 ? std::min(bins - 1, static_cast<int>(t)) : 0);
        }
    },
    nullptr);
  if (std::all_of(grid.symbols.begin(), grid.symbols.end(), [&](std::uint8_t s) { return s == grid.Excluded(); }))
    throw Error("slab partition", "the mask covers no point of the resampled grid");
  return grid;
}

std::vector<std::uint64_t> SliceHistograms(const SlabGrid & grid)
{
  std::vector<std::uint64_t> h(std::size_t(grid.slices) * grid.bins, 0);
  for (int k = 0; k < grid.slices; ++k)
  {
    const std::uint8_t * s = grid.Slice(k);
    std::uint64_t * hk = h.data() + std::size_t(k) * grid.bins;
    for (std::size_t p = 0; p < grid.PixelsPerSlice(); ++p)
      if (s[p] != grid.Excluded())
        ++hk[s[p]];
  }
  return h;
}

namespace
{
std::uint64_t Total(const std::uint64_t * h, int bins)
{
  std::uint64_t t = 0;
  for (int b = 0; b < bins; ++b)
    t += h[b];
  return t;
}
} // namespace

double JensenShannonOfCounts(const std::uint64_t * h1, const std::uint64_t * h2, int bins)
{
  const std::uint64_t v1 = Total(h1, bins), v2 = Total(h2, bins);
  if (!v1 || !v2)
    return 0.0;
  std::vector<std::uint64_t> mix(bins);
  for (int b = 0; b < bins; ++b)
    mix[b] = h1[b] + h2[b];
  const double pi1 = double(v1) / double(v1 + v2), pi2 = double(v2) / double(v1 + v2);
  const double js = EntropyOfCounts(mix.data(), bins) - pi1 * EntropyOfCounts(h1, bins) - pi2 * EntropyOfCounts(h2, bins);
  return std::max(0.0, js); // JS >= 0; rounding may leave -1e-16
}

double InformationGain(const std::uint64_t * h1, const std::uint64_t * h2, int bins, std::uint64_t total)
{
  if (!total)
    return 0.0;
  const std::uint64_t v = Total(h1, bins) + Total(h2, bins);
  return double(v) / double(total) * JensenShannonOfCounts(h1, h2, bins);
}

template <class T>
double NormalizedMutualInformation(const T * joint, int bins)
{
  // Cells (x, y) and (y, x) are summed as a pair and the marginals' entropies are added, so NMI(J) and NMI(J^T)
  // are bit-identical: reversing the slice order never changes a merge.
  double total = 0.0;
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
  auto clog = [](double c) { return c > 0.0 ? c * std::log2(c) : 0.0; };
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
template double NormalizedMutualInformation<std::uint32_t>(const std::uint32_t *, int);
template double NormalizedMutualInformation<std::uint64_t>(const std::uint64_t *, int);

SlabPartition TopDownPartition(const std::vector<std::uint64_t> & histograms, int bins, int slabs, double minGain)
{
  if (bins < 1 || histograms.size() % std::size_t(bins) != 0 || histograms.empty())
    throw Error("top-down partition", "slice histograms do not match the bin count");
  if (slabs < 1)
    throw Error("top-down partition", "the slab count must be at least 1, not " + std::to_string(slabs));
  const int n = static_cast<int>(histograms.size() / bins);
  std::vector<std::uint64_t> prefix(std::size_t(n + 1) * bins, 0);
  for (int k = 0; k < n; ++k)
    for (int b = 0; b < bins; ++b)
      prefix[std::size_t(k + 1) * bins + b] = prefix[std::size_t(k) * bins + b] + histograms[std::size_t(k) * bins + b];
  SlabPartition result;
  result.counted = Total(&prefix[std::size_t(n) * bins], bins);
  std::vector<std::uint64_t> h1(bins), h2(bins);
  struct Cut
  {
    int at = -1;
    double gain = 0.0;
  };
  auto bestCut = [&](int s, int e) {
    Cut best;
    for (int c = s + 1; c < e; ++c)
    {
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
  std::vector<int> starts{ 0 };
  std::vector<Cut> cuts{ bestCut(0, n) };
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
template <class T>
SlabPartition Group(const SlabGrid & grid, const std::vector<int> & units, const std::vector<int> & unitStart,
                    int slabs, double threshold)
{
  const int m = static_cast<int>(units.size());
  const int N = grid.bins, stride = N + 1; // the excluded symbol N gets its own row and column, dropped after
  const std::size_t pixels = grid.PixelsPerSlice();
  // Pixels that are counted in no slice never pair: drop them.
  std::vector<std::uint32_t> kept;
  for (std::size_t p = 0; p < pixels; ++p)
    for (int u : units)
      if (grid.Slice(u)[p] != grid.Excluded())
      {
        kept.push_back(static_cast<std::uint32_t>(p));
        break;
      }
  const std::size_t P = kept.size();
  std::vector<std::uint8_t> sym(std::size_t(m) * P);
  for (int a = 0; a < m; ++a)
    for (std::size_t q = 0; q < P; ++q)
      sym[std::size_t(a) * P + q] = grid.Slice(units[a])[kept[q]];
  const std::size_t cells = std::size_t(N) * N;
  auto pairIndex = [m](int a, int b) { // a < b, row-major upper triangle
    return std::size_t(a) * (2 * std::size_t(m) - a - 1) / 2 + (b - a - 1);
  };
  std::vector<T> joint(std::size_t(m) * (m - 1) / 2 * cells, 0);

  // Every slice pair once; work item t takes rows t and m - 1 - t so items cost the same.
  itk::MultiThreaderBase::New()->ParallelizeArray(
    0, (m + 1) / 2,
    [&](itk::SizeValueType t) {
      std::vector<std::uint32_t> h(4 * std::size_t(stride) * stride);
      std::vector<std::uint16_t> code(P);
      const int rows[2] = { int(t), m - 1 - int(t) };
      for (int r = 0; r < (rows[0] == rows[1] ? 1 : 2); ++r)
      {
        const int a = rows[r];
        const std::uint8_t * sa = &sym[std::size_t(a) * P];
        for (std::size_t q = 0; q < P; ++q)
          code[q] = static_cast<std::uint16_t>(sa[q] * stride);
        for (int b = a + 1; b < m; ++b)
        {
          std::fill(h.begin(), h.end(), 0u);
          const std::uint8_t * sb = &sym[std::size_t(b) * P];
          std::uint32_t * h0 = h.data(), * h1 = h0 + stride * stride, * h2 = h1 + stride * stride,
                        * h3 = h2 + stride * stride;
          std::size_t q = 0;
          // Four histograms: runs of equal pairs (background) would otherwise serialise on one counter.
          for (; q + 4 <= P; q += 4)
          {
            ++h0[code[q] + sb[q]];
            ++h1[code[q + 1] + sb[q + 1]];
            ++h2[code[q + 2] + sb[q + 2]];
            ++h3[code[q + 3] + sb[q + 3]];
          }
          for (; q < P; ++q)
            ++h0[code[q] + sb[q]];
          T * out = &joint[pairIndex(a, b) * cells];
          for (int x = 0; x < N; ++x)
            for (int y = 0; y < N; ++y)
            {
              const std::size_t c = std::size_t(x) * stride + y;
              out[std::size_t(x) * N + y] = T(h0[c]) + T(h1[c]) + T(h2[c]) + T(h3[c]);
            }
        }
      }
    },
    nullptr);

  SlabPartition result;
  result.histogramBytes = joint.size() * sizeof(T);
  std::vector<int> next(m), prev(m);
  std::vector<double> nmi(m, 0.0); // NMI between slab a and the slab after it
  for (int a = 0; a < m; ++a)
  {
    next[a] = a + 1 < m ? a + 1 : -1;
    prev[a] = a - 1;
    if (a + 1 < m)
      nmi[a] = NormalizedMutualInformation(&joint[pairIndex(a, a + 1) * cells], N);
  }
  auto at = [&](int a, int b) { return &joint[pairIndex(std::min(a, b), std::max(a, b)) * cells]; };
  int alive = m;
  while (alive > slabs)
  {
    int pick = -1;
    for (int a = 0; a >= 0 && a < m; a = next[a])
      if (next[a] >= 0 && (pick < 0 || nmi[a] > nmi[pick]))
        pick = a;
    if (pick < 0 || !(nmi[pick] > threshold))
      break;
    const int b = next[pick];
    // J(A u B, K) = J(A, K) + J(B, K): B's histograms are added onto A's (rows of J(min, max) are the lower slab, so
    // a slab before A keeps its rows; J(B, K) for K after B is in the same orientation as J(A, K)).
    for (int k = 0; k >= 0; k = next[k])
    {
      if (k == pick || k == b)
        continue;
      T * dst = at(pick, k);
      const T * src = at(b, k);
      for (std::size_t c = 0; c < cells; ++c)
        dst[c] += src[c];
    }
    next[pick] = next[b];
    if (next[b] >= 0)
      prev[next[b]] = pick;
    --alive;
    if (next[pick] >= 0)
      nmi[pick] = NormalizedMutualInformation(at(pick, next[pick]), N);
    if (prev[pick] >= 0)
      nmi[prev[pick]] = NormalizedMutualInformation(at(prev[pick], pick), N);
  }
  for (int a = 0; a >= 0; a = next[a])
  {
    result.starts.push_back(a == 0 ? 0 : unitStart[a]);
    if (next[a] >= 0)
    {
      result.score.push_back(nmi[a]);
      result.order.push_back(0);
    }
  }
  return result;
}
} // namespace

SlabPartition BottomUpGrouping(const SlabGrid & grid, int slabs, double threshold)
{
  if (slabs < 1)
    throw Error("bottom-up grouping", "the slab count must be at least 1, not " + std::to_string(slabs));
  if (grid.bins < 2 || grid.bins > 255 || grid.slices < 1)
    throw Error("bottom-up grouping", "the slab grid is empty");
  // Units are the slices with counted pixels; an empty slice joins the unit before it (the first unit starts at 0).
  std::vector<int> units, unitStart;
  std::uint64_t counted = 0, largest = 0;
  for (int k = 0; k < grid.slices; ++k)
  {
    const std::uint8_t * s = grid.Slice(k);
    const std::uint64_t c = grid.PixelsPerSlice() - std::count(s, s + grid.PixelsPerSlice(), grid.Excluded());
    if (!c)
      continue;
    counted += c;
    largest = std::max(largest, c);
    unitStart.push_back(units.empty() ? 0 : k);
    units.push_back(k);
  }
  if (units.empty())
    throw Error("bottom-up grouping", "no slice has a counted voxel");
  // J(A, B) counts at most pixels * |A| * |B| <= pixels * m^2 / 4 pairs: 32-bit counts halve the memory when that fits.
  const double m = double(units.size());
  SlabPartition r = double(largest) * m * m / 4.0 < 4.0e9 ? Group<std::uint32_t>(grid, units, unitStart, slabs, threshold)
                                                         : Group<std::uint64_t>(grid, units, unitStart, slabs, threshold);
  r.counted = counted;
  return r;
}
} // namespace obscura
