// Obscurance saliency (thesis sec. 5.4, eq. 5.4) against a brute-force regression, and viewpoint saliency
// (sec. 5.5.2, eq. 5.6) against the visibility filter.
#include "itkObscuranceSaliencyImageFilter.h"
#include "itkVoxelVisibilityImageFilter.h"
#include "itkMultiThreaderBase.h"
#include "obscuraTestVolumes.h"
#include "obscuraViewpointSaliency.h"
#include <gtest/gtest.h>
#include <random>

using obscura::VolumeType;
using Saliency = itk::ObscuranceSaliencyImageFilter<>;

namespace
{
VolumeType::Pointer
RunSaliency(const VolumeType * o, int threads = 0)
{
  auto f = Saliency::New();
  f->SetInput(o);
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

/** Weighted least squares O(k) ~ a + g . c(k) over the whole 5^3 box, w = 1 / |c|, solved as the normal equations
 * (the box is symmetric, so they decouple per axis), edge voxels repeated; then scaled by the maximum. */
std::vector<double>
BruteForce(const VolumeType * o)
{
  const auto size = o->GetLargestPossibleRegion().GetSize();
  const auto sp = o->GetSpacing();
  const int  n[3] = { int(size[0]), int(size[1]), int(size[2]) };
  auto       at = [&](int x, int y, int z) {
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
        for (int k = -2; k <= 2; ++k)
          for (int j = -2; j <= 2; ++j)
            for (int i = -2; i <= 2; ++i)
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
  // Every voxel is computed on its own: any thread count gives the same bits.
  const auto s1 = RunSaliency(o, 1), s3 = RunSaliency(o, 3);
  EXPECT_TRUE(std::equal(s1->GetBufferPointer(), s1->GetBufferPointer() + ref.size(), s3->GetBufferPointer()));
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
