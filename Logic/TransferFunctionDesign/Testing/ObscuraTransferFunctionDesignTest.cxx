// SPDX-License-Identifier: BSD-3-Clause
// obscura-real-data: TransferFunctionDesign.Ch2HippocampusConverges
// obscura-real-data: TransferFunctionDesign.Ch2betFocusShareSmallAndLargeSegments
// Automatic transfer functions (thesis ch. 8): gradients against finite differences of the rendered objective,
// the numerical corner cases, convergence on ch2 with the aal hippocampus, the written volume property, thread
// determinism and bad inputs; the background rule, the focus share, the written appearance and its opacity scale.
#include "itkImageRegionConstIteratorWithIndex.h"
#include "itkMultiThreaderBase.h"
#include "itkRegionOfInterestImageFilter.h"
#include "obscuraTestData.h"
#include "obscuraTestErrors.h"
#include "obscuraTestVolumes.h"
#include "obscuraTransferFunctionDesignLogic.h"
#include "obscuraVolumeIO.h"
#include <gtest/gtest.h>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <iostream>

using namespace obscura;
using obscura_test::MakeVolume;

namespace
{
/** Nested shells: 4 levels 0 (outside), 1, 2, 3 (core) in a 20^3 cube. */
VolumeType::Pointer
Shells(int n = 20)
{
  return MakeVolume(n, n, n, 1.0, [n](int x, int y, int z) {
    const double c = 0.5 * (n - 1), r = std::sqrt((x - c) * (x - c) + (y - c) * (y - c) + (z - c) * (z - c));
    return r < 3 ? 3.f : r < 6 ? 2.f : r < 9 ? 1.f : 0.f;
  });
}

std::unique_ptr<TransferFunctionDesign>
Design(VolumeType::Pointer v, const std::string & target = "occurrence", int viewpoints = 6,
       const std::string & divergence = "global")
{
  TransferFunctionDesignJob job;
  job.volume = "shells";
  job.background = IntensityRange{}; // the thesis' design over every bin: these tests check its equations
  job.target = ParseTarget(target);
  job.viewpoints = viewpoints;
  job.divergence = ParseEnum<DivergenceKind>(divergence, "test", "divergence");
  return PrepareDesign(job, v);
}

/** Central finite differences of the rendered objective F (every step re-renders all viewpoints). */
std::vector<double>
FiniteDifferences(const TransferFunctionObjective & f, const std::vector<double> & alpha, double h)
{
  std::vector<double> g(alpha.size());
  for (std::size_t i = 0; i < alpha.size(); ++i)
  {
    std::vector<double> a = alpha, b = alpha;
    a[i] += h;
    b[i] -= h;
    g[i] = (f.Evaluate(a, false).objective - f.Evaluate(b, false).objective) / (2 * h);
  }
  return g;
}

double
Cosine(const std::vector<double> & a, const std::vector<double> & b)
{
  double ab = 0, aa = 0, bb = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
  {
    ab += a[i] * b[i];
    aa += a[i] * a[i];
    bb += b[i] * b[i];
  }
  return ab / std::sqrt(aa * bb);
}
} // namespace

TEST(TransferFunctionDesign, OwnLevelsTargetsAndChannel)
{
  auto d = Design(Shells(), "occurrence");
  ASSERT_TRUE(d->ownLevels);
  ASSERT_EQ(d->layout.BinCount(), 4);
  double sum = 0;
  for (double o : d->stats.occurrence)
    sum += o;
  EXPECT_EQ(sum, 8000.0);
  for (int b = 0; b < 4; ++b)
  {
    EXPECT_DOUBLE_EQ(d->layout.IntensityCentre(b), b); // every level is its bin's centre
    EXPECT_NEAR(d->target[b], d->stats.occurrence[b] / 8000.0, 1e-15);
  }
  // eq. 8.10: occurrence * (centre - lowest edge) = occ * (b + 0.5).
  auto   di = Design(Shells(), "occurrence*intensity");
  double norm = 0;
  for (int b = 0; b < 4; ++b)
    norm += d->stats.occurrence[b] * (b + 0.5);
  for (int b = 0; b < 4; ++b)
    EXPECT_NEAR(di->target[b], d->stats.occurrence[b] * (b + 0.5) / norm, 1e-15);
  // eq. 8.9: the core (max distance smallest) weighs most per voxel.
  auto dd = Design(Shells(), "depth");
  EXPECT_GT(dd->target[3] / d->stats.occurrence[3], dd->target[1] / d->stats.occurrence[1]);
  // Channel: p(b) = sum_v p(v) p(b|v) equals the pooled distribution the objective uses.
  const std::vector<double> alpha{ 0.02, 0.1, 0.2, 0.4 };
  const auto                v = d->objective.Evaluate(alpha, false);
  const auto                pv = d->objective.ViewpointDistributions(alpha);
  std::vector<double>       visV;
  double                    visAll = 0;
  for (const auto & dir : d->directions)
  {
    BinVisibilityRayCaster::Result r;
    d->caster.Cast(dir, alpha, r);
    double vis = 0;
    for (int b = 0; b < 4; ++b)
      vis += alpha[b] * r.coverage[b];
    visV.push_back(vis);
    visAll += vis;
    // Energy (sum over rays of 1 - T) equals sum_b vis(b|v) up to rounding.
    EXPECT_NEAR(r.energy, vis, 1e-9 * vis);
  }
  for (int b = 0; b < 4; ++b)
  {
    double pb = 0;
    for (std::size_t k = 0; k < pv.size(); ++k)
      pb += visV[k] / visAll * pv[k][b];
    EXPECT_NEAR(pb, v.p[b], 1e-14);
  }
}

