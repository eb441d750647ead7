// SPDX-License-Identifier: BSD-3-Clause
// obscura-test-links: ObscuraRayCasting ObscuraIO
// obscura-real-data: Background.Ch2betObjectCoversTheAtlasBrain Background.CtAvmBackgroundIsPlausible
// Background detection (obscuraBackground.h): the rule on synthetic volumes, its edge cases, the user's override,
// and real data where present.
#include "obscuraBackground.h"
#include "obscuraError.h"
#include "obscuraTestData.h"
#include "obscuraTestVolumes.h"
#include "obscuraVolumeIO.h"
#include "itkMultiThreaderBase.h"
#include <gtest/gtest.h>
#include <cmath>
#include <iostream>
#include <limits>
#include <random>
#include <set>

using namespace obscura;
using obscura_test::MakeVolume;

namespace
{
const int kN = 32;
bool
InSphere(int x, int y, int z, double r)
{
  return std::hypot(x - 15.5, y - 15.5, z - 15.5) < r;
}
/** A sphere of object (values in [90, 110], a cavity of background intensity inside it) in noisy dark air. */
VolumeType::Pointer
SphereInAir(float scale = 1.f)
{
  std::mt19937                          rng(4);
  std::uniform_real_distribution<float> noise(0.f, 2.f), tissue(90.f, 110.f);
  return MakeVolume(kN, kN, kN, 1.0, [&](int x, int y, int z) {
    const float air = noise(rng), t = tissue(rng);
    const bool  cavity = InSphere(x, y, z, 4.0);
    return scale * (InSphere(x, y, z, 12.0) && !cavity ? t : air);
  });
}
/** The bare rule (no closing, no margin), whose object is exactly the voxels not grown from the border. */
BackgroundDetectionOptions
Bare()
{
  BackgroundDetectionOptions o;
  o.closingRadius = 0.0;
  o.margin = 0.0;
  return o;
}
std::size_t
Count(const std::vector<std::uint8_t> & m)
{
  std::size_t n = 0;
  for (auto v : m)
    n += v != 0;
  return n;
}
std::vector<std::uint8_t>
SphereMap(double r)
{
  std::vector<std::uint8_t> m;
  for (int z = 0; z < kN; ++z)
    for (int y = 0; y < kN; ++y)
      for (int x = 0; x < kN; ++x)
        m.push_back(InSphere(x, y, z, r));
  return m;
}
} // namespace

TEST(Background, DarkAirAroundASphereKeepsTheCavity)
{
  const Background b = DetectBackground(SphereInAir(), Bare());
  ASSERT_TRUE(b.Found()) << b.rule;
  // The range is the air's: from the minimum, below the tissue.
  EXPECT_GE(b.range.lo, 0.0);
  EXPECT_LE(b.range.hi, 2.0);
  EXPECT_GT(b.range.hi, 1.0);
  // The object is the whole sphere, its dark cavity included (not connected to the border).
  EXPECT_EQ(b.object, SphereMap(12.0));
  EXPECT_EQ(b.backgroundVoxels, b.object.size() - Count(SphereMap(12.0)));
  EXPECT_NE(b.rule.find("lowest"), std::string::npos) << b.rule;
}

// NaN and infinite voxels, alone and in runs (the histogram counts a run of equal values at once), are ignored by
// the histogram and never background: the detection equals the finite volume's, with those voxels object.
TEST(Background, NonFiniteVoxelsInRunsAreIgnoredAndStayObject)
{
  const VolumeType::Pointer finite = SphereInAir();
  const Background          reference = DetectBackground(finite, Bare());
  VolumeType::Pointer       v = SphereInAir();
  float *                   f = v->GetBufferPointer();
  const float               nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  // In the air: a run of NaNs across a row's end, a run of +inf, a lone -inf, a NaN between two air voxels.
  std::vector<std::size_t> special;
  for (std::size_t i = 2 * kN - 3; i < 2 * kN + 4; ++i)
    special.push_back(i), f[i] = nan;
  for (std::size_t i = 5 * kN; i < 5 * kN + 6; ++i)
    special.push_back(i), f[i] = inf;
  special.push_back(7 * kN + 3), f[7 * kN + 3] = -inf;
  special.push_back(9 * kN + 9), f[9 * kN + 9] = nan;
  const Background b = DetectBackground(v, Bare());
  ASSERT_TRUE(b.Found()) << b.rule;
  EXPECT_EQ(b.range.lo, reference.range.lo);
  EXPECT_EQ(b.range.hi, reference.range.hi);
  std::vector<std::uint8_t> expected = reference.object;
  for (std::size_t i : special)
    expected[i] = 1;
  EXPECT_EQ(b.object, expected);
  EXPECT_EQ(b.backgroundVoxels, reference.backgroundVoxels - special.size());
}

