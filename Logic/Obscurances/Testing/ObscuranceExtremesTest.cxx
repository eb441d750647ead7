// SPDX-License-Identifier: BSD-3-Clause
// Extreme numerics of volumetric obscurances and obscurance saliency (issue 33, item 2). With the intensity as the
// density, obscurances compare densities (denser occludes) and take normals from their gradient's direction, and
// the saliency is a gradient scaled by its maximum: both are invariant under scaling the volume by a power of two,
// from denormals to FLT_MAX. Closed forms on constant, background and one-voxel volumes; extreme and anisotropic
// spacings; one and two slices; a non-finite voxel.
#include "itkObscuranceSaliencyImageFilter.h"
#include "itkVolumetricObscuranceImageFilter.h"
#include "obscuraObscuranceBruteForce.h"
#include "obscuraTestExtremes.h"
#include "obscuraTestVolumes.h"
#include <gtest/gtest.h>
#include <cmath>
#include <random>

using obscura::VolumeType;
using obscura_test::MakeVolume;
using Settings = obscura_test::ObscuranceSettings;
using Domain = itk::ObscuranceEnums::Domain;
using Saliency = itk::ObscuranceSaliencyImageFilter<>;

namespace
{
std::vector<float>
Obscurance(const VolumeType * v, Domain domain = Domain::Hemisphere, double dmax = 4.0)
{
  auto f = itk::VolumetricObscuranceImageFilter<>::New();
  f->SetInput(v);
  f->SetNumberOfDirections(42);
  f->SetMaximumDistance(dmax);
  f->SetDomain(domain);
  f->Update();
  const float * o = f->GetOutput()->GetBufferPointer();
  return { o, o + v->GetLargestPossibleRegion().GetNumberOfPixels() };
}
std::vector<float>
BruteForce(const VolumeType * v, Domain domain = Domain::Hemisphere, double dmax = 4.0)
{
  Settings s;
  s.domain = domain;
  s.dmax = dmax;
  return obscura_test::BruteForce(v, s).o;
}
::testing::AssertionResult
Near(const std::vector<float> & a, const std::vector<float> & b, double tolerance)
{
  for (std::size_t i = 0; i < a.size(); ++i)
    if (!(std::fabs(double(a[i]) - double(b[i])) <= tolerance))
      return ::testing::AssertionFailure() << "voxel " << i << ": " << a[i] << " vs " << b[i];
  return ::testing::AssertionSuccess();
}
/** The saliency and its raw maximum |grad O|. */
std::pair<std::vector<float>, double>
RunSaliency(const VolumeType * v)
{
  auto f = Saliency::New();
  f->SetInput(v);
  f->Update();
  const float * s = f->GetOutput()->GetBufferPointer();
  return { { s, s + v->GetLargestPossibleRegion().GetNumberOfPixels() }, f->GetMaximumGradient() };
}
/** Levels 0 ... 4 times \p scale, or the two values +-high. */
VolumeType::Pointer
Levels(double scale, int nz = 6)
{
  return obscura_test::ScaledLevels(8, 7, nz, 5, 21, scale);
}
VolumeType::Pointer
TwoValued(float high)
{
  return obscura_test::TwoValued(8, 7, 6, high);
}
/** The fixed point of the filter (terms rounded to about 1e-8) against double sums (ObscuranceTest). */
constexpr double kFixedPoint = 2e-6;
} // namespace

