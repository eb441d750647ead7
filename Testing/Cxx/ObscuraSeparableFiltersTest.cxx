// SPDX-License-Identifier: BSD-3-Clause
// obscura-test-links: ObscuraCh6VolumetricAO ObscuraCh7SpatialImportance ObscuraIO
// obscura-real-data: VolumetricAmbientOcclusion.RealDataBlockMatchesEstimatorsOnBruteForceBoxStatistics
// obscura-real-data: SeparableKernels.VolumetricAOEqualsTheThreadsBitForBitOnRealData
// Separable kernels (Gaussian, box min/max, box mean/variance), the spatial importance map (thesis eq. 7.1) and
// volumetric ambient occlusion (ch. 6) against brute-force references, closed forms and stiff inputs.
#include "itkBoxMeanVarianceImageFilter.h"
#include "itkBoxMinimumMaximumImageFilter.h"
#include "itkClampedGaussianImageFilter.h"
#include "itkSpatialImportanceImageFilter.h"
#include "itkVolumetricAmbientOcclusionImageFilter.h"
#include "itkPlatformMultiThreader.h"
#include "obscuraTestData.h"
#include "obscuraTestVolumes.h"
#include "obscuraVolumeIO.h"
#include <gtest/gtest.h>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <random>

using namespace obscura;
using obscura_test::MakeVolume;
using Radius = itk::Size<3>;
using Gaussian = itk::ClampedGaussianImageFilter<VolumeType>;
using MinMax = itk::BoxMinimumMaximumImageFilter<VolumeType>;
using Moments = itk::BoxMeanVarianceImageFilter<VolumeType>;
using Importance = itk::SpatialImportanceImageFilter<VolumeType>;
using AO = itk::VolumetricAmbientOcclusionImageFilter<VolumeType>;

namespace
{
VolumeType::Pointer
RandomVolume(int nx, int ny, int nz, unsigned seed, float lo, float hi, bool integers = false)
{
  std::mt19937                          rng(seed);
  std::uniform_real_distribution<float> u(lo, hi);
  return MakeVolume(nx, ny, nz, 1.0, [&](int, int, int) {
    const float v = u(rng);
    return integers ? std::round(v) : v;
  });
}
Radius
R3(unsigned a, unsigned b, unsigned c)
{
  Radius r;
  r[0] = a;
  r[1] = b;
  r[2] = c;
  return r;
}
struct Grid
{
  long nx, ny, nz;
  explicit Grid(const VolumeType * v)
  {
    const auto s = v->GetLargestPossibleRegion().GetSize();
    nx = s[0];
    ny = s[1];
    nz = s[2];
  }
  long
  Index(long x, long y, long z) const
  {
    return (z * ny + y) * nx + x;
  }
  long
  Count() const
  {
    return nx * ny * nz;
  }
};
/** Calls f(q) for every voxel q of the box of radius r around (x, y, z), truncated to the volume. */
template <class F>
void
ForBox(const Grid & g, long x, long y, long z, const Radius & r, F && f)
{
  for (long c = std::max(0L, z - long(r[2])); c <= std::min(g.nz - 1, z + long(r[2])); ++c)
    for (long b = std::max(0L, y - long(r[1])); b <= std::min(g.ny - 1, y + long(r[1])); ++b)
      for (long a = std::max(0L, x - long(r[0])); a <= std::min(g.nx - 1, x + long(r[0])); ++a)
        f(g.Index(a, b, c));
}
/** ITK's platform threader that records the work units of each parallel loop it runs. The platform threader (a
 * thread per work unit, joined) rather than the pool: ThreadSanitizer sees its joins, not the pool's uninstrumented
 * semaphores (see ./obscura test --ci). */
class CountingThreader : public itk::PlatformMultiThreader
{
public:
  using Self = CountingThreader;
  using Pointer = itk::SmartPointer<Self>;
  itkNewMacro(Self);
  void
  ParallelizeArray(itk::SizeValueType first, itk::SizeValueType last, ArrayThreadingFunctorType fn,
                   itk::ProcessObject * filter) override
  {
    m_Loops.push_back(this->GetNumberOfWorkUnits());
    itk::PlatformMultiThreader::ParallelizeArray(first, last, fn, filter);
  }
  std::vector<itk::SizeValueType> m_Loops;
};
/** Runs \p f on a CountingThreader with \p threads work units (the default threader when 0) and checks that every
 * parallel loop it ran was given that many work units. */
template <class TFilter>
void
UpdateOnWorkUnits(TFilter * f, int threads)
{
  if (threads <= 0)
    return f->Update();
  auto threader = CountingThreader::New();
  f->SetMultiThreader(threader);
  f->SetNumberOfWorkUnits(threads);
  f->Update();
  ASSERT_FALSE(threader->m_Loops.empty()) << f->GetNameOfClass() << " ran no parallel loop on its threader";
  for (auto units : threader->m_Loops)
    EXPECT_EQ(units, itk::SizeValueType(threads)) << f->GetNameOfClass();
}
template <class TFilter>
typename TFilter::Pointer
RunFilter(const VolumeType * v, const Radius & r, int threads = 0)
{
  auto f = TFilter::New();
  f->SetInput(v);
  f->SetRadius(r);
  UpdateOnWorkUnits(f.GetPointer(), threads);
  return f;
}
/** Brute-force clamped separable Gaussian in double. */
std::vector<double>
ReferenceGaussian(const VolumeType * v, const Radius & r)
{
  const Grid          g(v);
  std::vector<double> cur(v->GetBufferPointer(), v->GetBufferPointer() + g.Count()), next(cur.size());
  const long          n[3] = { g.nx, g.ny, g.nz };
  for (int axis = 0; axis < 3; ++axis)
  {
    const long          rad = r[axis];
    std::vector<double> w(2 * rad + 1);
    double              sum = 0;
    for (long k = -rad; k <= rad; ++k)
      sum += w[k + rad] = rad == 0 ? 1.0 : std::exp(-0.5 * k * k / ((rad / 3.0) * (rad / 3.0)));
    for (long z = 0; z < g.nz; ++z)
      for (long y = 0; y < g.ny; ++y)
        for (long x = 0; x < g.nx; ++x)
        {
          long   p[3] = { x, y, z };
          double acc = 0;
          for (long k = -rad; k <= rad; ++k)
          {
            long q[3] = { x, y, z };
            q[axis] = std::min(std::max(p[axis] + k, 0L), n[axis] - 1);
            acc += w[k + rad] / sum * cur[g.Index(q[0], q[1], q[2])];
          }
          next[g.Index(x, y, z)] = acc;
        }
    std::swap(cur, next);
  }
  return cur;
}
bool
SameBits(const VolumeType * a, const VolumeType * b)
{
  const Grid g(a);
  return std::memcmp(a->GetBufferPointer(), b->GetBufferPointer(), g.Count() * sizeof(float)) == 0;
}
} // namespace

