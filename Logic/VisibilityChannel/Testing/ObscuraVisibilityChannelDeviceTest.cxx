// SPDX-License-Identifier: BSD-3-Clause
// The visibility channel with its casts on the visibility kernel (the CPU-emulated launch) against the CPU casts:
// VOMI, AO and the viewpoint measures within the bound the kernel's 2^-40 fixed-point sums carry through.
#include "obscuraTestVolumes.h"
#include "obscuraViewpointSphere.h"
#include "obscuraVisibilityChannelLogic.h"
#include <gtest/gtest.h>
#include <algorithm>
#include <cmath>
#include <random>

using namespace obscura;
using obscura_test::MakeClassification;
using obscura_test::MakeVolume;

namespace
{
double
MaxAbsVolume(const VolumeType * a, const VolumeType * b)
{
  const std::size_t n = a->GetLargestPossibleRegion().GetNumberOfPixels();
  double            worst = 0.0;
  for (std::size_t i = 0; i < n; ++i)
    worst = std::max(worst, std::abs(double(a->GetBufferPointer()[i]) - double(b->GetBufferPointer()[i])));
  return worst;
}
double
MaxAbs(const std::vector<double> & a, const std::vector<double> & b)
{
  EXPECT_EQ(a.size(), b.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < a.size() && i < b.size(); ++i)
    worst = std::max(worst, std::abs(a[i] - b[i]));
  return worst;
}
} // namespace

TEST(VisibilityChannelDevice, VomiAoAndMeasuresMatchTheCpuCasts)
{
  std::mt19937                          rng(7);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  const auto                            volume = MakeVolume(36, 32, 28, 1.0, [&](int x, int y, int z) {
    const double r = std::hypot(x - 17.5, y - 15.5, z - 13.5);
    return r < 12.0 ? 0.25f + 0.75f * u(rng) : 0.05f * u(rng);
  });
  const Classification                  cls =
    MakeClassification(0.0, 1.0, 256, [](double s) { return s < 0.2 ? 0.f : static_cast<float>(0.5 * s); });
  VisibilityChannelSettings settings;
  settings.directions = ViewpointSphere(42).Directions();
  settings.vomi = settings.ambientOcclusion = settings.measures = true;
  const VisibilityChannelOutputs cpu = ComputeVisibilityChannel(volume, cls, nullptr, {}, settings);
  settings.device.kernels = settings.device.emulated = true;
  settings.device.label = "CUDA kernels, emulated on the CPU";
  const VisibilityChannelOutputs gpu = ComputeVisibilityChannel(volume, cls, nullptr, {}, settings);

  // vis(z|v) differs by a few double roundings per voxel (FixedPointSumBound at a 2^-57 scale here); VOMI and AO
  // are float outputs, so they may differ by a float rounding where a value sits on a rounding boundary (1e-6 is
  // about 16 float ulps), and the viewpoint measures (doubles, sums of p log p over voxels) by ~1e-12 relative.
  ASSERT_TRUE(cpu.vomi && gpu.vomi && cpu.ambientOcclusion && gpu.ambientOcclusion);
  EXPECT_GT(cpu.maximumVOMI, 0.1);
  EXPECT_LE(MaxAbsVolume(cpu.vomi, gpu.vomi), 1e-6 * cpu.maximumVOMI);
  EXPECT_LE(MaxAbsVolume(cpu.ambientOcclusion, gpu.ambientOcclusion), 1e-6);
  EXPECT_NEAR(gpu.mutualInformation, cpu.mutualInformation, 1e-12 * cpu.mutualInformation);
  EXPECT_NEAR(gpu.maximumVOMI, cpu.maximumVOMI, 1e-6 * cpu.maximumVOMI);
  double largestInf = 0.0;
  for (double x : cpu.measures.informativeness)
    largestInf = std::max(largestInf, std::abs(x));
  EXPECT_GT(largestInf, 1.0);
  EXPECT_LE(MaxAbs(cpu.measures.entropy, gpu.measures.entropy), 1e-12);
  EXPECT_LE(MaxAbs(cpu.measures.mutualInformation, gpu.measures.mutualInformation), 1e-12);
  EXPECT_LE(MaxAbs(cpu.measures.informativeness, gpu.measures.informativeness), 1e-10 * largestInf);
}
