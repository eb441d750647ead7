// SPDX-License-Identifier: BSD-3-Clause
// Volumetric obscurances (thesis sec. 5.3): line geometry, the stack sweep against an independent brute-force march,
// eq. 5.1's hemisphere on phantoms with closed forms (flat surfaces, a spherical cavity), extreme cases, the corner
// phantom of fig. 5.4, thread-count determinism.
#include "itkVolumetricObscuranceImageFilter.h"
#include "itkMultiThreaderBase.h"
#include "obscuraObscuranceBruteForce.h"
#include "obscuraObscuranceLogic.h"
#include "obscuraTestErrors.h"
#include "obscuraTestVolumes.h"
#include "obscuraViewpointSphere.h"
#include "obscuraVoxelLines.h"
#include "obscuraRayGeometry.h"
#include <gtest/gtest.h>
#include <cstring>
#include <functional>
#include <random>

using obscura::VolumeType;
using Filter = itk::VolumetricObscuranceImageFilter<>;
using Rho = itk::ObscuranceEnums::Rho;
using Density = itk::ObscuranceEnums::Density;
using Domain = itk::ObscuranceEnums::Domain;

namespace
{
const Domain kAllDomains[] = { Domain::Hemisphere, Domain::Sphere };
const Rho    kAllRho[] = { Rho::AllOrNothing, Rho::Linear, Rho::Exponential, Rho::SquareRoot };

using Settings = obscura_test::ObscuranceSettings;
using Result = obscura_test::ObscuranceResult;

Result
RunFilter(const VolumeType * volume, const Settings & s)
{
  auto f = Filter::New();
  f->SetInput(volume);
  f->SetNumberOfDirections(s.directions);
  f->SetMaximumDistance(s.dmax);
  f->SetRho(s.rho);
  f->SetDensity(s.density);
  f->SetDomain(s.domain);
  f->SetColorBleeding(s.color);
  f->SetClassification(s.classification);
  if (s.threads > 0)
  {
    f->GetMultiThreader()->SetMaximumNumberOfThreads(s.threads);
    f->SetNumberOfWorkUnits(s.threads); // the filter hands its own setting to its threader
  }
  if (s.kernels)
  {
    obscura::DeviceChoice device;
    device.kernels = device.emulated = true;
    device.label = "CUDA kernels, emulated on the CPU";
    f->SetDevice(device);
  }
  f->Update();
  Result            r;
  const std::size_t n = volume->GetLargestPossibleRegion().GetNumberOfPixels();
  r.o.assign(f->GetOutput()->GetBufferPointer(), f->GetOutput()->GetBufferPointer() + n);
  if (s.color)
    for (std::size_t i = 0; i < n; ++i)
      for (int c = 0; c < 3; ++c)
        r.rgb.push_back(f->GetColorOutput()->GetBufferPointer()[i][c]);
  return r;
}

using obscura_test::BruteForce;

/** The filter's fixed point (terms rounded to about 1e-8) against the reference's double sums, then float. */
constexpr double kFixedPointTolerance = 2e-6;

::testing::AssertionResult
Near(const std::vector<float> & a, const std::vector<float> & b, double tolerance = kFixedPointTolerance)
{
  if (a.size() != b.size())
    return ::testing::AssertionFailure() << "sizes " << a.size() << " and " << b.size();
  for (std::size_t i = 0; i < a.size(); ++i)
    if (!(std::abs(double(a[i]) - double(b[i])) <= tolerance))
      return ::testing::AssertionFailure() << "element " << i << ": " << a[i] << " vs " << b[i];
  return ::testing::AssertionSuccess();
}

/** The one-line description of the itk::ExceptionObject \a f throws, or "<no error>". */
std::string
ItkErrorOf(const std::function<void()> & f)
{
  try
  {
    f();
  }
  catch (const itk::ExceptionObject & e)
  {
    return e.GetDescription();
  }
  return "<no error>";
}

VolumeType::Pointer
RandomVolume(int nx, int ny, int nz, unsigned seed, int levels = 5)
{
  std::mt19937                       rng(seed);
  std::uniform_int_distribution<int> u(0, levels - 1); // few levels: many ties, which must not occlude
  return obscura_test::MakeVolume(nx, ny, nz, 1.0, [&](int, int, int) { return float(u(rng)); });
}

obscura::Classification
GreyRamp()
{
  return obscura_test::MakeClassification(
    0.0, 4.0, 5, [](double s) { return float(s / 4.0); }, 0.8f, 0.4f, 0.2f);
}
} // namespace

