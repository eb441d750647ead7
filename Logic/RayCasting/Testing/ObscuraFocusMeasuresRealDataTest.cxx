// SPDX-License-Identifier: BSD-3-Clause
// obscura-test-links: ObscuraRayCasting ObscuraIO
// The focus measures on the demo's data (ch2bet, the AAL hippocampi, the detected background), where present: the
// image unchanged by asking for them, the fog of an opaque background measured, and the cost printed.
// OBSCURA_FOCUS_BENCH_SIZE=512 renders at 512 x 512 for timing (the default 192 keeps the test short).
#include "itkMultiThreaderBase.h"
#include "obscuraBackground.h"
#include "obscuraFraming.h"
#include "obscuraRenderedImage.h"
#include "obscuraTestData.h"
#include "obscuraTestVolumes.h"
#include "obscuraVolumeIO.h"
#include "obscuraVolumeRenderer.h"
#include <gtest/gtest.h>
#include <algorithm>
#include <ctime>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <iostream>

using namespace obscura;

namespace
{
/** Medians of `runs` interleaved timings of a and b (seconds of CPU time over all threads, which a loaded machine
 * disturbs less than wall time): the machines are noisy, pairs share the noise. */
void
InterleavedMedians(const std::function<void()> & a, const std::function<void()> & b, int runs, double & ta, double & tb)
{
  std::vector<double> sa, sb;
  for (int k = 0; k < runs; ++k)
  {
    for (int which = 0; which < 2; ++which)
    {
      const std::clock_t start = std::clock();
      (which ? b : a)();
      (which ? sb : sa).push_back(double(std::clock() - start) / CLOCKS_PER_SEC);
    }
  }
  std::sort(sa.begin(), sa.end());
  std::sort(sb.begin(), sb.end());
  ta = sa[runs / 2];
  tb = sb[runs / 2];
}
} // namespace

TEST(FocusMeasuresRealData, Ch2betHippocampiMeasuresLeaveTheImageUnchanged)
{
  const std::string ch2bet = obscura_test::kMricronData + "/ch2bet.nii.gz",
                    aal = obscura_test::kMricronData + "/aal.nii.gz";
  if (!obscura_test::FileExists(ch2bet) || !obscura_test::FileExists(aal))
    GTEST_SKIP() << "no mricron templates";
  const VolumeType::Pointer   volume = ReadVolume(ch2bet);
  const LabelMapType::Pointer labels = ReadLabelMap(aal);
  const Background            background = DetectBackground(volume);
  ASSERT_TRUE(background.Found()) << background.rule;
  std::vector<std::uint8_t> focus(background.object.size());
  for (std::size_t i = 0; i < focus.size(); ++i)
    focus[i] = labels->GetBufferPointer()[i] == 37 || labels->GetBufferPointer()[i] == 38; // Hippocampus_L, _R

  const VolumeGeometry g = VolumeGeometry::FromImage(volume.GetPointer());
  VolumeRenderer       r;
  r.SetVolume(volume);
  float maximum = 0.f;
  for (std::size_t i = 0; i < focus.size(); ++i)
    maximum = std::max(maximum, volume->GetBufferPointer()[i]);
  // A faint brain: the background (0) is transparent, the tissue thin enough to see into.
  r.SetClassification(obscura_test::MakeClassification(
    0, maximum, 256, [&](double v) { return v <= 0.0 ? 0.f : float(0.02 * v / maximum); }));
  r.SetFocusMask(&focus);
  r.SetObjectMask(&background.object);
  const char *   sizeText = std::getenv("OBSCURA_FOCUS_BENCH_SIZE");
  RenderSettings s;
  s.width = s.height = sizeText ? std::max(16, std::atoi(sizeText)) : 192;
  s.shade = false;
  // From the left, framed on the object: the hippocampi lie deep in the temporal lobes.
  const Camera cam = FramingCamera(g, MaskBounds(g, background.object), { -1, 0, 0 }, false);

  std::vector<float> plain, measured;
  FocusMeasures      m;
  double             tPlain, tMeasured;
  InterleavedMedians(
    [&] { plain = r.Render(cam, s); }, [&] { measured = r.Render(cam, s, &m); }, sizeText ? 9 : 3, tPlain, tMeasured);
  ASSERT_EQ(plain.size(), measured.size());
  EXPECT_EQ(0, std::memcmp(plain.data(), measured.data(), plain.size() * sizeof(float)));
  std::cout << s.width << "x" << s.height << " ch2bet render: " << 1e3 * tPlain << " ms plain, " << 1e3 * tMeasured
            << " ms with focus measures (CPU time, " << 100.0 * (tMeasured / tPlain - 1.0) << "% more; medians, "
            << itk::MultiThreaderBase::GetGlobalDefaultNumberOfThreads() << " threads), focusCoverage "
            << m.focusCoverage << ", focusImageShare " << m.focusImageShare << ", contextCoverage " << m.contextCoverage
            << ", fogLevel " << m.fogLevel << ", focus pixels " << m.focusPixels << std::endl;
  EXPECT_GT(m.focusPixels, std::size_t(s.width) * s.height / 200);
  EXPECT_GT(m.focusOpacity, 0.0);
  EXPECT_LT(m.focusImageShare, 0.5); // a faint brain in front still takes most of the opacity
  EXPECT_GT(m.contextPixels, std::size_t(s.width) * s.height / 4); // framed: the brain fills the view
  // The background is transparent, and the object map has a margin beyond the interpolation's reach: no fog.
  EXPECT_EQ(m.fogLevel, 0.0);
  // Framed on the object: the brain spans at least 70% of the image along its longer extent (anterior-posterior,
  // horizontal in this view), in perspective, where its box's near face reaches 90%.
  int top = s.height, bottom = -1, left = s.width, right = -1;
  for (int row = 0; row < s.height; ++row)
    for (int col = 0; col < s.width; ++col)
      if (plain[(std::size_t(row) * s.width + col) * 4 + 3] > 0.0f)
      {
        top = std::min(top, row);
        bottom = std::max(bottom, row);
        left = std::min(left, col);
        right = std::max(right, col);
      }
  std::cout << "brain extent: " << right - left + 1 << " x " << bottom - top + 1 << " of " << s.width << " x "
            << s.height << std::endl;
  EXPECT_GE(std::max(right - left, bottom - top) + 1, 0.7 * s.height);
  // The pictures, to look at: the render and its coverage map.
  const std::string dir = obscura_test::TempDir();
  WriteRenderedImage(plain, s.width, s.height, dir + "/focus-ch2bet-render.png");
  WriteRenderedImage(m.coverageMap, s.width, s.height, dir + "/focus-ch2bet-coverage.png");

  // An opaque background (the "visible grey box"): fog is what it shows outside the object.
  r.SetClassification(obscura_test::MakeClassification(
    0, maximum, 256, [&](double v) { return v <= 0.0 ? 0.01f : float(0.02 * v / maximum); }));
  FocusMeasures foggy;
  r.Render(cam, s, &foggy);
  EXPECT_GT(foggy.fogLevel, 0.01);
  EXPECT_EQ(foggy.focusPixels, m.focusPixels); // silhouettes do not depend on the transfer function
  EXPECT_EQ(foggy.outsidePixels, m.outsidePixels);
}