TEST(TransferFunctionDesign, GradientsAgainstFiniteDifferencesOfTheRenderedObjective)
{
  for (const std::string divergence : { "global", "viewpoint", "euclidean" })
    for (double beta : { 0.0, 0.5 })
    {
      auto d = Design(Shells(), "occurrence", 6, divergence);
      d->objective.SetBeta(beta);
      const std::vector<double> alpha{ 0.01, 0.05, 0.1, 0.2 };
      const std::vector<double> fd = FiniteDifferences(d->objective, alpha, 1e-6);
      d->objective.SetGradientModel(GradientModel::Exact);
      const std::vector<double> exact = d->objective.Evaluate(alpha).gradient;
      d->objective.SetGradientModel(GradientModel::Thesis);
      const std::vector<double> thesis = d->objective.Evaluate(alpha).gradient;
      double                    worstExact = 0, worstThesis = 0, scale = 0;
      for (double g : fd)
        scale = std::max(scale, std::abs(g));
      for (int b = 0; b < 4; ++b)
      {
        worstExact = std::max(worstExact, std::abs(exact[b] - fd[b]) / scale);
        worstThesis = std::max(worstThesis, std::abs(thesis[b] - fd[b]) / scale);
      }
      std::cout << divergence << " beta " << beta << ": max |grad - FD| / max |FD|: exact " << worstExact
                << ", thesis (eqs. 8.16-8.26) " << worstThesis << ", cosine(thesis, FD) " << Cosine(thesis, fd)
                << std::endl;
      // The exact gradient is the derivative of the rendered objective.
      EXPECT_LT(worstExact, 1e-5) << divergence;
      // The thesis' gradient neglects the occlusion (eq. 8.18) and the 1/(1-p) renormalisation differs from the
      // exact derivative of p = e alpha / E by a factor 1/(1 - p_i): it points the same way but is not equal.
      EXPECT_GT(Cosine(thesis, fd), 0.8) << divergence;
    }
  // The thesis' gradient's expected error, as a function of opacity. Eq. 8.24 is the derivative of the model p_i =
  // e_i alpha_i / E (eq. 8.17) with the transparencies in front held fixed (eq. 8.18), divided by 1 - p_i (the
  // renormalisation K_i of eq. 8.20): the exact derivative of that model is p_i / alpha_i (log2(p_i / q_i) - D).
  // So (a) times 1 - p_i, eq. 8.24 differs from the rendered objective's derivative only by the neglected occlusion
  // d e_i / d alpha_j = O(1) against a direct term O(1 / alpha): a relative error c s + O(s^2) when every opacity is
  // scaled by s (c = 0.0626 on these shells: measured 5.66% at s = 1, 0.0626% at s = 0.01); (b) as it stands its
  // ratio to the derivative tends to 1 / (1 - p_i), a bias that does not vanish.
  auto                d = Design(Shells());
  std::vector<double> error;
  std::vector<double> biasLow; // per bin: eq. 8.24 / FD at the lowest opacities
  for (double scale : { 1.0, 0.1, 0.01, 0.001 })
  {
    std::vector<double>       alpha{ 0.01 * scale, 0.05 * scale, 0.1 * scale, 0.2 * scale };
    const auto                v = d->objective.Evaluate(alpha);
    const std::vector<double> fd = FiniteDifferences(d->objective, alpha, 1e-7 * scale);
    double                    worst = 0, top = 0;
    for (int b = 0; b < 4; ++b)
    {
      top = std::max(top, std::abs(fd[b]));
      worst = std::max(worst, std::abs(v.gradient[b] * (1 - v.p[b]) - fd[b]));
    }
    std::cout << "opacity scale " << scale << ": thesis gradient x (1 - p) vs FD, max error / max |FD| " << worst / top
              << std::endl;
    error.push_back(worst / top);
    if (scale == 0.001)
      for (int b = 0; b < 4; ++b)
      {
        biasLow.push_back(v.gradient[b] / fd[b]);
        // Bin by bin the occlusion error is relative to the bin's own |FD| (up to 0.2% here), not the largest.
        EXPECT_NEAR(biasLow[b] * (1.0 - v.p[b]), 1.0, 5e-3) << "bin " << b << ": (b), the 1 / (1 - p) bias";
      }
  }
  EXPECT_NEAR(error[0], 0.0566, 0.003);   // s = 1: 5.7%
  EXPECT_NEAR(error[2], 6.26e-4, 0.3e-4); // s = 0.01: 0.06%
  // First order in s: each tenfold cut in opacity cuts the error tenfold (9.1x from s = 1, where O(s^2) shows).
  EXPECT_NEAR(error[1] / error[2], 10.0, 0.3);
  EXPECT_NEAR(error[2] / error[3], 10.0, 0.1);
  EXPECT_GT(error[0] / error[1], 8.5);
  // The bias is real where p is large: the core bin's 1 / (1 - p) is not 1.
  EXPECT_GT(*std::max_element(biasLow.begin(), biasLow.end()), 1.05);
}

TEST(TransferFunctionDesign, ZeroOpacityLeavesZero)
{
  auto                      d = Design(Shells());
  const std::vector<double> alpha{ 0.02, 0.0, 0.1, 0.2 };
  for (GradientModel m : { GradientModel::Thesis, GradientModel::Exact })
  {
    d->objective.SetGradientModel(m);
    const auto v = d->objective.Evaluate(alpha);
    EXPECT_TRUE(std::isfinite(v.gradient[1]));
    EXPECT_LT(v.gradient[1], 0.0); // q_1 > 0 and the bin is reachable: increase it
  }
  TransferFunctionOptimizer          opt;
  TransferFunctionOptimizer::Options o;
  o.maxIterations = 1;
  opt.SetOptions(o);
  const auto r = opt.Run(d->objective, alpha);
  EXPECT_GT(r.alpha[1], 0.0);
}

TEST(TransferFunctionDesign, DominantBinNearOne)
{
  // p_0 = 1 - 1e-13: the 1/(1 - p_0) of eq. 8.24 with its sums over the other bins taken directly.
  const std::vector<double> e{ 1.0, 1e-13, 0.0 }, alpha{ 1.0, 1.0, 0.5 }, q{ 0.5, 0.25, 0.25 };
  const std::vector<double> g = DivergenceGradient(DivergenceKind::Global, e, alpha, q);
  const long double         E = 1.0L + 1e-13L, p1 = 1e-13L / E, p0 = 1.0L / E;
  // (log(p0/q0) - D) / (1 - p0) = log(p0/q0) - log(p1/q1) exactly for two visible bins.
  const long double expect = (1.0L / E) * (std::log2(p0 / 0.5L) - std::log2(p1 / 0.25L));
  EXPECT_NEAR(g[0], double(expect), 1e-9 * std::abs(double(expect)));
  for (double v : g)
    EXPECT_TRUE(std::isfinite(v));
  // Exactly 1 (nothing else visible): nothing to renormalise against, no change.
  const std::vector<double> g1 = DivergenceGradient(DivergenceKind::Global, { 1.0, 0.0, 0.0 }, alpha, q);
  EXPECT_EQ(g1[0], 0.0);
  const std::vector<double> ge = DivergenceGradient(DivergenceKind::Euclidean, e, alpha, q);
  for (double v : ge)
    EXPECT_TRUE(std::isfinite(v));
}

TEST(TransferFunctionDesign, ZeroTargetWhereVisibleIsFiniteAndDrivenToZero)
{
  const std::vector<double> p{ 0.5, 0.5 }, q{ 1.0, 0.0 };
  EXPECT_NEAR(KullbackLeibler(p, q), 0.5 * std::log2(0.5 / 1.0) + 0.5 * std::log2(0.5 / kTargetFloor), 1e-12);
  auto                d = Design(Shells());
  std::vector<double> importance{ 1, 1, 0, 1 }; // level 2 must not be seen
  d->target = BuildTarget({ TargetFactor::Occurrence }, d->stats, d->layout, importance);
  d->objective.SetTarget(d->target);
  EXPECT_EQ(d->target[2], 0.0);
  TransferFunctionOptimizer opt;
  const auto                r = opt.Run(d->objective, { 0.02, 0.05, 0.1, 0.2 });
  EXPECT_TRUE(std::isfinite(r.best.divergence));
  EXPECT_EQ(r.alpha[2], 0.0);
  EXPECT_TRUE(r.converged) << r.stopReason << " D " << r.best.divergence;
}

TEST(TransferFunctionDesign, EmptyBinsAndUnreachableTarget)
{
  // Uniform bins over [0, 3] with 8 bins: levels 0..3 fill 4 of them, the others are empty.
  TransferFunctionDesignJob job;
  job.volume = "shells";
  job.background = IntensityRange{}; // eq. 8.7 over every bin with voxels, the background's included
  job.bins = 8;
  job.target = { TargetFactor::Uniform };
  auto d = PrepareDesign(job, Shells());
  int  empty = 0;
  for (int b = 0; b < 8; ++b)
    if (d->stats.occurrence[b] == 0)
    {
      ++empty;
      EXPECT_EQ(d->target[b], 0.0); // eq. 8.7 over the bins that exist
    }
  EXPECT_EQ(empty, 4);
  TransferFunctionOptimizer opt;
  const auto                r = opt.Run(d->objective, InitialOpacities(*d, nullptr));
  for (double g : r.best.gradient)
    EXPECT_TRUE(std::isfinite(g));
  EXPECT_TRUE(r.converged) << r.stopReason;

  // Unreachable: the core hidden behind a shell that is opaque and (for this test) outside the optimisation.
  auto                u = Design(Shells());
  std::vector<double> q{ 0.0, 0.0, 0.0, 1.0 };
  u->objective.SetTarget(q);
  TransferFunctionOptimizer::Options o;
  o.maxIterations = 15;
  opt.SetOptions(o);
  const auto ru = opt.Run(u->objective, { 0.0, kMaximumOpacity, kMaximumOpacity, 0.5 });
  EXPECT_TRUE(std::isfinite(ru.best.divergence));
  EXPECT_LE(ru.best.divergence, ru.initial.divergence);
}