TEST(VoxelLines, EveryVoxelOnExactlyOneLineAndStepsFollowTheDirection)
{
  const obscura::ViewpointSphere sphere(162);
  for (const std::array<int, 3> size : { std::array<int, 3>{ 7, 5, 3 }, { 1, 6, 4 }, { 5, 1, 1 }, { 1, 1, 1 } })
    for (int d = 0; d < sphere.Size(); ++d)
    {
      const obscura::VoxelLines lines(size, sphere.Direction(d) * glm::dvec3(1.0, 2.0, 0.5));
      std::vector<int>          hits(std::size_t(size[0]) * size[1] * size[2], 0);
      for (std::size_t l = 0; l < lines.LineCount(); ++l)
      {
        const auto line = lines.GetLine(l);
        for (int s = line.begin; s < line.end; ++s)
        {
          const std::ptrdiff_t p = line.base + lines.StepOffset(s);
          ASSERT_GE(p, 0);
          ASSERT_LT(p, std::ptrdiff_t(hits.size()));
          ++hits[p];
          if (s > line.begin)
          {
            // A step moves one voxel along the major axis (in the direction's sense) and at most one elsewhere.
            const std::ptrdiff_t q = line.base + lines.StepOffset(s - 1);
            const int            dp[3] = { int(p % size[0] - q % size[0]),
                                           int((p / size[0]) % size[1] - (q / size[0]) % size[1]),
                                           int(p / (size[0] * size[1]) - q / (size[0] * size[1])) };
            for (int a = 0; a < 3; ++a)
            {
              EXPECT_LE(std::abs(dp[a]), 1);
              if (dp[a] != 0)
              {
                EXPECT_GT(dp[a] * lines.Step()[a], 0.0) << "a step against the direction";
              }
            }
            EXPECT_EQ(std::abs(dp[lines.MajorAxis()]), 1);
          }
        }
      }
      for (int h : hits)
        ASSERT_EQ(h, 1) << "direction " << d << " size " << size[0] << "x" << size[1] << "x" << size[2];
    }
}

TEST(Obscurance, StackSweepEqualsBruteForceForEveryRho)
{
  const auto volume = RandomVolume(9, 7, 6, 1);
  for (Domain domain : kAllDomains)
    for (Rho rho : kAllRho)
      for (double dmax : { 2.0, 4.5, 100.0 })
      {
        Settings s;
        s.rho = rho;
        s.dmax = dmax;
        s.domain = domain;
        EXPECT_TRUE(Near(RunFilter(volume, s).o, BruteForce(volume, s).o)) << domain << " " << rho << " dmax " << dmax;
      }
}

TEST(Obscurance, OpacityDensityAndColourBleedingEqualBruteForce)
{
  auto volume = RandomVolume(8, 9, 5, 2);
  volume->SetSpacing(itk::Vector<double, 3>(std::array<double, 3>{ 1.0, 0.7, 1.6 }.data()));
  for (bool rotated : { false, true })
  {
    if (rotated)
    {
      // An oblique direction matrix: normals and lines must both follow it into physical space.
      VolumeType::DirectionType d;
      const double              c = std::cos(0.5), sn = std::sin(0.5);
      d.Fill(0.0);
      d[0][0] = c;
      d[0][1] = -sn;
      d[1][0] = sn;
      d[1][1] = c;
      d[2][2] = 1.0;
      volume->SetDirection(d);
    }
    for (Domain domain : kAllDomains)
      for (Rho rho : kAllRho)
      {
        Settings s;
        s.rho = rho;
        s.dmax = 3.0;
        s.density = Density::Opacity;
        s.domain = domain;
        s.color = true;
        s.classification = GreyRamp();
        const Result a = RunFilter(volume, s), b = BruteForce(volume, s);
        EXPECT_TRUE(Near(a.o, b.o)) << domain << " " << rho << " rotated " << rotated;
        EXPECT_TRUE(Near(a.rgb, b.rgb)) << domain << " " << rho << " rotated " << rotated;
      }
  }
}