// O(volume x 2^k) = O(volume) bit for bit for k = -149 (every value a denormal), 64 and 120, and +-FLT_MAX gives
// the bits of +-(2 - 2^-23), over the hemisphere and the sphere; the saliency the same within one float rounding
// (2^-23) and its raw maximum scaled by 2^k within 1e-6. Before issue 33 the saliency's raw gradient of a denormal
// volume was stored in float (a few denormal steps) and of +-FLT_MAX overflowed to infinity (every voxel 0).
TEST(ObscuranceExtremes, ScaledByAPowerOfTwoGivesTheSameResult)
{
  const auto base = Levels(1.0);
  const auto unitSaliency = RunSaliency(base);
  for (Domain domain : { Domain::Hemisphere, Domain::Sphere })
  {
    const std::vector<float> expected = Obscurance(base, domain);
    for (double scale : { 0x1p-149, 0x1p64, 0x1p120 })
      ASSERT_EQ(Obscurance(Levels(scale), domain), expected) << scale;
    ASSERT_EQ(Obscurance(TwoValued(FLT_MAX), domain), Obscurance(TwoValued(2.0f - 0x1p-23f), domain));
  }
  for (double scale : { 0x1p-149, 0x1p64, 0x1p120 })
  {
    const auto s = RunSaliency(Levels(scale));
    EXPECT_TRUE(Near(s.first, unitSaliency.first, 0x1p-23)) << scale;
    EXPECT_NEAR(s.second / scale, unitSaliency.second, 1e-6 * unitSaliency.second) << scale;
  }
  const auto high = RunSaliency(TwoValued(FLT_MAX)), unit = RunSaliency(TwoValued(2.0f - 0x1p-23f));
  EXPECT_TRUE(Near(high.first, unit.first, 0x1p-23));
  EXPECT_NEAR(high.second / 0x1p127, unit.second, 1e-6 * unit.second);
}

// A constant volume (1e30) and an all-background one (0): nothing is denser, O = 1 exactly over both domains; the
// saliency of a field without variation is 0 everywhere and its raw maximum 0.
TEST(ObscuranceExtremes, ConstantAndBackgroundVolumesGiveOneAndNoSaliency)
{
  for (float c : { 1e30f, 0.0f })
  {
    const auto v = MakeVolume(6, 5, 4, 1.0, [c](int, int, int) { return c; });
    for (Domain domain : { Domain::Hemisphere, Domain::Sphere })
      for (float o : Obscurance(v, domain))
        ASSERT_EQ(o, 1.0f);
    const auto s = RunSaliency(v);
    EXPECT_EQ(s.second, 0.0);
    for (float a : s.first)
      ASSERT_EQ(a, 0.0f);
  }
}

// One voxel of 1 in a background of 0 (7^3): the voxel itself is never occluded (O = 1), every other voxel is the
// brute-force integral of eq. 5.1; its saliency (radius 2) is exactly 0 at the voxel (every pair (k, -k) around it
// holds equal values) and beyond two voxels on any axis (no pair reaches it), 1 at its largest, in [0, 1] elsewhere.
TEST(ObscuranceExtremes, OneVoxelObjectGivesTheClosedForms)
{
  const auto v = MakeVolume(7, 7, 7, 1.0, [](int x, int y, int z) { return x == 3 && y == 3 && z == 3 ? 1.0f : 0.0f; });
  const int  centre = (3 * 7 + 3) * 7 + 3;
  for (Domain domain : { Domain::Hemisphere, Domain::Sphere })
  {
    const std::vector<float> o = Obscurance(v, domain);
    EXPECT_EQ(o[centre], 1.0f);
    EXPECT_TRUE(Near(o, BruteForce(v, domain), kFixedPoint));
  }
  const std::vector<float> s = RunSaliency(v).first;
  EXPECT_EQ(s[centre], 0.0f);
  EXPECT_EQ(*std::max_element(s.begin(), s.end()), 1.0f);
  for (int z = 0, i = 0; z < 7; ++z)
    for (int y = 0; y < 7; ++y)
      for (int x = 0; x < 7; ++x, ++i)
      {
        ASSERT_TRUE(s[i] >= 0.0f && s[i] <= 1.0f);
        if (std::max({ std::abs(x - 3), std::abs(y - 3), std::abs(z - 3) }) > 2)
        {
          ASSERT_EQ(s[i], 0.0f) << i;
        }
      }
}