TEST(SeparableGaussian, KernelIsSampledAtVoxelCentresAndSumsToOne)
{
  EXPECT_EQ(separable::GaussianHalfKernel(0), std::vector<float>{ 1.0f });
  for (unsigned r : { 1u, 3u, 10u })
  {
    const auto w = separable::GaussianHalfKernel(r);
    ASSERT_EQ(w.size(), r + 1);
    double sum = w[0];
    for (unsigned k = 1; k <= r; ++k)
      sum += 2.0 * w[k];
    EXPECT_NEAR(sum, 1.0, 1e-6);
    const double sigma = r / 3.0; // w[k] / w[0] = exp(-k^2 / (2 sigma^2))
    EXPECT_NEAR(w[r] / w[0], std::exp(-0.5 * r * r / (sigma * sigma)), 1e-6);
  }
}

TEST(SeparableGaussian, MatchesBruteForceWithClampedBorders)
{
  auto v = RandomVolume(13, 9, 7, 1, -1024.f, 3071.f);
  for (const Radius & r : { R3(0, 0, 0), R3(1, 1, 1), R3(2, 2, 2), R3(5, 5, 5), R3(20, 20, 20), R3(3, 0, 2) })
  {
    auto          f = RunFilter<Gaussian>(v, r);
    const auto    ref = ReferenceGaussian(v, r);
    const float * out = f->GetOutput()->GetBufferPointer();
    for (std::size_t i = 0; i < ref.size(); ++i)
      ASSERT_NEAR(out[i], ref[i], 2e-3) << "radius " << r << " voxel " << i;
  }
}

TEST(SeparableGaussian, BitIdenticalForAnyThreadCountAndKeepsGeometry)
{
  auto                    v = RandomVolume(31, 17, 23, 2, 0.f, 255.f);
  VolumeType::SpacingType sp;
  sp[0] = 0.5;
  sp[1] = 0.75;
  sp[2] = 2.0;
  v->SetSpacing(sp);
  VolumeType::PointType origin;
  origin[0] = -3;
  origin[1] = 4;
  origin[2] = 10;
  v->SetOrigin(origin);
  auto one = RunFilter<Gaussian>(v, R3(4, 4, 4), 1);
  auto three = RunFilter<Gaussian>(v, R3(4, 4, 4), 3);
  auto seven = RunFilter<Importance>(v, R3(4, 4, 4), 7);
  auto single = RunFilter<Importance>(v, R3(4, 4, 4), 1);
  EXPECT_TRUE(SameBits(one->GetOutput(), three->GetOutput()));
  EXPECT_TRUE(SameBits(seven->GetOutput(), single->GetOutput()));
  EXPECT_EQ(one->GetOutput()->GetSpacing(), sp);
  EXPECT_EQ(one->GetOutput()->GetOrigin(), origin);
  EXPECT_EQ(seven->GetOutput()->GetDirection(), v->GetDirection());
}

TEST(SeparableGaussian, RadiusInMillimetresPerAxis)
{
  auto                    v = RandomVolume(20, 20, 20, 3, 0.f, 1.f);
  VolumeType::SpacingType sp;
  sp[0] = 0.5;
  sp[1] = 1.0;
  sp[2] = 2.0;
  v->SetSpacing(sp);
  auto f = Gaussian::New();
  f->SetInput(v);
  f->SetRadiusInMillimetres(2.0);
  EXPECT_EQ(f->GetEffectiveRadius(v), R3(4, 2, 1));
  f->Update();
  const auto ref = ReferenceGaussian(v, R3(4, 2, 1));
  for (std::size_t i = 0; i < ref.size(); ++i)
    ASSERT_NEAR(f->GetOutput()->GetBufferPointer()[i], ref[i], 1e-5);
}

TEST(SpatialImportance, IsBlurMinusVolume)
{
  auto       v = RandomVolume(16, 12, 10, 4, -1024.f, 3071.f);
  auto       d = RunFilter<Importance>(v, R3(3, 3, 3));
  auto       g = RunFilter<Gaussian>(v, R3(3, 3, 3));
  const Grid grid(v);
  for (long i = 0; i < grid.Count(); ++i)
    ASSERT_EQ(d->GetOutput()->GetBufferPointer()[i], g->GetOutput()->GetBufferPointer()[i] - v->GetBufferPointer()[i]);
  // A linear ramp is kept by a symmetric kernel away from the borders: Delta D = 0 there; a flat volume: ~0.
  auto       ramp = MakeVolume(24, 24, 24, 1.0, [](int x, int y, int z) { return float(3 * x - 2 * y + z + 1000); });
  auto       rd = RunFilter<Importance>(ramp, R3(4, 4, 4));
  const Grid rg(ramp);
  for (long z = 4; z < 20; ++z)
    for (long y = 4; y < 20; ++y)
      for (long x = 4; x < 20; ++x)
        ASSERT_NEAR(rd->GetOutput()->GetBufferPointer()[rg.Index(x, y, z)], 0.0, 2e-3);
  auto flat = MakeVolume(5, 6, 1, 1.0, [](int, int, int) { return 1000.f; }); // one voxel thick, R > size
  auto fd = RunFilter<Importance>(flat, R3(10, 10, 10));
  for (int i = 0; i < 30; ++i)
    ASSERT_NEAR(fd->GetOutput()->GetBufferPointer()[i], 0.0, 1e-3);
}

TEST(BoxMinimumMaximum, MatchesBruteForceWithTiesAndAnyRadius)
{
  for (auto v : { RandomVolume(11, 8, 6, 5, 0.f, 5.f, true),
                  RandomVolume(9, 7, 1, 6, -1024.f, 3071.f),
                  RandomVolume(1, 1, 12, 7, 0.f, 1e6f) })
  {
    const Grid g(v);
    for (const Radius & r : { R3(0, 0, 0), R3(1, 1, 1), R3(2, 1, 3), R3(4, 4, 4), R3(30, 30, 30) })
    {
      auto          f = RunFilter<MinMax>(v, r);
      const float * lo = f->GetMinimumOutput()->GetBufferPointer();
      const float * hi = f->GetMaximumOutput()->GetBufferPointer();
      for (long z = 0; z < g.nz; ++z)
        for (long y = 0; y < g.ny; ++y)
          for (long x = 0; x < g.nx; ++x)
          {
            float a = INFINITY, b = -INFINITY;
            ForBox(g, x, y, z, r, [&](long q) {
              a = std::min(a, v->GetBufferPointer()[q]);
              b = std::max(b, v->GetBufferPointer()[q]);
            });
            ASSERT_EQ(lo[g.Index(x, y, z)], a) << r;
            ASSERT_EQ(hi[g.Index(x, y, z)], b) << r;
          }
    }
  }
}

