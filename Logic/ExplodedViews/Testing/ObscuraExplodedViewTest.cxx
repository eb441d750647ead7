// SPDX-License-Identifier: BSD-3-Clause
// obscura-real-data: ExplodedFocus.Ch2betHippocampiOnTheCutFaces
// Thesis ch. 4: entropy rate (eq. 4.4), JS gain (eqs. 4.5-4.6), NMI (eqs. 4.7-4.8), slab partitioning, the
// exploded renderer and the logic's slab table, against closed forms, direct definitions and brute force.
#include "obscuraEntropyRate.h"
#include "obscuraExplodedViewLogic.h"
#include "obscuraSlabPartition.h"
#include "obscuraTestErrors.h"
#include "obscuraTestVolumes.h"
#include "obscuraInputs.h"
#include "obscuraTestData.h"
#include "obscuraVolumeIO.h"
#include "obscuraVolumeRenderer.h"
#include "itkMultiThreaderBase.h"
#include <vtkPlane.h>
#include <vtkPolyData.h>
#include <vtkTransform.h>
#include <glm/geometric.hpp>
#include <gtest/gtest.h>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <sstream>

using namespace obscura;
using obscura_test::ErrorOf;
using obscura_test::MakeVolume;

namespace
{
double
H(const std::vector<double> & p)
{
  double h = 0.0;
  for (double x : p)
    if (x > 0.0)
      h -= x * std::log2(x);
  return h;
}
double
Hb(double q)
{
  return H({ q, 1.0 - q });
}

/** Brute-force block entropy of a set of sequences: every block of `length` in a std::map. */
double
BruteBlockEntropy(const std::vector<std::vector<int>> & seqs, int length)
{
  if (length == 0)
    return 0.0;
  std::map<std::vector<int>, double> counts;
  double                             total = 0.0;
  for (const auto & s : seqs)
    for (std::size_t i = 0; i + length <= s.size(); ++i)
    {
      counts[std::vector<int>(s.begin() + i, s.begin() + i + length)] += 1.0;
      total += 1.0;
    }
  std::vector<double> p;
  for (const auto & [k, c] : counts)
    p.push_back(c / total);
  return H(p);
}

BlockEntropyCounter
CountSequence(const std::vector<int> & s, int bins, int L)
{
  BlockEntropyCounter c(bins, L);
  for (int x : s)
    c.Push(x);
  return c;
}

struct ThreadCount
{
  int saved = itk::MultiThreaderBase::GetGlobalDefaultNumberOfThreads();
  explicit ThreadCount(int n) { itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(n); }
  ~ThreadCount() { itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(saved); }
};
} // namespace

// ---- Entropy rate against closed forms -------------------------------------------------------------------------

TEST(EntropyRate, IidSequenceGivesItsEntropy)
{
  const std::vector<double>       p{ 0.5, 0.25, 0.125, 0.125 }; // H = 1.75 bits
  std::mt19937                    rng(7);
  std::discrete_distribution<int> draw(p.begin(), p.end());
  std::vector<int>                s(2000000);
  for (int & x : s)
    x = draw(rng);
  const BlockEntropyCounter c = CountSequence(s, 4, 3);
  EXPECT_NEAR(c.EntropyRate(), 1.75, 2e-3);
  EXPECT_EQ(c.LongBlocks(), s.size() - 2);
  EXPECT_EQ(c.ShortBlocks(), s.size() - 1);
}

TEST(EntropyRate, PeriodicSequenceGivesZero)
{
  std::vector<int> s;
  for (int i = 0; i < 100000; ++i)
    s.push_back(i % 5 == 4 ? 0 : i % 5); // period 5, symbol 0 twice: needs the previous symbol to predict
  const BlockEntropyCounter c = CountSequence(s, 5, 3);
  EXPECT_NEAR(c.ShortBlockEntropy(), std::log2(5.0), 1e-4); // five distinct 2-blocks
  EXPECT_NEAR(c.EntropyRate(), 0.0, 1e-4);
  // L = 1 gives H(X), not the rate: the estimator needs blocks longer than the memory.
  EXPECT_NEAR(CountSequence(s, 5, 1).EntropyRate(), H({ 0.4, 0.2, 0.2, 0.2 }), 1e-4);
}

TEST(EntropyRate, MarkovChainGivesItsRate)
{
  const double                           a = 0.1, b = 0.3; // P(0 -> 1), P(1 -> 0)
  const double                           pi0 = b / (a + b), rate = pi0 * Hb(a) + (1.0 - pi0) * Hb(b);
  std::mt19937                           rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<int>                       s(3000000);
  int                                    x = 0;
  for (int & v : s)
  {
    x = x == 0 ? (u(rng) < a ? 1 : 0) : (u(rng) < b ? 0 : 1);
    v = x;
  }
  EXPECT_NEAR(CountSequence(s, 2, 3).EntropyRate(), rate, 2e-3);
  EXPECT_NEAR(CountSequence(s, 2, 2).EntropyRate(), rate, 2e-3); // L = 2 already exact for order 1
  EXPECT_GT(CountSequence(s, 2, 1).EntropyRate(), rate + 0.05);  // H(X) overestimates it
}

TEST(EntropyRate, BlockEntropiesMatchBruteForceAndSequencesBreak)
{
  std::mt19937                       rng(3);
  std::uniform_int_distribution<int> sym(0, 5);
  std::vector<std::vector<int>>      seqs(40);
  BlockEntropyCounter                dense(6, 3), sparse(200, 3); // 200^3 > 2^22: the sorted-code histogram
  for (auto & s : seqs)
  {
    s.resize(1 + rng() % 30);
    for (int & x : s)
      x = sym(rng) % 3 == 0 ? 0 : sym(rng);
    dense.Break();
    sparse.Break();
    for (int x : s)
    {
      dense.Push(x);
      sparse.Push(x);
    }
  }
  EXPECT_NEAR(dense.LongBlockEntropy(), BruteBlockEntropy(seqs, 3), 1e-12);
  EXPECT_NEAR(dense.ShortBlockEntropy(), BruteBlockEntropy(seqs, 2), 1e-12);
  // Both histograms sum the same counts in code order: bit-identical.
  EXPECT_EQ(dense.LongBlockEntropy(), sparse.LongBlockEntropy());
  EXPECT_EQ(dense.EntropyRate(), sparse.EntropyRate());
  // No L-block at all: rate 0 (nothing to predict), not NaN.
  BlockEntropyCounter shortOnly(4, 3);
  shortOnly.Push(1);
  shortOnly.Push(2);
  EXPECT_EQ(shortOnly.LongBlocks(), 0u);
  EXPECT_EQ(shortOnly.EntropyRate(), 0.0);
}

TEST(EntropyRate, RaysSampleVoxelValues)
{
  // 65^3 unit voxels: the ray grid is odd (113 rays a side) and centred, so rays along x hit voxel centres and the
  // samples are the voxels themselves. Voxels i.i.d. over 4 levels: h along x is H(p) (closed form).
  const std::vector<double>       p{ 0.4, 0.3, 0.2, 0.1 };
  std::mt19937                    rng(5);
  std::discrete_distribution<int> draw(p.begin(), p.end());
  auto                            v = MakeVolume(65, 65, 65, 1.0, [&](int, int, int) { return float(draw(rng)); });
  EntropyRateEstimator            e;
  e.SetVolume(v);
  EntropyRateParameters par;
  par.bins = 4;
  par.raySpacing = 1.0;
  e.SetParameters(par);
  std::size_t               samples = 0;
  const BlockEntropyCounter c = e.Count({ 1, 0, 0 }, &samples);
  EXPECT_EQ(samples, std::size_t(65) * 65 * 65);
  EXPECT_EQ(c.LongBlocks(), std::size_t(65) * 65 * 63);
  EXPECT_NEAR(c.EntropyRate(), H(p), 0.01);
  // Each ray one sequence: the counter of the rays equals counting the voxel rows by hand.
  BlockEntropyCounter rows(4, 3);
  const float *       d = v->GetBufferPointer();
  for (int z = 0; z < 65; ++z)
    for (int y = 0; y < 65; ++y)
    {
      rows.Break();
      for (int x = 0; x < 65; ++x)
        rows.Push(int(d[(z * 65 + y) * 65 + x]));
    }
  EXPECT_NEAR(c.EntropyRate(), rows.EntropyRate(), 1e-12);
}

