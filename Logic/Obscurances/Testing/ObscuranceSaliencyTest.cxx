// SPDX-License-Identifier: BSD-3-Clause
// Obscurance saliency (thesis sec. 5.4, eq. 5.4) against a brute-force regression and the isotropically sampled
// field, and viewpoint saliency (sec. 5.5.2, eq. 5.6) against voxels projected directly and the visibility filter.
#include "itkObscuranceSaliencyImageFilter.h"
#include "itkVoxelVisibilityImageFilter.h"
#include "itkMultiThreaderBase.h"
#include "obscuraTestVolumes.h"
#include "obscuraViewpointSaliency.h"
#include <gtest/gtest.h>
#include <algorithm>
#include <cstring>
#include <random>

using obscura::VolumeType;
using Saliency = itk::ObscuranceSaliencyImageFilter<>;

namespace
{
VolumeType::Pointer
RunSaliency(const VolumeType * o, int threads = 0, bool kernels = false)
{
  auto f = Saliency::New();
  f->SetInput(o);
  if (kernels)
  {
    obscura::DeviceChoice device;
    device.kernels = device.emulated = true;
    f->SetDevice(device);
  }
  if (threads > 0)
  {
    f->GetMultiThreader()->SetMaximumNumberOfThreads(threads);
    f->SetNumberOfWorkUnits(threads);
  }
  f->Update();
  VolumeType::Pointer out = f->GetOutput();
  out->DisconnectPipeline();
  return out;
}

/** Weighted least squares O(k) ~ a + g . c(k) over the box of half-widths `radius` (voxels per axis), w = 1 / |c|,
 * solved as the normal equations (the box is symmetric, so they decouple per axis), edge voxels repeated; the raw
 * |g| (O per mm), or scaled by its maximum. Default box: 2 mm of the smallest spacing each side, as the filter's. */
std::vector<double>
BruteForce(const VolumeType * o, std::array<int, 3> radius = { 0, 0, 0 }, bool scaled = true)
{
  const auto size = o->GetLargestPossibleRegion().GetSize();
  const auto sp = o->GetSpacing();
  const int  n[3] = { int(size[0]), int(size[1]), int(size[2]) };
  if (radius[0] == 0)
    for (int a = 0; a < 3; ++a)
      radius[a] = std::max(1, int(std::lround(2.0 * std::min({ sp[0], sp[1], sp[2] }) / sp[a])));
  auto at = [&](int x, int y, int z) {
    x = std::clamp(x, 0, n[0] - 1);
    y = std::clamp(y, 0, n[1] - 1);
    z = std::clamp(z, 0, n[2] - 1);
    return double(o->GetBufferPointer()[x + n[0] * (y + n[1] * z)]);
  };
  std::vector<double> s;
  for (int z = 0; z < n[2]; ++z)
    for (int y = 0; y < n[1]; ++y)
      for (int x = 0; x < n[0]; ++x)
      {
        double num[3] = { 0, 0, 0 }, den[3] = { 0, 0, 0 };
        for (int k = -radius[2]; k <= radius[2]; ++k)
          for (int j = -radius[1]; j <= radius[1]; ++j)
            for (int i = -radius[0]; i <= radius[0]; ++i)
            {
              if (!i && !j && !k)
                continue;
              const double c[3] = { i * sp[0], j * sp[1], k * sp[2] };
              const double w = 1.0 / std::sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
              for (int a = 0; a < 3; ++a)
              {
                num[a] += w * at(x + i, y + j, z + k) * c[a];
                den[a] += w * c[a] * c[a];
              }
            }
        const double g[3] = { num[0] / den[0], num[1] / den[1], num[2] / den[2] };
        s.push_back(std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]));
      }
  const double m = *std::max_element(s.begin(), s.end());
  if (scaled)
    for (double & v : s)
      v /= m;
  return s;
}
} // namespace