namespace
{
/** Brute-force box mean and variance in long double with a two-pass (centred) variance. */
void
CheckMoments(const VolumeType * v, const Radius & r, double meanTolerance, double relativeVarianceTolerance,
             double absoluteVarianceTolerance)
{
  const Grid    g(v);
  auto          f = RunFilter<Moments>(v, r);
  const float * mean = f->GetMeanOutput()->GetBufferPointer();
  const float * var = f->GetVarianceOutput()->GetBufferPointer();
  for (long z = 0; z < g.nz; ++z)
    for (long y = 0; y < g.ny; ++y)
      for (long x = 0; x < g.nx; ++x)
      {
        long double s = 0, n = 0, s2 = 0;
        ForBox(g, x, y, z, r, [&](long q) {
          s += v->GetBufferPointer()[q];
          n += 1;
        });
        const long double m = s / n;
        ForBox(g, x, y, z, r, [&](long q) { s2 += (v->GetBufferPointer()[q] - m) * (v->GetBufferPointer()[q] - m); });
        const double refVar = double(s2 / n);
        const long   i = g.Index(x, y, z);
        ASSERT_NEAR(mean[i], double(m), meanTolerance) << r << " at " << x << "," << y << "," << z;
        ASSERT_NEAR(var[i], refVar, absoluteVarianceTolerance + relativeVarianceTolerance * refVar)
          << r << " at " << x << "," << y << "," << z;
        ASSERT_GE(var[i], 0.0f);
      }
}
} // namespace

TEST(BoxMeanVariance, MatchesBruteForce)
{
  CheckMoments(RandomVolume(12, 9, 7, 8, 0.f, 255.f), R3(1, 1, 1), 1e-4, 1e-5, 1e-6);
  CheckMoments(RandomVolume(12, 9, 7, 9, -1024.f, 3071.f, true), R3(2, 3, 1), 1e-3, 1e-5, 1e-4);
  CheckMoments(RandomVolume(8, 8, 1, 10, 0.f, 10.f), R3(3, 3, 3), 1e-5, 1e-5, 1e-7);    // one voxel thick
  CheckMoments(RandomVolume(5, 4, 3, 11, 0.f, 10.f), R3(20, 20, 20), 1e-5, 1e-5, 1e-7); // R > volume
  CheckMoments(RandomVolume(6, 6, 6, 12, 0.f, 10.f), R3(0, 0, 0), 0.0, 0.0, 0.0);       // R = 0: v and 0
}

TEST(BoxMeanVariance, NoCancellationOnCTValuesWithTinyVariance)
{
  // Bone at 1000 HU with +-3/1024 HU of texture next to air at -1024: variance ~5e-6 HU^2 where E[v^2] = 1e6.
  auto v = MakeVolume(20, 16, 12, 1.0, [](int x, int y, int z) {
    return x < 6 ? -1024.f : 1000.f + float((x * 7 + y * 3 + z * 5) % 7 - 3) / 1024.f;
  });
  CheckMoments(v, R3(2, 2, 2), 1e-4, 1e-3, 1e-9);
  // The textbook float formula E[v^2] - E[v]^2 cannot see it: it is off by more than the variance itself.
  const Grid g(v);
  float      s = 0, s2 = 0;
  int        n = 0;
  ForBox(g, 12, 8, 6, R3(2, 2, 2), [&](long q) {
    s += v->GetBufferPointer()[q];
    s2 += v->GetBufferPointer()[q] * v->GetBufferPointer()[q];
    ++n;
  });
  auto        f = RunFilter<Moments>(v, R3(2, 2, 2));
  const float ours = f->GetVarianceOutput()->GetBufferPointer()[g.Index(12, 8, 6)];
  EXPECT_GT(std::abs(s2 / n - (s / n) * (s / n) - ours), ours);
  // Flat regions: variance exactly 0 and the mean exact, at any offset.
  for (float c : { -1024.f, 3071.f, 1e6f })
  {
    auto flat = MakeVolume(7, 5, 4, 1.0, [&](int, int, int) { return c; });
    auto ff = RunFilter<Moments>(flat, R3(2, 2, 2));
    for (int i = 0; i < 140; ++i)
    {
      ASSERT_EQ(ff->GetMeanOutput()->GetBufferPointer()[i], c);
      ASSERT_EQ(ff->GetVarianceOutput()->GetBufferPointer()[i], 0.0f);
    }
  }
  // Values near 1e6 (float32 spacing 0.0625): relative accuracy of the float data itself.
  CheckMoments(RandomVolume(10, 8, 6, 13, 1e6f - 50.f, 1e6f + 50.f), R3(2, 2, 2), 0.07, 1e-4, 1e-2);
}

TEST(BoxMeanVariance, BitIdenticalForAnyThreadCountAndMeanOnly)
{
  auto v = RandomVolume(33, 19, 25, 14, -1024.f, 3071.f);
  auto a = RunFilter<Moments>(v, R3(5, 5, 5), 1);
  auto b = RunFilter<Moments>(v, R3(5, 5, 5), 4);
  EXPECT_TRUE(SameBits(a->GetMeanOutput(), b->GetMeanOutput()));
  EXPECT_TRUE(SameBits(a->GetVarianceOutput(), b->GetVarianceOutput()));
  auto m = Moments::New();
  m->SetInput(v);
  m->SetRadius(5);
  m->ComputeVarianceOff();
  m->Update();
  EXPECT_TRUE(SameBits(a->GetMeanOutput(), m->GetMeanOutput()));
  EXPECT_EQ(m->GetVarianceOutput()->GetBufferedRegion().GetNumberOfPixels(), 0u);
  auto c = RunFilter<MinMax>(v, R3(5, 5, 5), 1), d = RunFilter<MinMax>(v, R3(5, 5, 5), 3);
  EXPECT_TRUE(SameBits(c->GetMinimumOutput(), d->GetMinimumOutput()));
  EXPECT_TRUE(SameBits(c->GetMaximumOutput(), d->GetMaximumOutput()));
}

