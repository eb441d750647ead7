// SPDX-License-Identifier: BSD-3-Clause
// Extreme numerics of volumetric ambient occlusion (issue 33, item 2): every estimator (the CDF reconstruction,
// the Gaussian CDF, Penner's Chebyshev, the exact count) is a function of ratios of the intensities, so a volume
// scaled by a power of two must give the same bits, from denormals to FLT_MAX; closed forms on constant,
// background, one-voxel and two-valued volumes; spacings; one and two slices; a non-finite voxel.
#include "itkVolumetricAmbientOcclusionImageFilter.h"
#include "obscuraAmbientOcclusionEstimators.h"
#include "obscuraTestBoxes.h"
#include "obscuraTestExtremes.h"
#include "obscuraTestVolumes.h"
#include <gtest/gtest.h>
#include <cmath>
#include <random>

using obscura::VolumeType;
using obscura_test::MakeVolume;
using AO = itk::VolumetricAmbientOcclusionImageFilter<VolumeType>;
using Method = AO::Method;
using Neighbourhood = AO::Neighbourhood;

namespace
{
const Method kAllMethods[] = { Method::CDFReconstruction, Method::GaussianCDF, Method::Chebyshev, Method::Exact };

struct Setting
{
  Method        method;
  bool          ties;
  Neighbourhood neighbourhood;
};
/** Every method, with and without the tie correction, centred and on the tangent sphere. */
std::vector<Setting>
AllSettings()
{
  std::vector<Setting> all;
  for (Method m : kAllMethods)
    for (bool ties : { true, false })
      for (Neighbourhood n : { Neighbourhood::Centred, Neighbourhood::Tangent })
        all.push_back({ m, ties, n });
  return all;
}
std::vector<float>
Occlusion(const VolumeType * v, const Setting & s, unsigned radius = 2, double mm = 0.0, bool emulated = false)
{
  auto                  f = AO::New();
  obscura::DeviceChoice device;
  device.kernels = device.emulated = emulated;
  f->SetDevice(device);
  f->SetInput(v);
  f->SetRadius(radius);
  f->SetRadiusInMillimetres(mm);
  f->SetMethod(s.method);
  f->SetTieCorrection(s.ties);
  f->SetNeighbourhood(s.neighbourhood);
  f->Update();
  const float * out = f->GetOutput()->GetBufferPointer();
  return { out, out + v->GetLargestPossibleRegion().GetNumberOfPixels() };
}
/** Integers in [-100, 100] (with a plateau of -100, the tie value) times \p scale. */
VolumeType::Pointer
Integers(double scale, int nz = 5)
{
  std::mt19937                       rng(11);
  std::uniform_int_distribution<int> u(-130, 100);
  return MakeVolume(7, 6, nz, 1.0, [&](int, int, int) { return float(std::max(u(rng), -100) * scale); });
}
} // namespace

// VAO(p) = Pr[v <= v_p] and its estimators depend on the intensities only through ratios: the volume times 2^-149
// (every value a denormal, the smallest 2^-149), 2^64 (values to 1.8e21: spreads beyond 1.8e19, whose variance
// overflowed float to infinity before issue 33 and gave Chebyshev 0), 2^120, and +-FLT_MAX gives the same bits as
// the volume itself, for every method, tie correction and neighbourhood.
TEST(AmbientOcclusionExtremes, ScaledByAPowerOfTwoGivesTheSameBitsFromDenormalsToFloatMax)
{
  const auto base = Integers(1.0);
  for (const Setting & s : AllSettings())
  {
    const std::vector<float> expected = Occlusion(base, s);
    for (double scale : { 0x1p-149, 0x1p64, 0x1p120 })
      ASSERT_EQ(Occlusion(Integers(scale), s), expected) << int(s.method) << s.ties << int(s.neighbourhood) << scale;
  }
  // +-FLT_MAX = +-(2 - 2^-23) 2^127 against +-(2 - 2^-23): two values, the lower one tied.
  const auto high = obscura_test::TwoValued(6, 5, 4, FLT_MAX), unit = obscura_test::TwoValued(6, 5, 4, 2.0f - 0x1p-23f);
  for (const Setting & s : AllSettings())
    ASSERT_EQ(Occlusion(high, s), Occlusion(unit, s)) << int(s.method);
}