TEST(EntropyRate, PeriodicAndConstantAlongAnAxis)
{
  // Period 4 along x, constant along y and z: h = 0 along x (periodic) and along y (constant runs).
  auto                 v = MakeVolume(65, 33, 33, 1.0, [](int x, int, int) { return float((x % 4 == 3) ? 1 : x % 4); });
  EntropyRateEstimator e;
  e.SetVolume(v);
  EntropyRateParameters par;
  par.bins = 3;
  par.raySpacing = 1.0;
  e.SetParameters(par);
  // Rays of 65 samples hold 63 3-blocks and 64 2-blocks, whose phase frequencies differ by O(1/65): the estimate
  // is 0 up to that finite-length residue (the long-sequence limit is tested above); constant runs give exactly 0.
  EXPECT_NEAR(e.Rate({ 1, 0, 0 }), 0.0, 2e-3);
  EXPECT_EQ(e.Rate({ 0, 1, 0 }), 0.0);
  EXPECT_GT(e.Rate(glm::normalize(glm::dvec3(1, 1, 0.3))), 0.1); // oblique rays cross the stripes irregularly
}

TEST(EntropyRate, AntipodesGiveTheSameRateAndAreCastOnce)
{
  std::mt19937                          rng(9);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  auto v = MakeVolume(20, 17, 14, 1.5, [&](int x, int y, int z) { return std::sin(0.4f * x + 0.2f * y) + u(rng); });
  EntropyRateEstimator e;
  e.SetVolume(v);
  e.SetParameters({ 1.0, 0.7, 16, 3 });
  const ViewpointSphere sphere(42);
  for (int i : { 0, 5, 17, 30 })
    EXPECT_NEAR(e.Rate(sphere.Direction(i)), e.Rate(sphere.Direction(sphere.Antipode(i))), 1e-3);
  const auto r = e.Sphere(sphere);
  EXPECT_EQ(r.evaluated, 21);
  for (int i = 0; i < 42; ++i)
  {
    EXPECT_EQ(r.rate[i], r.rate[sphere.Antipode(i)]);
    EXPECT_GE(r.rate[i], r.rate[r.best]);
  }
}

// ---- The thesis' synthetic model: six tilted layers -------------------------------------------------------------

namespace
{
// Layers perpendicular to a sphere direction that is tilted against every cube axis (an icosahedron vertex).
struct Layers
{
  glm::dvec3          normal;
  double              thickness = 12.0;
  VolumeType::Pointer volume;
  Layers()
  {
    normal = ViewpointSphere(42).Direction(5); // (0, 1, phi) / |.|
    const double c = 31.5;
    volume = MakeVolume(64, 64, 64, 1.0, [&](int x, int y, int z) {
      const double s = glm::dot(glm::dvec3(x - c, y - c, z - c), normal);
      const int    m = std::clamp(int(std::floor(s / thickness)) + 3, 0, 5);
      return float(10 * m);
    });
  }
};
} // namespace

TEST(ExplodedView, SixLayersMostStructuredViewAndCuts)
{
  const Layers          model;
  const ViewpointSphere sphere(42);
  EntropyRateEstimator  e;
  e.SetVolume(model.volume);
  e.SetParameters({});
  const auto       r = e.Sphere(sphere);
  const glm::dvec3 best = sphere.Direction(r.best);
  const double     step = sphere.MaxNeighbourAngle();
  // Eq. 4.4 measures unpredictability along the rays: rays inside a layer (views edge-on to the layers) see
  // constant runs, h ~ 0, while rays along the normal change material every `thickness` mm. So the lowest rate lies
  // on the great circle perpendicular to the normal (within one sphere step), and the normal has the highest.
  EXPECT_LT(std::abs(glm::dot(best, model.normal)), std::sin(step)) << "best " << r.best;
  const int normalIndex = sphere.Nearest(model.normal);
  for (int i = 0; i < sphere.Size(); ++i)
    EXPECT_LE(r.rate[i], r.rate[normalIndex] + 1e-12);
  EXPECT_LT(r.rate[r.best], 0.1 * r.rate[normalIndex]);

  // Slabs perpendicular to the layer normal: top-down cuts fall on the five material boundaries (offsets
  // -2t, -t, 0, t, 2t from the centre), within one slice.
  const SlabGrid      grid = ResampleAlongAxis(model.volume, model.normal, 32);
  const SlabPartition p = TopDownPartition(SliceHistograms(grid), grid.bins, 6);
  ASSERT_EQ(p.Slabs(), 6);
  for (int i = 1; i < 6; ++i)
    EXPECT_NEAR(grid.BoundaryOffset(p.starts[i]), (i - 3) * model.thickness, grid.spacing + 1e-9) << i;
  // Bottom-up cannot see these layers: every slice perpendicular to the normal is a single value, and NMI between
  // slabs of single values is 1 (or 0 once a slab holds two values and its partner one): the measure needs in-plane
  // structure. See BottomUpFindsTexturedLayers.
}

TEST(ExplodedView, BottomUpFindsTexturedLayers)
{
  // Six layers of six slices along z; each layer repeats its own random in-plane pattern, so slices of one layer
  // are identical (NMI 1) and slices of two layers independent (NMI near 0).
  std::mt19937       rng(17);
  std::vector<float> pattern(6 * 16 * 16);
  for (float & p : pattern)
    p = float(rng() % 8);
  auto v = MakeVolume(16, 16, 36, 1.0, [&](int x, int y, int z) { return pattern[(z / 6) * 256 + y * 16 + x]; });
  const SlabGrid      grid = ResampleAlongAxis(v, { 0, 0, 1 }, 8);
  const SlabPartition q = BottomUpGrouping(grid, 6);
  EXPECT_EQ(q.starts, (std::vector<int>{ 0, 6, 12, 18, 24, 30 }));
  for (double s : q.score)
    EXPECT_LT(s, 0.2);
  // And with a threshold instead of a count: merges stop when no pair exceeds it.
  EXPECT_EQ(BottomUpGrouping(grid, 1, 0.5).starts, q.starts);
  EXPECT_EQ(TopDownPartition(SliceHistograms(grid), 8, 6).Slabs(), 6);
}

// ---- JS, gain and NMI against their definitions ------------------------------------------------------------------

TEST(SlabPartition, JensenShannonAndGainMatchDefinitions)
{
  std::mt19937 rng(21);
  for (int trial = 0; trial < 50; ++trial)
  {
    const int                  n = 2 + trial % 7;
    std::vector<std::uint64_t> h1(n), h2(n);
    for (int b = 0; b < n; ++b)
    {
      h1[b] = rng() % 50;
      h2[b] = rng() % 80;
    }
    h1[0] += 1;
    h2[n - 1] += 1;
    double v1 = 0, v2 = 0;
    for (int b = 0; b < n; ++b)
    {
      v1 += h1[b];
      v2 += h2[b];
    }
    const double        pi1 = v1 / (v1 + v2), pi2 = v2 / (v1 + v2);
    std::vector<double> p1(n), p2(n), mix(n);
    for (int b = 0; b < n; ++b)
    {
      p1[b] = h1[b] / v1;
      p2[b] = h2[b] / v2;
      mix[b] = pi1 * p1[b] + pi2 * p2[b];
    }
    const double js = H(mix) - pi1 * H(p1) - pi2 * H(p2); // eq. 4.5
    EXPECT_NEAR(JensenShannonOfCounts(h1.data(), h2.data(), n), js, 1e-12);
    const std::uint64_t total = std::uint64_t(v1 + v2) * 3;
    EXPECT_NEAR(InformationGain(h1.data(), h2.data(), n, total), (v1 + v2) / double(total) * js, 1e-12); // eq. 4.6
  }
  // Closed forms: identical distributions give 0; disjoint supports give H(pi).
  const std::vector<std::uint64_t> a{ 3, 6, 0, 0 }, b{ 0, 0, 5, 7 }, a2{ 1, 2, 0, 0 };
  EXPECT_NEAR(JensenShannonOfCounts(a.data(), a2.data(), 4), 0.0, 1e-15);
  EXPECT_NEAR(JensenShannonOfCounts(a.data(), b.data(), 4), Hb(9.0 / 21.0), 1e-12);
  const std::vector<std::uint64_t> empty(4, 0);
  EXPECT_EQ(JensenShannonOfCounts(a.data(), empty.data(), 4), 0.0);
  EXPECT_EQ(InformationGain(a.data(), b.data(), 4, 0), 0.0);
}