TEST(TransferFunctionDesign, FullyOccludedSegment)
{
  // Slot 1 = the core; the shell around it opaque: the segment's bins get no coverage at all.
  TransferFunctionDesign d;
  d.volume = Shells();
  const std::size_t n = 8000;
  d.slots.assign(n, 0);
  const float * v = d.volume->GetBufferPointer();
  for (std::size_t z = 0; z < n; ++z)
    d.slots[z] = v[z] == 3.f ? 1 : 0;
  d.layout.intensityBins = 4;
  d.layout.intensityLow = -0.5;
  d.layout.intensityWidth = 1.0;
  d.layout.slotCount = 2;
  d.caster.SetVolume(d.volume);
  d.caster.SetLayout(d.layout);
  d.caster.SetSlots(&d.slots);
  d.stats = ComputeBinStatistics(d.volume, nullptr, &d.slots, d.layout);
  EXPECT_EQ(d.stats.occurrence[4 + 3], double(std::count(v, v + n, 3.f))); // the core's voxels, all in slot 1
  EXPECT_EQ(d.stats.occurrence[3], 0.0);
  std::vector<double> importance(8, 0.2);
  importance[7] = 1.0;
  d.target = BuildTarget({ TargetFactor::Occurrence }, d.stats, d.layout, importance);
  d.objective.SetCaster(&d.caster);
  d.objective.SetViewpoints(DesignViewpoints(6));
  d.objective.SetTarget(d.target);
  std::vector<double> alpha(8, 0.0);
  alpha[1] = alpha[2] = kMaximumOpacity; // opaque shells
  alpha[7] = 0.5;
  for (GradientModel m : { GradientModel::Thesis, GradientModel::Exact })
  {
    d.objective.SetGradientModel(m);
    const auto val = d.objective.Evaluate(alpha);
    EXPECT_EQ(val.coverage[7], 0.0);
    EXPECT_EQ(SlotShares(d, val.p)[1], 0.0);
    for (double g : val.gradient)
      EXPECT_TRUE(std::isfinite(g));
    EXPECT_EQ(val.gradient[7], 0.0); // no ray reaches it: its opacity changes nothing
  }
}

TEST(TransferFunctionDesign, ViewpointDivergenceIsTheDivergenceOfThatViewAlone)
{
  // VID (eq. 8.13) = D_KL(p(B|v) || q) of one viewpoint; GID (eq. 8.12) uses p(B) = sum_v p(v) p(B|v). On a
  // spherically symmetric phantom every axis view sees the same p(B|v), so VID = GID and a VID that pooled the
  // views would pass. Here a slab of level 1 on the +x side hides an off-centre ball (levels 2, 3) from +x only.
  const int                 n = 20;
  auto                      volume = MakeVolume(n, n, n, 1.0, [](int x, int y, int z) {
    const double r = std::sqrt((x - 7.0) * (x - 7.0) + (y - 10.0) * (y - 10.0) + (z - 10.0) * (z - 10.0));
    return r < 2.5 ? 3.f : r < 5 ? 2.f : (x >= 15 && x <= 18) ? 1.f : 0.f;
  });
  const std::vector<double> alpha{ 0.01, 0.3, 0.2, 0.6 };
  TransferFunctionDesignJob job;
  job.volume = "asymmetric";
  job.background = IntensityRange{};
  job.target = ParseTarget("occurrence");
  job.viewpoints = 6; // +x, -x, +y, -y, +z, -z
  auto global = PrepareDesign(job, volume);
  ASSERT_EQ(global->layout.BinCount(), 4);
  const std::vector<double> & q = global->target;
  // The definitions applied by hand to each view's own cast: p_b = alpha_b e_b / sum_j alpha_j e_j.
  auto divergence = [&](const std::vector<double> & e) {
    double E = 0, kl = 0;
    for (int b = 0; b < 4; ++b)
      E += alpha[b] * e[b];
    for (int b = 0; b < 4; ++b)
    {
      const double p = alpha[b] * e[b] / E;
      if (p > 0)
        kl += p * std::log2(p / std::max(q[b], kTargetFloor));
    }
    return kl;
  };
  std::vector<double> pooled(4, 0.0), vid;
  for (int v = 0; v < 6; ++v)
  {
    BinVisibilityRayCaster::Result r;
    global->caster.Cast(global->directions[v], alpha, r);
    for (int b = 0; b < 4; ++b)
      pooled[b] += r.coverage[b];
    job.divergence = DivergenceKind::Viewpoint;
    job.viewpoint = v;
    const double value = PrepareDesign(job, volume)->objective.Evaluate(alpha, false).divergence;
    EXPECT_NEAR(value, divergence(r.coverage), 1e-12) << "viewpoint " << v;
    vid.push_back(value);
  }
  const double gid = global->objective.Evaluate(alpha, false).divergence;
  EXPECT_NEAR(gid, divergence(pooled), 1e-12);
  std::cout << "GID " << gid << ", VID +x " << vid[0] << ", -x " << vid[1] << ", +y " << vid[2] << std::endl;
  EXPECT_GT(std::abs(vid[0] - gid), 0.05); // the slab hides the ball from +x
  EXPECT_GT(std::abs(vid[1] - gid), 0.05);
  EXPECT_GT(std::abs(vid[0] - vid[1]), 0.1);

  // The exact gradient of the VID of +x is the derivative of that view's rendered divergence.
  job.viewpoint = 0;
  auto d = PrepareDesign(job, volume);
  d->objective.SetGradientModel(GradientModel::Exact);
  const std::vector<double> g = d->objective.Evaluate(alpha).gradient,
                            fd = FiniteDifferences(d->objective, alpha, 1e-6);
  global->objective.SetGradientModel(GradientModel::Exact);
  const std::vector<double> gGlobal = global->objective.Evaluate(alpha).gradient;
  double                    scale = 0, worst = 0, apart = 0;
  for (int b = 0; b < 4; ++b)
    scale = std::max(scale, std::abs(fd[b]));
  for (int b = 0; b < 4; ++b)
  {
    worst = std::max(worst, std::abs(g[b] - fd[b]) / scale);
    apart = std::max(apart, std::abs(gGlobal[b] - fd[b]) / scale);
  }
  EXPECT_LT(worst, 1e-5);
  EXPECT_GT(apart, 0.1); // the global gradient is not the viewpoint's
}

TEST(TransferFunctionDesign, FourThousandNinetySixBins)
{
  auto v = MakeVolume(24, 24, 24, 1.0, [](int x, int y, int z) { return float((x * 577 + y * 24 + z * 7) % 4096); });
  auto d = Design(v);
  ASSERT_TRUE(d->ownLevels);
  EXPECT_EQ(d->layout.BinCount(), 4096);
  TransferFunctionOptimizer          opt;
  TransferFunctionOptimizer::Options o;
  o.maxIterations = 30;
  opt.SetOptions(o);
  const auto r = opt.Run(d->objective, InitialOpacities(*d, nullptr));
  for (double g : r.best.gradient)
    ASSERT_TRUE(std::isfinite(g));
  EXPECT_LT(r.best.divergence, 0.5 * r.initial.divergence);
}

