// SPDX-License-Identifier: BSD-3-Clause
// obscura-test-links: ObscuraCh7SpatialImportance
// Extreme numerics of the separable filters (issue 33, item 2): the clamped Gaussian, the spatial importance map,
// the box minimum/maximum and the box moments on denormal volumes, intensities near +-FLT_MAX and of 1e19 and more,
// constant and all-background volumes, a one-voxel object, extreme and anisotropic spacings and one- and two-slice
// volumes, each against its definition computed here in double (a triple sum over the box, no separable pass).
#include "itkBoxMeanVarianceImageFilter.h"
#include "itkBoxMinimumMaximumImageFilter.h"
#include "itkClampedGaussianImageFilter.h"
#include "itkSpatialImportanceImageFilter.h"
#include "obscuraTestBoxes.h"
#include "obscuraTestExtremes.h"
#include "obscuraTestVolumes.h"
#include <gtest/gtest.h>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>

using obscura::VolumeType;
using obscura_test::kDenormal;
using obscura_test::Box;
using obscura_test::BruteForceBoxes;
using obscura_test::MakeVolume;
using Gaussian = itk::ClampedGaussianImageFilter<VolumeType>;
using Importance = itk::SpatialImportanceImageFilter<VolumeType>;
using MinMax = itk::BoxMinimumMaximumImageFilter<VolumeType>;
using Moments = itk::BoxMeanVarianceImageFilter<VolumeType>;

namespace
{
/** G*V by its definition: the triple sum over the (2R+1)^3 taps of the product of the filter's 1D weights (sampled
 * at voxel centres, normalised), neighbours clamped to the volume, in double. */
std::vector<double>
BruteForceGaussian(const VolumeType * v, int r)
{
  const auto               s = v->GetLargestPossibleRegion().GetSize();
  const long               n[3] = { long(s[0]), long(s[1]), long(s[2]) };
  const std::vector<float> w = obscura::separable::GaussianHalfKernel(r);
  const float *            in = v->GetBufferPointer();
  auto                     clamp = [](long q, long m) { return std::min(std::max(q, 0L), m - 1); };
  std::vector<double>      out;
  for (long z = 0; z < n[2]; ++z)
    for (long y = 0; y < n[1]; ++y)
      for (long x = 0; x < n[0]; ++x)
      {
        double sum = 0;
        for (long k = -r; k <= r; ++k)
          for (long j = -r; j <= r; ++j)
            for (long i = -r; i <= r; ++i)
              sum += double(w[std::abs(i)]) * w[std::abs(j)] * w[std::abs(k)] *
                     in[(clamp(z + k, n[2]) * n[1] + clamp(y + j, n[1])) * n[0] + clamp(x + i, n[0])];
        out.push_back(sum);
      }
  return out;
}

struct Outputs
{
  std::vector<float> gaussian, importance, minimum, maximum, mean, variance;
};
template <class F>
std::vector<float>
Buffer(F & f, unsigned i)
{
  const auto * image = f->GetOutput(i);
  return { image->GetBufferPointer(),
           image->GetBufferPointer() + image->GetLargestPossibleRegion().GetNumberOfPixels() };
}
/** All four filters of radius r (voxels), or of radius mm millimetres when mm > 0; on the CPU threads, or through
 * the CUDA kernels emulated on the CPU (\p emulated). */
Outputs
RunAll(const VolumeType * v, unsigned r, double mm = 0.0, bool emulated = false)
{
  Outputs               o;
  obscura::DeviceChoice device;
  device.kernels = device.emulated = emulated;
  auto run = [&](auto f) {
    f->SetInput(v);
    f->SetRadius(r);
    f->SetRadiusInMillimetres(mm);
    f->SetDevice(device);
    f->Update();
    return f;
  };
  auto g = run(Gaussian::New());
  o.gaussian = Buffer(g, 0);
  auto s = run(Importance::New());
  o.importance = Buffer(s, 0);
  auto b = run(MinMax::New());
  o.minimum = Buffer(b, 0);
  o.maximum = Buffer(b, 1);
  auto m = run(Moments::New());
  o.mean = Buffer(m, 0);
  o.variance = Buffer(m, 1);
  return o;
}
/** Every output against the definitions: the minimum and maximum exactly, the mean and G*V within
 * \p tolerance times the largest magnitude of the volume (float accumulation), G*V - V within twice that, the
 * variance within \p tolerance relative (or \p floor absolute), saturated at FLT_MAX when beyond float. */
void
ExpectDefinitions(const VolumeType * v, unsigned r, double tolerance, double floor = 0.0)
{
  const Outputs             o = RunAll(v, r);
  const std::vector<Box>    boxes = BruteForceBoxes(v, int(r));
  const std::vector<double> blur = BruteForceGaussian(v, int(r));
  const float *             in = v->GetBufferPointer();
  double                    big = 0;
  for (std::size_t i = 0; i < boxes.size(); ++i)
    big = std::max(big, std::fabs(double(in[i])));
  const double scale = tolerance * big + floor;
  for (std::size_t i = 0; i < boxes.size(); ++i)
  {
    const Box & b = boxes[i];
    ASSERT_EQ(o.minimum[i], float(b.minimum)) << i;
    ASSERT_EQ(o.maximum[i], float(b.maximum)) << i;
    ASSERT_NEAR(o.mean[i], b.mean, scale) << i;
    ASSERT_NEAR(o.gaussian[i], blur[i], scale) << i;
    const double difference = std::clamp(blur[i] - in[i], -double(FLT_MAX), double(FLT_MAX));
    ASSERT_NEAR(o.importance[i], difference, 2 * scale) << i;
    const double variance = std::min(b.variance, double(FLT_MAX));
    ASSERT_GE(o.variance[i], 0.0f) << i;
    ASSERT_NEAR(o.variance[i], variance, tolerance * variance + floor * floor + double(kDenormal)) << i;
  }
}
VolumeType::Pointer
Random(int nx, int ny, int nz, unsigned seed, const std::function<float(double)> & f)
{
  std::mt19937                           rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  return MakeVolume(nx, ny, nz, 1.0, [&](int, int, int) { return f(u(rng)); });
}
} // namespace