TEST(SlabPartition, NmiMatchesDefinitionAndLiesInUnitInterval)
{
  std::mt19937 rng(31);
  for (int trial = 0; trial < 100; ++trial)
  {
    const int                  n = 2 + trial % 9;
    std::vector<std::uint64_t> j(n * n);
    for (auto & c : j)
      c = rng() % 4 == 0 ? 0 : rng() % 100;
    j[0] += 1;
    j[n * n - 1] += 1;
    double t = 0;
    for (auto c : j)
      t += c;
    std::vector<double> px(n, 0), py(n, 0), pxy;
    for (int x = 0; x < n; ++x)
      for (int y = 0; y < n; ++y)
      {
        px[x] += j[x * n + y] / t;
        py[y] += j[x * n + y] / t;
        pxy.push_back(j[x * n + y] / t);
      }
    double I = 0; // eq. 4.7
    for (int x = 0; x < n; ++x)
      for (int y = 0; y < n; ++y)
      {
        const double p = j[x * n + y] / t;
        if (p > 0)
          I += p * std::log2(p / (px[x] * py[y]));
      }
    const double nmi = NormalizedMutualInformation(j.data(), n);
    EXPECT_NEAR(nmi, I / H(pxy), 1e-12); // eq. 4.8
    EXPECT_GE(nmi, 0.0);
    EXPECT_LE(nmi, 1.0);
    // Symmetric bit for bit: the transposed histogram (the reversed slab order) gives the same value.
    std::vector<std::uint64_t> jt(n * n);
    for (int x = 0; x < n; ++x)
      for (int y = 0; y < n; ++y)
        jt[y * n + x] = j[x * n + y];
    EXPECT_EQ(NormalizedMutualInformation(jt.data(), n), nmi);
  }
  // Closed forms: a diagonal (Y = X) gives 1, an outer product (independent) gives 0; the defined cases.
  const std::vector<std::uint32_t> diag{ 5, 0, 0, 0, 7, 0, 0, 0, 2 }, outer{ 2, 4, 6, 3, 6, 9, 1, 2, 3 };
  EXPECT_NEAR(NormalizedMutualInformation(diag.data(), 3), 1.0, 1e-12);
  EXPECT_NEAR(NormalizedMutualInformation(outer.data(), 3), 0.0, 1e-12);
  const std::vector<std::uint32_t> none(9, 0), single{ 0, 0, 0, 0, 8, 0, 0, 0, 0 };
  EXPECT_EQ(NormalizedMutualInformation(none.data(), 3), 0.0);
  EXPECT_EQ(NormalizedMutualInformation(single.data(), 3), 1.0);
}

// ---- Partitioning against brute force ---------------------------------------------------------------------------

namespace
{
SlabGrid
RandomGrid(int slices, int nu, int nw, int bins, unsigned seed, double excluded = 0.0)
{
  SlabGrid g;
  g.nu = nu;
  g.nw = nw;
  g.slices = slices;
  g.bins = bins;
  std::mt19937                           rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  // Slices drift through a few regimes so that merges have structure.
  for (int k = 0; k < slices; ++k)
    for (int p = 0; p < nu * nw; ++p)
    {
      const int regime = (k * 3) / slices;
      g.symbols.push_back(u(rng) < excluded
                            ? g.Excluded()
                            : std::uint8_t((regime * 2 + (p % 3) + (u(rng) < 0.3 ? rng() % bins : 0)) % bins));
    }
  return g;
}

/** Bottom-up by recounting every joint histogram from the voxels (the definition, no incremental sums). */
std::vector<int>
BruteBottomUp(const SlabGrid & g, int slabs, std::vector<double> & scores)
{
  std::vector<std::pair<int, int>> s; // [first, last) slices
  for (int k = 0; k < g.slices; ++k)
    s.push_back({ k, k + 1 });
  const int N = g.bins;
  auto      nmi = [&](std::pair<int, int> a, std::pair<int, int> b) {
    std::vector<std::uint64_t> j(N * N, 0);
    for (int x = a.first; x < a.second; ++x)
      for (int y = b.first; y < b.second; ++y)
        for (std::size_t p = 0; p < g.PixelsPerSlice(); ++p)
          if (g.Slice(x)[p] != g.Excluded() && g.Slice(y)[p] != g.Excluded())
            ++j[g.Slice(x)[p] * N + g.Slice(y)[p]];
    return NormalizedMutualInformation(j.data(), N);
  };
  while (int(s.size()) > slabs)
  {
    int    pick = 0;
    double best = -1;
    for (std::size_t i = 0; i + 1 < s.size(); ++i)
    {
      const double v = nmi(s[i], s[i + 1]);
      if (v > best)
      {
        best = v;
        pick = int(i);
      }
    }
    s[pick].second = s[pick + 1].second;
    s.erase(s.begin() + pick + 1);
  }
  std::vector<int> starts;
  scores.clear();
  for (std::size_t i = 0; i < s.size(); ++i)
  {
    starts.push_back(s[i].first);
    if (i + 1 < s.size())
      scores.push_back(nmi(s[i], s[i + 1]));
  }
  return starts;
}
} // namespace

TEST(SlabPartition, BottomUpMatchesRecountingFromVoxels)
{
  for (unsigned seed : { 1u, 2u, 3u })
  {
    const SlabGrid g = RandomGrid(14, 6, 5, 6, seed, seed == 3 ? 0.3 : 0.0);
    for (int slabs : { 1, 3, 7 })
    {
      std::vector<double>    scores;
      const std::vector<int> starts = BruteBottomUp(g, slabs, scores);
      const SlabPartition    p = BottomUpGrouping(g, slabs);
      EXPECT_EQ(p.starts, starts) << seed << " " << slabs;
      ASSERT_EQ(p.score.size(), scores.size());
      for (std::size_t i = 0; i < scores.size(); ++i)
        EXPECT_NEAR(p.score[i], scores[i], 1e-12);
    }
  }
}

TEST(SlabPartition, TopDownMatchesExhaustiveFirstCut)
{
  const SlabGrid                   g = RandomGrid(20, 4, 4, 5, 8);
  const std::vector<std::uint64_t> h = SliceHistograms(g);
  const SlabPartition              p = TopDownPartition(h, 5, 2);
  ASSERT_EQ(p.Slabs(), 2);
  // Exhaustive: the gain of every cut from summed voxel histograms.
  double best = -1;
  int    at = -1;
  for (int c = 1; c < 20; ++c)
  {
    std::vector<std::uint64_t> a(5, 0), b(5, 0);
    for (int k = 0; k < 20; ++k)
      for (std::size_t q = 0; q < g.PixelsPerSlice(); ++q)
        ++(k < c ? a : b)[g.Slice(k)[q]];
    const double gain = InformationGain(a.data(), b.data(), 5, 20 * 16);
    if (gain > best)
    {
      best = gain;
      at = c;
    }
  }
  EXPECT_EQ(p.starts[1], at);
  EXPECT_NEAR(p.score[0], best, 1e-12);
  EXPECT_EQ(p.counted, 20u * 16u);
  // More cuts never lower the total gain and every cut's gain is positive.
  const SlabPartition p5 = TopDownPartition(h, 5, 5);
  EXPECT_EQ(p5.Slabs(), 5);
  for (double s : p5.score)
    EXPECT_GT(s, 0.0);
}

TEST(SlabPartition, MergeOrderInvariantToSliceReversal)
{
  const SlabGrid g = RandomGrid(30, 7, 6, 8, 42, 0.1);
  SlabGrid       r = g;
  for (int k = 0; k < g.slices; ++k)
    std::copy(g.Slice(k),
              g.Slice(k) + g.PixelsPerSlice(),
              r.symbols.begin() + std::size_t(g.slices - 1 - k) * g.PixelsPerSlice());
  for (int slabs : { 2, 5, 11 })
  {
    const SlabPartition a = BottomUpGrouping(g, slabs), b = BottomUpGrouping(r, slabs);
    ASSERT_EQ(a.Slabs(), b.Slabs());
    const int K = a.Slabs();
    for (int i = 1; i < K; ++i)
    {
      EXPECT_EQ(a.starts[i], g.slices - b.starts[K - i]) << slabs;
      EXPECT_EQ(a.score[i - 1], b.score[K - 1 - i]) << slabs;
    }
  }
}

// ---- Extreme cases ------------------------------------------------------------------------------------------------

