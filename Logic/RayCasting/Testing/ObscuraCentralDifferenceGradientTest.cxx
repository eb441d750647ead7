// SPDX-License-Identifier: BSD-3-Clause
// obscura-test-links: ObscuraRayCasting ObscuraIO
// obscura-real-data: CentralDifferenceGradient.RealCtBitIdenticalToItk
// The renderer's gradient: a brute-force central difference per voxel, ITK's GradientImageFilter bit for bit, and
// the same bits for any thread count.
#include "itkCentralDifferenceGradientImageFilter.h"
#include "itkGradientImageFilter.h"
#include "itkMultiThreaderBase.h"
#include "obscuraImageTypes.h"
#include "obscuraTestData.h"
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
      EXPECT_EQ(DifferingVoxels(g, one), 0u) << t << " threads";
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