TEST(ObscuranceSaliency, EqualsBruteForceRegression)
{
  std::mt19937                          rng(11);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  auto o = obscura_test::MakeVolume(9, 8, 7, 1.0, [&](int, int, int) { return u(rng); });
  o->SetSpacing(itk::Vector<double, 3>(std::array<double, 3>{ 1.0, 1.5, 2.0 }.data()));
  const auto                s = RunSaliency(o);
  const std::vector<double> ref = BruteForce(o);
  for (std::size_t i = 0; i < ref.size(); ++i)
    ASSERT_NEAR(s->GetBufferPointer()[i], ref[i], 2e-6) << i;
  EXPECT_EQ(*std::max_element(s->GetBufferPointer(), s->GetBufferPointer() + ref.size()), 1.0f);
  EXPECT_EQ(s->GetSpacing(), o->GetSpacing());
  // 2 mm each side on every axis: 2, 1 and 1 voxels of 1, 1.5 and 2 mm.
  auto f = Saliency::New();
  f->SetInput(o);
  f->Update();
  EXPECT_EQ(f->GetAxisRadius(), (std::array<int, 3>{ 2, 1, 1 }));
  // Every voxel is computed on its own: any thread count gives the same bits.
  const auto s1 = RunSaliency(o, 1), s3 = RunSaliency(o, 3);
  EXPECT_TRUE(std::equal(s1->GetBufferPointer(), s1->GetBufferPointer() + ref.size(), s3->GetBufferPointer()));
}

TEST(ObscuranceSaliency, TheCudaKernelEmulatedIsBitIdenticalToTheCpu)
{
  // Anisotropic (so the box differs per axis), small enough that most voxels touch the border.
  std::mt19937                          rng(54);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  auto o = obscura_test::MakeVolume(13, 9, 7, 1.0, [&](int, int, int) { return u(rng); });
  o->SetSpacing(itk::Vector<double, 3>(std::array<double, 3>{ 0.6, 1.0, 1.3 }.data()));
  const VolumeType::Pointer cpu = RunSaliency(o), gpu = RunSaliency(o, 0, true);
  const std::size_t         n = o->GetLargestPossibleRegion().GetNumberOfPixels();
  EXPECT_EQ(0, std::memcmp(cpu->GetBufferPointer(), gpu->GetBufferPointer(), n * sizeof(float)));
  EXPECT_EQ(*std::max_element(gpu->GetBufferPointer(), gpu->GetBufferPointer() + n), 1.0f);
}

TEST(ObscuranceSaliency, ClosedForms)
{
  // A constant field has no gradient: 0 everywhere (pairs cancel exactly), not NaN.
  const auto flat = RunSaliency(obscura_test::MakeVolume(7, 7, 7, 1.0, [](int, int, int) { return 0.7f; }));
  for (std::size_t i = 0; i < 343; ++i)
    ASSERT_EQ(flat->GetBufferPointer()[i], 0.0f);
  // A linear ramp O = 0.01 x (mm, spacing 2): the regression is exact in the interior, |grad| = 0.01 / mm.
  auto ramp = obscura_test::MakeVolume(12, 9, 9, 2.0, [](int x, int, int) { return float(0.02 * x); });
  auto f = Saliency::New();
  f->SetInput(ramp);
  f->Update();
  EXPECT_NEAR(f->GetMaximumGradient(), 0.01, 1e-7);
  EXPECT_FLOAT_EQ(f->GetOutput()->GetPixel({ { 6, 4, 4 } }), 1.0f);
  EXPECT_LT(f->GetOutput()->GetPixel({ { 0, 4, 4 } }), 1.0f); // the repeated edge flattens the border
  EXPECT_EQ(f->GetRadius(), 2u);
}

TEST(ObscuranceSaliency, ObliqueLinearFieldOnAnAnisotropicGridGivesThePhysicalGradient)
{
  // O = g . x (physical mm) on spacing (1, 1.5, 2): the per-axis normal equations recover g exactly, direction and
  // magnitude, wherever the box stays inside (the thesis' numerators alone would weigh each axis by its own
  // sum w c_i^2 and turn g).
  const double g[3] = { 0.01, -0.02, 0.015 };
  auto         o = obscura_test::MakeVolume(14, 12, 10, 1.0, [&](int x, int y, int z) {
    return float(0.5 + g[0] * x * 1.0 + g[1] * y * 1.5 + g[2] * z * 2.0);
  });
  o->SetSpacing(itk::Vector<double, 3>(std::array<double, 3>{ 1.0, 1.5, 2.0 }.data()));
  auto f = Saliency::New();
  f->SetInput(o);
  f->Update();
  EXPECT_NEAR(f->GetMaximumGradient(), std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]), 2e-7);
  EXPECT_NEAR(f->GetOutput()->GetPixel({ { 7, 6, 5 } }), 1.0f, 1e-5);
}