TEST(AmbientOcclusionEstimators, ClosedForms)
{
  // t^beta: E at the midpoint gives beta = 1, F = t; E = min: all mass at min, F = 1; E = max: F = 0 below max.
  EXPECT_DOUBLE_EQ(CdfReconstructionOcclusion(25, 0, 100, 50), 0.25);
  EXPECT_NEAR(CdfReconstructionOcclusion(50, 0, 100, 75), std::pow(0.5, 3.0), 1e-15);
  EXPECT_EQ(CdfReconstructionOcclusion(10, 0, 100, 0), 1.0);
  EXPECT_EQ(CdfReconstructionOcclusion(0, 0, 100, 0), 1.0);
  EXPECT_EQ(CdfReconstructionOcclusion(99, 0, 100, 100), 0.0);
  EXPECT_EQ(CdfReconstructionOcclusion(100, 0, 100, 100), 1.0);
  EXPECT_EQ(CdfReconstructionOcclusion(7, 7, 7, 7), 1.0); // flat: dv = 0
  EXPECT_EQ(CdfReconstructionOcclusion(0, 0, 100, 50), 0.0);
  EXPECT_EQ(CdfReconstructionOcclusion(50, 0, 100, 100.001), 0.0); // mean a rounding above max
  // Gaussian: Phi at one sigma, sigma = 0 is the step with ties unoccluded.
  EXPECT_NEAR(GaussianOcclusion(11, 10, 1, false), 0.5 * (1 + std::erf(1 / std::sqrt(2.0))), 1e-15);
  EXPECT_EQ(GaussianOcclusion(10, 10, 0, true), 1.0);
  EXPECT_EQ(GaussianOcclusion(9.999, 10, 0, true), 0.0);
  EXPECT_EQ(GaussianOcclusion(1e6, 0, 1e-30, true), 1.0);
  // Chebyshev: 1 at or below the mean, d^2 / (sigma^2 + d^2) above.
  EXPECT_EQ(ChebyshevOcclusion(5, 10, 4), 1.0);
  EXPECT_DOUBLE_EQ(ChebyshevOcclusion(12, 10, 4), 0.5);
  EXPECT_EQ(ChebyshevOcclusion(12, 10, 0), 1.0);
  // Variance opacity factor (eq. 6.13).
  EXPECT_DOUBLE_EQ(VarianceOpacityFactor(2.5, 5), 0.5);
  EXPECT_EQ(VarianceOpacityFactor(50, 5), 1.0);
  EXPECT_EQ(VarianceOpacityFactor(3, 0), 1.0);
}

TEST(AmbientOcclusionEstimators, WinitzkiErfWithinItsBoundAndNaNFree)
{
  double worst = 0;
  for (double x = -10; x <= 10; x += 1e-3)
  {
    const double e = WinitzkiErf(x);
    ASSERT_FALSE(std::isnan(e));
    if (std::abs(x) > 1e-6)
      worst = std::max(worst, std::abs(e - std::erf(x)) / std::abs(std::erf(x)));
  }
  EXPECT_LT(worst, 4e-4);
  EXPECT_EQ(WinitzkiErf(1e300), 1.0);
  EXPECT_EQ(WinitzkiErf(-INFINITY), -1.0);
  EXPECT_EQ(WinitzkiErf(0.0), 0.0);
}

TEST(AmbientOcclusionEstimators, TieMassGivesTheTiedShareAtTheTieValue)
{
  // 30% of the box at the background b = -1024, the rest spread above: at v_p = b the count is exactly 0.3.
  const TieMass tie{ -1024.0, 0.3 };
  const double  mean = 0.3 * -1024.0 + 0.7 * 500.0;
  EXPECT_NEAR(CdfReconstructionOcclusion(-1024.0, -1024.0, 1000.0, mean, tie), 0.3, 1e-12);
  EXPECT_EQ(CdfReconstructionOcclusion(-1024.0, -1024.0, 1000.0, mean), 0.0); // without: t^beta at t = 0
  EXPECT_NEAR(
    GaussianOcclusion(-1024.0, mean, 1e5, true, tie),
    0.3 + 0.7 * GaussianOcclusion(-1024.0,
                                  500.0,
                                  (1e5 + (mean + 1024.0) * (mean + 1024.0)) / 0.7 - std::pow((mean + 1024.0) / 0.7, 2),
                                  true),
    1e-9);
  EXPECT_EQ(GaussianOcclusion(-1024.0, -1024.0, 0.0, true, { -1024.0, 1.0 }), 1.0);
}

namespace
{
/** The AO filter's output for every method (each checked NaN-free in [0, 1]). */
std::vector<VolumeType::Pointer>
AllMethods(const VolumeType * v, const Radius & r, double mm = 0.0, int threads = 0, bool ties = true,
           AO::Neighbourhood neighbourhood = AO::Neighbourhood::Centred)
{
  std::vector<VolumeType::Pointer> out;
  for (auto m : { AO::Method::CDFReconstruction, AO::Method::GaussianCDF, AO::Method::Chebyshev, AO::Method::Exact })
    for (bool approx : { true, false })
    {
      if (approx == false && m != AO::Method::GaussianCDF)
        continue;
      auto f = AO::New();
      f->SetInput(v);
      f->SetRadius(r);
      f->SetRadiusInMillimetres(mm);
      f->SetMethod(m);
      f->SetApproximateErf(approx);
      f->SetTieCorrection(ties);
      f->SetNeighbourhood(neighbourhood);
      UpdateOnWorkUnits(f.GetPointer(), threads);
      const Grid    g(v);
      const float * a = f->GetOutput()->GetBufferPointer();
      for (long i = 0; i < g.Count(); ++i)
        EXPECT_TRUE(a[i] >= 0.0f && a[i] <= 1.0f) << "method " << int(m) << " voxel " << i << " = " << a[i];
      EXPECT_EQ(f->GetOutput()->GetSpacing(), v->GetSpacing());
      out.push_back(f->GetOutput());
    }
  return out;
}
} // namespace

TEST(VolumetricAmbientOcclusion, StiffInputsStayInUnitIntervalWithoutNaN)
{
  auto flat = MakeVolume(6, 5, 4, 1.0, [](int, int, int) { return -1024.f; });
  for (auto & out : AllMethods(flat, R3(2, 2, 2)))
    for (int i = 0; i < 120; ++i)
      ASSERT_EQ(out->GetBufferPointer()[i], 1.0f); // every neighbour ties: unoccluded
  auto ct = RandomVolume(10, 9, 8, 20, -1024.f, 3071.f, true);
  for (const Radius & r : { R3(0, 0, 0), R3(1, 1, 1), R3(5, 5, 5), R3(40, 40, 40) })
  {
    auto outs = AllMethods(ct, r);
    if (r[0] == 0) // the box and the sphere are the voxel itself
    {
      for (auto & out : outs)
        for (int i = 0; i < 720; ++i)
          ASSERT_EQ(out->GetBufferPointer()[i], 1.0f);
    }
  }
  AllMethods(RandomVolume(7, 6, 1, 21, 0.f, 255.f, true), R3(3, 3, 3)); // one voxel thick (uint8-like ties)
  AllMethods(RandomVolume(8, 8, 8, 22, 1e6f - 10.f, 1e6f + 10.f), R3(2, 2, 2));
  // Two values only: E = min or E = max in many boxes.
  AllMethods(MakeVolume(9, 9, 9, 1.0, [](int x, int, int) { return x < 3 ? 0.f : 100.f; }), R3(2, 2, 2));
  auto                    aniso = RandomVolume(12, 10, 6, 23, 0.f, 100.f);
  VolumeType::SpacingType sp;
  sp[0] = 0.5;
  sp[1] = 1.0;
  sp[2] = 2.5;
  aniso->SetSpacing(sp);
  AllMethods(aniso, R3(1, 1, 1), 2.5);
}