TEST(Obscurance, TheCudaSweepEmulatedIsBitIdenticalToTheCpu)
{
  // The kernel does the filter's operations in its order (cuda/kernels/obscuraObscuranceKernel.h): the same bits,
  // on an anisotropic, rotated grid, for every rho and domain, with opacity density and colour bleeding, and with
  // d_max beyond the lines' length.
  auto volume = RandomVolume(11, 9, 7, 5);
  volume->SetSpacing(itk::Vector<double, 3>(std::array<double, 3>{ 0.9, 0.7, 1.6 }.data()));
  VolumeType::DirectionType d;
  const double              c = std::cos(0.3), sn = std::sin(0.3);
  d.Fill(0.0);
  d[0][0] = c;
  d[0][2] = sn;
  d[1][1] = 1.0;
  d[2][0] = -sn;
  d[2][2] = c;
  volume->SetDirection(d);
  for (Domain domain : kAllDomains)
    for (Rho rho : kAllRho)
      for (bool opacity : { false, true })
      {
        Settings s;
        s.directions = 42;
        s.rho = rho;
        s.dmax = opacity ? 3.5 : 40.0;
        s.domain = domain;
        s.density = opacity ? Density::Opacity : Density::Intensity;
        s.color = opacity;
        s.classification = GreyRamp();
        const Result cpu = RunFilter(volume, s);
        s.kernels = true;
        const Result gpu = RunFilter(volume, s);
        ASSERT_EQ(cpu.o.size(), gpu.o.size());
        EXPECT_EQ(0, std::memcmp(cpu.o.data(), gpu.o.data(), cpu.o.size() * sizeof(float)))
          << domain << " " << rho << " opacity " << opacity;
        EXPECT_EQ(cpu.rgb, gpu.rgb) << domain << " " << rho;
        // Not trivially equal: the phantom is partly occluded.
        EXPECT_LT(*std::min_element(gpu.o.begin(), gpu.o.end()), 0.9f);
      }
  Settings s;
  s.kernels = true;
  s.dmax = 300.0;
  // A choice not resolved from `auto` is strict: a one-line error (under auto the CPU runs it: DeviceFallback).
  std::string error = "<no error>";
  try
  {
    RunFilter(volume, s);
  }
  catch (const std::runtime_error & e)
  {
    error = e.what();
  }
  EXPECT_NE(error.find("stack entries, too few for MaximumDistance 300 (--device auto or cpu"), std::string::npos)
    << error;
}

