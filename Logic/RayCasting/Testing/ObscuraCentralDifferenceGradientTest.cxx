// SPDX-License-Identifier: BSD-3-Clause
// obscura-test-links: ObscuraRayCasting ObscuraIO
// obscura-real-data: CentralDifferenceGradient.RealCtBitIdenticalToItk
// The renderer's gradient: a brute-force central difference per voxel, ITK's GradientImageFilter bit for bit, and
// the same bits for any thread count; extreme numerics (issue 33, item 2): ITK's bits and the closed forms on
// denormals, +-FLT_MAX, one voxel, extreme spacings, one and two slices and non-finite voxels.
#include "itkCentralDifferenceGradientImageFilter.h"
#include "itkGradientImageFilter.h"
#include "itkMultiThreaderBase.h"
#include "obscuraImageTypes.h"
#include "obscuraTestData.h"
#include "obscuraTestExtremes.h"
#include "obscuraTestVolumes.h"
#include "obscuraVolumeIO.h"
#include "obscuraVolumeRenderer.h"
#include <gtest/gtest.h>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>

using namespace obscura;

namespace
{
GradientImageType::Pointer
Fused(const VolumeType * volume, int threads = 0)
{
  auto filter = itk::CentralDifferenceGradientImageFilter<VolumeType, GradientImageType>::New();
  filter->SetInput(volume);
  if (threads > 0)
    filter->SetNumberOfWorkUnits(threads);
  filter->Update();
  return filter->GetOutput();
}

GradientImageType::Pointer
Itk(const VolumeType * volume)
{
  auto filter = itk::GradientImageFilter<VolumeType, float, float, GradientImageType>::New();
  filter->SetInput(volume);
  filter->Update();
  return filter->GetOutput();
}

/** Voxels whose gradients differ in any bit (memcmp: -0 and +0 differ too). */
std::size_t
DifferingVoxels(const GradientImageType * a, const GradientImageType * b)
{
  const std::size_t n = a->GetBufferedRegion().GetNumberOfPixels();
  std::size_t       differing = 0;
  for (std::size_t i = 0; i < n; ++i)
    differing += std::memcmp(&a->GetBufferPointer()[i], &b->GetBufferPointer()[i], sizeof(float) * 3) != 0;
  return differing;
}

/** Random values with zeros of both signs among them, on an anisotropic grid. */
VolumeType::Pointer
RandomVolume(int nx, int ny, int nz, unsigned seed)
{
  std::mt19937                          rng(seed);
  std::uniform_real_distribution<float> u(-100.f, 100.f);
  auto                                  v = obscura_test::MakeVolume(nx, ny, nz, 1.0, [&](int, int, int) {
    const float r = u(rng);
    return r > 80.f ? 0.f : r < -80.f ? -0.f : r;
  });
  v->SetSpacing(VolumeType::SpacingType(std::array<double, 3>{ 0.7, 1.3, 2.9 }.data()));
  return v;
}
} // namespace

TEST(CentralDifferenceGradient, EqualsABruteForceCentralDifferenceAtEveryVoxel)
{
  const int                 nx = 9, ny = 7, nz = 5;
  const VolumeType::Pointer v = RandomVolume(nx, ny, nz, 3);
  const auto                g = Fused(v);
  const double              sp[3] = { 0.7, 1.3, 2.9 };
  auto                      at = [&](int x, int y, int z) { // zero-flux Neumann: the nearest voxel inside
    return double(v->GetPixel({ { std::clamp(x, 0, nx - 1), std::clamp(y, 0, ny - 1), std::clamp(z, 0, nz - 1) } }));
  };
  double worst = 0.0;
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < nx; ++x)
      {
        const double expected[3] = { (at(x + 1, y, z) - at(x - 1, y, z)) / (2.0 * sp[0]),
                                     (at(x, y + 1, z) - at(x, y - 1, z)) / (2.0 * sp[1]),
                                     (at(x, y, z + 1) - at(x, y, z - 1)) / (2.0 * sp[2]) };
        for (int a = 0; a < 3; ++a)
        {
          const double got = g->GetPixel({ { x, y, z } })[a];
          // float coefficients and one float rounding: a few float ulps of the larger term
          worst = std::max(worst, std::abs(got - expected[a]) / (1.0 + std::abs(expected[a])));
        }
      }
  EXPECT_LT(worst, 1e-6);
  // An edge voxel gets half the one-sided difference (its outer neighbour is itself).
  EXPECT_FLOAT_EQ(g->GetPixel({ { 0, 3, 2 } })[0], float((at(1, 3, 2) - at(0, 3, 2)) / (2.0 * sp[0])));
}