// Penner's estimate d^2 / (sigma^2 + d^2) on a checkerboard of 0 and 2e20 (spread 1e20, variance 1e40, beyond
// float): at an interior voxel of value 2e20 the box of radius 1 holds 13 high voxels of 27 (those an even number
// of steps away), so d = 14/27 2e20, sigma^2 = (13/27)(14/27)(2e20)^2 and the estimate is 14/27 (0 before issue
// 33: inf/inf); at a low voxel, below the mean, 1.
TEST(AmbientOcclusionExtremes, ChebyshevOnASpreadOf1e20IsItsClosedForm)
{
  const auto v = MakeVolume(5, 5, 5, 1.0, [](int x, int y, int z) { return (x + y + z) % 2 == 0 ? 2e20f : 0.0f; });
  const std::vector<float> o = Occlusion(v, { Method::Chebyshev, false, Neighbourhood::Centred }, 1);
  const int                centre = (2 * 5 + 2) * 5 + 2;
  EXPECT_NEAR(o[centre], 14.0 / 27, 1e-6);
  EXPECT_EQ(o[centre + 1], 1.0f);
}

// A constant volume (1e30) and an all-background one (0): nothing is denser than v_p anywhere, VAO = 1 exactly
// for every method, tie correction and neighbourhood.
TEST(AmbientOcclusionExtremes, ConstantAndAllBackgroundVolumesGiveOne)
{
  for (float c : { 1e30f, 0.0f })
    for (const Setting & s : AllSettings())
      for (float a : Occlusion(MakeVolume(6, 5, 4, 1.0, [c](int, int, int) { return c; }), s))
        ASSERT_EQ(a, 1.0f) << c << " " << int(s.method);
}

// One voxel of 1 in a background of 0 (7^3, radius 1, centred, tie correction on): at the voxel nothing is denser,
// the exact count and the CDF reconstruction give 1, Penner's bound d^2 / (sigma^2 + d^2) with d = 26/27 and
// sigma^2 = 26/729 gives 26/27; the Gaussian's rest (the voxel itself, a point mass) is found from the float tie
// share and mean 6e-7 above v_p, so it gives the tied share 26/27 rather than 1 (a rounding limit of the tie
// correction, left as it is: bounded here). At a face neighbour the exact count over the sphere of radius 1 (7
// voxels) is 6/7, the CDF and Gaussian give the tied share 26/27 (the rest lies above v_p), Chebyshev 1 (v_p below
// the mean); two voxels away (outside the box) all give 1.
TEST(AmbientOcclusionExtremes, OneVoxelObjectGivesTheClosedForms)
{
  const auto v = MakeVolume(7, 7, 7, 1.0, [](int x, int y, int z) { return x == 3 && y == 3 && z == 3 ? 1.0f : 0.0f; });
  const int  centre = (3 * 7 + 3) * 7 + 3;
  for (Method m : kAllMethods)
  {
    const std::vector<float> o = Occlusion(v, { m, true, Neighbourhood::Centred }, 1);
    if (m == Method::GaussianCDF)
    {
      EXPECT_TRUE(o[centre] >= float(26.0 / 27) && o[centre] <= 1.0f) << o[centre];
    }
    else
    {
      EXPECT_NEAR(o[centre], m == Method::Chebyshev ? 26.0 / 27 : 1.0, 1e-7) << int(m);
    }
    EXPECT_EQ(o[centre + 2], 1.0f) << int(m);
    const double face = m == Method::Exact ? 6.0 / 7 : m == Method::Chebyshev ? 1.0 : 26.0 / 27;
    EXPECT_NEAR(o[centre + 1], face, 1e-6) << int(m);
  }
}

// Spacings of 1e-6 ... 1e6 mm: a centred radius in voxels does not read the spacing (the same bits as at 1 mm),
// a radius in mm of one voxel is one voxel; on 0.1 x 0.1 x 10 mm a radius of 0.2 mm is (2, 2, 0) voxels, the same
// bits as that voxel radius. On the tangent sphere (whose normal reads the spacing) every value lies in [0, 1].
TEST(AmbientOcclusionExtremes, ExtremeAndAnisotropicSpacings)
{
  const auto base = Integers(1.0);
  for (const Setting & s : AllSettings())
  {
    const std::vector<float> unit = Occlusion(base, s, 1);
    for (double sp : obscura_test::kExtremeSpacings)
    {
      auto v = Integers(1.0);
      obscura_test::SetSpacing(v, sp, sp, sp);
      for (const std::vector<float> & o : { Occlusion(v, s, 1), Occlusion(v, s, 1, sp) })
        if (s.neighbourhood == Neighbourhood::Centred)
        {
          ASSERT_EQ(o, unit) << sp;
        }
        else
          for (float a : o)
            ASSERT_TRUE(a >= 0.0f && a <= 1.0f) << sp << " " << a;
    }
    auto v = Integers(1.0);
    obscura_test::SetSpacing(v, 0.1, 0.1, 10.0);
    auto f = AO::New();
    f->SetRadiusInMillimetres(0.2);
    ASSERT_EQ(f->GetEffectiveRadius(v), (itk::Size<3>{ { 2, 2, 0 } }));
    if (s.neighbourhood == Neighbourhood::Centred)
    {
      auto g = AO::New();
      g->SetInput(v);
      g->SetRadius(itk::Size<3>{ { 2, 2, 0 } });
      g->SetMethod(s.method);
      g->SetTieCorrection(s.ties);
      g->Update();
      const float * expected = g->GetOutput()->GetBufferPointer();
      ASSERT_EQ(Occlusion(v, s, 1, 0.2), std::vector<float>(expected, expected + 7 * 6 * 5)) << int(s.method);
    }
  }
}