TEST(Obscurance, ExtremeCases)
{
  const auto random = RandomVolume(10, 8, 7, 3);
  Settings   s;
  // d_max beyond the volume: every occluder on a line counts; with all-or-nothing (rho free of d_max) a larger
  // d_max changes nothing.
  s.dmax = 1000.0;
  EXPECT_TRUE(Near(RunFilter(random, s).o, BruteForce(random, s).o));
  s.rho = Rho::AllOrNothing;
  const Result far = RunFilter(random, s);
  EXPECT_TRUE(Near(far.o, BruteForce(random, s).o));
  s.dmax = 1e6;
  EXPECT_EQ(RunFilter(random, s).o, far.o);
  s.rho = Rho::SquareRoot;
  // d_max = 1 voxel: no sphere direction is axis-aligned, so one line step is longer than 1 and nothing occludes.
  s.dmax = 1.0;
  for (float o : RunFilter(random, s).o)
    ASSERT_EQ(o, 1.0f);
  // A constant volume: nothing is denser than anything, O = 1 and W = ambient exactly.
  s.dmax = 64.0;
  s.color = true;
  s.classification = GreyRamp();
  const Result flat = RunFilter(obscura_test::MakeVolume(6, 5, 4, 1.0, [](int, int, int) { return 2.0f; }), s);
  for (float o : flat.o)
    ASSERT_EQ(o, 1.0f);
  for (float c : flat.rgb)
    ASSERT_EQ(c, 1.0f);
  s.color = false;
  // Densities decreasing along the lines (the stack's worst case: everything pushed, popped at once).
  for (const auto & volume :
       { obscura_test::MakeVolume(40, 1, 1, 1.0, [](int x, int, int) { return float(-x); }),
         obscura_test::MakeVolume(12, 11, 10, 1.0, [](int x, int y, int z) { return float(-(x + 2 * y + 3 * z)); }) })
    for (double dmax : { 3.0, 64.0 })
    {
      s.dmax = dmax;
      EXPECT_TRUE(Near(RunFilter(volume, s).o, BruteForce(volume, s).o));
    }
  // One-voxel-thick volumes, each orientation, and a single voxel.
  s.dmax = 5.0;
  for (const auto & size : { std::array<int, 3>{ 1, 9, 8 }, { 9, 1, 8 }, { 9, 8, 1 }, { 1, 1, 1 } })
  {
    const auto thin = RandomVolume(size[0], size[1], size[2], 4);
    for (Domain domain : kAllDomains)
    {
      s.domain = domain;
      EXPECT_TRUE(Near(RunFilter(thin, s).o, BruteForce(thin, s).o)) << domain;
    }
  }
  // A bright voxel at the end of a 1x1xN column: it is never occluded, its neighbour is (over the sphere, by the
  // directions close enough to +z that their line steps straight onto it; its hemisphere faces away, -z).
  s.domain = Domain::Sphere;
  const auto   column = obscura_test::MakeVolume(1, 1, 6, 1.0, [](int, int, int z) { return z == 5 ? 1.0f : 0.0f; });
  const Result c = RunFilter(column, s);
  EXPECT_EQ(c.o[5], 1.0f);
  EXPECT_LT(c.o[4], 1.0f);
  s.domain = Domain::Hemisphere;
  EXPECT_EQ(RunFilter(column, s).o[4], 1.0f);
}

TEST(Obscurance, BitIdenticalForAnyThreadCount)
{
  const auto volume = RandomVolume(24, 20, 18, 5, 50);
  Settings   s;
  s.directions = 162;
  s.dmax = 16;
  s.color = true;
  s.classification = GreyRamp();
  s.threads = 1;
  const Result one = RunFilter(volume, s);
  for (int t : { 2, 3, 7 })
  {
    s.threads = t;
    const Result r = RunFilter(volume, s);
    EXPECT_EQ(r.o, one.o) << t << " threads";
    EXPECT_EQ(r.rgb, one.rgb) << t << " threads";
  }
}

TEST(Obscurance, OutputKeepsGeometryAndParametersAreChecked)
{
  auto volume = RandomVolume(5, 4, 3, 6);
  volume->SetOrigin(itk::Point<double, 3>(std::array<double, 3>{ -3.0, 2.0, 7.0 }.data()));
  VolumeType::DirectionType dir;
  dir.Fill(0.0);
  dir[0][1] = 1.0;
  dir[1][0] = -1.0;
  dir[2][2] = 1.0;
  volume->SetDirection(dir);
  auto f = Filter::New();
  f->SetInput(volume);
  f->SetMaximumDistance(3);
  f->Update();
  EXPECT_EQ(f->GetOutput()->GetOrigin(), volume->GetOrigin());
  EXPECT_EQ(f->GetOutput()->GetDirection(), volume->GetDirection());
  EXPECT_EQ(f->GetOutput()->GetSpacing(), volume->GetSpacing());
  EXPECT_EQ(f->GetNumberOfDirections(), 162u);
  EXPECT_EQ(f->GetRho(), Rho::SquareRoot);
  std::ostringstream os;
  f->Print(os);
  EXPECT_NE(os.str().find("Rho: SquareRoot"), std::string::npos);

  EXPECT_EQ(f->GetDomain(), Domain::Hemisphere);
  EXPECT_NE(os.str().find("Domain: Hemisphere"), std::string::npos);

  auto bad = Filter::New();
  bad->SetInput(volume);
  bad->SetNumberOfDirections(100);
  auto expectOneLine = [&](const std::string & part) {
    const std::string message = ItkErrorOf([&] { bad->Update(); });
    EXPECT_NE(message.find(part), std::string::npos) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  };
  expectOneLine("NumberOfDirections must be 12, 42, 162, 642 or 2562, not 100");
  bad->SetNumberOfDirections(12);
  bad->SetColorBleeding(true); // without a classification
  expectOneLine("colour bleeding and opacity density need a classification");
  bad->SetColorBleeding(false);
  bad->SetMaximumDistance(0.0);
  expectOneLine("MaximumDistance must be positive and finite, not 0");
}

