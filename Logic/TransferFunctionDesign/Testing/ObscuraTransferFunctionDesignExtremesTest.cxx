// SPDX-License-Identifier: BSD-3-Clause
// The automatic transfer-function design on extreme numbers: denormal, 1e30-sized and near-float-maximum
// intensities, spacings from 1e-6 to 1e6 mm, a constant volume, a volume that is all background and a fully opaque
// start (no ray gets past its first sample).
#include "obscuraTestErrors.h"
#include "obscuraTestExtremes.h"
#include "obscuraTransferFunctionDesignLogic.h"
#include <gtest/gtest.h>
#include <cmath>

using namespace obscura;
using obscura_test::ScaledShells;

namespace
{
/** Four uniform bins over the volume's range and no background: every rule of the design is a ratio of intensities
 * or lengths, so a power-of-two intensity scale or any spacing keeps the same bins. */
TransferFunctionDesignJob
ShellJob()
{
  TransferFunctionDesignJob job;
  job.volume = "shells";
  job.bins = 4;
  job.background = IntensityRange{};
  job.maxIterations = 20;
  return job;
}

TransferFunctionOptimizer::Result
Optimise(VolumeType::Pointer volume, const TransferFunctionDesignJob & job = ShellJob())
{
  auto                               d = PrepareDesign(job, volume);
  TransferFunctionOptimizer          optimizer;
  TransferFunctionOptimizer::Options o;
  o.maxIterations = job.maxIterations;
  optimizer.SetOptions(o);
  return optimizer.Run(d->objective, InitialOpacities(*d, nullptr));
}
} // namespace

TEST(TransferFunctionDesignExtremes, PowerOfTwoIntensityScalesGiveTheSameDesignBitForBit)
{
  // Bins, target and casts are invariant under a power-of-two scale of the intensities (the bin of v is
  // (v - low) / width in double): denormal voxels (2^-140), voxels near 1e30 (2^100) and near float's maximum
  // (+-3.35e38, 2^127) give the unscaled design's opacities, divergence and iterations exactly.
  const auto reference = Optimise(ScaledShells(1.0));
  ASSERT_GT(reference.iterations, 1);
  ASSERT_TRUE(std::isfinite(reference.best.divergence));
  for (const int exponent : { -140, 100, 127 })
  {
    const auto r = Optimise(ScaledShells(std::ldexp(1.0, exponent)));
    EXPECT_EQ(r.alpha, reference.alpha) << "2^" << exponent;
    EXPECT_EQ(r.best.divergence, reference.best.divergence) << "2^" << exponent;
    EXPECT_EQ(r.iterations, reference.iterations) << "2^" << exponent;
  }
}

TEST(TransferFunctionDesignExtremes, SpacingsFromAMicrometreToAKilometreGiveTheSameDesign)
{
  // Ray spacing and sample distance follow the spacing and the opacities are per sample, so the design is the 1 mm
  // one up to the rounding of ray and sample positions: opacities within 1e-9. Rays 0.77 voxels apart: one voxel
  // apart, the outermost rays run exactly in the box's faces, where rounding alone decides whether they enter.
  TransferFunctionDesignJob job = ShellJob();
  job.raySpacing = 0.77;
  job.sampleDistance = 0.5;
  const auto reference = Optimise(ScaledShells(1.0), job);
  for (const double spacing : { 1e-6, 1e-3, 0.02, 1e3, 1e6 })
  {
    job.raySpacing = 0.77 * spacing;
    job.sampleDistance = 0.5 * spacing;
    const auto r = Optimise(ScaledShells(1.0, spacing), job);
    ASSERT_EQ(r.alpha.size(), reference.alpha.size());
    for (std::size_t b = 0; b < r.alpha.size(); ++b)
      EXPECT_NEAR(r.alpha[b], reference.alpha[b], 1e-9) << "spacing " << spacing << " bin " << b;
    EXPECT_EQ(r.iterations, reference.iterations) << spacing;
  }
}