TEST(Background, BrightBackgroundIsFoundAsTheHighestMode)
{
  // A dark object (50, with a darker core of 10: the lowest intensity is object) in bright fluid (200).
  const auto       v = MakeVolume(kN, kN, kN, 1.0, [](int x, int y, int z) {
    return InSphere(x, y, z, 12.0) ? (InSphere(x, y, z, 5.0) ? 10.f : 50.f) : 200.f;
  });
  const Background b = DetectBackground(v, Bare());
  ASSERT_TRUE(b.Found()) << b.rule;
  EXPECT_EQ(b.range.lo, 200.0);
  EXPECT_EQ(b.range.hi, 200.0);
  EXPECT_EQ(b.object, SphereMap(12.0));
  EXPECT_NE(b.rule.find("highest"), std::string::npos) << b.rule;
}

TEST(Background, NoBackgroundWhenTheObjectFillsTheBorder)
{
  // A smooth ramp: the border's mode grows over the whole volume, so there is nothing to tell apart.
  const auto ramp = MakeVolume(kN, kN, kN, 1.0, [](int x, int y, int z) { return float(x + y + z); });
  Background b = DetectBackground(ramp);
  EXPECT_FALSE(b.Found()) << b.rule;
  EXPECT_TRUE(b.range.Empty());
  EXPECT_EQ(Count(b.object), b.object.size());
  EXPECT_EQ(b.BackgroundFraction(), 0.0);
  // Tissue cut by the field of view: the border is a mid-range intensity (50) between dark and bright structures.
  const auto cut = MakeVolume(kN, kN, kN, 1.0, [](int x, int y, int z) {
    return InSphere(x, y, z, 6.0) ? 100.f : (InSphere(x, y, z, 11.0) ? 0.f : 50.f);
  });
  b = DetectBackground(cut);
  EXPECT_FALSE(b.Found()) << b.rule;
  EXPECT_NE(b.rule.find("neither"), std::string::npos) << b.rule;
  EXPECT_EQ(Count(b.object), b.object.size());
  // An extreme mode on only a third of the border (one slab of air at the bottom) is not a background.
  const auto slab = MakeVolume(kN, kN, kN, 1.0, [](int, int, int z) { return z < 3 ? 0.f : 100.f + z; });
  b = DetectBackground(slab);
  EXPECT_FALSE(b.Found()) << b.rule;
  EXPECT_NE(b.rule.find("border"), std::string::npos) << b.rule;
}

TEST(Background, ConstantVolumeHasNoBackground)
{
  for (float c : { 0.f, -1000.f, 3.0e38f })
  {
    const Background b = DetectBackground(MakeVolume(7, 6, 5, 1.0, [=](int, int, int) { return c; }));
    EXPECT_FALSE(b.Found());
    EXPECT_TRUE(b.range.Empty());
    EXPECT_EQ(Count(b.object), 7u * 6u * 5u);
    EXPECT_NE(b.rule.find("constant"), std::string::npos);
  }
}

TEST(Background, HugeAndTinyIntensitiesGiveTheSameObject)
{
  // The rule bins [min, max] in double: scaling by powers of two (exact in float) changes nothing but the range.
  const Background ref = DetectBackground(SphereInAir());
  for (float scale : { std::ldexp(1.f, 100), std::ldexp(1.f, -100), -1.f })
  {
    const Background b = DetectBackground(SphereInAir(scale));
    if (scale < 0.f)
    {
      // Negated: the air is now the highest intensity, still the border's mode.
      ASSERT_TRUE(b.Found()) << b.rule;
      EXPECT_EQ(b.object, ref.object);
      EXPECT_EQ(b.range.hi, -ref.range.lo);
      continue;
    }
    ASSERT_TRUE(b.Found()) << b.rule;
    EXPECT_EQ(b.object, ref.object);
    EXPECT_EQ(b.range.lo, ref.range.lo * scale);
    EXPECT_EQ(b.range.hi, ref.range.hi * scale);
  }
}