TEST(Obscurance, RhoFunctionsAreTheThesisCurves)
{
  for (double x : { 0.01, 0.25, 0.5, 1.0 })
  {
    EXPECT_EQ(Filter::Rho(Rho::AllOrNothing, x), 0.0);
    EXPECT_DOUBLE_EQ(Filter::Rho(Rho::Linear, x), x);
    EXPECT_NEAR(Filter::Rho(Rho::Exponential, x), 1.0 - std::exp(-x), 1e-15);
    EXPECT_DOUBLE_EQ(Filter::Rho(Rho::SquareRoot, x), std::sqrt(x));
  }
}

namespace
{
/** The thesis' corner phantom (128^3, fig. 5.4; d_max = 64 voxels as there): three mutually perpendicular opaque walls
 * (x = 0 green, y = 0 blue, floor z = 0 white), the rest transparent; density from the opacity. */
template <int N>
struct CornerOf
{
  static constexpr int n = N;
  VolumeType::Pointer  volume = obscura_test::MakeVolume(
    n, n, n, 1.0, [](int x, int y, int z) { return z == 0 ? 3.0f : (x == 0 ? 1.0f : (y == 0 ? 2.0f : 0.0f)); });
  obscura::Classification cls = [] {
    obscura::Classification c =
      obscura_test::MakeClassification(0.0, 3.0, 4, [](double s) { return s > 0.5 ? 1.f : 0.f; });
    const float rgb[12] = { 0, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1 };
    c.rgb.assign(rgb, rgb + 12);
    return c;
  }();
  Result
  Run(Rho rho, Domain domain = Domain::Sphere, Density density = Density::Opacity) const
  {
    Settings s;
    s.directions = 162;
    s.dmax = n / 2;
    s.rho = rho;
    s.domain = domain;
    s.density = density;
    s.color = true;
    s.classification = cls;
    return RunFilter(volume, s);
  }
  static std::size_t
  At(int x, int y, int z)
  {
    return x + n * (y + std::size_t(n) * z);
  }
};
using Corner = CornerOf<96>; // d_max 48: every probe below lies within the volume and at the distances it names
} // namespace