TEST(ExplodedView, ConstantVolume)
{
  // No structure: every direction has h = 0, the tie goes to viewpoint 0 (documented choice). Top-down finds no cut
  // with a gain, so the volume stays one slab; bottom-up sees NMI 1 everywhere (each slice holds one value) and
  // merges from the first slice on while more slabs than asked remain.
  auto                 v = MakeVolume(9, 10, 11, 1.0, [](int, int, int) { return 3.f; });
  EntropyRateEstimator e;
  e.SetVolume(v);
  e.SetParameters({});
  const auto r = e.Sphere(ViewpointSphere(12));
  for (double h : r.rate)
    EXPECT_EQ(h, 0.0);
  EXPECT_EQ(r.best, 0);
  const SlabGrid g = ResampleAlongAxis(v, { 0, 0, 1 }, 8);
  EXPECT_EQ(g.slices, 11);
  EXPECT_EQ(TopDownPartition(SliceHistograms(g), 8, 4).Slabs(), 1);
  const SlabPartition b = BottomUpGrouping(g, 4);
  EXPECT_EQ(b.starts, (std::vector<int>{ 0, 8, 9, 10 }));
  for (double s : b.score)
    EXPECT_EQ(s, 1.0);
}

TEST(ExplodedView, OneSliceOneVoxelMaskAndTooManySlabs)
{
  auto           one = MakeVolume(6, 5, 1, 1.0, [](int x, int y, int) { return float(x + y); });
  const SlabGrid g1 = ResampleAlongAxis(one, { 0, 0, 1 }, 16);
  EXPECT_EQ(g1.slices, 1);
  EXPECT_EQ(TopDownPartition(SliceHistograms(g1), 16, 5).Slabs(), 1);
  EXPECT_EQ(BottomUpGrouping(g1, 5).Slabs(), 1);

  // A mask of one voxel: the grid centred on it has one counted point; the rays see runs of one sample.
  auto v = MakeVolume(9, 9, 9, 1.0, [](int x, int y, int z) { return float(x * y + z); });
  auto mask = LabelMapType::New();
  mask->CopyInformation(v);
  mask->SetRegions(v->GetLargestPossibleRegion());
  mask->Allocate(true);
  mask->SetPixel({ { 4, 2, 6 } }, 3);
  const SlabGrid gm = ResampleAlongAxis(v, { 0, 1, 0 }, 8, 0.0, mask, { 3 });
  EXPECT_EQ(SliceHistograms(gm).size(), std::size_t(gm.slices) * 8);
  std::uint64_t counted = 0;
  for (auto c : SliceHistograms(gm))
    counted += c;
  EXPECT_EQ(counted, 1u);
  EXPECT_EQ(TopDownPartition(SliceHistograms(gm), 8, 3).Slabs(), 1);
  EXPECT_EQ(BottomUpGrouping(gm, 3).Slabs(), 1);
  ASSERT_EQ(gm.slices, 1);
  EXPECT_NEAR(gm.Offset(0), 2.0 - 4.0, 1e-12); // the voxel's y offset from the volume centre
  EntropyRateEstimator e;
  e.SetVolume(v);
  e.SetMask(mask, { 3 });
  e.SetParameters({});
  EXPECT_EQ(e.Rate({ 0, 0, 1 }), 0.0);

  // More slabs than slices: every slice its own slab, no more.
  auto           five = MakeVolume(4, 4, 5, 1.0, [](int x, int, int z) { return float(z * z + (x & 1)); });
  const SlabGrid g5 = ResampleAlongAxis(five, { 0, 0, 1 }, 32);
  EXPECT_EQ(TopDownPartition(SliceHistograms(g5), 32, 10).Slabs(), 5);
  EXPECT_EQ(BottomUpGrouping(g5, 10).Slabs(), 5);
}

TEST(ExplodedView, AxisAlignedGridIsTheVolumesOwnSlices)
{
  auto           v = MakeVolume(7, 6, 5, 2.0, [](int x, int y, int z) { return float(x + 7 * y + 42 * z); });
  const SlabGrid g = ResampleAlongAxis(v, { 0, 0, 1 }, 210);
  ASSERT_EQ(g.slices, 5);
  EXPECT_EQ(g.nu * g.nw, 42);
  EXPECT_NEAR(g.BoundaryOffset(0), -5.0, 1e-12);
  EXPECT_NEAR(g.BoundaryOffset(5), 5.0, 1e-12);
  // Values 0..209 in 210 bins over [0, 209]: bin = value, and slice k holds exactly the voxels of z = k.
  for (int k = 0; k < 5; ++k)
  {
    std::vector<int> got(g.Slice(k), g.Slice(k) + g.PixelsPerSlice()), want;
    for (int y = 0; y < 6; ++y)
      for (int x = 0; x < 7; ++x)
        want.push_back(x + 7 * y + 42 * k);
    std::sort(got.begin(), got.end());
    EXPECT_EQ(got, want) << k;
  }
}

TEST(ExplodedView, OneAndTwoThreadsBitIdentical)
{
  const Layers              model;
  std::vector<double>       rates[2];
  std::vector<std::uint8_t> symbols[2];
  SlabPartition             parts[2];
  for (int t = 0; t < 2; ++t)
  {
    ThreadCount          threads(t + 1);
    EntropyRateEstimator e;
    e.SetVolume(model.volume);
    e.SetParameters({ 1.5, 1.0, 32, 3 });
    rates[t] = e.Sphere(ViewpointSphere(42)).rate;
    const SlabGrid g = ResampleAlongAxis(model.volume, glm::normalize(glm::dvec3(0.3, 0.2, 1)), 32);
    symbols[t] = g.symbols;
    parts[t] = BottomUpGrouping(g, 5);
  }
  EXPECT_EQ(rates[0], rates[1]);
  EXPECT_EQ(symbols[0], symbols[1]);
  EXPECT_EQ(parts[0].starts, parts[1].starts);
  EXPECT_EQ(parts[0].score, parts[1].score);
}

TEST(ExplodedView, TheCudaProbeEmulatedCountsTheCpusBlocksBitIdentical)
{
  // An anisotropic, rotated volume with structure in every direction; the kernel's counts are integers, so the
  // rates must be the CPU's to the bit, with and without a mask, for block lengths 1, 3 and 4.
  auto v = MakeVolume(23, 19, 15, 1.0, [](int x, int y, int z) {
    return float(std::sin(0.7 * x) * 40.0 + std::cos(0.45 * y + 0.2 * z) * 25.0 + 3.0 * z);
  });
  v->SetSpacing(itk::Vector<double, 3>(std::array<double, 3>{ 0.9, 1.1, 1.7 }.data()));
  VolumeType::DirectionType d;
  const double              c = std::cos(0.35), sn = std::sin(0.35);
  d.Fill(0.0);
  d[0][0] = c;
  d[0][1] = -sn;
  d[1][0] = sn;
  d[1][1] = c;
  d[2][2] = 1.0;
  v->SetDirection(d);
  auto mask = LabelMapType::New();
  mask->CopyInformation(v);
  mask->SetRegions(v->GetLargestPossibleRegion());
  mask->Allocate(true);
  for (int z = 2; z < 13; ++z)
    for (int y = 3; y < 17; ++y)
      for (int x = 1; x < 20; ++x)
        mask->SetPixel({ { x, y, z } }, (x + y) % 5 ? 2 : 7);
  DeviceChoice emulated;
  emulated.kernels = emulated.emulated = true;
  for (bool masked : { false, true })
    for (int length : { 1, 3, 4 })
    {
      EntropyRateEstimator e;
      e.SetVolume(v);
      if (masked)
        e.SetMask(mask, { 2 });
      e.SetParameters({ 0.0, 0.0, 16, length });
      const auto cpu = e.Sphere(ViewpointSphere(42));
      e.SetDevice(emulated);
      const auto gpu = e.Sphere(ViewpointSphere(42));
      EXPECT_FALSE(cpu.kernels);
      EXPECT_TRUE(gpu.kernels);
      EXPECT_EQ(cpu.rate, gpu.rate) << "masked " << masked << " L " << length;
      EXPECT_EQ(cpu.samples, gpu.samples);
      EXPECT_EQ(cpu.best, gpu.best);
      EXPECT_GT(cpu.samples, 1000u);
      // Not a degenerate case: the rates differ between views.
      EXPECT_LT(*std::min_element(cpu.rate.begin(), cpu.rate.end()),
                *std::max_element(cpu.rate.begin(), cpu.rate.end()));
    }
  // Block spaces beyond the dense histograms stay on the CPU, and say so.
  EntropyRateEstimator e;
  e.SetVolume(v);
  e.SetParameters({ 0.0, 0.0, 256, 3 });
  e.SetDevice(emulated);
  EXPECT_FALSE(e.Sphere(ViewpointSphere(12)).kernels);
}