TEST(TransferFunctionDesignExtremes, ConstantAndAllBackgroundVolumesAreOneLineErrors)
{
  using obscura_test::ErrorOf;
  using obscura_test::ExpectMessage;
  // One intensity (here float's nearest to 3e38, printed to 17 digits): no two tissues to tell apart.
  ExpectMessage(ErrorOf([] {
                  PrepareDesign(ShellJob(),
                                obscura_test::MakeVolume(6, 6, 6, 1.0, [](int, int, int) { return 3e38f; }));
                }),
                { "shells", "has one intensity only (3.0000000054977558e+38)", "nothing to tell apart" });
  // Every bin background (the user's range covers the whole volume): no bin is left to carry the target.
  ExpectMessage(ErrorOf([] {
                  TransferFunctionDesignJob job = ShellJob();
                  job.background = ParseIntensityRange("-2:2");
                  PrepareDesign(job, ScaledShells(1.0));
                }),
                { "target", "zero" });
}

TEST(TransferFunctionDesignExtremes, FullyOpaqueStartHasADefinedDesign)
{
  // Every bin at opacity 1: each ray stops at its first sample, so only the outermost bin is seen (p = 1 there, 0
  // elsewhere). The divergence, its gradient and the optimised opacities are finite (no log 0, 0/0 or 1/(1 - 1)),
  // the opacities stay in [0, 1], under both gradient models.
  for (GradientModel model : { GradientModel::Thesis, GradientModel::Exact })
  {
    TransferFunctionDesignJob job = ShellJob();
    job.gradient = model;
    auto                      d = PrepareDesign(job, ScaledShells(1.0));
    const std::vector<double> opaque(d->layout.BinCount(), 1.0);
    const auto                v = d->objective.Evaluate(opaque);
    EXPECT_TRUE(std::isfinite(v.divergence));
    for (double g : v.gradient)
      EXPECT_TRUE(std::isfinite(g));
    EXPECT_EQ(v.p[0], 1.0);
    TransferFunctionOptimizer          optimizer;
    TransferFunctionOptimizer::Options o;
    o.maxIterations = 10;
    optimizer.SetOptions(o);
    const auto r = optimizer.Run(d->objective, opaque);
    EXPECT_TRUE(std::isfinite(r.best.divergence));
    EXPECT_LE(r.best.divergence, v.divergence);
    for (double a : r.alpha)
    {
      EXPECT_GE(a, 0.0);
      EXPECT_LE(a, 1.0);
    }
  }
}

TEST(TransferFunctionDesignExtremes, OneVoxelObjectHasADefinedDesign)
{
  // One voxel of 1 in 9^3 zeros on a 0.1 x 0.1 x 10 mm grid, two bins (its own levels), no background: the target is
  // the occurrence (728 and 1 of 729), the divergence stays finite, >= 0 and at most the start's, opacities in
  // [0, 1].
  auto volume =
    obscura_test::MakeVolume(9, 9, 9, 1.0, [](int x, int y, int z) { return x == 4 && y == 4 && z == 4 ? 1.f : 0.f; });
  VolumeType::SpacingType spacing;
  spacing[0] = spacing[1] = 0.1;
  spacing[2] = 10.0;
  volume->SetSpacing(spacing);
  TransferFunctionDesignJob job = ShellJob();
  job.bins = 0;
  auto d = PrepareDesign(job, volume);
  ASSERT_EQ(d->layout.BinCount(), 2);
  EXPECT_DOUBLE_EQ(d->target[1], 1.0 / 729.0);
  const auto r = Optimise(volume, job);
  EXPECT_TRUE(std::isfinite(r.best.divergence));
  EXPECT_GE(r.best.divergence, 0.0);
  EXPECT_LE(r.best.divergence, r.initial.divergence);
  for (double a : r.alpha)
  {
    EXPECT_GE(a, 0.0);
    EXPECT_LE(a, 1.0);
  }
}