// Over the sphere (the option), air in the corner sees the three walls; the walls, of equal opacity, occlude none.
TEST(Obscurance, CornerPhantomDarkensTowardsTheCornerAndBleedsColours)
{
  const Corner corner;
  const Result r = corner.Run(Rho::SquareRoot);
  // Along the diagonal the obscurance falls towards the corner.
  for (int i = 2; i < 40; ++i)
    EXPECT_LE(r.o[Corner::At(i - 1, i - 1, i - 1)], r.o[Corner::At(i, i, i)]) << i;
  EXPECT_LT(r.o[Corner::At(1, 1, 1)], r.o[Corner::At(8, 8, 8)]);
  EXPECT_LT(r.o[Corner::At(8, 8, 8)], r.o[Corner::At(20, 20, 20)]);
  // Beyond d_max from every wall nothing occludes; the walls themselves are never occluded (nothing is denser).
  EXPECT_EQ(r.o[Corner::At(80, 80, 80)], 1.0f);
  EXPECT_EQ(r.o[Corner::At(0, 20, 20)], 1.0f);
  // Next to one wall, far from the others, about half of the directions hit it (all-or-nothing: they count 0).
  EXPECT_NEAR(corner.Run(Rho::AllOrNothing).o[Corner::At(1, 80, 80)], 0.5, 0.05);
  auto rgb = [&](int x, int y, int z) {
    const std::size_t i = 3 * Corner::At(x, y, z);
    return std::array<float, 3>{ r.rgb[i], r.rgb[i + 1], r.rgb[i + 2] };
  };
  // Air by the green wall is green, by the blue wall blue; on the white floor near each wall the wall's colour bleeds.
  auto green = rgb(1, 80, 80), blue = rgb(80, 1, 80), floorGreen = rgb(2, 80, 1), floorBlue = rgb(80, 2, 1);
  EXPECT_GT(green[1], green[0]);
  EXPECT_GT(green[1], green[2]);
  EXPECT_GT(blue[2], blue[0]);
  EXPECT_GT(blue[2], blue[1]);
  EXPECT_GT(floorGreen[1], floorGreen[2]);
  EXPECT_GT(floorBlue[2], floorBlue[1]);
  // Far from the walls: the ambient white.
  EXPECT_EQ(rgb(80, 80, 80), (std::array<float, 3>{ 1.f, 1.f, 1.f }));
}

TEST(Obscurance, CornerPhantomOrdersTheRhoFamiliesAsFigure54)
{
  // rho_aon <= rho_exp <= rho_lin <= rho_sqrt on (0, 1], so the obscurances are ordered voxel by voxel:
  // all-or-nothing darkest, then exponential, linear, and square root the lightest. The order holds at any size; a
  // 64^3 corner costs an eighth of a 128^3 one (four runs on 128^3: 33 s in Release, 220 s under AddressSanitizer).
  const CornerOf<64>  corner;
  std::vector<Result> r;
  for (Rho rho : kAllRho)
    r.push_back(corner.Run(rho));
  const int order[4] = { 0, 2, 1, 3 }; // AllOrNothing, Exponential, Linear, SquareRoot
  for (int k = 1; k < 4; ++k)
  {
    double meanLow = 0, meanHigh = 0;
    for (std::size_t i = 0; i < r[0].o.size(); ++i)
    {
      ASSERT_LE(r[order[k - 1]].o[i], r[order[k]].o[i]) << i;
      meanLow += r[order[k - 1]].o[i];
      meanHigh += r[order[k]].o[i];
    }
    EXPECT_LT(meanLow, meanHigh);
  }
}

TEST(Obscurance, CornerPhantomOverTheHemisphere)
{
  const Corner corner;
  // Opacity density: air beside a wall faces away from it (its normal points to lower density), so it is open;
  // the walls (equal opacity, which does not occlude) are open too. On the floor near a wall, the air's hemisphere
  // faces up and sees the wall at grazing angles: the wall's colour still bleeds there.
  const Result r = corner.Run(Rho::SquareRoot, Domain::Hemisphere);
  EXPECT_EQ(r.o[Corner::At(1, 80, 80)], 1.0f);
  EXPECT_EQ(r.o[Corner::At(0, 20, 20)], 1.0f);
  const std::size_t floorGreen = 3 * Corner::At(2, 80, 1), floorBlue = 3 * Corner::At(80, 2, 1);
  EXPECT_GT(r.rgb[floorGreen + 1], r.rgb[floorGreen + 2]);
  EXPECT_GT(r.rgb[floorBlue + 2], r.rgb[floorBlue + 1]);
  EXPECT_LT(r.o[Corner::At(2, 80, 1)], 1.0f);
  // Intensity density (green 1 < blue 2 < floor 3): the green wall's surface faces +x and sees the denser floor
  // and blue wall, more of them and nearer towards the corner; the floor, the densest, is never occluded.
  const Result i = corner.Run(Rho::SquareRoot, Domain::Hemisphere, Density::Intensity);
  EXPECT_LT(i.o[Corner::At(0, 2, 2)], i.o[Corner::At(0, 10, 10)]);
  EXPECT_LT(i.o[Corner::At(0, 10, 10)], i.o[Corner::At(0, 40, 40)]);
  EXPECT_LT(i.o[Corner::At(0, 40, 40)], 1.0f);
  EXPECT_EQ(i.o[Corner::At(40, 40, 0)], 1.0f);
}