TEST(VolumetricAmbientOcclusion, ExactCountMatchesTheSphereDefinition)
{
  auto v = RandomVolume(9, 8, 7, 30, 0.f, 4.f, true); // many ties
  auto f = AO::New();
  f->SetInput(v);
  f->SetRadius(2);
  f->SetMethod(AO::Method::Exact);
  f->Update();
  const Grid g(v);
  for (long z = 0; z < g.nz; ++z)
    for (long y = 0; y < g.ny; ++y)
      for (long x = 0; x < g.nx; ++x)
      {
        int         n = 0, le = 0;
        const float vp = v->GetBufferPointer()[g.Index(x, y, z)];
        ForBox(g, x, y, z, R3(2, 2, 2), [&](long q) {
          const long qx = q % g.nx, qy = (q / g.nx) % g.ny, qz = q / (g.nx * g.ny);
          if ((qx - x) * (qx - x) + (qy - y) * (qy - y) + (qz - z) * (qz - z) <= 4)
          {
            ++n;
            le += v->GetBufferPointer()[q] <= vp;
          }
        });
        ASSERT_FLOAT_EQ(f->GetOutput()->GetBufferPointer()[g.Index(x, y, z)], float(double(le) / n));
      }
}

TEST(VolumetricAmbientOcclusion, TieCorrectionIsExactOnBackgroundVoxels)
{
  // Air at -1024 with tissue strictly above: at an air voxel the estimate is the air share of its box.
  std::mt19937                          rng(40);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  auto v = MakeVolume(14, 12, 10, 1.0, [&](int, int, int) { return u(rng) < 0.4f ? -1024.f : 40.f + 1000.f * u(rng); });
  const Grid g(v);
  for (auto m : { AO::Method::CDFReconstruction, AO::Method::GaussianCDF })
  {
    auto f = AO::New();
    f->SetInput(v);
    f->SetRadius(2);
    f->SetMethod(m);
    f->Update();
    EXPECT_EQ(f->GetTieValueUsed(), -1024.0);
    for (long z = 0; z < g.nz; ++z)
      for (long y = 0; y < g.ny; ++y)
        for (long x = 0; x < g.nx; ++x)
        {
          if (v->GetBufferPointer()[g.Index(x, y, z)] != -1024.f)
            continue;
          int n = 0, air = 0;
          ForBox(g, x, y, z, R3(2, 2, 2), [&](long q) {
            ++n;
            air += v->GetBufferPointer()[q] == -1024.f;
          });
          const double expected = m == AO::Method::GaussianCDF ? 0.0 : double(air) / n;
          if (m == AO::Method::CDFReconstruction)
            ASSERT_NEAR(f->GetOutput()->GetBufferPointer()[g.Index(x, y, z)], expected, 1e-5);
          else // the Gaussian of the rest adds its own tail below its mean
            ASSERT_GE(f->GetOutput()->GetBufferPointer()[g.Index(x, y, z)], double(air) / n - 1e-5);
        }
  }
}

TEST(VolumetricAmbientOcclusion, BitIdenticalForAnyThreadCount)
{
  auto v = RandomVolume(21, 17, 13, 50, -1024.f, 3071.f, true);
  for (auto neighbourhood : { AO::Neighbourhood::Centred, AO::Neighbourhood::Tangent })
    for (bool ties : { true, false })
    {
      auto a = AllMethods(v, R3(3, 3, 3), 0.0, 1, ties, neighbourhood);
      auto b = AllMethods(v, R3(3, 3, 3), 0.0, 5, ties, neighbourhood);
      for (std::size_t i = 0; i < a.size(); ++i)
        EXPECT_TRUE(SameBits(a[i], b[i])) << i << " " << neighbourhood << " ties " << ties;
    }
}

namespace
{
/** Statistics of the values of a box, brute force in double: min and max of all and of those not at \p tie, mean,
 * variance, the tied share. */
struct BoxStatistics
{
  double lo = INFINITY, hi = -INFINITY, restLo = INFINITY, restHi = -INFINITY, mean = 0, variance = 0, tied = 0;
};
BoxStatistics
BruteForceBox(const VolumeType * v, long x, long y, long z, const Radius & r, double tie)
{
  const Grid          g(v);
  std::vector<double> values;
  ForBox(g, x, y, z, r, [&](long q) { values.push_back(v->GetBufferPointer()[q]); });
  BoxStatistics s;
  for (double a : values)
  {
    s.lo = std::min(s.lo, a);
    s.hi = std::max(s.hi, a);
    s.mean += a / values.size();
    s.tied += (a == tie ? 1.0 : 0.0) / values.size();
    if (a != tie)
    {
      s.restLo = std::min(s.restLo, a);
      s.restHi = std::max(s.restHi, a);
    }
  }
  for (double a : values)
    s.variance += (a - s.mean) * (a - s.mean) / values.size();
  return s;
}
} // namespace