// Spacings of 1e-6 ... 1e6 mm (isotropic): the distances and d_max (voxels of the smallest spacing) scale together,
// so O is that of 1 mm within the fixed point, the saliency within 1e-6 and its raw maximum (O per mm) divided by
// the spacing; on 0.1 x 0.1 x 10 mm O is the brute-force integral of eq. 5.1 (the physical distances and normals).
TEST(ObscuranceExtremes, ExtremeAndAnisotropicSpacings)
{
  const auto               base = Levels(1.0);
  const std::vector<float> unit = Obscurance(base);
  const auto               unitSaliency = RunSaliency(base);
  for (double sp : obscura_test::kExtremeSpacings)
  {
    auto v = Levels(1.0);
    obscura_test::SetSpacing(v, sp, sp, sp);
    EXPECT_TRUE(Near(Obscurance(v), unit, kFixedPoint)) << sp;
    const auto s = RunSaliency(v);
    EXPECT_TRUE(Near(s.first, unitSaliency.first, 1e-6)) << sp;
    EXPECT_NEAR(s.second * sp, unitSaliency.second, 1e-6 * unitSaliency.second) << sp;
  }
  auto v = Levels(1.0);
  obscura_test::SetSpacing(v, 0.1, 0.1, 10.0);
  for (Domain domain : { Domain::Hemisphere, Domain::Sphere })
    EXPECT_TRUE(Near(Obscurance(v, domain, 40.0), BruteForce(v, domain, 40.0), kFixedPoint));
  const std::vector<float> s = RunSaliency(v).first;
  EXPECT_EQ(*std::max_element(s.begin(), s.end()), 1.0f);
  EXPECT_TRUE(obscura_test::AllFinite(s.data(), s.size()));
}

// One- and two-slice volumes: O is the brute-force integral over both domains; the saliency, whose box repeats the
// edge slices, is finite, in [0, 1] and 1 at its largest.
TEST(ObscuranceExtremes, OneAndTwoSliceVolumes)
{
  for (int slices : { 1, 2 })
  {
    const auto v = Levels(1.0, slices);
    for (Domain domain : { Domain::Hemisphere, Domain::Sphere })
      EXPECT_TRUE(Near(Obscurance(v, domain), BruteForce(v, domain), kFixedPoint)) << slices;
    const std::vector<float> s = RunSaliency(v).first;
    EXPECT_EQ(*std::max_element(s.begin(), s.end()), 1.0f);
    for (float a : s)
      ASSERT_TRUE(a >= 0.0f && a <= 1.0f) << slices;
  }
}

// A NaN or infinite voxel: O stays in [0, 1] at every voxel (a NaN density is neither denser nor less dense than
// any other; an infinite one occludes or is occluded like the largest or least value). The saliency keeps the
// voxels whose box holds it non-finite and scales the others by the finite maximum, so they stay in [0, 1] with
// 1 at their largest (an infinite maximum made every voxel 0 before issue 33).
TEST(ObscuranceExtremes, ANonFiniteVoxel)
{
  for (float bad : { NAN, INFINITY, -INFINITY })
  {
    const auto v = MakeVolume(8, 7, 6, 1.0, [bad](int x, int y, int z) {
      return x == 3 && y == 3 && z == 2 ? bad : float((x + 2 * y + z) % 5);
    });
    for (Domain domain : { Domain::Hemisphere, Domain::Sphere })
      for (float o : Obscurance(v, domain))
        ASSERT_TRUE(o >= 0.0f && o <= 1.0f) << bad << " " << o;
    const std::vector<float> s = RunSaliency(v).first;
    float                    largest = 0.0f;
    for (int z = 0, i = 0; z < 6; ++z)
      for (int y = 0; y < 7; ++y)
        for (int x = 0; x < 8; ++x, ++i)
        {
          const bool inBox = std::abs(x - 3) <= 2 && std::abs(y - 3) <= 2 && std::abs(z - 2) <= 2;
          if (!inBox)
          {
            ASSERT_TRUE(s[i] >= 0.0f && s[i] <= 1.0f) << bad << " at " << i << ": " << s[i];
            largest = std::max(largest, s[i]);
          }
        }
    EXPECT_GT(largest, 0.0f) << bad;
  }
}