TEST(ExplodedView, BadInputs)
{
  auto v = MakeVolume(5, 5, 5, 1.0, [](int x, int, int) { return float(x); });
  obscura_test::ExpectMessage(ErrorOf([&] { ResampleAlongAxis(v, { 0, 0, 1 }, 1); }), { "bins", "[2, 255]" });
  obscura_test::ExpectMessage(ErrorOf([&] { ResampleAlongAxis(v, { 0, 0, 1 }, 256); }), { "bins" });
  obscura_test::ExpectMessage(ErrorOf([&] { ResampleAlongAxis(v, { 0, 0, 0 }, 8); }), { "zero vector" });
  obscura_test::ExpectMessage(ErrorOf([&] { BlockEntropyCounter(4, 0); }), { "block length" });
  obscura_test::ExpectMessage(ErrorOf([&] { BlockEntropyCounter(65536, 4); }), { "63 bits" });
  obscura_test::ExpectMessage(ErrorOf([&] { BlockEntropyCounter(0, 3); }), { "bin count" });
  auto mask = LabelMapType::New();
  mask->CopyInformation(v);
  mask->SetRegions(v->GetLargestPossibleRegion());
  mask->Allocate(true);
  obscura_test::ExpectMessage(ErrorOf([&] {
                                ResampleAlongAxis(v, { 0, 0, 1 }, 8, 0.0, mask);
                              }),
                              { "mask selects no voxel" });
  EntropyRateEstimator e;
  e.SetVolume(v);
  obscura_test::ExpectMessage(ErrorOf([&] { e.SetMask(mask, {}); }), { "mask selects no voxel" });
  obscura_test::ExpectMessage(ErrorOf([&] { e.SetParameters({ -1.0, 0.0, 32, 3 }); }), { "non-negative" });
  obscura_test::ExpectMessage(ErrorOf([&] { e.Rate({ 0, 0, 0 }); }), { "zero vector" });
  const SlabGrid g = ResampleAlongAxis(v, { 0, 0, 1 }, 8);
  obscura_test::ExpectMessage(ErrorOf([&] { BottomUpGrouping(g, 0); }), { "slab count" });
  obscura_test::ExpectMessage(ErrorOf([&] { TopDownPartition(SliceHistograms(g), 8, 0); }), { "slab count" });
  obscura_test::ExpectMessage(ErrorOf([&] { TopDownPartition({ 1, 2, 3 }, 8, 2); }), { "bin count" });
  VolumeRenderer renderer;
  obscura_test::ExpectMessage(ErrorOf([&] {
                                renderer.SetExplosion({ 0, 0, 1 }, { 1.0, 0.5 }, { 0, 1, 2 });
                              }),
                              { "explosion", "increase" });
  obscura_test::ExpectMessage(ErrorOf([&] { renderer.SetExplosion({ 0, 0, 1 }, { 1.0 }, { 0 }); }), { "translations" });
  obscura_test::ExpectMessage(ErrorOf([&] { renderer.SetExplosion({ 0, 0, 1 }, { 1.0 }, { 2, 1 }); }), { "overlap" });
}

// ---- Exploded rendering and the logic's outputs ------------------------------------------------------------------

TEST(ExplodedView, RendererDisplacesSlabsAlongTheAxis)
{
  // Two blobs, one above z = 0 and one below; seen along x with z up. Moving the upper slab by 4 pixels (parallel
  // projection) moves its image 4 rows up and leaves the lower half as it was.
  auto           v = MakeVolume(32, 32, 32, 1.0, [](int x, int y, int z) {
    const double a = std::hypot(x - 15.5, y - 12.0, z - 22.0), b = std::hypot(x - 15.5, y - 20.0, z - 8.0);
    return float(a < 6 ? 1.0 : (b < 5 ? 0.6 : 0.0));
  });
  VolumeRenderer r;
  r.SetVolume(v);
  r.SetClassification(obscura_test::MakeClassification(0, 1, 64, [](double s) { return s > 0.3 ? 0.3 : 0.0; }));
  const VolumeGeometry g = VolumeGeometry::FromImage(v.GetPointer());
  const Camera         cam = Camera::LookingAt(g, { 1, 0, 0 }, true);
  RenderSettings       s;
  s.width = s.height = 64;
  s.shade = false;
  const std::vector<float> plain = r.Render(cam, s);
  r.SetExplosion({ 0, 0, 1 }, { 0.0 }, { 0.0, 0.0 });
  const std::vector<float> zero = r.Render(cam, s);
  double                   maxDiff = 0.0;
  for (std::size_t i = 0; i < plain.size(); ++i)
    maxDiff = std::max(maxDiff, double(std::abs(plain[i] - zero[i])));
  EXPECT_LT(maxDiff, 1e-5); // a zero explosion is the plain image (samples on the plane belong to one slab)
  const double pixel = 2.0 * cam.parallelScale / s.height;
  r.SetExplosion({ 0, 0, 1 }, { 0.0 }, { 0.0, 4 * pixel });
  const std::vector<float> moved = r.Render(cam, s);
  int                      compared = 0;
  for (int row = 0; row < s.height; ++row)
    for (int col = 0; col < s.width; ++col)
    {
      // Row 0 is the top; the plane z = 0 (the volume centre) is the middle row.
      const double z = cam.parallelScale * (1.0 - 2.0 * (row + 0.5) / s.height);
      if (z > 0.5 && row >= 4)
      {
        for (int c = 0; c < 4; ++c)
          EXPECT_NEAR(moved[((row - 4) * s.width + col) * 4 + c], plain[(row * s.width + col) * 4 + c], 1e-5);
        ++compared;
      }
      if (z < -0.5)
      {
        for (int c = 0; c < 4; ++c)
          EXPECT_NEAR(moved[(row * s.width + col) * 4 + c], plain[(row * s.width + col) * 4 + c], 1e-5);
      }
    }
  EXPECT_GT(compared, 500);
  r.SetExplosion({ 0, 0, 1 }, {}, {}); // off again: the plain path
  EXPECT_EQ(r.Render(cam, s), plain);
}

TEST(ExplodedView, SlabTablePlanesAndTransforms)
{
  const Layers        model;
  const SlabGrid      grid = ResampleAlongAxis(model.volume, model.normal, 32);
  const SlabPartition p = TopDownPartition(SliceHistograms(grid), grid.bins, 6);
  const SlabTable     t = MakeSlabTable(grid, p, SlabStrategy::TopDown, 10.0);
  ASSERT_EQ(t.Slabs(), 6);
  std::uint64_t voxels = 0;
  for (int i = 0; i < 6; ++i)
  {
    EXPECT_NEAR(t.end[i] - t.start[i], t.sliceCount[i] * grid.spacing, 1e-9);
    if (i)
    {
      EXPECT_EQ(t.start[i], t.end[i - 1]);
    }
    EXPECT_NEAR(t.translation[i], 10.0 * (i - 2.5), 1e-12);
    voxels += t.voxels[i];
  }
  EXPECT_EQ(voxels, p.counted);
  const auto planes = CuttingPlanes(t);
  const auto transforms = SlabTransforms(t);
  ASSERT_EQ(planes.size(), 5u);
  ASSERT_EQ(transforms.size(), 6u);
  for (std::size_t i = 0; i < planes.size(); ++i)
  {
    // The plane passes through centre + offset * axis: its signed distance from the centre is -offset.
    const double d = planes[i]->EvaluateFunction(t.centre.x, t.centre.y, t.centre.z);
    EXPECT_NEAR(d, -t.Planes()[i], 1e-9);
  }
  double       moved[3];
  const double origin[3] = { 0, 0, 0 };
  transforms[5]->TransformPoint(origin, moved);
  EXPECT_NEAR(glm::dot(glm::dvec3(moved[0], moved[1], moved[2]), t.axis), 25.0, 1e-9);
  const auto poly = CuttingPlanesToPolyData(t, 100.0);
  EXPECT_EQ(poly->GetNumberOfCells(), 5);
  EXPECT_EQ(poly->GetNumberOfPoints(), 20);
}

// ---- Exploded views that open the focus (issue 13, item 7) -------------------------------------------------------