TEST(Background, UserRangeOverridesTheRule)
{
  const auto       v = SphereInAir();
  const Background given = BackgroundFromRange(v, ParseIntensityRange("0:2"), 0.0, 0.0);
  EXPECT_EQ(given.object, SphereMap(12.0));
  EXPECT_NE(given.rule.find("given"), std::string::npos);
  // A range that takes the tissue too: the fill reaches every voxel connected through it, the cavity included.
  const Background all = BackgroundFromRange(v, ParseIntensityRange("-1:200"));
  EXPECT_EQ(Count(all.object), 0u);
  const Background none = BackgroundFromRange(v, ParseIntensityRange("none"));
  EXPECT_FALSE(none.Found());
  EXPECT_EQ(Count(none.object), none.object.size());
}

TEST(Background, ClosingFillsNarrowCleftsAndTheMarginDilates)
{
  // A cube of tissue with a 2-voxel slot and a 12-voxel notch, both open to the air above it.
  const auto                 v = MakeVolume(40, 40, 40, 1.0, [](int x, int y, int z) {
    const bool cube = x >= 8 && x <= 31 && y >= 8 && y <= 31 && z >= 8 && z <= 31;
    const bool slot = x >= 19 && x <= 20 && z >= 20, notch = y >= 12 && y <= 23 && x >= 24 && z >= 16;
    return cube && !slot && !notch ? 100.f : 0.f;
  });
  auto                       at = [](int x, int y, int z) { return (std::size_t(z) * 40 + y) * 40 + x; };
  BackgroundDetectionOptions o = Bare();
  o.closingRadius = 4.0;
  Background b = DetectBackground(v, o);
  ASSERT_TRUE(b.Found()) << b.rule;
  EXPECT_EQ(b.object[at(19, 15, 28)], 1); // the slot, 2 wide, is closed
  EXPECT_EQ(b.object[at(20, 30, 31)], 1);
  EXPECT_EQ(b.object[at(29, 18, 28)], 0); // the notch, 12 wide, stays open
  EXPECT_EQ(b.object[at(3, 20, 20)], 0);  // the air around stays air
  EXPECT_EQ(b.object[at(7, 20, 20)], 0);
  // The margin: 2 mm of 1 mm voxels, a chessboard dilation by 2.
  o.margin = 2.0;
  b = DetectBackground(v, o);
  EXPECT_EQ(b.object[at(6, 20, 20)], 1);
  EXPECT_EQ(b.object[at(6, 6, 6)], 1);
  EXPECT_EQ(b.object[at(5, 20, 20)], 0);
  EXPECT_EQ(b.object[at(29, 18, 28)], 0); // 5 voxels from the notch's walls
  EXPECT_EQ(b.object[at(29, 22, 28)], 1); // 2 from the wall at y = 24
  EXPECT_EQ(b.object[at(29, 21, 28)], 0); // 3 from it
  // The defaults close 4 mm and add 2 mm.
  const Background d = DetectBackground(v);
  EXPECT_EQ(d.object, b.object);
  EXPECT_EQ(d.backgroundVoxels, b.object.size() - Count(b.object));
}