TEST(TransferFunctionDesign, BetaZeroAndOne)
{
  auto                      d = Design(Shells());
  TransferFunctionOptimizer opt;
  const std::vector<double> start{ 0.02, 0.05, 0.1, 0.2 };
  d->objective.SetBeta(0.0);
  const auto r0 = opt.Run(d->objective, start);
  EXPECT_TRUE(r0.converged);
  EXPECT_LE(r0.best.divergence, 0.001);
  EXPECT_DOUBLE_EQ(r0.best.objective, r0.best.divergence); // F = D at beta = 0
  d->objective.SetBeta(1.0);                               // F = -E / E_max: every reachable bin goes opaque
  const auto r1 = opt.Run(d->objective, start);
  EXPECT_GT(r1.best.energy, r0.best.energy);
  for (int b = 0; b < 4; ++b)
    EXPECT_GE(r1.alpha[b], start[b]); // dE/dalpha_i = e_i >= 0: nothing becomes more transparent
  EXPECT_GT(r1.best.energy / r1.best.maximumEnergy, 0.99);
  EXPECT_NEAR(r1.best.objective, -r1.best.energy / r1.best.maximumEnergy, 1e-12);
  d->objective.SetBeta(1.0 - 1e-9);
  const auto r2 = opt.Run(d->objective, start);
  EXPECT_TRUE(std::isfinite(r2.best.objective));
}

namespace
{
/** The optimiser on the shells from opacities where the occlusion the model neglects (eq. 8.18) is large, with eta
 * starting at the model's full correction: its first iteration already makes F worse. */
TransferFunctionOptimizer::Result
OvershootingRun(bool restart)
{
  auto                               d = Design(Shells());
  TransferFunctionOptimizer          opt;
  TransferFunctionOptimizer::Options o;
  o.initialStep = 1.0;
  o.threshold = 1e-12; // never reached: the run shows its whole trajectory
  o.maxIterations = 40;
  o.restart = restart;
  opt.SetOptions(o);
  return opt.Run(d->objective, { 0.3, 0.5, 0.7, 0.9 });
}
} // namespace

TEST(TransferFunctionDesign, RestartHalvesEveryStepExactly)
{
  // With restarts every iteration steps from the best point with the best's gradient, so after a worse iteration
  // t the step of iteration t + 1 is exactly half of t's, bin by bin (before the fix: 0.6, halved then grown by 1.2).
  const auto                  r = OvershootingRun(true);
  double                      best = r.history[0].objective;
  const std::vector<double> * bestAlpha = &r.history[0].alpha;
  int                         restarts = 0, compared = 0;
  for (std::size_t t = 1; t + 1 < r.history.size(); ++t)
  {
    if (r.history[t].objective < best)
    {
      best = r.history[t].objective;
      bestAlpha = &r.history[t].alpha;
      continue;
    }
    ++restarts;
    for (std::size_t b = 0; b < bestAlpha->size(); ++b)
    {
      const double first = r.history[t].alpha[b] - (*bestAlpha)[b];
      const double second = r.history[t + 1].alpha[b] - (*bestAlpha)[b];
      const auto   inside = [](double a) { return a > 0.0 && a < kMaximumOpacity; }; // not clamped
      // Steps below 1e-6 carry the rounding of alpha (~1e-16) into the ratio.
      if (std::abs(first) < 1e-6 || !inside(r.history[t].alpha[b]) || !inside(r.history[t + 1].alpha[b]))
        continue;
      EXPECT_NEAR(second / first, 0.5, 1e-8) << "iteration " << t + 1 << ", bin " << b;
      ++compared;
    }
  }
  ASSERT_GT(restarts, 0) << "the run never overshot: the test checks nothing";
  EXPECT_GT(compared, 0);
  EXPECT_EQ(r.alpha, *bestAlpha);
}

TEST(TransferFunctionDesign, WithoutRestartTheBestIsStillKept)
{
  // restart = false: a worse iteration is stepped from (plain steepest descent), but the result is the lowest F seen.
  const auto  r = OvershootingRun(false);
  std::size_t lowest = 0, worse = 0;
  for (std::size_t t = 1; t < r.history.size(); ++t)
  {
    worse += r.history[t].objective >= r.history[t - 1].objective;
    if (r.history[t].objective < r.history[lowest].objective)
      lowest = t;
  }
  ASSERT_GT(worse, 0u) << "the run never overshot: the test checks nothing";
  EXPECT_EQ(r.best.objective, r.history[lowest].objective);
  EXPECT_EQ(r.alpha, r.history[lowest].alpha);
  // Without the restart the iteration after a worse one does not start from the best: some step there is not the
  // restart's exact half.
  const auto withRestart = OvershootingRun(true);
  EXPECT_NE(r.history.back().alpha, withRestart.history.back().alpha);
}

TEST(TransferFunctionDesign, StallWindowStopsOnlyWhenAsked)
{
  auto d = Design(Shells());
  d->objective.SetBeta(0.5); // F has no known floor: the threshold on D is not a stop
  TransferFunctionOptimizer          opt;
  TransferFunctionOptimizer::Options o;
  o.maxIterations = 60;
  opt.SetOptions(o);
  const std::vector<double> start{ 0.02, 0.05, 0.1, 0.2 };
  const auto                stalled = opt.Run(d->objective, start);
  EXPECT_TRUE(stalled.converged);
  EXPECT_EQ(stalled.stopReason, "objective changed less than the threshold in 5 iterations");
  EXPECT_EQ(stalled.iterations % 5, 0);
  EXPECT_LT(stalled.iterations, 60);
  o.stallWindow = 0;
  opt.SetOptions(o);
  const auto capped = opt.Run(d->objective, start);
  EXPECT_FALSE(capped.converged);
  EXPECT_GT(capped.iterations, stalled.iterations);
  EXPECT_LE(capped.best.objective, stalled.best.objective); // it kept the best of a longer run
}

TEST(TransferFunctionDesign, BadOptimiserOptions)
{
  using obscura_test::ErrorOf;
  using obscura_test::ExpectMessage;
  auto d = Design(Shells());
  auto run = [&](const std::function<void(TransferFunctionOptimizer::Options &)> & edit) {
    return ErrorOf([&] {
      TransferFunctionOptimizer          opt;
      TransferFunctionOptimizer::Options o;
      edit(o);
      opt.SetOptions(o);
      opt.Run(d->objective, { 0.02, 0.05, 0.1, 0.2 });
    });
  };
  ExpectMessage(run([](auto & o) { o.stepGrowth = 0.9; }), { "step growth", "0.9", ">= 1" });
  ExpectMessage(run([](auto & o) { o.stepGrowth = std::nan(""); }), { "step growth" });
  ExpectMessage(run([](auto & o) { o.stallWindow = -1; }), { "stall window", "-1" });
  ExpectMessage(run([](auto & o) { o.pinned = { 1, 0 }; }), { "2 pinned flags for 4 bins" });
}

TEST(TransferFunctionDesign, WrittenVolumePropertyReproducesTheOpacities)
{
  auto                      d = Design(Shells());
  const std::vector<double> alpha{ 0.0, 0.25, 0.5, kMaximumOpacity };
  const std::string         dir = obscura_test::ScratchDir("TransferFunctionDesign", "vp");
  const std::string         path = dir + "/out.vp.json";
  DesignedTransferFunction(*d, alpha, TransferFunction::Ramp(0, 3)).WriteVolumePropertyJson(path);
  const TransferFunction back = TransferFunction::ReadVolumePropertyJson(path);
  EXPECT_DOUBLE_EQ(back.GetScalarOpacityUnitDistance(), d->caster.GetSampleDistance());
  const Classification c = back.BuildClassification(0.0, 3.0, 4); // at the bin centres
  for (int b = 0; b < 4; ++b)
    EXPECT_NEAR(c.opacity[b], alpha[b], 1e-7);
  const std::vector<double> again = InitialOpacities(*d, &back);
  for (int b = 0; b < 4; ++b)
    EXPECT_NEAR(again[b], alpha[b], 1e-6);
}