namespace
{
/** Ten layers of four slices along z, each repeating its own random 40 x 40 pattern of 8 levels: the most
 * structured view is the z axis (constant runs along it), with or without a mask inside. */
VolumeType::Pointer
LayeredBox()
{
  std::mt19937       rng(23);
  std::vector<float> pattern(10 * 40 * 40);
  for (float & p : pattern)
    p = float(rng() % 8);
  return MakeVolume(40, 40, 40, 1.0, [&](int x, int y, int z) { return 1.0f + pattern[(z / 4) * 1600 + y * 40 + x]; });
}

/** A label map on the volume's grid: `label` where inside(x, y, z), else 0. */
LabelMapType::Pointer
LabelsWhere(const VolumeType * v, unsigned short label, const std::function<bool(int, int, int)> & inside)
{
  auto labels = LabelMapType::New();
  labels->CopyInformation(v);
  labels->SetRegions(v->GetLargestPossibleRegion());
  labels->Allocate(true);
  const auto size = v->GetLargestPossibleRegion().GetSize();
  for (int z = 0; z < int(size[2]); ++z)
    for (int y = 0; y < int(size[1]); ++y)
      for (int x = 0; x < int(size[0]); ++x)
        if (inside(x, y, z))
          labels->SetPixel({ { x, y, z } }, label);
  return labels;
}

bool
InBall(int x, int y, int z, const glm::dvec3 & c, double r)
{
  return glm::length(glm::dvec3(x, y, z) - c) <= r;
}

ExplodedViewJob
FocusJob(SlabStrategy strategy, int slabs)
{
  ExplodedViewJob job;
  job.strategy = strategy;
  job.slabs = slabs;
  job.entropy.bins = 8;
  return job;
}

/** Opacity 0.05 over the whole intensity range [1, 8] of LayeredBox(): thick enough to hide a deep focus. */
TransferFunction
DenseTissue()
{
  TransferFunction tf;
  tf.SetScalarOpacityPoints({ { 0.0, 0.0 }, { 0.5, 0.0 }, { 1.0, 0.3 }, { 8.0, 0.3 } });
  tf.SetColorPoints({ { 0.0, 1.0, 1.0, 1.0 } });
  tf.SetShade(false);
  return tf;
}

LabelTable
OneSegment(unsigned short label, const std::array<double, 3> & colour)
{
  LabelTable t;
  t.source = "test table";
  t.segments.push_back({ "Focus", label, colour, SegmentColorSource::LookupTable });
  return t;
}
} // namespace

TEST(ExplodedFocus, CrossingBoundariesHaveTheRegionOnBothFaces)
{
  // Focus voxels on z = 1, 2 and 4 (z = 3 is a gap): the grid covers z = 1..4, and only the boundary between its
  // slices 0 and 1 (z = 1 | 2) has the focus on both faces; none next to the gap, none at the grid's faces.
  auto           v = MakeVolume(3, 3, 6, 1.0, [](int x, int, int z) { return float(x + z); });
  auto           labels = LabelsWhere(v, 2, [](int x, int, int z) { return x == 1 && (z == 1 || z == 2 || z == 4); });
  const SlabGrid g = ResampleAlongAxis(v, { 0, 0, 1 }, 8, 0.0, labels, { 2 });
  ASSERT_EQ(g.slices, 4); // the masked region's box: z = 1..4
  EXPECT_EQ(CrossingBoundaries(g), (std::vector<bool>{ false, true, false, false, false }));
  // Top-down keeps to them: one cut possible, so two slabs however many are asked; a wrong-sized list is an error.
  const SlabPartition p = TopDownPartition(SliceHistograms(g), 8, 4, 0.0, CrossingBoundaries(g));
  EXPECT_EQ(p.starts, (std::vector<int>{ 0, 1 }));
  obscura_test::ExpectMessage(ErrorOf([&] { TopDownPartition(SliceHistograms(g), 8, 4, 0.0, { true }); }),
                              { "top-down partition", "5" });
  // Bottom-up merges across the gap first, even when more slabs than units are asked.
  EXPECT_EQ(BottomUpGrouping(g, 4, 0.0, true).starts, (std::vector<int>{ 0, 1 }));
  EXPECT_EQ(BottomUpGrouping(g, 4, 0.0, false).starts, (std::vector<int>{ 0, 1, 3 }));
}

TEST(ExplodedFocus, PlanesCutThroughAnOffCentreBall)
{
  // Closed form: a ball of radius r about c spans (c.a - r, c.a + r) along the axis a (offsets from the volume
  // centre); a plane crossing it lies strictly inside, within r - 1/2 (the voxel centres of the two slices beside it
  // are in the ball). Without the mask the same volume is cut over its whole height, outside the ball too.
  const VolumeType::Pointer v = LayeredBox();
  const glm::dvec3          c(26, 14, 24);
  const double              r = 8.0;
  auto                      labels = LabelsWhere(v, 7, [&](int x, int y, int z) { return InBall(x, y, z, c, r); });
  const glm::dvec3          centre(19.5);
  for (SlabStrategy strategy : { SlabStrategy::TopDown, SlabStrategy::BottomUp })
  {
    const ExplodedView view = ComputeExplodedView(v, labels, { 7 }, FocusJob(strategy, 6));
    ASSERT_NEAR(std::abs(view.table.axis.z), 1.0, 1e-12) << SlabStrategyName(strategy);
    const double ca = glm::dot(c - centre, view.table.axis);
    EXPECT_EQ(view.table.Slabs(), 6) << SlabStrategyName(strategy);
    for (double p : view.table.Planes())
      EXPECT_LE(std::abs(p - ca), r - 0.5 + 1e-9) << SlabStrategyName(strategy) << " plane " << p;
  }
  const ExplodedView whole = ComputeExplodedView(v, nullptr, {}, FocusJob(SlabStrategy::TopDown, 6));
  const double       ca = glm::dot(c - centre, whole.table.axis);
  int                outside = 0;
  for (double p : whole.table.Planes())
    outside += std::abs(p - ca) > r ? 1 : 0;
  EXPECT_GT(outside, 0);
}

TEST(ExplodedFocus, NoPlaneInTheGapBetweenTwoBalls)
{
  // Two balls along z with empty slices between them (as the left and right hippocampus along a lateral axis): a
  // plane in the gap would cut no focus. Without the crossing rule the top-down cut of largest gain is there.
  const VolumeType::Pointer v = LayeredBox();
  const glm::dvec3          lower(20, 20, 9), upper(20, 20, 30);
  const double              r = 5.0;
  auto                      labels =
    LabelsWhere(v, 4, [&](int x, int y, int z) { return InBall(x, y, z, lower, r) || InBall(x, y, z, upper, r); });
  const glm::dvec3 centre(19.5);
  auto             inABall = [&](double p, const glm::dvec3 & axis) {
    return std::abs(p - glm::dot(lower - centre, axis)) <= r - 0.5 + 1e-9 ||
           std::abs(p - glm::dot(upper - centre, axis)) <= r - 0.5 + 1e-9;
  };
  for (SlabStrategy strategy : { SlabStrategy::TopDown, SlabStrategy::BottomUp })
  {
    const ExplodedView view = ComputeExplodedView(v, labels, { 4 }, FocusJob(strategy, 5));
    ASSERT_NEAR(std::abs(view.table.axis.z), 1.0, 1e-12);
    EXPECT_GE(view.table.Slabs(), 2) << SlabStrategyName(strategy);
    for (double p : view.table.Planes())
      EXPECT_TRUE(inABall(p, view.table.axis)) << SlabStrategyName(strategy) << " plane " << p;
  }
  const SlabGrid      g = ResampleAlongAxis(v, { 0, 0, 1 }, 8, 0.0, labels, { 4 });
  const SlabPartition free = TopDownPartition(SliceHistograms(g), 8, 5);
  bool                inGap = false;
  for (int i = 1; i < free.Slabs(); ++i)
    inGap = inGap || !inABall(g.BoundaryOffset(free.starts[i]), { 0, 0, 1 });
  EXPECT_TRUE(inGap);
}

TEST(ExplodedFocus, FocusInOneOrTwoSlicesGivesFewerSlabs)
{
  // A plate one voxel thick across z: no plane can have it on both faces, so one slab (the plain render) however
  // many are asked. Two slices thick: one plane, between them. (Along z directly: rays across a thin plate see runs
  // too short for any block, so many directions tie at rate 0 and the most structured view is not the point here.)
  const VolumeType::Pointer v = LayeredBox();
  for (int thickness : { 1, 2 })
  {
    auto           labels = LabelsWhere(v, 9, [&](int x, int y, int z) {
      return z >= 19 && z < 19 + thickness && x >= 8 && x < 30 && y >= 10 && y < 28; // z = 19 | 20: two layers
    });
    const SlabGrid g = ResampleAlongAxis(v, { 0, 0, 1 }, 8, 0.0, labels, { 9 });
    ASSERT_EQ(g.slices, thickness);
    const SlabPartition p = TopDownPartition(SliceHistograms(g), 8, 6, 0.0, CrossingBoundaries(g));
    const SlabTable     table = MakeSlabTable(g, p, SlabStrategy::TopDown, 3.0);
    EXPECT_EQ(table.Slabs(), thickness);
    EXPECT_EQ(BottomUpGrouping(g, 6, 0.0, true).Slabs(), thickness);
    if (thickness == 2)
    {
      ASSERT_EQ(table.Planes().size(), 1u);
      EXPECT_NEAR(table.Planes()[0], 19.5 - 19.5, 1e-9);
    }
    // The render still works: with no plane it is the plain path, framed and measured alike.
    const ExplodedFocusRender out =
      RenderExplodedFocus(v, labels, { 9 }, OneSegment(9, { 1, 0, 0 }), DenseTissue(), table, 48, 40, 1.0);
    EXPECT_EQ(out.image.size(), 48u * 40u * 4u);
    EXPECT_GT(out.measures.focusPixels, 0u);
  }
}