TEST(Background, FloodAndClosingEqualTheDefinitionsAppliedVoxelByVoxel)
{
  // Random speckle, so the background has holes, tunnels and overhangs the scanline fill and the sliding boxes must
  // get exactly right: the reference floods voxel by voxel (6 neighbours) and closes with whole boxes per voxel.
  const int                             nx = 23, ny = 19, nz = 17;
  std::mt19937                          rng(11);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  const VolumeType::Pointer             v = MakeVolume(nx, ny, nz, 1.0, [&](int, int, int) { return u(rng); });
  IntensityRange                        range;
  range.lo = 0.0;
  range.hi = 0.36; // near the 3D site-percolation threshold (0.31): a tortuous background, often one path only
  const auto                at = [&](int x, int y, int z) { return (std::size_t(z) * ny + y) * nx + x; };
  const float *             f = v->GetBufferPointer();
  std::vector<std::uint8_t> object(std::size_t(nx) * ny * nz, 1);
  std::vector<std::size_t>  queue;
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < nx; ++x)
        if ((x == 0 || y == 0 || z == 0 || x == nx - 1 || y == ny - 1 || z == nz - 1) && range.Contains(f[at(x, y, z)]))
        {
          object[at(x, y, z)] = 0;
          queue.push_back(at(x, y, z));
        }
  for (std::size_t q = 0; q < queue.size(); ++q)
  {
    const int x = int(queue[q] % nx), y = int(queue[q] / nx % ny), z = int(queue[q] / (std::size_t(nx) * ny));
    const int d[6][3] = { { 1, 0, 0 }, { -1, 0, 0 }, { 0, 1, 0 }, { 0, -1, 0 }, { 0, 0, 1 }, { 0, 0, -1 } };
    for (const auto & e : d)
    {
      const int a = x + e[0], b = y + e[1], c = z + e[2];
      if (a >= 0 && b >= 0 && c >= 0 && a < nx && b < ny && c < nz && object[at(a, b, c)] &&
          range.Contains(f[at(a, b, c)]))
      {
        object[at(a, b, c)] = 0;
        queue.push_back(at(a, b, c));
      }
    }
  }
  const std::size_t flooded = queue.size();
  ASSERT_GT(flooded, object.size() / 20);
  ASSERT_LT(flooded, object.size());
  // Box dilation: any voxel of the box set; erosion: every voxel of the box set, outside the volume unset.
  auto box = [&](const std::vector<std::uint8_t> & in, int w, bool dilate) {
    std::vector<std::uint8_t> out(in.size());
    for (int z = 0; z < nz; ++z)
      for (int y = 0; y < ny; ++y)
        for (int x = 0; x < nx; ++x)
        {
          bool any = false, all = true;
          for (int c = z - w; c <= z + w; ++c)
            for (int b = y - w; b <= y + w; ++b)
              for (int a = x - w; a <= x + w; ++a)
              {
                const bool set = a >= 0 && b >= 0 && c >= 0 && a < nx && b < ny && c < nz && in[at(a, b, c)];
                any = any || set;
                all = all && set;
              }
          out[at(x, y, z)] = dilate ? any : all;
        }
    return out;
  };
  // r = 9: windows as wide as y (19) and wider than z (17), whose erosion keeps nothing of an axis that short.
  for (const auto & [r, m] : { std::pair{ 2, 1 }, std::pair{ 1, 0 }, std::pair{ 0, 1 }, std::pair{ 9, 3 } })
  {
    std::vector<std::uint8_t> expected = object;
    if (r > 0)
    {
      const std::vector<std::uint8_t> closed = box(box(object, r, true), r, false);
      for (std::size_t i = 0; i < expected.size(); ++i)
        expected[i] |= closed[i];
    }
    if (m > 0)
      expected = box(expected, m, true);
    const Background b = BackgroundFromRange(v, range, double(r), double(m));
    EXPECT_EQ(b.object, expected) << "closing " << r << ", margin " << m;
    EXPECT_EQ(b.backgroundVoxels, expected.size() - Count(expected));
  }
  EXPECT_EQ(BackgroundFromRange(v, range, 0.0, 0.0).backgroundVoxels, flooded);
}

TEST(Background, ParsesRangesAndRefusesNonsense)
{
  IntensityRange r = ParseIntensityRange("-1024:-900");
  EXPECT_EQ(r.lo, -1024.0);
  EXPECT_EQ(r.hi, -900.0);
  r = ParseIntensityRange("1e3:2.5e3");
  EXPECT_EQ(r.lo, 1000.0);
  EXPECT_EQ(r.hi, 2500.0);
  r = ParseIntensityRange("7:7");
  EXPECT_TRUE(r.Contains(7.0));
  EXPECT_TRUE(ParseIntensityRange("none").Empty());
  for (const char * bad : { "", "5", ":", "a:b", "3:1", "1:2:3", "nan:1", "1:inf", "1:", "0x:1" })
  {
    try
    {
      ParseIntensityRange(bad, "--background");
      ADD_FAILURE() << "accepted '" << bad << "'";
    }
    catch (const obscura::Error & e)
    {
      EXPECT_EQ(std::string(e.what()).rfind("--background: ", 0), 0u) << e.what();
    }
  }
}

TEST(Background, MaskFromIntensityRanges)
{
  const auto v = MakeVolume(5, 1, 2, 1.0, [](int x, int, int z) { return float(x + 5 * z); });
  const auto m = MaskFromIntensityRanges(v, { { 1, 2 }, { 7.5, 8 } });
  EXPECT_EQ(m, (std::vector<std::uint8_t>{ 0, 1, 1, 0, 0, 0, 0, 0, 1, 0 }));
  EXPECT_EQ(Count(MaskFromIntensityRanges(v, {})), 0u);
}