TEST(TransferFunctionDesign, BitIdenticalForOneAndTwoThreads)
{
  auto d = Design(Shells(24));
  d->objective.SetGradientModel(GradientModel::Exact);
  const std::vector<double> alpha{ 0.02, 0.05, 0.1, 0.2 };
  const auto                before = itk::MultiThreaderBase::GetGlobalDefaultNumberOfThreads();
  itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(1);
  const auto a = d->objective.Evaluate(alpha);
  itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(2);
  const auto b = d->objective.Evaluate(alpha);
  itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(before);
  EXPECT_EQ(std::memcmp(a.gradient.data(), b.gradient.data(), 4 * sizeof(double)), 0);
  EXPECT_EQ(std::memcmp(a.coverage.data(), b.coverage.data(), 4 * sizeof(double)), 0);
  EXPECT_EQ(a.divergence, b.divergence);
}

TEST(TransferFunctionDesign, BadInputs)
{
  using obscura_test::ErrorOf;
  using obscura_test::ExpectMessage;
  ExpectMessage(ErrorOf([] { ParseTarget("occurrence*colour"); }), { "target", "colour" });
  auto run = [](const std::function<void(TransferFunctionDesignJob &)> & edit) {
    return ErrorOf([&] {
      TransferFunctionDesignJob job;
      job.volume = "shells";
      edit(job);
      PrepareDesign(job, Shells());
    });
  };
  ExpectMessage(run([](auto & j) { j.beta = 1.5; }), { "beta" });
  ExpectMessage(run([](auto & j) { j.bins = 1; }), { "bins" });
  ExpectMessage(run([](auto & j) { j.viewpoints = 7; }), { "viewpoint" });
  ExpectMessage(run([](auto & j) { j.divergence = ParseEnum<DivergenceKind>("chi2", "test", "divergence"); }),
                { "divergence", "chi2" });
  ExpectMessage(run([](auto & j) { j.segments = ParseSegmentImportance("A=1", "segments"); }), { "segments", "mask" });
  ExpectMessage(run([](auto & j) { j.intensityImportance = ParseIntensityImportance("5=1", "intensityImportance"); }),
                { "intensityImportance", "5=1" });
  ExpectMessage(run([](auto & j) { j.target = ParseTarget("gradient"); }), { "target", "gradient bins" });
  ExpectMessage(run([](auto & j) { j.intensityImportance = ParseIntensityImportance("*=0", "intensityImportance"); }),
                { "target", "zero" });
  ExpectMessage(run([](auto & j) { j.viewpoint = 6; }), { "viewpoint", "6" });
  ExpectMessage(run([](auto & j) { j.opacityScale = 0.5; }), { "opacityScale", "0.5", "[1, 256]" });
  ExpectMessage(run([](auto & j) { j.opacityScale = std::nan(""); }), { "opacityScale" });
  ExpectMessage(run([](auto & j) { j.focusShare = 1.0; }), { "focusShare", "context vanishes" });
  if (obscura_test::FileExists(obscura_test::kMricronData + "/aal.nii.gz"))
  {
    const std::string aal = obscura_test::kMricronData + "/aal.nii.gz";
    ExpectMessage(ErrorOf([&] {
                    TransferFunctionDesignJob job;
                    job.volume = obscura_test::kMricronData + "/ch2.nii.gz";
                    job.mask = aal;
                    job.segments = ParseSegmentImportance("Hippocampus_X=1", "segments");
                    PrepareDesign(job);
                  }),
                  { "Hippocampus_X" });
    ExpectMessage(ErrorOf([&] {
                    TransferFunctionDesignJob job;
                    job.volume = obscura_test::kMricronData + "/ch2.nii.gz";
                    job.mask = aal;
                    job.segments = ParseSegmentImportance("Hippocampus_L=heavy", "segments");
                    PrepareDesign(job);
                  }),
                  { "segments", "heavy" });
  }
}

TEST(TransferFunctionDesign, Ch2HippocampusConverges)
{
  const std::string ch2 = obscura_test::kMricronData + "/ch2.nii.gz", aal = obscura_test::kMricronData + "/aal.nii.gz";
  if (!obscura_test::FileExists(ch2) || !obscura_test::FileExists(aal))
    GTEST_SKIP() << "no mricron templates";
  VolumeType::Pointer volume = ReadVolume(ch2);
  double              shares[2];
  for (int weighted = 1; weighted >= 0; --weighted)
  {
    TransferFunctionDesignJob job;
    job.volume = ch2;
    job.mask = aal;
    job.segments = ParseSegmentImportance(
      weighted ? "Hippocampus_L=1,Hippocampus_R=1,*=0.2" : "Hippocampus_L=1,Hippocampus_R=1,*=1", "segments");
    job.raySpacing = 2.0; // rays 2 voxels apart keep the test short (the bench measures the effect)
    auto d = PrepareDesign(job, volume);
    EXPECT_EQ(d->layout.slotCount, 3);
    TransferFunctionOptimizer opt;
    const auto                r = opt.Run(d->objective, InitialOpacities(*d, nullptr));
    EXPECT_TRUE(r.converged) << r.stopReason;
    EXPECT_LT(r.best.divergence, 0.001);
    const std::vector<double> s = SlotShares(*d, r.best.p);
    shares[weighted] = s[1] + s[2];
    std::cout << (weighted ? "importance 1 / 0.2" : "unweighted") << ": D " << r.initial.divergence << " -> "
              << r.best.divergence << " in " << r.iterations << " iterations, hippocampus share "
              << SlotShares(*d, r.initial.p)[1] + SlotShares(*d, r.initial.p)[2] << " -> " << shares[weighted]
              << std::endl;
  }
  EXPECT_GT(shares[1], 2.0 * shares[0]);
}

namespace
{
/** Shells with a mask: label 1 on the core (level 3), label 2 on the x < 10 half of level 2, and label 3 in the
 * table only (no voxel). */
Segmentation
ShellSegments(const VolumeType * v)
{
  Segmentation seg;
  seg.labelMap = AllocateLike<LabelMapType>(v);
  const float *    value = v->GetBufferPointer();
  unsigned short * label = seg.labelMap->GetBufferPointer();
  const int        n = static_cast<int>(v->GetLargestPossibleRegion().GetSize()[0]);
  for (std::size_t z = 0; z < v->GetLargestPossibleRegion().GetNumberOfPixels(); ++z)
    label[z] = value[z] == 3.f ? 1 : value[z] == 2.f && int(z % n) < n / 2 ? 2 : 0;
  seg.table.source = "shells-labels";
  seg.table.segments = { { "Core", 1, std::array<double, 3>{ 1.0, 0.5, 0.0 }, SegmentColorSource::LookupTable },
                         { "Half", 2, std::array<double, 3>{ 0.0, 0.6, 0.9 }, SegmentColorSource::LookupTable },
                         { "Absent", 3, std::array<double, 3>{ 0.9, 0.9, 0.0 }, SegmentColorSource::LookupTable } };
  return seg;
}

TransferFunctionDesignJob
ShellJob(const std::string & segments, std::optional<double> share)
{
  TransferFunctionDesignJob job;
  job.volume = "shells";
  job.mask = "shells-labels";
  job.segments = ParseSegmentImportance(segments, "segments");
  job.focusShare = share;
  return job;
}
} // namespace