TEST(ExplodedFocus, FocusShowsInItsColourAndTheContextIsThinnedOnlyAsNeeded)
{
  // A ball deep in dense tissue. Covered pixels (F >= A / 2) show the focus' red: with a white colour function every
  // sample's colour is its modulation, a blend of red (1, 0, 0) and greys, so red exceeds green and green equals
  // blue. The automatic
  // context factor is the first of 1, 1/4, ... reaching the target: the factor four times as large does not.
  const VolumeType::Pointer v = LayeredBox();
  auto labels = LabelsWhere(v, 5, [&](int x, int y, int z) { return InBall(x, y, z, { 22, 18, 21 }, 7.0); });
  const ExplodedView        view = ComputeExplodedView(v, labels, { 5 }, FocusJob(SlabStrategy::TopDown, 4));
  const LabelTable          table = OneSegment(5, { 1, 0, 0 });
  const ExplodedFocusRender chosen = RenderExplodedFocus(v, labels, { 5 }, table, DenseTissue(), view.table, 64, 64);
  ASSERT_TRUE(chosen.measures.HasFocus());
  EXPECT_GE(chosen.measures.focusCoverage, kExplodedCoverageTarget);
  EXPECT_LE(chosen.contextOpacity, 1.0);
  if (chosen.contextOpacity < 1.0)
  {
    // The factor before it failed on the search's grid or at the size asked (a given factor renders once).
    const auto [sw, sh] = ExplodedSearchGrid(64, 64);
    EXPECT_EQ(sw, 32);
    EXPECT_EQ(sh, 32);
    const ExplodedFocusRender small =
      RenderExplodedFocus(v, labels, { 5 }, table, DenseTissue(), view.table, sw, sh, 4.0 * chosen.contextOpacity);
    const ExplodedFocusRender full =
      RenderExplodedFocus(v, labels, { 5 }, table, DenseTissue(), view.table, 64, 64, 4.0 * chosen.contextOpacity);
    EXPECT_EQ(full.renders, 1);
    EXPECT_TRUE(small.measures.focusCoverage < kExplodedCoverageTarget ||
                full.measures.focusCoverage < kExplodedCoverageTarget);
  }
  int covered = 0;
  for (std::size_t p = 0; p < std::size_t(64 * 64); ++p)
  {
    const float * m = &chosen.measures.coverageMap[4 * p];
    if (m[0] == 0.0f && m[1] == 1.0f && m[2] == 0.0f)
    {
      const float * c = &chosen.image[4 * p];
      EXPECT_GT(c[0], c[1] + 0.1f) << p;
      EXPECT_NEAR(c[1], c[2], 1e-6) << p;
      ++covered;
    }
  }
  EXPECT_EQ(std::size_t(covered), chosen.measures.coveredPixels);
  obscura_test::ExpectMessage(
    ErrorOf([&] { RenderExplodedFocus(v, labels, { 5 }, table, DenseTissue(), view.table, 8, 8, 1.5); }),
    { "contextOpacity", "(0, 1]" });
}

TEST(ExplodedFocus, FramingViewDirectionAndModulationClosedForms)
{
  // The view: 30 degrees above the planes, from the side given (made perpendicular to the axis).
  const glm::dvec3 d = ExplodedViewDirection({ 0, 0, 2 }, { 3, 0, 5 }, 30.0);
  EXPECT_NEAR(d.x, std::cos(M_PI / 6), 1e-12);
  EXPECT_NEAR(d.y, 0.0, 1e-12);
  EXPECT_NEAR(d.z, 0.5, 1e-12);
  const glm::dvec3 along = ExplodedViewDirection({ 0, 0, 1 }, { 0, 0, 4 }, 30.0); // no side: the frame's u
  EXPECT_NEAR(glm::dot(along, ViewFrame({ 0, 0, 1 }).u), std::cos(M_PI / 6), 1e-12);
  // The exploded box: swept by the smallest and largest translation along the axis.
  PhysicalBox box;
  box.Extend({ 0, 0, 0 });
  box.Extend({ 1, 2, 3 });
  SlabTable t;
  t.axis = { 0, 0, 1 };
  t.translation = { -2.0, 0.0, 5.0 };
  const PhysicalBox e = ExplodedBounds(box, t);
  EXPECT_EQ(e.lo, glm::dvec3(0, 0, -2));
  EXPECT_EQ(e.hi, glm::dvec3(1, 2, 8));
  // The modulation: the factor on the voxels marked, 1 elsewhere; factors outside (0, 1] are refused.
  auto                            v = MakeVolume(2, 2, 1, 1.0, [](int, int, int) { return 1.f; });
  const std::vector<std::uint8_t> thinned{ 0, 1, 0, 0 };
  const VolumeType::Pointer       m = ContextOpacityModulation(v, thinned, 0.25);
  EXPECT_EQ(std::vector<float>(m->GetBufferPointer(), m->GetBufferPointer() + 4),
            (std::vector<float>{ 1.f, 0.25f, 1.f, 1.f }));
  obscura_test::ExpectMessage(ErrorOf([&] { ContextOpacityModulation(v, thinned, 0.0); }), { "contextOpacity" });
  obscura_test::ExpectMessage(ErrorOf([&] { ContextOpacityModulation(v, { 1 }, 0.5); }), { "contextOpacity", "1" });
}

TEST(ExplodedFocus, ContextInFrontOfABallIsItsShadowTowardsTheCamera)
{
  // Closed form, seen along -x (camera on +x): a ball of radius R about c hides the context voxels q with
  // (q - c) . x > sqrt(R^2 - d^2), d the distance of q from the line through c along x; nothing behind or beside it.
  // Voxels within 2 voxels of the silhouette's rim or the ball's surface are left to the splat's footprint (a cell's
  // half diagonal rounded up to whole pixels) and rounding either way.
  auto                      v = MakeVolume(32, 32, 32, 1.0, [](int, int, int) { return 1.f; });
  const glm::dvec3          c(14, 17, 15);
  const double              R = 6.0;
  std::vector<std::uint8_t> focus(32 * 32 * 32);
  std::size_t               i = 0;
  for (int z = 0; z < 32; ++z)
    for (int y = 0; y < 32; ++y)
      for (int x = 0; x < 32; ++x, ++i)
        focus[i] = InBall(x, y, z, c, R);
  const VolumeGeometry g = VolumeGeometry::FromImage(v.GetPointer());
  for (double shift : { 0.0, 40.0 })
  {
    // Exploded: the slab above the centre (z > 15.5) moved 40 mm up with its half of the ball and its context; seen
    // across the axis the same voxels hide the focus (both must move, or the upper half would be missed).
    SlabTable t;
    t.axis = { 0, 0, 1 };
    t.centre = g.centre;
    t.start = { -16.0 };
    t.translation = { 0.0 };
    if (shift > 0.0)
    {
      t.start = { -16.0, 0.0 };
      t.translation = { 0.0, shift };
    }
    const Camera                    cam = FramingCamera(g, ExplodedBounds(VolumeBounds(g), t), { 1, 0, 0 }, true);
    const std::vector<std::uint8_t> front = ContextInFrontOfFocus(g, focus, t, cam, 160, 160);
    int                             inFront = 0;
    i = 0;
    for (int z = 0; z < 32; ++z)
      for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 32; ++x, ++i)
        {
          if (focus[i])
          {
            EXPECT_EQ(front[i], 0);
            continue;
          }
          const double d = std::hypot(y - c.y, z - c.z), depth = d < R ? std::sqrt(R * R - d * d) : 0.0;
          if (d < R - 2.0 && x - c.x > depth + 2.0)
          {
            EXPECT_EQ(front[i], 1) << x << ' ' << y << ' ' << z;
            ++inFront;
          }
          else if (d > R + 2.0 || x - c.x < -depth - 2.0 || x < c.x - R)
          {
            EXPECT_EQ(front[i], 0) << x << ' ' << y << ' ' << z;
          }
        }
    EXPECT_GT(inFront, 400); // the clearly-hidden set is not empty (457 voxels)
  }
  Camera perspective = FramingCamera(g, VolumeBounds(g), { 1, 0, 0 }, false);
  obscura_test::ExpectMessage(ErrorOf([&] { ContextInFrontOfFocus(g, focus, SlabTable{}, perspective, 8, 8); }),
                              { "parallel camera" });
}