TEST(CentralDifferenceGradient, BitIdenticalToItkGradientImageFilter)
{
  const VolumeType::Pointer v = RandomVolume(23, 17, 11, 5);
  EXPECT_EQ(DifferingVoxels(Fused(v), Itk(v)), 0u);
  // A rotated and flipped grid: the gradient is rotated into physical space as ITK rotates it.
  VolumeType::DirectionType d;
  const double              c = std::cos(0.3), s = std::sin(0.3);
  d(0, 0) = c, d(0, 1) = -s, d(0, 2) = 0.0;
  d(1, 0) = s, d(1, 1) = c, d(1, 2) = 0.0;
  d(2, 0) = 0.0, d(2, 1) = 0.0, d(2, 2) = -1.0;
  v->SetDirection(d);
  EXPECT_EQ(DifferingVoxels(Fused(v), Itk(v)), 0u);
}

TEST(CentralDifferenceGradient, ThinAxesAndConstantVolumes)
{
  // One voxel along z (both neighbours are the voxel itself) and two along y: ITK's numbers, and a zero z component.
  const VolumeType::Pointer thin = RandomVolume(6, 2, 1, 7);
  const auto                g = Fused(thin);
  EXPECT_EQ(DifferingVoxels(g, Itk(thin)), 0u);
  for (std::size_t i = 0; i < 12; ++i)
    EXPECT_EQ(g->GetBufferPointer()[i][2], 0.0f);
  // A constant volume has a zero gradient everywhere, +0 bits (no signed zero reaches the renderer).
  const auto flat = Fused(obscura_test::MakeVolume(5, 4, 3, 1.0, [](int, int, int) { return -3.5f; }));
  for (std::size_t i = 0; i < 60; ++i)
    for (int a = 0; a < 3; ++a)
      EXPECT_FALSE(std::signbit(flat->GetBufferPointer()[i][a]) || flat->GetBufferPointer()[i][a] != 0.0f);
}

TEST(CentralDifferenceGradient, BitIdenticalForAnyThreadCount)
{
  const VolumeType::Pointer  v = RandomVolume(31, 29, 37, 9);
  const auto                 saved = itk::MultiThreaderBase::GetGlobalDefaultNumberOfThreads();
  GradientImageType::Pointer one;
  for (int t : { 1, 2, 3, 7 })
  {
    itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(t);
    const auto g = Fused(v, t);
    if (!one)
      one = g;
    else
    {
      EXPECT_EQ(DifferingVoxels(g, one), 0u) << t << " threads";
    }
  }
  itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(saved);
}

TEST(CentralDifferenceGradient, RealCtBitIdenticalToItk)
{
  const std::string path = obscura_test::kSharedData + "/CT_AVM.nii.gz";
  if (!obscura_test::FileExists(path))
    GTEST_SKIP() << path << " is absent";
  const VolumeType::Pointer v = ReadVolume(path);
  EXPECT_EQ(DifferingVoxels(Fused(v), Itk(v)), 0u);
}