TEST(Background, Ch2betObjectCoversTheAtlasBrain)
{
  const std::string ch2bet = obscura_test::kMricronData + "/ch2bet.nii.gz",
                    aal = obscura_test::kMricronData + "/aal.nii.gz";
  if (!obscura_test::FileExists(ch2bet) || !obscura_test::FileExists(aal))
    GTEST_SKIP() << "no mricron templates";
  const VolumeType::Pointer   volume = ReadVolume(ch2bet);
  const LabelMapType::Pointer labels = ReadLabelMap(aal);
  ASSERT_EQ(labels->GetLargestPossibleRegion().GetSize(), volume->GetLargestPossibleRegion().GetSize());
  const Background b = DetectBackground(volume);
  ASSERT_TRUE(b.Found()) << b.rule;
  std::cout << "ch2bet: " << b.rule << std::endl;
  EXPECT_EQ(b.range.lo, 0.0);
  std::size_t            labelled = 0, inside = 0;
  const unsigned short * l = labels->GetBufferPointer();
  for (std::size_t i = 0; i < b.object.size(); ++i)
    if (l[i])
    {
      ++labelled;
      inside += b.object[i];
    }
  ASSERT_GT(labelled, 100000u);
  EXPECT_GE(double(inside) / double(labelled), 0.99) << inside << " of " << labelled;
  // A skull-stripped brain: most of the box is air, and the brain is more than a tenth of it.
  EXPECT_GT(b.BackgroundFraction(), 0.5);
  EXPECT_LT(b.BackgroundFraction(), 0.9);
}

TEST(Background, CtAvmBackgroundIsPlausible)
{
  const std::string ct = obscura_test::kSharedData + "/CT_AVM.nii.gz";
  if (!obscura_test::FileExists(ct))
    GTEST_SKIP() << "no " << ct;
  const VolumeType::Pointer volume = ReadVolume(ct);
  const Background          b = DetectBackground(volume);
  ASSERT_TRUE(b.Found()) << b.rule;
  std::cout << "CT_AVM: " << b.rule << std::endl;
  EXPECT_EQ(b.range.lo, 0.0);
  // The contrast-filled vessels (250 and above) are never background.
  const float * v = volume->GetBufferPointer();
  std::size_t   lost = 0;
  for (std::size_t i = 0; i < b.object.size(); ++i)
    lost += v[i] >= 250.f && !b.object[i];
  EXPECT_EQ(lost, 0u);
  // The head and its surroundings: the air outside is most of the box (96% of the voxels are 0, many inside the
  // head); about three quarters is plausible.
  EXPECT_GT(b.BackgroundFraction(), 0.5);
  EXPECT_LT(b.BackgroundFraction(), 0.9);
}

TEST(Background, ItkBrainSlicesBackgroundIsPlausible)
{
  const std::string path = obscura_test::kItkData + "/BrainProtonDensity3Slices.mha";
  if (!obscura_test::FileExists(path))
    GTEST_SKIP() << "no " << path;
  const VolumeType::Pointer volume = ReadVolume(path);
  const Background          b = DetectBackground(volume);
  std::cout << "BrainProtonDensity3Slices: " << b.rule << std::endl;
  ASSERT_TRUE(b.Found()) << b.rule;
  // The head is in the middle of the slices.
  const auto        size = volume->GetLargestPossibleRegion().GetSize();
  const std::size_t centre = (std::size_t(size[2] / 2) * size[1] + size[1] / 2) * size[0] + size[0] / 2;
  EXPECT_EQ(b.object[centre], 1);
  EXPECT_GT(b.BackgroundFraction(), 0.1);
  EXPECT_LT(b.BackgroundFraction(), 0.8);
}

TEST(Background, DetectionIsBitIdenticalForAnyThreadCount)
{
  // The histogram, extremes and closing run in parallel passes: their result must not depend on the work units.
  const auto volume = SphereInAir();
  const int  saved = itk::MultiThreaderBase::GetGlobalDefaultNumberOfThreads();
  itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(1);
  const Background reference = DetectBackground(volume);
  ASSERT_TRUE(reference.Found());
  std::set<int> workUnits{ int(itk::MultiThreaderBase::New()->GetNumberOfWorkUnits()) };
  for (int threads : { 2, 3, 7 })
  {
    itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(threads);
    workUnits.insert(int(itk::MultiThreaderBase::New()->GetNumberOfWorkUnits()));
    const Background b = DetectBackground(volume);
    EXPECT_EQ(b.object, reference.object) << threads << " threads";
    EXPECT_EQ(b.range.lo, reference.range.lo);
    EXPECT_EQ(b.range.hi, reference.range.hi);
  }
  itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(saved);
  EXPECT_EQ(workUnits.size(), 4u); // the loops really ran split four different ways
}