TEST(ExplodedFocus, OneAndTwoThreadsBitIdentical)
{
  const VolumeType::Pointer v = LayeredBox();
  auto labels = LabelsWhere(v, 5, [&](int x, int y, int z) { return InBall(x, y, z, { 22, 18, 21 }, 7.0); });
  const ExplodedView  view = ComputeExplodedView(v, labels, { 5 }, FocusJob(SlabStrategy::TopDown, 4));
  ExplodedFocusRender out[2];
  for (int t = 0; t < 2; ++t)
  {
    ThreadCount threads(t + 1);
    out[t] = RenderExplodedFocus(v, labels, { 5 }, OneSegment(5, { 0, 0.5, 1 }), DenseTissue(), view.table, 40, 32);
  }
  EXPECT_EQ(out[0].image, out[1].image);
  EXPECT_EQ(out[0].measures.coverageMap, out[1].measures.coverageMap);
  EXPECT_EQ(out[0].measures.focusCoverage, out[1].measures.focusCoverage);
  EXPECT_EQ(out[0].contextOpacity, out[1].contextOpacity);
}

TEST(ExplodedFocus, JobErrorsNameTheOptionOrFile)
{
  // A mask whose table lists the asked labels but holds none of them; options that contradict each other.
  const std::string         dir = obscura_test::ScratchDir("ExplodedFocus", "JobErrors");
  const VolumeType::Pointer v = LayeredBox();
  WriteImage(v.GetPointer(), dir + "/box.mha");
  auto labels = LabelsWhere(v, 3, [](int x, int y, int z) { return x == 5 && y == 6 && z < 9; });
  WriteImage(labels.GetPointer(), dir + "/labels.nrrd");
  {
    std::ofstream table(dir + "/labels.nrrd.txt");
    table << "3 Three\n5 Five\n6 Six\n";
  }
  DenseTissue().WriteVolumePropertyJson(dir + "/dense.vp.json");
  ExplodedViewJob job = FocusJob(SlabStrategy::TopDown, 3);
  job.viewpoints = 12;
  job.transferFunction = dir + "/dense.vp.json";
  job.width = job.height = 32;
  job.volume = dir + "/box.mha";
  job.mask = dir + "/labels.nrrd";
  job.slabTable = dir + "/slabs.csv";
  job.labels = "Five,Six";
  obscura_test::ExpectMessage(ErrorOf([&] { RunExplodedView(job); }), { "labels.nrrd", "do not overlap the volume" });
  EXPECT_FALSE(obscura_test::FileExists(job.slabTable));
  job.labels = "Seven";
  obscura_test::ExpectMessage(ErrorOf([&] { RunExplodedView(job); }), { "labels.nrrd", "Seven" });
  job.labels = "Three";
  job.coverageMap = dir + "/coverage.png";
  obscura_test::ExpectMessage(ErrorOf([&] { RunExplodedView(job); }), { "coverageMap", "render" });
  job.render = dir + "/render.png";
  job.contextOpacity = 2.0;
  obscura_test::ExpectMessage(ErrorOf([&] { RunExplodedView(job); }), { "contextOpacity", "(0, 1]" });
  EXPECT_FALSE(obscura_test::FileExists(job.render));
  // And a good run returns the measures, writes the map beside the render, and a mask-free run keeps its results.
  job.contextOpacity = 0.0;
  const NamedResults                 results = RunExplodedView(job);
  std::map<std::string, std::string> r(results.begin(), results.end());
  for (const char * key : { "focusCoverage", "focusImageShare", "contextCoverage", "fogLevel", "contextOpacity" })
    EXPECT_EQ(r.count(key), 1u) << key;
  EXPECT_TRUE(obscura_test::FileExists(job.coverageMap));
  job.mask.clear();
  job.coverageMap.clear();
  const NamedResults plain = RunExplodedView(job);
  EXPECT_EQ(plain.size(), 10u); // the view's six and the picture's fog, span, luminance and opacity
  std::map<std::string, std::string> p(plain.begin(), plain.end());
  for (const char * key : { "fogLevel", "objectSpan", "objectLuminance", "objectOpacity" })
    EXPECT_EQ(p.count(key), 1u) << key;
}

TEST(ExplodedFocus, Ch2betHippocampiOnTheCutFaces)
{
  // The demo's exploded view: ch2bet with the AAL hippocampi, top-down, 6 slabs, 42 viewpoints, 512 x 512.
  const std::string ch2bet = obscura_test::kMricronData + "/ch2bet.nii.gz";
  const std::string aal = obscura_test::kMricronData + "/aal.nii.gz";
  if (!obscura_test::FileExists(ch2bet) || !obscura_test::FileExists(aal))
    GTEST_SKIP() << "mricron-data (ch2bet, aal) not installed";
  const std::string dir = obscura_test::ScratchDir("ExplodedFocus", "Ch2bet");
  ExplodedViewJob   job;
  job.volume = ch2bet;
  job.mask = aal;
  job.labels = "Hippocampus_L,Hippocampus_R";
  job.strategy = SlabStrategy::TopDown;
  job.slabs = 6;
  job.viewpoints = 42;
  job.render = dir + "/render-exploded.png";
  job.coverageMap = dir + "/coverage-exploded.png";
  job.slabTable = dir + "/slabs.csv";
  const NamedResults                 results = RunExplodedView(job);
  std::map<std::string, std::string> r(results.begin(), results.end());
  EXPECT_EQ(r["slabCount"], "6");

  // Every inner plane has hippocampus voxels within one voxel on both of its sides (so inside their extent).
  const VolumeType::Pointer   volume = ReadVolume(ch2bet);
  std::vector<unsigned short> selection;
  const LabelMapType::Pointer labels = LoadMask(aal, job.labels, volume, selection);
  const VolumeGeometry        g = VolumeGeometry::FromImage(volume.GetPointer());
  glm::dvec3                  axis;
  ASSERT_EQ(std::sscanf(r["axis"].c_str(), "%lf,%lf,%lf", &axis.x, &axis.y, &axis.z), 3);
  std::vector<double>             offsets;
  const std::vector<std::uint8_t> focus = SelectedVoxels(labels, selection);
  std::size_t                     i = 0;
  for (int z = 0; z < g.size[2]; ++z)
    for (int y = 0; y < g.size[1]; ++y)
      for (int x = 0; x < g.size[0]; ++x, ++i)
        if (focus[i])
          offsets.push_back(glm::dot(g.IndexToPhysical(glm::dvec3(x, y, z)) - g.centre, axis));
  std::ifstream csv(job.slabTable);
  std::string   line;
  std::getline(csv, line);
  int planes = 0;
  for (int row = 0; std::getline(csv, line); ++row)
  {
    // slab,strategy,axis_x,axis_y,axis_z,start_mm,...: the start of every slab but the first is a plane.
    std::stringstream cells(line);
    std::string       cell;
    for (int c = 0; c < 6; ++c)
      std::getline(cells, cell, ',');
    if (row == 0)
      continue;
    const double p = std::stod(cell);
    const auto   below = std::count_if(offsets.begin(), offsets.end(), [&](double o) { return o < p && o > p - 1.0; });
    const auto   above = std::count_if(offsets.begin(), offsets.end(), [&](double o) { return o > p && o < p + 1.0; });
    EXPECT_GT(below, 0) << "plane " << p;
    EXPECT_GT(above, 0) << "plane " << p;
    ++planes;
  }
  EXPECT_EQ(planes, 5);

  // The bars (see the report): the focus shows on at least half its pixels, no fog, the brain kept around it.
  EXPECT_GE(std::stod(r["focusCoverage"]), 0.5);
  EXPECT_LT(std::stod(r["fogLevel"]), 0.01);
  EXPECT_GE(std::stod(r["contextCoverage"]), 0.5);
  EXPECT_GT(std::stod(r["focusImageShare"]), 0.0);
  EXPECT_TRUE(obscura_test::FileExists(job.coverageMap));
}