// Denormal volumes (multiples of 2^-149) and +-FLT_MAX: ITK's bits. The gradient of +-FLT_MAX neighbours at 1 mm is
// +-FLT_MAX (0.5 FLT_MAX + 0.5 FLT_MAX, summed in double): finite; the denormals' differences stay denormal, not
// flushed to 0 (2^-149 x 2 / 2 at a neighbour of a one-step voxel).
TEST(CentralDifferenceGradient, DenormalAndFloatMaxVolumesGiveItksBits)
{
  std::mt19937                       rng(13);
  std::uniform_int_distribution<int> u(-50, 50);
  const auto                         denormal =
    obscura_test::MakeVolume(7, 6, 5, 1.0, [&](int, int, int) { return u(rng) * obscura_test::kDenormal; });
  EXPECT_EQ(DifferingVoxels(Fused(denormal), Itk(denormal)), 0u);
  const auto step =
    obscura_test::MakeVolume(3, 1, 1, 1.0, [](int x, int, int) { return x == 2 ? 2 * obscura_test::kDenormal : 0.0f; });
  EXPECT_EQ(Fused(step)->GetBufferPointer()[1][0], obscura_test::kDenormal);
  const auto big =
    obscura_test::MakeVolume(7, 6, 5, 1.0, [](int x, int y, int z) { return (x + y + z) % 2 ? FLT_MAX : -FLT_MAX; });
  const auto g = Fused(big);
  EXPECT_EQ(DifferingVoxels(g, Itk(big)), 0u);
  EXPECT_TRUE(obscura_test::AllFinite(&g->GetBufferPointer()[0][0], 3 * 7 * 6 * 5));
  const auto ramp = obscura_test::MakeVolume(3, 1, 1, 1.0, [](int x, int, int) {
    return x == 0 ? -FLT_MAX : x == 2 ? FLT_MAX : 0.0f;
  });
  EXPECT_EQ(Fused(ramp)->GetBufferPointer()[1][0], FLT_MAX);
}

// A one-voxel object (1 at (3, 3, 3) of 7^3, spacing 0.1 x 0.1 x 10 mm): its six face neighbours get +-0.5 / spacing
// on their axis towards it, float(0.5 / 0.1) = 5 and float(0.5 / 10) = 0.05 (float coefficients), every other voxel
// 0; ITK's bits. A constant volume of 1e30 and an all-background one: +0 everywhere.
TEST(CentralDifferenceGradient, OneVoxelObjectConstantAndBackgroundClosedForms)
{
  auto v = obscura_test::MakeVolume(
    7, 7, 7, 1.0, [](int x, int y, int z) { return x == 3 && y == 3 && z == 3 ? 1.0f : 0.0f; });
  obscura_test::SetSpacing(v, 0.1, 0.1, 10.0);
  const auto g = Fused(v);
  EXPECT_EQ(DifferingVoxels(g, Itk(v)), 0u);
  const float coefficient[3] = { float(0.5 / 0.1), float(0.5 / 0.1), float(0.5 / 10.0) };
  for (int z = 0, i = 0; z < 7; ++z)
    for (int y = 0; y < 7; ++y)
      for (int x = 0; x < 7; ++x, ++i)
        for (int a = 0; a < 3; ++a)
        {
          const int  at[3] = { x, y, z }, other[2] = { (a + 1) % 3, (a + 2) % 3 };
          const bool neighbour = std::abs(at[a] - 3) == 1 && at[other[0]] == 3 && at[other[1]] == 3;
          ASSERT_EQ(g->GetBufferPointer()[i][a], neighbour ? (at[a] < 3 ? coefficient[a] : -coefficient[a]) : 0.0f)
            << i << " axis " << a;
        }
  for (float c : { 1e30f, 0.0f })
  {
    const auto flat = Fused(obscura_test::MakeVolume(5, 4, 3, 1.0, [c](int, int, int) { return c; }));
    for (std::size_t i = 0; i < 60; ++i)
      for (int a = 0; a < 3; ++a)
        ASSERT_FALSE(std::signbit(flat->GetBufferPointer()[i][a]) || flat->GetBufferPointer()[i][a] != 0.0f);
  }
}