// Every voxel of a real-data block (ch2bet's lateral edge: brain, background and the volume's border) against the
// estimators applied to box statistics computed here by brute force, with and without the tie mass.
TEST(VolumetricAmbientOcclusion, RealDataBlockMatchesEstimatorsOnBruteForceBoxStatistics)
{
  const std::string path = obscura_test::kMricronData + "/ch2bet.nii.gz";
  if (!obscura_test::FileExists(path))
    GTEST_SKIP() << "no " << path;
  const VolumeType::Pointer full = ReadVolume(path);
  const long                x0 = 0, y0 = 90, z0 = 70, n = 28; // x from the volume's border into the brain
  const Grid                fg(full);
  auto                      v = MakeVolume(
    n, n, n, 1.0, [&](int x, int y, int z) { return full->GetBufferPointer()[fg.Index(x0 + x, y0 + y, z0 + z)]; });
  const Grid    g(v);
  const float * in = v->GetBufferPointer();
  const double  background = *std::min_element(in, in + g.Count());
  std::size_t   tiedVoxels = 0, tissueBesideTies = 0;
  const Radius  r = R3(4, 4, 4);
  for (bool ties : { true, false })
    for (auto m : { AO::Method::CDFReconstruction, AO::Method::GaussianCDF, AO::Method::Chebyshev })
    {
      auto f = AO::New();
      f->SetInput(v);
      f->SetRadius(r);
      f->SetMethod(m);
      f->SetApproximateErf(false);
      f->SetTieCorrection(ties);
      f->Update();
      const bool tieUsed = ties && m != AO::Method::Chebyshev;
      EXPECT_EQ(std::isnan(f->GetTieValueUsed()), !tieUsed);
      if (tieUsed)
      {
        EXPECT_EQ(f->GetTieValueUsed(), background);
      }
      const float * out = f->GetOutput()->GetBufferPointer();
      for (long z = 0; z < g.nz; ++z)
        for (long y = 0; y < g.ny; ++y)
          for (long x = 0; x < g.nx; ++x)
          {
            const BoxStatistics b = BruteForceBox(v, x, y, z, r, background);
            const double        vp = in[g.Index(x, y, z)];
            TieMass             tie;
            if (tieUsed)
              tie = { background, b.tied, b.restLo, b.restHi };
            double expected = 0;
            if (m == AO::Method::CDFReconstruction)
              expected = CdfReconstructionOcclusion(vp, b.lo, b.hi, b.mean, tie);
            else if (m == AO::Method::GaussianCDF)
              expected = GaussianOcclusion(vp, b.mean, b.variance, false, tie);
            else
              expected = ChebyshevOcclusion(vp, b.mean, b.variance);
            ASSERT_NEAR(out[g.Index(x, y, z)], expected, 2e-4)
              << int(m) << " ties " << ties << " at " << x << "," << y << "," << z;
            tiedVoxels += vp == background;
            tissueBesideTies += vp != background && b.tied > 0;
          }
    }
  EXPECT_GT(tiedVoxels, 1000u);       // the block holds background,
  EXPECT_GT(tissueBesideTies, 1000u); // and tissue whose box holds some: where the rest's ends matter
}

// t^beta's remainder beside the tie mass spans the rest's own ends: on a box of background and two tissue values the
// estimate is the mixture with t^beta over [low, high], not over [background, high].
TEST(AmbientOcclusionEstimators, TieMassRemainderSpansTheRestsOwnEnds)
{
  // 40% at 0, 30% at 100, 30% at 200; at v_p = 100 the count is 0.7 (ties unoccluded).
  const double  mean = 0.3 * 100 + 0.3 * 200;
  const TieMass tie{ 0.0, 0.4, 100.0, 200.0 };
  // The rest: mean 150 over [100, 200], beta = 1, F_rest(100) = 0; the mixture gives 0.4.
  EXPECT_NEAR(CdfReconstructionOcclusion(100, 0, 200, mean, tie), 0.4, 1e-12);
  // With the box's ends: the rest's mean 150 over [0, 200], beta = 3, F_rest(100) = 0.5^3.
  const TieMass boxEnds{ 0.0, 0.4 };
  EXPECT_NEAR(CdfReconstructionOcclusion(100, 0, 200, mean, boxEnds), 0.4 + 0.6 * 0.125, 1e-12);
  // v_p between the tie and the rest's minimum: only the tied share is below.
  EXPECT_NEAR(CdfReconstructionOcclusion(50, 0, 200, mean, tie), 0.4, 1e-12);
  // A flat rest (one value): the step at it.
  EXPECT_NEAR(CdfReconstructionOcclusion(100, 0, 100, 0.6 * 100, { 0.0, 0.4, 100.0, 100.0 }), 1.0, 1e-12);
  EXPECT_NEAR(CdfReconstructionOcclusion(99, 0, 100, 0.6 * 100, { 0.0, 0.4, 100.0, 100.0 }), 0.4, 1e-12);
  // No rest at all (restMinimum > restMaximum): the step at the tie.
  EXPECT_EQ(CdfReconstructionOcclusion(0, 0, 0, 0, { 0.0, 0.5, INFINITY, -INFINITY }), 1.0);
}

// A flat wall, v = 0 for x < 10 and 100 + x beyond: at a wall voxel the tangent sphere lies on the low side, where
// every value is <= v_p, so the exact count and the box estimates give 1; the centred sphere counts its denser half.
TEST(VolumetricAmbientOcclusion, TangentSphereOfAWallLiesOnItsLowSide)
{
  auto         v = MakeVolume(24, 9, 9, 1.0, [](int x, int, int) { return x < 10 ? 0.f : 100.1f + 0.37f * x; });
  const Grid   g(v);
  const Radius r = R3(6, 6, 6);
  const auto   c = AO::TangentCentre(v, r, 10, 4, 4);
  EXPECT_DOUBLE_EQ(c[0], 7.0); // p - (R/2) x: the gradient points to +x
  EXPECT_DOUBLE_EQ(c[1], 4.0);
  EXPECT_DOUBLE_EQ(c[2], 4.0);
  EXPECT_EQ(AO::ExactTangentOcclusionAt(v, r, 10, 4, 4), 1.0);
  // One voxel further in, the sphere around x = 8 (radius 3), counted by the definition.
  int        inside = 0, le = 0;
  const auto c2 = AO::TangentCentre(v, r, 11, 4, 4);
  EXPECT_DOUBLE_EQ(c2[0], 8.0);
  for (int z = 0; z < 9; ++z)
    for (int y = 0; y < 9; ++y)
      for (int x = 0; x < 24; ++x)
        if ((x - 8.0) * (x - 8.0) + (y - 4.0) * (y - 4.0) + (z - 4.0) * (z - 4.0) <= 9.0 + 1e-9)
        {
          ++inside;
          le += v->GetBufferPointer()[g.Index(x, y, z)] <= v->GetBufferPointer()[g.Index(11, 4, 4)];
        }
  EXPECT_DOUBLE_EQ(AO::ExactTangentOcclusionAt(v, r, 11, 4, 4), double(le) / inside);
  for (auto m : { AO::Method::CDFReconstruction, AO::Method::GaussianCDF, AO::Method::Chebyshev, AO::Method::Exact })
  {
    auto f = AO::New();
    f->SetInput(v);
    f->SetRadius(r);
    f->SetMethod(m);
    f->SetNeighbourhood(AO::Neighbourhood::Tangent);
    f->Update();
    // In the flat background (no gradient: the sphere around p) every method gives 1, its box's rounding aside.
    EXPECT_EQ(f->GetOutput()->GetBufferPointer()[g.Index(2, 4, 4)], 1.0f) << int(m);
    if (m == AO::Method::GaussianCDF || m == AO::Method::Chebyshev)
      continue; // their continuous tails reach above v_p at the wall
    EXPECT_FLOAT_EQ(f->GetOutput()->GetBufferPointer()[g.Index(10, 4, 4)], 1.0f) << int(m);
    f->SetNeighbourhood(AO::Neighbourhood::Centred);
    f->Update();
    EXPECT_LT(f->GetOutput()->GetBufferPointer()[g.Index(10, 4, 4)], 0.75f) << int(m);
  }
}