// Multiples of the smallest denormal (0 ... 255 x 2^-149): min and max exact, the mean and G*V within one denormal
// step (the volume is scaled into float's normal range and back: one rounding), the variance (~1e-86, below
// 2^-149) is 0: a denormal volume must not be flushed to zero nor give NaN. Before issue 33 each product of a
// weight and a denormal rounded to a multiple of 2^-149, several steps in all.
TEST(SeparableExtremes, DenormalVolumeGivesItsDefinitionsToTheDenormalStep)
{
  const auto v = Random(7, 6, 5, 1, [](double u) { return float(std::floor(128 * (u + 1))) * kDenormal; });
  ExpectDefinitions(v, 1, 0.0, double(kDenormal));
  const Outputs o = RunAll(v, 1);
  EXPECT_GT(*std::max_element(o.gaussian.begin(), o.gaussian.end()), 0.0f); // not flushed to zero
  for (float s : o.variance)
    ASSERT_EQ(s, 0.0f);
}

// Intensities of +-FLT_MAX (3.4e38, random signs) and a constant FLT_MAX volume: G*V and the box mean stay finite
// and within 1e-6 of FLT_MAX of their double definitions, G*V - V (up to 2 FLT_MAX) saturates at +-FLT_MAX, the
// variance (~1e76) saturates at FLT_MAX. Before issue 33, the pair sums of the Gaussian and the mean's float
// deviation overflowed to infinity, and the variance to infinity.
TEST(SeparableExtremes, IntensitiesNearFloatMaxStayFiniteAndSaturate)
{
  const auto signs = Random(6, 5, 4, 2, [](double u) { return u < 0 ? -FLT_MAX : FLT_MAX; });
  ExpectDefinitions(signs, 1, 1e-6);
  const Outputs o = RunAll(signs, 1);
  EXPECT_TRUE(obscura_test::AllFinite(o.gaussian.data(), o.gaussian.size()));
  EXPECT_TRUE(obscura_test::AllFinite(o.importance.data(), o.importance.size()));
  EXPECT_TRUE(obscura_test::AllFinite(o.mean.data(), o.mean.size()));
  for (std::size_t i = 0; i < o.variance.size(); ++i) // a box holding both signs: variance ~1e76
    ASSERT_EQ(o.variance[i], o.minimum[i] < o.maximum[i] ? FLT_MAX : 0.0f) << i;
  const Outputs flat = RunAll(MakeVolume(5, 4, 3, 1.0, [](int, int, int) { return FLT_MAX; }), 2);
  for (std::size_t i = 0; i < flat.mean.size(); ++i)
  {
    ASSERT_NEAR(flat.gaussian[i], FLT_MAX, 1e-6 * FLT_MAX) << i;
    ASSERT_LE(std::fabs(flat.importance[i]), 1e-6 * FLT_MAX) << i;
    ASSERT_EQ(flat.mean[i], FLT_MAX) << i;
    ASSERT_EQ(flat.variance[i], 0.0f) << i;
  }
}