// Spacings of 1e-6 ... 1e6 mm: ITK's bits, and a unit ramp along each axis has the interior gradient 1 / spacing
// within one float rounding (2 float(0.5 / s)); at 1e-6 mm with values of 1e38 the gradient (1e44) lies beyond float
// and is +inf, as ITK's (the float rounding of the double result), and the other components stay 0.
TEST(CentralDifferenceGradient, ExtremeSpacingsGiveItksBitsAndTheClosedForm)
{
  for (double s : obscura_test::kExtremeSpacings)
  {
    auto v = RandomVolume(6, 5, 4, 17);
    obscura_test::SetSpacing(v, s, s, s);
    EXPECT_EQ(DifferingVoxels(Fused(v), Itk(v)), 0u) << s;
    for (int a = 0; a < 3; ++a)
    {
      auto         ramp = obscura_test::MakeVolume(5, 5, 5, s, [a](int x, int y, int z) {
        return float(a == 0 ? x : a == 1 ? y : z);
      });
      const double got = Fused(ramp)->GetPixel({ { 2, 2, 2 } })[a];
      EXPECT_NEAR(got, 1.0 / s, 2e-7 / s) << s << " axis " << a;
    }
  }
  auto       steep = obscura_test::MakeVolume(3, 1, 1, 1e-6, [](int x, int, int) { return x * 1e38f; });
  const auto g = Fused(steep), itk = Itk(steep);
  for (int i = 0; i < 3; ++i)
  {
    EXPECT_EQ(g->GetBufferPointer()[i][0], INFINITY) << i;
    EXPECT_EQ(itk->GetBufferPointer()[i][0], INFINITY) << i;
    EXPECT_EQ(g->GetBufferPointer()[i][1], 0.0f) << i; // ITK: NaN (its rotation's 0 x inf), see the class comment
  }
}

// One- and two-slice volumes: ITK's bits; along a one-voxel axis the component is +0 (both neighbours are the voxel),
// along a two-voxel axis it is half the difference of the two slices over the spacing at both.
TEST(CentralDifferenceGradient, OneAndTwoSliceVolumes)
{
  for (int slices : { 1, 2 })
  {
    const auto v = RandomVolume(6, 5, slices, 19 + slices);
    const auto g = Fused(v);
    EXPECT_EQ(DifferingVoxels(g, Itk(v)), 0u) << slices;
    for (int i = 0; i < 30; ++i)
    {
      const double expected =
        slices == 1 ? 0.0 : (double(v->GetBufferPointer()[i + 30]) - v->GetBufferPointer()[i]) / (2 * 2.9);
      EXPECT_NEAR(g->GetBufferPointer()[i][2], expected, 1e-5 * (1 + std::abs(expected))) << i;
      EXPECT_NEAR(g->GetBufferPointer()[i + 30 * (slices - 1)][2], expected, 1e-5 * (1 + std::abs(expected))) << i;
    }
  }
}

// A NaN or infinite voxel (at (2, 2, 1)): only the components whose differences read it are non-finite, those of
// its six neighbours along their axis towards it; every other component of every voxel is finite and ITK's bits
// wherever ITK's is finite (ITK's zero centre coefficient and rotation make all components of the voxel and its
// neighbours NaN: the class comment).
TEST(CentralDifferenceGradient, ANonFiniteVoxelReachesOnlyTheComponentsThatReadIt)
{
  for (float bad : { NAN, INFINITY, -INFINITY })
  {
    const auto v = obscura_test::MakeVolume(
      6, 5, 4, 1.0, [bad](int x, int y, int z) { return x == 2 && y == 2 && z == 1 ? bad : float(x * y - z); });
    const auto g = Fused(v), itk = Itk(v);
    for (int z = 0, i = 0; z < 4; ++z)
      for (int y = 0; y < 5; ++y)
        for (int x = 0; x < 6; ++x, ++i)
          for (int a = 0; a < 3; ++a)
          {
            const int  at[3] = { x, y, z }, bad3[3] = { 2, 2, 1 };
            const bool reads = std::abs(at[a] - bad3[a]) == 1 && at[(a + 1) % 3] == bad3[(a + 1) % 3] &&
                               at[(a + 2) % 3] == bad3[(a + 2) % 3];
            const float got = g->GetBufferPointer()[i][a], expected = itk->GetBufferPointer()[i][a];
            ASSERT_EQ(std::isfinite(got), !reads) << bad << " at " << i << " axis " << a;
            if (std::isfinite(expected))
            {
              ASSERT_EQ(std::memcmp(&got, &expected, sizeof got), 0) << bad << " at " << i << " axis " << a;
            }
          }
  }
}