TEST(ObscuranceSaliency, AnisotropicGridMatchesTheIsotropicallySampledField)
{
  // A smooth field (a Gaussian of sigma 4 mm, centred off the grid) sampled on 1 x 1 x 2 mm and on 1 mm voxels
  // (exact resampling, the field being known): at the shared voxels, the raw gradient |g| (O per mm) of the
  // anisotropic grid should be the isotropic one's. With the physical box (1 voxel of 2 mm along z) it nearly is;
  // a box of 5 voxels on every axis reaches 4 mm along z, twice the isotropic box, and smooths the field more.
  auto field = [](double x, double y, double z) {
    const double dx = x - 12.3, dy = y - 11.6, dz = z - 12.9;
    return float(std::exp(-(dx * dx + dy * dy + dz * dz) / (2 * 16.0)));
  };
  const int  n = 25;
  const auto iso = obscura_test::MakeVolume(n, n, n, 1.0, [&](int x, int y, int z) { return field(x, y, z); });
  auto       aniso = obscura_test::MakeVolume(n, n, 13, 1.0, [&](int x, int y, int z) { return field(x, y, 2.0 * z); });
  aniso->SetSpacing(itk::Vector<double, 3>(std::array<double, 3>{ 1.0, 1.0, 2.0 }.data()));
  auto raw = [](const VolumeType * v) {
    auto f = Saliency::New();
    f->SetInput(v);
    f->Update();
    std::vector<double> out(f->GetOutput()->GetBufferPointer(),
                            f->GetOutput()->GetBufferPointer() + v->GetLargestPossibleRegion().GetNumberOfPixels());
    for (double & s : out)
      s *= f->GetMaximumGradient();
    return out;
  };
  const std::vector<double> isoG = raw(iso), anisoG = raw(aniso);
  const std::vector<double> indexBox = BruteForce(aniso, { 2, 2, 2 }, false);
  double                    maxG = 0, errPhysical = 0, errIndexBox = 0;
  for (int z = 3; z < 10; ++z) // away from the repeated edges
    for (int y = 4; y < n - 4; ++y)
      for (int x = 4; x < n - 4; ++x)
      {
        const double      reference = isoG[x + n * (y + std::size_t(n) * 2 * z)];
        const std::size_t i = x + n * (y + std::size_t(n) * z);
        maxG = std::max(maxG, reference);
        errPhysical = std::max(errPhysical, std::abs(anisoG[i] - reference));
        errIndexBox = std::max(errIndexBox, std::abs(indexBox[i] - reference));
      }
  // Measured: largest difference 2.0 % of the largest gradient with the physical box, 18.8 % with 5 voxels per axis.
  EXPECT_LT(errPhysical, 0.03 * maxG);
  EXPECT_GT(errIndexBox, 5 * errPhysical);
}