// Spreads of 1e19 and more through the moments: values in +-2^64 (1.8e19, variance ~1e38, within float), and
// values of +-1e20 (variance ~1e40: saturated at FLT_MAX) and of 1e30 + +-1e29 (variance ~3e57, FLT_MAX). The
// variance within 1e-5 relative of its two-pass double definition below FLT_MAX. Before issue 33 a spread above
// 1.8e19 made the stored variance infinite (Chebyshev's estimate then gave 0).
TEST(SeparableExtremes, MomentsOfSpreadsOf1e19AndMoreKeepTheirDefinition)
{
  ExpectDefinitions(Random(7, 6, 5, 3, [](double u) { return float(u * 0x1p64); }), 2, 1e-5);
  ExpectDefinitions(Random(7, 6, 5, 4, [](double u) { return float(u * 1e20); }), 1, 1e-5);
  ExpectDefinitions(Random(6, 6, 6, 5, [](double u) { return float(1e30 + u * 1e29); }), 1, 1e-5);
  // A shifted volume (values 3e20 +- 1e19, variance ~3e37): the moments of the scaled volume scaled back.
  ExpectDefinitions(Random(6, 5, 4, 6, [](double u) { return float(3e20 + u * 1e19); }), 1, 1e-5);
}

// A constant volume c = 7.3 (and c = -1e-30): min = max = mean = c exactly, the variance exactly 0, G*V within 1e-6
// of c (float weights summing to 1 within rounding), G*V - V within 1e-6 |c| of 0.
TEST(SeparableExtremes, ConstantVolumeGivesItsValueAndZeroVariance)
{
  for (float c : { 7.3f, -1e-30f })
  {
    const Outputs o = RunAll(MakeVolume(6, 5, 4, 1.0, [c](int, int, int) { return c; }), 2);
    for (std::size_t i = 0; i < o.mean.size(); ++i)
    {
      ASSERT_EQ(o.minimum[i], c);
      ASSERT_EQ(o.maximum[i], c);
      ASSERT_EQ(o.mean[i], c);
      ASSERT_EQ(o.variance[i], 0.0f);
      ASSERT_NEAR(o.gaussian[i], c, 1e-6 * std::fabs(c));
      ASSERT_NEAR(o.importance[i], 0.0, 1e-6 * std::fabs(c));
    }
  }
}

// An all-background volume (every voxel 0): every output exactly 0, no NaN from 0/0 anywhere.
TEST(SeparableExtremes, AllBackgroundVolumeGivesZeroEverywhere)
{
  const Outputs o = RunAll(MakeVolume(5, 4, 3, 1.0, [](int, int, int) { return 0.0f; }), 1);
  for (const auto * out : { &o.gaussian, &o.importance, &o.minimum, &o.maximum, &o.mean, &o.variance })
    for (float s : *out)
      ASSERT_EQ(s, 0.0f);
}

// One voxel of 1 in a background of 0 (7^3, at the centre; radius 1): the definitions at every voxel; at the
// voxel's 26 neighbours the box mean is 1/27 and the variance 1/27 - 1/729 = 26/729, G*V at the voxel is w0^3.
TEST(SeparableExtremes, OneVoxelObjectGivesTheClosedForms)
{
  const auto v = MakeVolume(7, 7, 7, 1.0, [](int x, int y, int z) { return x == 3 && y == 3 && z == 3 ? 1.0f : 0.0f; });
  ExpectDefinitions(v, 1, 1e-6);
  const Outputs o = RunAll(v, 1);
  const float   w0 = obscura::separable::GaussianHalfKernel(1)[0];
  const int     centre = (3 * 7 + 3) * 7 + 3;
  EXPECT_NEAR(o.gaussian[centre], double(w0) * w0 * w0, 1e-7);
  EXPECT_NEAR(o.mean[centre + 1], 1.0 / 27, 1e-7);
  EXPECT_NEAR(o.variance[centre + 1], 26.0 / 729, 1e-7);
  EXPECT_EQ(o.maximum[centre + 7 * 7 + 7 + 1], 1.0f); // the corner neighbour (1, 1, 1) away
  EXPECT_EQ(o.maximum[centre + 2], 0.0f);             // two voxels away: outside the box
}