TEST(TransferFunctionDesign, BackgroundBinsAreTheContextSlotsInRange)
{
  BinLayout L = BinLayout::Uniform(0.0, 4.0, 4); // centres 0.5, 1.5, 2.5, 3.5
  L.slotCount = 2;
  const std::vector<std::uint8_t> b = BackgroundBins(L, IntensityRange{ 0.0, 1.5 });
  EXPECT_EQ(b, (std::vector<std::uint8_t>{ 1, 1, 0, 0, 0, 0, 0, 0 }));             // slot 1 (a focus) never
  EXPECT_EQ(BackgroundBins(L, IntensityRange{}), std::vector<std::uint8_t>(8, 0)); // "none"
  EXPECT_EQ(BackgroundBins(L, IntensityRange{ 3.5, 3.5 }), (std::vector<std::uint8_t>{ 0, 0, 0, 1, 0, 0, 0, 0 }));
  // A range narrower than a bin pins the bin holding it (air at one value), also at the clamped top edge.
  EXPECT_EQ(BackgroundBins(L, IntensityRange{ 0.1, 0.2 }), (std::vector<std::uint8_t>{ 1, 0, 0, 0, 0, 0, 0, 0 }));
  EXPECT_EQ(BackgroundBins(L, IntensityRange{ 4.0, 4.0 }), (std::vector<std::uint8_t>{ 0, 0, 0, 1, 0, 0, 0, 0 }));
  EXPECT_EQ(BackgroundBins(L, IntensityRange{ 0.6, 1.6 }), (std::vector<std::uint8_t>{ 0, 1, 0, 0, 0, 0, 0, 0 }));
}

TEST(TransferFunctionDesign, BackgroundHasNoTargetAndStaysTransparent)
{
  TransferFunctionDesignJob job; // automatic: the border of the shells is level 0
  job.volume = "shells";
  auto d = PrepareDesign(job, Shells());
  ASSERT_TRUE(d->background.Found());
  EXPECT_TRUE(d->background.range.Contains(0.0));
  EXPECT_FALSE(d->background.range.Contains(1.0));
  EXPECT_EQ(d->pinned, (std::vector<std::uint8_t>{ 1, 0, 0, 0 }));
  EXPECT_EQ(d->target[0], 0.0);
  const double tissue = d->stats.occurrence[1] + d->stats.occurrence[2] + d->stats.occurrence[3];
  for (int b = 1; b < 4; ++b)
    EXPECT_NEAR(d->target[b], d->stats.occurrence[b] / tissue, 1e-15); // occurrence over the tissue only
  const DesignResult r = OptimiseDesign(*d, job, nullptr, TransferFunction::Ramp(0, 3));
  EXPECT_EQ(r.alpha0[0], 0.0);
  EXPECT_EQ(r.result.alpha[0], 0.0); // pinned, exactly
  EXPECT_EQ(r.result.best.p[0], 0.0);
  EXPECT_TRUE(r.result.converged) << r.result.stopReason;
  EXPECT_EQ(r.transferFunction.GetScalarOpacityPoints()[0].y, 0.0);
  // The user's override: no background at all, or another range.
  job.background = ParseIntensityRange("none");
  EXPECT_EQ(PrepareDesign(job, Shells())->pinned, std::vector<std::uint8_t>(4, 0));
  job.background = ParseIntensityRange("0:1");
  EXPECT_EQ(PrepareDesign(job, Shells())->pinned, (std::vector<std::uint8_t>{ 1, 1, 0, 0 }));
  // The optimiser holds pinned bins whatever their gradient, and refuses flags of the wrong length.
  TransferFunctionOptimizer          opt;
  TransferFunctionOptimizer::Options o;
  o.pinned = { 0, 0, 1, 0 };
  opt.SetOptions(o);
  EXPECT_EQ(opt.Run(d->objective, { 0.0, 0.05, 0.123, 0.2 }).alpha[2], 0.123);
  o.pinned = { 1 };
  opt.SetOptions(o);
  obscura_test::ExpectMessage(obscura_test::ErrorOf([&] {
                                opt.Run(d->objective, { 0.0, 0.1, 0.1, 0.1 });
                              }),
                              { "pinned", "4 bins" });
}

TEST(TransferFunctionDesign, BackgroundThatIsNotTheLowestIntensity)
{
  // A bright border (200, e.g. fluid around a phantom) around tissue 50 and 100 holding a dark cyst (0).
  auto                      v = MakeVolume(24, 24, 24, 1.0, [](int x, int y, int z) {
    const double r = std::sqrt((x - 11.5) * (x - 11.5) + (y - 11.5) * (y - 11.5) + (z - 11.5) * (z - 11.5));
    return r < 3 ? 0.f : r < 6 ? 100.f : r < 9 ? 50.f : 200.f;
  });
  TransferFunctionDesignJob job;
  job.volume = "bright border";
  job.bins = 4; // centres 25, 75, 125, 175 over [0, 200]: 200 falls in the last bin
  auto d = PrepareDesign(job, v);
  EXPECT_TRUE(d->background.range.Contains(200.0));
  EXPECT_FALSE(d->background.range.Contains(0.0));
  EXPECT_EQ(d->pinned, (std::vector<std::uint8_t>{ 0, 0, 0, 1 }));
  EXPECT_GT(d->target[0], 0.0); // the dark cyst is tissue
  EXPECT_EQ(d->target[3], 0.0);
  const DesignResult r = OptimiseDesign(*d, job, nullptr, TransferFunction::Ramp(0, 200));
  EXPECT_EQ(r.result.alpha[3], 0.0);
  EXPECT_EQ(r.result.best.p[3], 0.0);
  EXPECT_GT(r.result.alpha[0], 0.0);
}

TEST(TransferFunctionDesign, FocusWeightClosedForm)
{
  EXPECT_DOUBLE_EQ(FocusWeight(2.0, 6.0, 0.4), 0.4 * 6.0 / (0.6 * 2.0));
  // The share it gives: w F / (w F + C) = s.
  const double w = FocusWeight(1e-9, 1.0, 0.25);
  EXPECT_NEAR(w * 1e-9 / (w * 1e-9 + 1.0), 0.25, 1e-15);
  using obscura_test::ErrorOf;
  using obscura_test::ExpectMessage;
  ExpectMessage(ErrorOf([] { FocusWeight(1, 1, 1.0); }), { "focusShare", "context vanishes" });
  ExpectMessage(ErrorOf([] { FocusWeight(1, 1, 0.0); }), { "focusShare", "focus vanish" });
  ExpectMessage(ErrorOf([] { FocusWeight(1, 1, std::nan("")); }), { "focusShare", "outside (0, 1)" });
  ExpectMessage(ErrorOf([] { FocusWeight(0, 1, 0.5); }), { "focusShare", "focus has no target mass" });
  ExpectMessage(ErrorOf([] { FocusWeight(1, 0, 0.5); }), { "focusShare", "context has no target mass" });
}