TEST(SeparableGaussian, MatchesBruteForceOnRowsLongerThanAVectorBlock)
{
  auto v = RandomVolume(37, 19, 6, 42, -1024.f, 3071.f, true);
  for (const Radius & r : { R3(3, 3, 3), R3(10, 2, 1) })
  {
    auto          f = RunFilter<Gaussian>(v, r);
    auto          d = RunFilter<Importance>(v, r);
    const auto    ref = ReferenceGaussian(v, r);
    const float * out = f->GetOutput()->GetBufferPointer();
    const float * delta = d->GetOutput()->GetBufferPointer();
    for (std::size_t i = 0; i < ref.size(); ++i)
    {
      ASSERT_NEAR(out[i], ref[i], 2e-3) << "radius " << r << " voxel " << i;
      ASSERT_EQ(delta[i], out[i] - v->GetBufferPointer()[i]) << "G*V - V, as the last pass writes it";
    }
  }
}

TEST(BoxMoments, MatchBruteForceOnRowsLongerThanALineBlock)
{
  auto v = RandomVolume(45, 21, 5, 43, 0.f, 9.f, true);
  CheckMoments(v, R3(3, 2, 1), 1e-4, 1e-5, 1e-5);
  CheckMoments(RandomVolume(70, 3, 2, 44, -1024.f, 3071.f, true), R3(5, 1, 1), 1e-3, 1e-5, 1e-4);
  const Grid g(v);
  auto       f = RunFilter<MinMax>(v, R3(4, 3, 1));
  for (long z = 0; z < g.nz; ++z)
    for (long y = 0; y < g.ny; ++y)
      for (long x = 0; x < g.nx; ++x)
      {
        float a = INFINITY, b = -INFINITY;
        ForBox(g, x, y, z, R3(4, 3, 1), [&](long q) {
          a = std::min(a, v->GetBufferPointer()[q]);
          b = std::max(b, v->GetBufferPointer()[q]);
        });
        ASSERT_EQ(f->GetMinimumOutput()->GetBufferPointer()[g.Index(x, y, z)], a);
        ASSERT_EQ(f->GetMaximumOutput()->GetBufferPointer()[g.Index(x, y, z)], b);
      }
}

TEST(VolumetricAmbientOcclusion, ExactOcclusionAtCountsTheEllipsoidOfAnAnisotropicRadius)
{
  auto          v = RandomVolume(10, 7, 6, 45, 0.f, 4.f, true);
  const auto    rows = AO::SphereRows(R3(3, 2, 1));
  const Grid    g(v);
  const float * in = v->GetBufferPointer();
  for (long z = 0; z < g.nz; ++z)
    for (long y = 0; y < g.ny; ++y)
      for (long x = 0; x < g.nx; ++x)
      {
        int n = 0, le = 0;
        ForBox(g, x, y, z, R3(3, 2, 1), [&](long q) {
          const long dx = q % g.nx - x, dy = (q / g.nx) % g.ny - y, dz = q / (g.nx * g.ny) - z;
          if (4 * dx * dx + 9 * dy * dy + 36 * dz * dz <= 36) // (dx/3)^2 + (dy/2)^2 + dz^2 <= 1
          {
            ++n;
            le += in[q] <= in[g.Index(x, y, z)];
          }
        });
        ASSERT_EQ(AO::ExactOcclusionAt(v, rows, x, y, z), double(le) / n);
      }
}

// The kernels (cuda/obscuraSeparable.h, cuda/obscuraAmbientOcclusion.h) through the filters' SetDevice, run by the
// CPU-emulated launch one thread at a time, as a GPU runs them: the same bits as the filters' threads, which run
// the same kernels kLanes threads at a time (ThreaderExecutor), for every filter, odd extents and anisotropic radii.
namespace
{
DeviceChoice
EmulatedKernels()
{
  DeviceChoice d;
  d.kernels = true;
  d.emulated = true;
  d.label = "CUDA kernels, emulated on the CPU";
  return d;
}
template <class TImage>
bool
SameBits(const TImage * a, const TImage * b)
{
  const std::size_t n = a->GetLargestPossibleRegion().GetNumberOfPixels();
  return n == b->GetLargestPossibleRegion().GetNumberOfPixels() &&
         std::memcmp(a->GetBufferPointer(), b->GetBufferPointer(), n * sizeof(*a->GetBufferPointer())) == 0;
}
/** The filter's outputs on the threads and through the emulated kernels. */
template <class TFilter, class TInput, class Configure>
std::array<typename TFilter::Pointer, 2>
BothWays(const TInput * input, Configure && configure)
{
  std::array<typename TFilter::Pointer, 2> f = { TFilter::New(), TFilter::New() };
  f[1]->SetDevice(EmulatedKernels());
  for (auto & filter : f)
  {
    filter->SetInput(input);
    configure(filter.GetPointer());
    filter->Update();
  }
  return f;
}
const Radius kDeviceRadii[] = { R3(3, 2, 4), R3(0, 2, 1), R3(5, 5, 0), R3(1, 1, 1) };
} // namespace

TEST(SeparableKernels, GaussianAndSpatialImportanceEqualTheThreadsBitForBit)
{
  const auto v = RandomVolume(37, 23, 19, 11, -1000.0f, 3000.0f);
  for (const Radius & r : kDeviceRadii)
  {
    const auto g = BothWays<Gaussian>(v.GetPointer(), [&](Gaussian * f) { f->SetRadius(r); });
    EXPECT_TRUE(SameBits(g[0]->GetOutput(), g[1]->GetOutput())) << r;
    const auto d = BothWays<Importance>(v.GetPointer(), [&](Importance * f) { f->SetRadius(r); });
    EXPECT_TRUE(SameBits(d[0]->GetOutput(), d[1]->GetOutput())) << r;
  }
  // Integer pixels become float exactly, so the kernels take them too.
  using ShortImage = itk::Image<short, 3>;
  auto s = ShortImage::New();
  s->SetRegions(v->GetLargestPossibleRegion());
  s->Allocate();
  for (std::size_t i = 0; i < v->GetLargestPossibleRegion().GetNumberOfPixels(); ++i)
    s->GetBufferPointer()[i] = static_cast<short>(v->GetBufferPointer()[i]);
  using ShortImportance = itk::SpatialImportanceImageFilter<ShortImage>;
  const auto d = BothWays<ShortImportance>(s.GetPointer(), [](ShortImportance * f) { f->SetRadius(4); });
  EXPECT_TRUE(SameBits(d[0]->GetOutput(), d[1]->GetOutput()));
}