// Spacings of 1e-6, 1e-3, 1e3 and 1e6 mm and 0.1 x 0.1 x 10 mm: a radius in voxels does not depend on the spacing
// (the same bits as at 1 mm); a radius in millimetres of two voxels of the smallest spacing is 2 voxels on those
// axes and round(0.2 / 10) = 0 on the 10 mm axis, which the filters then leave unfiltered: the same bits as the
// voxel radius (2, 2, 0).
TEST(SeparableExtremes, ExtremeAndAnisotropicSpacingsGiveTheVoxelRadiusResult)
{
  const auto    v = Random(6, 5, 4, 7, [](double u) { return float(100 * u); });
  const Outputs unit = RunAll(v, 1);
  for (double s : obscura_test::kExtremeSpacings)
  {
    auto          w = MakeVolume(6, 5, 4, s, [&](int x, int y, int z) { return v->GetPixel({ { x, y, z } }); });
    const Outputs o = RunAll(w, 1), mm = RunAll(w, 1, 1.0 * s);
    for (const auto & r : { o, mm })
    {
      EXPECT_EQ(r.gaussian, unit.gaussian) << s;
      EXPECT_EQ(r.importance, unit.importance) << s;
      EXPECT_EQ(r.mean, unit.mean) << s;
      EXPECT_EQ(r.variance, unit.variance) << s;
      EXPECT_EQ(r.minimum, unit.minimum) << s;
    }
  }
  obscura_test::SetSpacing(v, 0.1, 0.1, 10.0);
  auto r = MinMax::New();
  r->SetInput(v);
  r->SetRadiusInMillimetres(0.2);
  EXPECT_EQ(r->GetEffectiveRadius(v)[2], 0u);
  auto byVoxels = [&](auto f) {
    f->SetInput(v);
    f->SetRadius(itk::Size<3>{ { 2, 2, 0 } });
    f->Update();
    return Buffer(f, 0);
  };
  auto byMm = [&](auto f) {
    f->SetInput(v);
    f->SetRadiusInMillimetres(0.2);
    f->Update();
    return Buffer(f, 0);
  };
  EXPECT_EQ(byMm(Gaussian::New()), byVoxels(Gaussian::New()));
  EXPECT_EQ(byMm(Moments::New()), byVoxels(Moments::New()));
  EXPECT_EQ(byMm(MinMax::New()), byVoxels(MinMax::New()));
}