namespace
{
/** A density ramp across a plane: 0 below, 1 above, linear over `width` mm along the unit physical normal `up`
 * through the volume centre. */
VolumeType::Pointer
PlaneRamp(int n, const glm::dvec3 & up, double width, const std::array<double, 3> & spacing,
          const VolumeType::DirectionType * direction = nullptr)
{
  auto v = obscura_test::MakeVolume(n, n, n, 1.0, [](int, int, int) { return 0.0f; });
  v->SetSpacing(itk::Vector<double, 3>(spacing.data()));
  if (direction)
    v->SetDirection(*direction);
  const auto g = obscura::VolumeGeometry::FromImage(v.GetPointer());
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x)
      {
        const double h = glm::dot(g.IndexToPhysical(glm::dvec3(x, y, z)) - g.centre, up);
        v->SetPixel({ { x, y, z } }, float(std::clamp(0.5 + h / width, 0.0, 1.0)));
      }
  return v;
}
} // namespace

TEST(Obscurance, AnOpenFlatSurfaceGetsOneOverTheHemisphereAndAboutAHalfOverTheSphere)
{
  // Axis-aligned ramp: along every direction of the open hemisphere (towards lower density) nothing is denser, so
  // eq. 5.1 gives exactly 1 on the ramp; over the sphere, the half of the directions that climb it are occluded at
  // once (all-or-nothing: they count 0), so O is about 0.5.
  const int  n = 24;
  const auto ramp = PlaneRamp(n, { 0, 0, 1 }, 4.0, { 1.0, 1.0, 1.0 });
  Settings   s;
  s.directions = 162;
  s.dmax = 8;
  s.rho = Rho::AllOrNothing;
  const Result hemi = RunFilter(ramp, s);
  s.domain = Domain::Sphere;
  const Result sphere = RunFilter(ramp, s);
  for (int z = 10; z <= 13; ++z) // 0 < D < 1 and a non-zero central difference
  {
    const std::size_t i = 12 + n * (12 + std::size_t(n) * z);
    EXPECT_EQ(hemi.o[i], 1.0f) << z;
    EXPECT_NEAR(sphere.o[i], 0.5, 0.05) << z;
  }
}

TEST(Obscurance, TheHemisphereFollowsAnObliqueSurfaceOnARotatedAnisotropicGrid)
{
  // The normal must be the physical one: from index-space differences (spacing or direction ignored), the
  // hemisphere would tilt into the ramp and the directions entering it would be occluded.
  VolumeType::DirectionType d;
  const double              c = std::cos(0.4), sn = std::sin(0.4);
  d.Fill(0.0);
  d[0][0] = c;
  d[0][2] = sn;
  d[1][1] = 1.0;
  d[2][0] = -sn;
  d[2][2] = c;
  const glm::dvec3 up = glm::normalize(glm::dvec3(0.3, -0.5, 0.8));
  const int        n = 28;
  const auto       ramp = PlaneRamp(n, up, 6.0, { 0.8, 1.0, 1.3 }, &d);
  Settings         s;
  s.directions = 162;
  s.dmax = 6;
  s.rho = Rho::AllOrNothing;
  const Result r = RunFilter(ramp, s);
  double       minimum = 1.0, mean = 0.0;
  int          count = 0;
  for (int z = 8; z < n - 8; ++z)
    for (int y = 8; y < n - 8; ++y)
      for (int x = 8; x < n - 8; ++x)
      {
        const float v = ramp->GetPixel({ { x, y, z } });
        if (v > 0.2f && v < 0.8f)
        {
          const double o = r.o[x + n * (y + std::size_t(n) * z)];
          minimum = std::min(minimum, o);
          mean += o;
          ++count;
        }
      }
  ASSERT_GT(count, 100);
  // Not exactly 1: a Bresenham line strays up to half a voxel from its ray, so at grazing angles (cos below about
  // 0.4, a sixth of the cosine weight) its first steps can climb the ramp (measured: mean 0.916, minimum 0.842).
  EXPECT_GT(mean / count, 0.9);
  EXPECT_GT(minimum, 0.8);
}