// One- and two-slice volumes (radius 2, beyond their thickness): the centred box estimates are the estimator
// functions of the box statistics by their definition (truncated to the slices) within 1e-5 (float moments), the
// exact count within [0, 1], the tie correction off.
TEST(AmbientOcclusionExtremes, OneAndTwoSliceVolumesAreTheEstimatorsOfTheirBoxes)
{
  for (int slices : { 1, 2 })
  {
    const auto                           v = Integers(0.37, slices);
    const std::vector<obscura_test::Box> boxes = obscura_test::BruteForceBoxes(v, 2);
    const float *                        in = v->GetBufferPointer();
    for (Method m : kAllMethods)
    {
      const std::vector<float> o = Occlusion(v, { m, false, Neighbourhood::Centred });
      for (std::size_t i = 0; i < o.size(); ++i)
      {
        const obscura_test::Box & b = boxes[i];
        double                    expected = o[i];
        if (m == Method::CDFReconstruction)
          expected = obscura::CdfReconstructionOcclusion(in[i], b.minimum, b.maximum, b.mean);
        else if (m == Method::GaussianCDF)
          expected = obscura::GaussianOcclusion(in[i], b.mean, b.variance, true);
        else if (m == Method::Chebyshev)
          expected = obscura::ChebyshevOcclusion(in[i], b.mean, b.variance);
        ASSERT_NEAR(o[i], expected, 1e-5) << slices << " " << int(m) << " at " << i;
        ASSERT_TRUE(o[i] >= 0.0f && o[i] <= 1.0f);
      }
    }
  }
}

// A NaN or infinite voxel: every output stays in [0, 1] (the estimators clamp what its boxes make non-finite), and
// outside the boxes that hold it (radius 1) the output is within 1e-5 of the volume with that voxel at an ordinary
// value: the tie value and the flat test's scale are taken over the finite values (an infinite magnitude made every
// box flat before issue 33).
TEST(AmbientOcclusionExtremes, ANonFiniteVoxelStaysInItsBoxes)
{
  auto at = [](float bad) {
    return MakeVolume(
      7, 6, 5, 1.0, [bad](int x, int y, int z) { return x == 3 && y == 3 && z == 2 ? bad : float(x * y); });
  };
  for (Method m : kAllMethods)
    for (bool ties : { true, false })
    {
      const Setting            s{ m, ties, Neighbourhood::Centred };
      const std::vector<float> ordinary = Occlusion(at(5.0f), s, 1);
      for (float bad : { NAN, INFINITY, -INFINITY })
      {
        const std::vector<float> o = Occlusion(at(bad), s, 1);
        for (int z = 0, i = 0; z < 5; ++z)
          for (int y = 0; y < 6; ++y)
            for (int x = 0; x < 7; ++x, ++i)
            {
              ASSERT_TRUE(o[i] >= 0.0f && o[i] <= 1.0f) << bad << " " << int(m) << " at " << i;
              if (std::abs(x - 3) > 1 || std::abs(y - 3) > 1 || std::abs(z - 2) > 1)
              {
                ASSERT_NEAR(o[i], ordinary[i], 1e-5) << bad << " " << int(m) << ties << " at " << i;
              }
            }
      }
    }
}

// The kernels' path (emulated on the CPU, as a GPU runs them; the exact count stays on the threads) on the
// denormal, 2^64 and +-FLT_MAX volumes and one with a NaN voxel: the same bits as the threads.
TEST(AmbientOcclusionExtremes, TheKernelsGiveTheThreadsBitsOnExtremeVolumes)
{
  auto nanVoxel = Integers(1.0);
  nanVoxel->GetBufferPointer()[100] = NAN;
  for (const auto & v : { Integers(0x1p-149), Integers(0x1p64), obscura_test::TwoValued(7, 6, 5, FLT_MAX), nanVoxel })
    for (const Setting & s : AllSettings())
      if (s.method != Method::Exact)
      {
        ASSERT_EQ(Occlusion(v, s, 2, 0.0, true), Occlusion(v, s)) << int(s.method) << s.ties << int(s.neighbourhood);
      }
}