TEST(SeparableKernels, BoxMinimumMaximumAndMomentsEqualTheThreadsBitForBit)
{
  const auto v = RandomVolume(41, 17, 23, 12, -1024.0f, 2000.0f, true); // integers: ties everywhere
  for (const Radius & r : kDeviceRadii)
  {
    const auto m = BothWays<MinMax>(v.GetPointer(), [&](MinMax * f) { f->SetRadius(r); });
    EXPECT_TRUE(SameBits(m[0]->GetMinimumOutput(), m[1]->GetMinimumOutput())) << r;
    EXPECT_TRUE(SameBits(m[0]->GetMaximumOutput(), m[1]->GetMaximumOutput())) << r;
    for (bool variance : { true, false })
    {
      const auto b = BothWays<Moments>(v.GetPointer(), [&](Moments * f) {
        f->SetRadius(r);
        f->SetComputeVariance(variance);
      });
      EXPECT_TRUE(SameBits(b[0]->GetMeanOutput(), b[1]->GetMeanOutput())) << r;
      if (variance)
        EXPECT_TRUE(SameBits(b[0]->GetVarianceOutput(), b[1]->GetVarianceOutput())) << r;
      else
        EXPECT_EQ(b[1]->GetVarianceOutput()->GetBufferedRegion().GetNumberOfPixels(), 0u);
    }
  }
}

TEST(SeparableKernels, RadiiBeyondTheVolumeAndSingleSlicesEqualTheThreads)
{
  // Windows wider than the volume (every box truncated on both sides) and a volume one slice thick.
  for (const auto & shape : { std::array<int, 3>{ 5, 4, 3 }, std::array<int, 3>{ 9, 7, 1 } })
  {
    const auto v = RandomVolume(shape[0], shape[1], shape[2], 14, -50.0f, 50.0f, true);
    for (const Radius & r : { R3(6, 1, 9), R3(2, 8, 0), R3(11, 11, 11) })
    {
      const auto g = BothWays<Importance>(v.GetPointer(), [&](Importance * f) { f->SetRadius(r); });
      EXPECT_TRUE(SameBits(g[0]->GetOutput(), g[1]->GetOutput())) << r;
      const auto m = BothWays<MinMax>(v.GetPointer(), [&](MinMax * f) { f->SetRadius(r); });
      EXPECT_TRUE(SameBits(m[0]->GetMinimumOutput(), m[1]->GetMinimumOutput())) << r;
      EXPECT_TRUE(SameBits(m[0]->GetMaximumOutput(), m[1]->GetMaximumOutput())) << r;
      const auto b = BothWays<Moments>(v.GetPointer(), [&](Moments * f) { f->SetRadius(r); });
      EXPECT_TRUE(SameBits(b[0]->GetMeanOutput(), b[1]->GetMeanOutput())) << r;
      EXPECT_TRUE(SameBits(b[0]->GetVarianceOutput(), b[1]->GetVarianceOutput())) << r;
      for (auto method : { AO::Method::CDFReconstruction, AO::Method::GaussianCDF })
      {
        const auto a = BothWays<AO>(v.GetPointer(), [&](AO * f) {
          f->SetRadius(r);
          f->SetMethod(method);
        });
        EXPECT_TRUE(SameBits(a[0]->GetOutput(), a[1]->GetOutput())) << r << " " << method;
      }
    }
  }
}

TEST(SeparableKernels, VolumetricAOEqualsTheThreadsBitForBitOnRealData)
{
  const std::string path = obscura_test::kMricronData + "/ch2bet.nii.gz";
  if (!obscura_test::FileExists(path))
    GTEST_SKIP() << "no " << path;
  const VolumeType::Pointer full = ReadVolume(path);
  const Grid                fg(full);
  // A block from the border (background ties) into the brain, on an anisotropic grid for the tangent gradient.
  auto v = MakeVolume(
    31, 26, 21, 1.0, [&](int x, int y, int z) { return full->GetBufferPointer()[fg.Index(x, 90 + y, 70 + z)]; });
  const double spacing[3] = { 1.0, 0.8, 1.5 };
  v->SetSpacing(spacing);
  for (auto method : { AO::Method::CDFReconstruction, AO::Method::GaussianCDF, AO::Method::Chebyshev })
    for (auto neighbourhood : { AO::Neighbourhood::Centred, AO::Neighbourhood::Tangent })
      for (bool ties : { true, false })
        for (bool approximate : { true, false })
        {
          const auto f = BothWays<AO>(v.GetPointer(), [&](AO * a) {
            a->SetRadius(R3(5, 4, 3));
            a->SetMethod(method);
            a->SetNeighbourhood(neighbourhood);
            a->SetTieCorrection(ties);
            a->SetApproximateErf(approximate);
          });
          EXPECT_TRUE(SameBits(f[0]->GetOutput(), f[1]->GetOutput()))
            << method << " " << neighbourhood << " ties " << ties << " approximate " << approximate;
          const double t0 = f[0]->GetTieValueUsed(), t1 = f[1]->GetTieValueUsed();
          EXPECT_TRUE(t0 == t1 || (std::isnan(t0) && std::isnan(t1))) << t0 << " " << t1;
        }
  // A given tie value, and the exact count (no kernel: the threads run it whatever the device).
  const auto tie = BothWays<AO>(v.GetPointer(), [](AO * a) {
    a->SetRadius(3);
    a->SetTieValue(0.0);
  });
  EXPECT_TRUE(SameBits(tie[0]->GetOutput(), tie[1]->GetOutput()));
  EXPECT_EQ(tie[1]->GetTieValueUsed(), 0.0);
  const auto exact = BothWays<AO>(v.GetPointer(), [](AO * a) {
    a->SetRadius(2);
    a->SetMethod(AO::Method::Exact);
  });
  EXPECT_TRUE(SameBits(exact[0]->GetOutput(), exact[1]->GetOutput()));
}

TEST(SeparableKernels, ADeviceChoiceRunsTheKernelsNotTheThreads)
{
  // Without a GPU the device launch fails: proof that a choice with kernels (not emulated) leaves the threads.
  std::string reason;
  if (CudaDeviceAvailable(reason))
    GTEST_SKIP() << "a CUDA device answers here";
  DeviceChoice device = EmulatedKernels();
  device.emulated = false;
  const auto v = RandomVolume(8, 8, 8, 13, 0.0f, 1.0f);
  auto       f = Importance::New();
  f->SetInput(v);
  f->SetDevice(device);
  EXPECT_ANY_THROW(f->Update());
  auto cpu = Importance::New();
  cpu->SetInput(v);
  EXPECT_NO_THROW(cpu->Update()); // the default is the CPU
  EXPECT_FALSE(cpu->GetDevice().kernels);
}