TEST(Obscurance, SphericalCavityMatchesTheClosedForm)
{
  // Air (0) in a ball of radius R inside a solid (1). From a point of the cavity's wall, facing its centre, the
  // far wall lies at the chord 2 R cos(theta): with linear rho and d_max >= 2R, eq. 5.1 gives
  // 2 int_0^1 (2 R mu / d_max) mu dmu = 4 R / (3 d_max). At the centre (no gradient: the sphere) every direction
  // meets the wall at R: O = R / d_max.
  const int    n = 33, centre = 16;
  const double radius = 10.0, dmax = 32.0;
  const auto   cavity = obscura_test::MakeVolume(n, n, n, 1.0, [&](int x, int y, int z) {
    const double r2 = double((x - centre) * (x - centre) + (y - centre) * (y - centre) + (z - centre) * (z - centre));
    return r2 <= radius * radius ? 0.0f : 1.0f;
  });
  Settings     s;
  s.directions = 642;
  s.dmax = dmax;
  s.rho = Rho::Linear;
  const Result r = RunFilter(cavity, s);
  double       wall = 0.0, wallSphere = 0.0;
  int          count = 0;
  s.domain = Domain::Sphere;
  const Result sphere = RunFilter(cavity, s);
  for (int z = 1; z < n - 1; ++z)
    for (int y = 1; y < n - 1; ++y)
      for (int x = 1; x < n - 1; ++x)
      {
        auto at = [&](int i, int j, int k) { return cavity->GetPixel({ { i, j, k } }); };
        if (at(x, y, z) == 0.0f && (at(x - 1, y, z) + at(x + 1, y, z) + at(x, y - 1, z) + at(x, y + 1, z) +
                                    at(x, y, z - 1) + at(x, y, z + 1)) > 0.0f)
        {
          const std::size_t i = x + n * (y + std::size_t(n) * z);
          wall += r.o[i];
          wallSphere += sphere.o[i];
          ++count;
        }
      }
  EXPECT_NEAR(wall / count, 4 * radius / (3 * dmax), 0.03);
  // The first solid voxel along a line lies between R and R + 1 (measured 0.333 for 0.3125).
  EXPECT_GT(r.o[centre * (1 + n + n * n)], radius / dmax);
  EXPECT_LT(r.o[centre * (1 + n + n * n)], (radius + 1) / dmax);
  EXPECT_LT(wallSphere / count, 0.5 * wall / count); // the sphere counts the wall behind as well
}

TEST(ObscuranceLogic, SettingsAsUsersWriteThemAndOneLineErrors)
{
  EXPECT_EQ(obscura::ParseEnum<Domain>("hemisphere", "command line", "--domain"), Domain::Hemisphere);
  EXPECT_EQ(obscura::ParseEnum<Domain>("sphere", "command line", "--domain"), Domain::Sphere);
  EXPECT_EQ(obscura::ObscuranceSettings{}.domain, Domain::Hemisphere);
  EXPECT_EQ(obscura::ParseRho("all-or-nothing", "rho"), Rho::AllOrNothing);
  EXPECT_EQ(obscura::RhoName(Rho::Exponential), "exponential");
  obscura_test::ExpectMessage(obscura_test::ErrorOf([] { obscura::ParseEnum<Domain>("ball", "s.json", "domain"); }),
                              { "s.json", "domain must be hemisphere or sphere, not 'ball'" });
  obscura_test::ExpectMessage(obscura_test::ErrorOf([] { obscura::ParseRho("cube", "s.json"); }),
                              { "s.json", "rho must be sqrt, linear, exponential or all-or-nothing, not 'cube'" });
  obscura_test::ExpectMessage(obscura_test::ErrorOf([] { obscura::ParseEnum<Density>("mass", "s.json", "density"); }),
                              { "s.json", "density must be intensity or opacity, not 'mass'" });
}