TEST(TransferFunctionDesign, FocusShareOfTheTargetKeepsItsShape)
{
  const VolumeType::Pointer v = Shells();
  const Segmentation        seg = ShellSegments(v);
  TransferFunctionDesignJob plainJob = ShellJob("Core=1,Half=0.5,*=0.2", std::nullopt);
  plainJob.background = IntensityRange{};
  auto plain = PrepareDesign(plainJob, v, &seg);
  ASSERT_EQ(plain->layout.slotCount, 3);
  EXPECT_EQ(plain->selection, (std::vector<unsigned short>{ 1, 2 }));
  TransferFunctionDesignJob job = plainJob;
  for (double s : { 0.4, 1e-6, 0.999999 })
  {
    job.focusShare = s;
    auto d = PrepareDesign(job, v, &seg);
    EXPECT_NEAR(BinShare(d->focus, d->target), s, 1e-12);
    const double F = BinShare(plain->focus, plain->target);
    EXPECT_NEAR(d->focusWeight, s * (1 - F) / ((1 - s) * F), 1e-12 * d->focusWeight);
    // Within the focus and within the context, the target is the unsolved one rescaled by one factor each.
    const double inFocus = s / F, inContext = (1 - s) / (1 - F);
    for (int b = 0; b < d->layout.BinCount(); ++b)
      EXPECT_NEAR(d->target[b], plain->target[b] * (d->focus[b] ? inFocus : inContext), 1e-12) << b;
    // The listed weights keep their ratio (Core : Half = 1 : 0.5).
    EXPECT_DOUBLE_EQ(d->slotImportance[2] / d->slotImportance[1], 0.5);
  }
  // A listed segment of weight 0 is neither focus nor context: it keeps no target.
  job = ShellJob("Core=1,Half=0,*=1", 0.3);
  job.background = IntensityRange{};
  auto z = PrepareDesign(job, v, &seg);
  EXPECT_NEAR(BinShare(z->focus, z->target), 0.3, 1e-12);
  for (int b = 0; b < z->layout.BinCount(); ++b)
    if (z->layout.Slot(b) == 2)
    {
      EXPECT_EQ(z->target[b], 0.0);
    }
  // The design reaches it.
  job = ShellJob("Core,Half", 0.4);
  auto       d = PrepareDesign(job, v, &seg);
  const auto r = OptimiseDesign(*d, job, nullptr, TransferFunction::Ramp(0, 3));
  EXPECT_TRUE(r.result.converged) << r.result.stopReason;
  EXPECT_NEAR(BinShare(d->focus, r.result.best.p), 0.4, 0.08);
}

TEST(TransferFunctionDesign, FocusShareOnIntensityRanges)
{
  TransferFunctionDesignJob job;
  job.volume = "shells";
  job.intensityImportance = ParseIntensityImportance("3:3=1,1:1=0.1,*=0.2", "intensityImportance");
  job.focusShare = 0.3;
  auto d = PrepareDesign(job, Shells());
  EXPECT_EQ(d->focus, (std::vector<std::uint8_t>{ 0, 0, 0, 1 })); // only the range weighted above the rest
  EXPECT_NEAR(BinShare(d->focus, d->target), 0.3, 1e-12);
  // The context keeps its own ratio 0.1 : 0.2 per voxel.
  EXPECT_NEAR(d->target[1] / d->stats.occurrence[1] / (d->target[2] / d->stats.occurrence[2]), 0.5, 1e-12);
  const auto r = OptimiseDesign(*d, job, nullptr, TransferFunction::Ramp(0, 3));
  EXPECT_TRUE(r.result.converged) << r.result.stopReason;
  EXPECT_NEAR(BinShare(d->focus, r.result.best.p), 0.3, 0.06);
}

TEST(TransferFunctionDesign, FocusShareRefusals)
{
  using obscura_test::ErrorOf;
  using obscura_test::ExpectMessage;
  const VolumeType::Pointer v = Shells();
  const Segmentation        seg = ShellSegments(v);
  auto                      prepare = [&](TransferFunctionDesignJob job, const Segmentation * s) {
    return ErrorOf([&] { PrepareDesign(job, v, s); });
  };
  ExpectMessage(prepare(ShellJob("Core", 1.0), &seg), { "focusShare", "context vanishes" });
  ExpectMessage(prepare(ShellJob("Core", 0.0), &seg), { "focusShare", "focus vanish" });
  ExpectMessage(prepare(ShellJob("Core,*=0", 0.5), &seg), { "focusShare", "context has no target mass" });
  TransferFunctionDesignJob none;
  none.volume = "shells";
  none.focusShare = 0.4;
  ExpectMessage(prepare(none, nullptr), { "focusShare", "needs a focus" });
  none.intensityImportance = ParseIntensityImportance("3:3=0.1,*=0.2", "intensityImportance"); // nothing above *
  ExpectMessage(prepare(none, nullptr), { "focusShare", "needs a focus" });
  // A focus of one voxel: refused for a share, kept for explicit importances.
  Segmentation one = seg;
  one.labelMap = AllocateLike<LabelMapType>(v.GetPointer());
  one.labelMap->FillBuffer(0);
  one.labelMap->GetBufferPointer()[10 * 400 + 10 * 20 + 10] = 1;
  ExpectMessage(prepare(ShellJob("Core", 0.4), &one), { "focusShare", "1 voxel", "27" });
  EXPECT_EQ(prepare(ShellJob("Core=1,*=0.2", std::nullopt), &one), "<no error>");
  // Listed labels that are all absent from the mask.
  ExpectMessage(prepare(ShellJob("Absent", 0.4), &seg), { "shells-labels", "overlap" });
  ExpectMessage(prepare(ShellJob("Absent=1,*=0.2", std::nullopt), &seg), { "shells-labels", "overlap" });
}

TEST(TransferFunctionDesign, WrittenFunctionKeepsTheAppearanceAndColoursTheFocus)
{
  EXPECT_EQ(ScaleOpacities({ 0.0, 0.1, 0.5 }, 1.0), (std::vector<double>{ 0.0, 0.1, 0.5 }));
  EXPECT_EQ(ScaleOpacities({ 0.5 }, 1e6)[0], kMaximumOpacity);
  const std::vector<double> k2 = ScaleOpacities({ 0.0, 0.1, 0.5 }, 2.0);
  EXPECT_EQ(k2[0], 0.0);
  EXPECT_NEAR(k2[1], 0.19, 1e-15);
  EXPECT_NEAR(k2[2], 0.75, 1e-15);
  const VolumeType::Pointer v = Shells();
  const Segmentation        seg = ShellSegments(v);
  TransferFunctionDesignJob job = ShellJob("Core,Half", 0.4);
  auto                      d = PrepareDesign(job, v, &seg);
  TransferFunction          look = TransferFunction::Ramp(0, 3, 0.5, 0.8, 0.7, 0.6);
  look.SetShade(true);
  look.SetLighting({ 0.3, 0.6, 0.4, 25.0 });
  look.SetInterpolation(TransferFunction::Interpolation::Nearest);
  look.SetGradientOpacityPoints({ { 0.0, 0.2, 0.5, 0.0 }, { 2.0, 1.0, 0.5, 0.0 } });
  const std::vector<double> alpha(d->layout.BinCount(), 0.1);
  for (bool colours : { false, true })
  {
    const TransferFunction tf = WrittenTransferFunction(*d, alpha, look, colours);
    EXPECT_TRUE(tf.GetShade());
    EXPECT_EQ(tf.GetLighting(), look.GetLighting());
    EXPECT_EQ(tf.GetInterpolation(), TransferFunction::Interpolation::Nearest);
    EXPECT_EQ(tf.GetGradientOpacityPoints(), look.GetGradientOpacityPoints());
    const double         span = d->layout.intensityBins * d->layout.intensityWidth;
    const Classification c = tf.BuildClassification(d->layout.intensityLow, d->layout.intensityLow + 3 * span, 1201);
    const std::size_t    core = c.ScalarIndex(d->layout.intensityLow + span + 3.5 * d->layout.intensityWidth);
    EXPECT_NEAR(c.rgb[3 * core], colours ? 1.0 : 0.8, 1e-6); // slot 1 = Core: its table colour (1, 0.5, 0)
    EXPECT_NEAR(c.rgb[3 * core + 1], colours ? 0.5 : 0.7, 1e-6);
  }
  const LabelMapType::Pointer map = SlotMap(*d);
  EXPECT_TRUE(std::equal(d->slots.begin(), d->slots.end(), map->GetBufferPointer()));
  EXPECT_EQ(map->GetSpacing(), v->GetSpacing());
}