TEST(ViewpointSaliency, OpticallyThinPhantomEqualsTheVoxelsProjectedDirectly)
{
  // A reference without a ray caster. In an optically thin volume (opacity a = k v per mm, k v << 1 along any
  // ray) nothing occludes: sample i absorbs alpha_i T_i ~ k v(x_i) step, splatted trilinearly, and with S linear in
  // x the splat's saliency is S(x_i). Rays raySpacing apart and samples step apart fill space, so S(v) ~
  // k / raySpacing^2 int v S dV, and for the trilinear interpolant of v and a linear S that integral is
  // sum_z v_z S_z V_voxel: every voxel projected once, whatever the viewpoint. The projected area is, the same way,
  // k sum_z v_z V_voxel. Compact support (v = 0 near the border), so no sample is clipped.
  const int    n = 20;
  const double k = 1e-4, spacing = 0.8;
  const auto   volume = obscura_test::MakeVolume(n, n, n, spacing, [](int x, int y, int z) {
    const double r2 = (x - 9.3) * (x - 9.3) + (y - 10.2) * (y - 10.2) + (z - 8.7) * (z - 8.7);
    return float(std::pow(std::max(0.0, 1.0 - r2 / 36.0), 2));
  });
  auto         saliencyOf = [](int x, int y, int z) { return 0.2 + 0.03 * x - 0.02 * y + 0.01 * z; };
  const auto   saliency =
    obscura_test::MakeVolume(n, n, n, spacing, [&](int x, int y, int z) { return float(saliencyOf(x, y, z)); });
  const auto cls = obscura_test::MakeClassification(0.0, 1.0, 4096, [&](double s) { return float(k * s); });
  double     projected = 0.0, mass = 0.0;
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x)
      {
        const double v = volume->GetPixel({ { x, y, z } });
        projected += k * v * saliencyOf(x, y, z) * spacing * spacing * spacing;
        mass += k * v * spacing * spacing * spacing;
      }
  const double                     raySpacing = spacing; // the caster's default: the smallest spacing
  const obscura::ViewpointSphere   sphere(12);
  const obscura::ViewpointSaliency vs = obscura::ComputeViewpointSaliency(volume, cls, saliency, sphere);
  for (int v = 0; v < sphere.Size(); ++v)
  {
    // Measured: at most 0.03 % off on the 12 viewpoints (the lattice of samples, the remaining absorption).
    EXPECT_NEAR(vs.saliency[v], projected / (raySpacing * raySpacing), 1e-3 * projected) << v;
    EXPECT_NEAR(vs.projectedArea[v], mass, 1e-3 * mass) << v;
  }
}

TEST(ViewpointSaliency, IsSaliencyWeightedVisibility)
{
  // A bright cube off centre; saliency = a ramp, so views differ.
  const auto volume = obscura_test::MakeVolume(12, 12, 12, 1.0, [](int x, int y, int z) {
    return (x > 2 && x < 7 && y > 3 && y < 9 && z > 4 && z < 10) ? 1.0f : 0.0f;
  });
  const auto saliency =
    obscura_test::MakeVolume(12, 12, 12, 1.0, [](int x, int y, int z) { return float(x + 2 * y) / 40.f; });
  const auto cls = obscura_test::MakeClassification(0.0, 1.0, 64, [](double s) { return float(0.6 * s); });
  const obscura::ViewpointSphere   sphere(12);
  const obscura::ViewpointSaliency vs = obscura::ComputeViewpointSaliency(volume, cls, saliency, sphere);
  ASSERT_EQ(vs.saliency.size(), 12u);
  for (int v : { 0, 5, 11 })
  {
    auto vis = itk::VoxelVisibilityImageFilter<>::New();
    vis->SetInput(volume);
    vis->SetClassification(cls);
    vis->SetViewDirection(itk::Vector<double, 3>(&sphere.Direction(v)[0]));
    vis->Update();
    double expected = 0.0;
    for (std::size_t z = 0; z < 1728; ++z)
      expected += double(saliency->GetBufferPointer()[z]) * vis->GetOutput()->GetBufferPointer()[z];
    EXPECT_NEAR(vs.saliency[v], expected, 1e-9 * expected) << v;
    EXPECT_GT(vs.projectedArea[v], 0.0);
    EXPECT_DOUBLE_EQ(vs.saliencyPerArea[v], vs.saliency[v] / vs.projectedArea[v]);
  }
  for (int v = 0; v < 12; ++v)
  {
    EXPECT_LE(vs.saliency[v], vs.saliency[vs.mostSalient]);
    EXPECT_GE(vs.saliency[v], vs.saliency[vs.leastSalient]);
    EXPECT_LE(vs.saliencyPerArea[v], vs.saliencyPerArea[vs.mostSalientPerArea]);
  }
  EXPECT_NE(vs.mostSalient, vs.leastSalient);
}