// One- and two-slice volumes (and a one-voxel-thick column): the box is truncated to the slices and the Gaussian
// clamps to them, so the definitions hold at every voxel, for a radius of 2 beyond the volume's thickness.
TEST(SeparableExtremes, OneAndTwoSliceVolumesKeepTheirDefinitions)
{
  for (int slices : { 1, 2 })
    ExpectDefinitions(Random(6, 5, slices, 8 + slices, [](double u) { return float(50 * u); }), 2, 1e-6);
  ExpectDefinitions(Random(1, 1, 6, 10, [](double u) { return float(50 * u); }), 2, 1e-6);
}
// A NaN or an infinite voxel (at (3, 3, 2) of 7 x 6 x 5, radius 1) makes the outputs of exactly the 27 boxes that
// hold it non-finite (the minimum stays finite beside +inf), and leaves every other voxel's output finite: the
// Gaussian and the minimum/maximum the same bits as with that voxel 0, the moments within 1e-6 of them. Before
// issue 33 the moments' shift by the slice mean spread it over the whole volume (every mean NaN, every variance
// 0), and the minimum/maximum kept a NaN only where it was the first operand of a block.
TEST(SeparableExtremes, ANonFiniteVoxelSpoilsOnlyTheBoxesHoldingIt)
{
  auto at = [](float bad) {
    return MakeVolume(
      7, 6, 5, 1.0, [bad](int x, int y, int z) { return x == 3 && y == 3 && z == 2 ? bad : float(x + y); });
  };
  const Outputs zero = RunAll(at(0.0f), 1);
  for (float bad : { NAN, INFINITY, -INFINITY })
  {
    const Outputs o = RunAll(at(bad), 1);
    for (int z = 0, i = 0; z < 5; ++z)
      for (int y = 0; y < 6; ++y)
        for (int x = 0; x < 7; ++x, ++i)
        {
          const bool inBox = std::abs(x - 3) <= 1 && std::abs(y - 3) <= 1 && std::abs(z - 2) <= 1;
          ASSERT_EQ(std::isfinite(o.gaussian[i]), !inBox) << bad << " at " << i;
          ASSERT_EQ(std::isfinite(o.importance[i]), !inBox) << i;
          ASSERT_EQ(std::isfinite(o.mean[i]), !inBox) << i;
          ASSERT_EQ(std::isfinite(o.variance[i]), !inBox) << i;
          ASSERT_EQ(std::isfinite(o.minimum[i]), !inBox || bad > 0) << i;
          ASSERT_EQ(std::isfinite(o.maximum[i]), !inBox || bad < 0) << i;
          if (inBox)
            continue;
          ASSERT_EQ(o.gaussian[i], zero.gaussian[i]) << i;
          ASSERT_EQ(o.minimum[i], zero.minimum[i]) << i;
          ASSERT_EQ(o.maximum[i], zero.maximum[i]) << i;
          ASSERT_NEAR(o.mean[i], zero.mean[i], 1e-6 * 11) << i;
          ASSERT_NEAR(o.variance[i], zero.variance[i], 1e-6 * 121) << i;
        }
  }
}
// A radius of 1 mm on a 1e-6 mm grid is a million voxels: beyond the volume every box is the whole volume, so the
// box minimum/maximum and moments are those of the whole volume (the brute force of radius 6), computed with the
// radius cut to the volume's extent (the passes' memory grew with the radius: about 7 GB for this 120-voxel volume
// before issue 33).
TEST(SeparableExtremes, ARadiusFarBeyondTheVolumeIsTheWholeVolume)
{
  const auto v = Random(6, 5, 4, 12, [](double u) { return float(10 * u); });
  obscura_test::SetSpacing(v, 1e-6, 1e-6, 1e-6);
  const std::vector<Box> whole = BruteForceBoxes(v, 6);
  auto                   minMax = MinMax::New();
  minMax->SetInput(v);
  minMax->SetRadiusInMillimetres(1.0);
  minMax->Update();
  EXPECT_EQ(minMax->GetEffectiveRadius(v)[0], 1000000u);
  auto moments = Moments::New();
  moments->SetInput(v);
  moments->SetRadiusInMillimetres(1.0);
  moments->Update();
  for (std::size_t i = 0; i < whole.size(); ++i)
  {
    ASSERT_EQ(minMax->GetMinimumOutput()->GetBufferPointer()[i], float(whole[i].minimum));
    ASSERT_EQ(minMax->GetMaximumOutput()->GetBufferPointer()[i], float(whole[i].maximum));
    ASSERT_NEAR(moments->GetMeanOutput()->GetBufferPointer()[i], whole[i].mean, 1e-5);
    ASSERT_NEAR(moments->GetVarianceOutput()->GetBufferPointer()[i], whole[i].variance, 1e-5 * whole[i].variance);
  }
}

// The kernels' path (emulated on the CPU, as a GPU runs them) on the denormal, +-FLT_MAX, spread-of-1e20 and
// non-finite volumes: the same bits as the threads (the scaling and the finite references are the filters' and the
// kernels' own, shared by both paths).
TEST(SeparableExtremes, TheKernelsGiveTheThreadsBitsOnExtremeVolumes)
{
  auto bits = [](const std::vector<float> & a, const std::vector<float> & b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
  };
  const auto nanVoxel =
    MakeVolume(7, 6, 5, 1.0, [](int x, int y, int z) { return x == 3 && y == 3 ? NAN : float(x + z); });
  for (const auto & v : { Random(7, 6, 5, 1, [](double u) { return float(std::floor(128 * (u + 1))) * kDenormal; }),
                          Random(6, 5, 4, 2, [](double u) { return u < 0 ? -FLT_MAX : FLT_MAX; }),
                          Random(7, 6, 5, 4, [](double u) { return float(u * 1e20); }),
                          nanVoxel })
  {
    const Outputs cpu = RunAll(v, 1), kernels = RunAll(v, 1, 0.0, true);
    EXPECT_TRUE(bits(cpu.gaussian, kernels.gaussian));
    EXPECT_TRUE(bits(cpu.importance, kernels.importance));
    EXPECT_TRUE(bits(cpu.minimum, kernels.minimum));
    EXPECT_TRUE(bits(cpu.maximum, kernels.maximum));
    EXPECT_TRUE(bits(cpu.mean, kernels.mean));
    EXPECT_TRUE(bits(cpu.variance, kernels.variance));
  }
}