TEST(TransferFunctionDesign, OpacityScaleMakesTheDesignAsLegibleAsThePreset)
{
  // A faint design (0.002 per step) against an opaque appearance: the scale raises it to 0.75 of the preset's
  // luminance; an opaque design needs no scale.
  const VolumeType::Pointer v = MakeVolume(32, 32, 32, 1.0, [](int x, int y, int z) {
    const double r = std::sqrt((x - 15.5) * (x - 15.5) + (y - 15.5) * (y - 15.5) + (z - 15.5) * (z - 15.5));
    return r < 6 ? 3.f : r < 12 ? 2.f : 0.f;
  });
  TransferFunctionDesignJob job;
  job.volume = "spheres";
  auto d = PrepareDesign(job, v);
  ASSERT_TRUE(d->background.Found());
  TransferFunction preset = TransferFunction::Ramp(0, 3, 0.6);
  preset.SetShade(true);
  auto flat = [&](double alpha) { // every bin but the background's
    std::vector<double> out(d->layout.BinCount(), alpha);
    out[0] = 0.0;
    return out;
  };
  const std::vector<double> faint = flat(0.002);
  const OpacityScale        s = LegibleOpacityScale(*d, faint, preset, false, { 1, 0, 0 });
  EXPECT_GT(s.presetLuminance, 0.05);
  EXPECT_GT(s.scale, 1.0);
  EXPECT_GE(s.luminance, kLegibleLuminanceRatio * s.presetLuminance);
  EXPECT_LE(s.scale, kMaximumOpacityScale);
  // Minimal within the bisection's 5%: 5% less does not reach the bar.
  const OpacityScale below = LegibleOpacityScale(*d, ScaleOpacities(faint, s.scale / 1.06), preset, false, { 1, 0, 0 });
  EXPECT_GT(below.scale, 1.0);
  const OpacityScale one = LegibleOpacityScale(*d, flat(0.9), preset, false, { 1, 0, 0 });
  EXPECT_EQ(one.scale, 1.0);
  EXPECT_EQ(one.renders, 2);
  EXPECT_GE(one.luminance, kLegibleLuminanceRatio * one.presetLuminance);
  // The same for any thread count.
  const auto before = itk::MultiThreaderBase::GetGlobalDefaultNumberOfThreads();
  itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(1);
  const OpacityScale single = LegibleOpacityScale(*d, faint, preset, false, { 1, 0, 0 });
  itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(before);
  EXPECT_EQ(single.scale, s.scale);
  EXPECT_EQ(single.luminance, s.luminance);
  EXPECT_EQ(single.presetLuminance, s.presetLuminance);
}

namespace
{
/** A focus-share design on ch2bet: the reached share in the final p (6 viewpoints, rays 4 mm apart, samples 2 mm
 * apart: coarse, to keep the test short) and the background's p. */
void
ExpectShareReached(const VolumeType::Pointer & volume, const Segmentation & seg, const std::string & segments,
                   double share, double minVoxelShare, double maxVoxelShare)
{
  TransferFunctionDesignJob job;
  job.volume = "ch2bet";
  job.mask = seg.table.source;
  job.segments = ParseSegmentImportance(segments, "segments");
  job.focusShare = share;
  job.raySpacing = 4.0;
  job.sampleDistance = 2.0;
  job.maxIterations = 300; // the hippocampi take about 210 at this sampling (a 100-fold enrichment of the focus)
  auto         d = PrepareDesign(job, volume, &seg);
  const double voxels = double(d->slots.size());
  double       focusVoxels = 0;
  for (std::uint8_t s : d->slots)
    focusVoxels += s > 0;
  EXPECT_GT(focusVoxels / voxels, minVoxelShare);
  EXPECT_LT(focusVoxels / voxels, maxVoxelShare);
  EXPECT_NEAR(BinShare(d->focus, d->target), share, 1e-12);
  const DesignResult r = OptimiseDesign(*d, job, nullptr, TransferFunction::Ramp(0, 255));
  const double       reached = BinShare(d->focus, r.result.best.p);
  std::cout << segments << ": " << focusVoxels / voxels << " of the voxels, background " << d->background.range.lo
            << ":" << d->background.range.hi << ", share " << BinShare(d->focus, r.result.initial.p) << " -> "
            << reached << " (asked " << share << ") in " << r.result.iterations << " iterations, D "
            << r.result.best.divergence << std::endl;
  EXPECT_TRUE(r.result.converged) << r.result.stopReason;
  EXPECT_NEAR(reached, share, 0.2 * share);
  for (std::size_t b = 0; b < d->pinned.size(); ++b)
    if (d->pinned[b])
    {
      EXPECT_EQ(r.result.best.p[b], 0.0);
    }
}
} // namespace

TEST(TransferFunctionDesign, Ch2betFocusShareSmallAndLargeSegments)
{
  const std::string ch2 = obscura_test::kMricronData + "/ch2bet.nii.gz";
  const std::string aal = obscura_test::kMricronData + "/aal.nii.gz";
  if (!obscura_test::FileExists(ch2) || !obscura_test::FileExists(aal))
    GTEST_SKIP() << "no mricron templates";
  // The brain's bounding box (voxels > 0), so that half the brain is a large share of the voxels.
  const VolumeType::Pointer full = ReadVolume(ch2);
  const auto                fullSize = full->GetLargestPossibleRegion().GetSize();
  itk::Index<3>             lo{ { long(fullSize[0]), long(fullSize[1]), long(fullSize[2]) } }, hi{ { 0, 0, 0 } };
  for (itk::ImageRegionConstIteratorWithIndex<VolumeType> it(full, full->GetLargestPossibleRegion()); !it.IsAtEnd();
       ++it)
    if (it.Get() > 0.f)
      for (int a = 0; a < 3; ++a)
      {
        lo[a] = std::min(lo[a], it.GetIndex()[a]);
        hi[a] = std::max(hi[a], it.GetIndex()[a]);
      }
  itk::ImageRegion<3> box;
  box.SetIndex(lo);
  for (int a = 0; a < 3; ++a)
    box.SetSize(a, hi[a] - lo[a] + 1);
  auto crop = itk::RegionOfInterestImageFilter<VolumeType, VolumeType>::New();
  crop->SetInput(full);
  crop->SetRegionOfInterest(box);
  crop->Update();
  const VolumeType::Pointer volume = crop->GetOutput();
  Segmentation              atlas = ReadSegmentation(aal);
  atlas.table.source = aal;
  // Deep and small: the hippocampi (< 0.5% of the voxels).
  ExpectShareReached(volume, atlas, "Hippocampus_L,Hippocampus_R", 0.4, 0.0, 0.005);
  // Large: the brain's voxels left of the middle (> 20% of the voxels).
  Segmentation half;
  half.labelMap = AllocateLike<LabelMapType>(volume.GetPointer());
  const auto    size = volume->GetLargestPossibleRegion().GetSize();
  const float * v = volume->GetBufferPointer();
  for (std::size_t z = 0; z < volume->GetLargestPossibleRegion().GetNumberOfPixels(); ++z)
    half.labelMap->GetBufferPointer()[z] = v[z] > 0.f && (z % size[0]) < size[0] / 2 ? 1 : 0;
  half.table.source = "left half";
  half.table.segments = { { "Half", 1, std::nullopt, SegmentColorSource::None } };
  ExpectShareReached(volume, half, "Half", 0.4, 0.2, 1.0);
}
