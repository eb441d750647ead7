// SPDX-License-Identifier: BSD-3-Clause
// The illustrative effects of thesis chapters 5-7 in the renderer, each against its closed form: obscurance times
// Blinn-Phong (eq. 5.5) with the low/high remap (sec. 5.5.1), colour offsets (eqs. 7.3-7.4), stippling (eq. 7.6),
// the opacity factors of eqs. 5.5.2 and 7.5, and the classic linear depth cue.
#include "itkMultiThreaderBase.h"
#include "obscuraError.h"
#include "obscuraTestErrors.h"
#include "obscuraOpacityModulation.h"
#include "obscuraTestVolumes.h"
#include "obscuraVolumeRenderer.h"
#include <gtest/gtest.h>
#include <cmath>
#include <cstring>
#include <limits>

using namespace obscura;
using obscura_test::MakeClassification;
using obscura_test::MakeVolume;

namespace
{
constexpr int kN = 12, kImage = 24;

/** A lit block: constant opacity, a constant gradient along x and the camera on +x, so N.L = 1 everywhere. */
struct LitBlock
{
  VolumeType::Pointer        volume = MakeVolume(kN, kN, kN, 1.0, [](int, int, int) { return 0.5f; });
  GradientImageType::Pointer gradient = GradientImageType::New();
  VolumeGeometry             geometry = VolumeGeometry::FromImage(volume.GetPointer());
  VolumeRenderer             renderer;
  LitBlock(float opacity = 0.2f)
  {
    gradient->CopyInformation(volume);
    gradient->SetRegions(volume->GetLargestPossibleRegion());
    gradient->Allocate();
    itk::CovariantVector<float, 3> gx;
    gx[0] = 1.0f;
    gx[1] = gx[2] = 0.0f;
    gradient->FillBuffer(gx);
    renderer.SetVolume(volume);
    renderer.SetGradient(gradient);
    renderer.SetClassification(MakeClassification(
      0, 1, 3, [=](double) { return opacity; }, 0.8f, 0.6f, 0.4f));
  }
  std::vector<float>
  Render(const RenderSettings & s) const
  {
    return renderer.Render(Camera::LookingAt(geometry, { 1, 0, 0 }, true), s);
  }
};
RenderSettings
Settings(bool shade)
{
  RenderSettings s;
  s.width = s.height = kImage;
  s.shade = shade;
  s.earlyTermination = 0.0;
  return s;
}
VolumeType::Pointer
Constant(float v)
{
  return MakeVolume(kN, kN, kN, 1.0, [=](int, int, int) { return v; });
}
void
ExpectImagesNear(const std::vector<float> & a, const std::vector<float> & b, double scaleOfB, double tol)
{
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i)
  {
    if (i % 4 != 3)
    {
      ASSERT_NEAR(a[i], scaleOfB * b[i], tol) << "at " << i;
    }
  }
}
} // namespace

TEST(RendererEffects, ObscuranceMultipliesTheLocalLighting)
{
  // Eq. 5.5: (k_d N.L C + k_s (N.H)^n) O. With O = 1 it is Blinn-Phong without the ambient term; with O = 0.5 the
  // premultiplied colour halves (opacity is untouched).
  LitBlock       block;
  RenderSettings s = Settings(true);
  s.ambient = 0.0;
  const auto blinnPhong = block.Render(s);
  auto       one = Constant(1.0f), half = Constant(0.5f);
  s.ambient = 0.3; // ignored by eq. 5.5
  s.ambientMode = RenderSettings::AmbientMode::Obscurance;
  block.renderer.SetAmbientVolume(one);
  ExpectImagesNear(block.Render(s), blinnPhong, 1.0, 1e-6);
  block.renderer.SetAmbientVolume(half);
  const auto halved = block.Render(s);
  ExpectImagesNear(halved, blinnPhong, 0.5, 1e-6);
  const float * centre = &halved[(std::size_t(kImage / 2) * kImage + kImage / 2) * 4];
  EXPECT_GT(centre[0], 0.1f); // the block is actually seen
}

TEST(RendererEffects, AmbientOnlyIsTheUnshadedAmbientImage)
{
  // Eq. 3.6: the ambient term alone, k_i A C, whatever `shade` says: the unshaded image scaled by k_i A.
  LitBlock       block;
  auto           half = Constant(0.5f);
  RenderSettings unshaded = Settings(false);
  unshaded.ambientIntensity = 0.8;
  block.renderer.SetAmbientVolume(half);
  const auto     expected = block.Render(unshaded);
  RenderSettings only = Settings(true);
  only.ambientIntensity = 0.8;
  only.ambientMode = RenderSettings::AmbientMode::Only;
  ExpectImagesNear(block.Render(only), expected, 1.0, 0.0);
  block.renderer.SetAmbientVolume(nullptr);
  ExpectImagesNear(expected, block.Render(Settings(false)), 0.4, 1e-6);
}

TEST(RendererEffects, LowHighRemapOfObscurance)
{
  // Sec. 5.5.1: below low -> 0 (black), above high -> 1, in between unchanged.
  LitBlock       block;
  RenderSettings s = Settings(true);
  s.ambientMode = RenderSettings::AmbientMode::Obscurance;
  auto one = Constant(1.0f), o = Constant(0.3f);
  block.renderer.SetAmbientVolume(one);
  const auto unoccluded = block.Render(s);
  block.renderer.SetAmbientVolume(o);
  const auto asIs = block.Render(s);
  ExpectImagesNear(asIs, unoccluded, 0.3, 1e-6);

  s.ambientLow = 0.4;
  s.ambientHigh = 0.9;
  const auto black = block.Render(s);
  ExpectImagesNear(black, unoccluded, 0.0, 0.0);
  EXPECT_GT(black[(std::size_t(kImage / 2) * kImage + kImage / 2) * 4 + 3], 0.1f); // still opaque: only dark

  s.ambientLow = 0.1;
  s.ambientHigh = 0.2;
  ExpectImagesNear(block.Render(s), unoccluded, 1.0, 0.0);
  s.ambientLow = 0.2;
  s.ambientHigh = 0.4;
  ExpectImagesNear(block.Render(s), asIs, 1.0, 0.0);
  s.ambientLow = 0.5;
  s.ambientHigh = 0.4;
  EXPECT_ONE_LINE_ERROR(block.Render(s));
}

TEST(RendererEffects, ColourOffsetAddsLambdaTimesDeltaWeightedByOpacity)
{
  // Eq. 7.3 on an unshaded block over black: sum_k T_k a_k (C + l D) = image(0) + l D alpha.
  LitBlock       block;
  RenderSettings s = Settings(false);
  const auto     base = block.Render(s);
  auto           d = Constant(0.1f);
  block.renderer.SetColorOffset(d);
  s.colorOffsetScale = 0.5;
  const auto offset = block.Render(s);
  for (std::size_t i = 0; i < base.size(); i += 4)
    for (int ch = 0; ch < 3; ++ch)
      ASSERT_NEAR(offset[i + ch], base[i + ch] + 0.5 * 0.1 * base[i + 3], 1e-6);
  // A large negative offset clamps each channel at black instead of subtracting light.
  s.colorOffsetScale = -10.0;
  const auto dark = block.Render(s);
  for (std::size_t i = 0; i < dark.size(); i += 4)
  {
    ASSERT_EQ(dark[i], 0.0f);
    ASSERT_EQ(dark[i + 3], base[i + 3]);
  }
  // A scale of zero is the plain image, bit for bit.
  s.colorOffsetScale = 0.0;
  EXPECT_EQ(block.Render(s), base);
}

TEST(RendererEffects, StipplingDrawsWhiteWithTheProbabilityOfEquation76)
{
  LitBlock       block(0.05f);
  RenderSettings s = Settings(false);
  s.width = s.height = 64;
  auto n = Constant(0.5f);
  block.renderer.SetStippleVolume(n);
  auto whiteFraction = [&](const std::vector<float> & img) {
    double colour = 0, alpha = 0;
    for (std::size_t i = 0; i < img.size(); i += 4)
    {
      colour += img[i];
      alpha += img[i + 3];
    }
    return colour / alpha;
  };
  s.stippleThreshold = 0.4; // n >= t: every sample white
  EXPECT_NEAR(whiteFraction(block.Render(s)), 1.0, 1e-6);
  s.stippleThreshold = 1.0;
  s.stippleDensity = 0.0; // f n = 0 < r (almost surely): every sample black
  EXPECT_EQ(whiteFraction(block.Render(s)), 0.0);
  s.stippleDensity = 1.5; // P(white) = P(r <= f n) = 0.75
  const auto stippled = block.Render(s);
  EXPECT_NEAR(whiteFraction(stippled), 0.75, 0.01);

  // Reproducible: the same seed gives the same image for any thread count; another seed another pattern.
  const auto saved = itk::MultiThreaderBase::GetGlobalDefaultNumberOfThreads();
  itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(1);
  const auto oneThread = block.Render(s);
  itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(2);
  const auto twoThreads = block.Render(s);
  itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(saved);
  EXPECT_EQ(oneThread, stippled);
  EXPECT_EQ(twoThreads, stippled);
  s.stippleSeed = 2;
  const auto other = block.Render(s);
  EXPECT_NE(other, stippled);
  EXPECT_NEAR(whiteFraction(other), 0.75, 0.01);
}

TEST(RendererEffects, OpacityFactorsOfEquation75AndSaliency)
{
  // Eq. 7.5 (same form as eq. 3.9).
  EXPECT_FLOAT_EQ(ThresholdedOpacityFactor(0.1f, 0.2, 0.8, 3.0, 2.0), 0.3f);
  EXPECT_FLOAT_EQ(ThresholdedOpacityFactor(0.5f, 0.2, 0.8, 3.0, 2.0), 1.0f);
  EXPECT_FLOAT_EQ(ThresholdedOpacityFactor(0.9f, 0.2, 0.8, 3.0, 2.0), 1.8f);
  // Fig. 7.5's setting t_l = t_h = 1: everything below 1 is scaled by k_l |ΔD|.
  EXPECT_FLOAT_EQ(ThresholdedOpacityFactor(0.25f, 1.0, 1.0, 2.0, 1.0), 0.5f);
  // Saliency (fig. 5.7): below 0.2 transparent; gain 2 doubles the most salient.
  EXPECT_EQ(SaliencyOpacityFactor(0.19f, 0.2, 2.0), 0.0f);
  EXPECT_FLOAT_EQ(SaliencyOpacityFactor(0.2f, 0.2, 2.0), 1.0f);
  EXPECT_FLOAT_EQ(SaliencyOpacityFactor(0.6f, 0.2, 2.0), 1.5f);
  EXPECT_FLOAT_EQ(SaliencyOpacityFactor(1.0f, 0.2, 2.0), 2.0f);
  EXPECT_FLOAT_EQ(SaliencyOpacityFactor(1.0f, 1.0, 3.0), 3.0f); // threshold 1: no division by 1 - t = 0
  EXPECT_EQ(SaliencyOpacityFactor(0.99f, 1.0, 3.0), 0.0f);
}

TEST(RendererEffects, NormalizedAbsoluteImportanceHandlesFlatAndNaN)
{
  auto          delta = MakeVolume(4, 1, 1, 1.0, [](int x, int, int) {
    return x == 0 ? -4.0f : x == 1 ? 2.0f : x == 2 ? 0.0f : std::numeric_limits<float>::quiet_NaN();
  });
  auto          n = NormalizedAbsolute(delta);
  const float * p = n->GetBufferPointer();
  EXPECT_EQ(p[0], 1.0f);
  EXPECT_EQ(p[1], 0.5f);
  EXPECT_EQ(p[2], 0.0f);
  EXPECT_EQ(p[3], 0.0f);
  // A flat volume has ΔD = 0 everywhere: the normalised map is 0, not 0/0.
  auto flat = NormalizedAbsolute(Constant(0.0f));
  for (std::size_t i = 0; i < std::size_t(kN) * kN * kN; ++i)
    ASSERT_EQ(flat->GetBufferPointer()[i], 0.0f);
}

TEST(RendererEffects, DepthCueDarkensEachSampleByItsViewDepth)
{
  // Classic linear depth cueing on an unshaded uniform block seen along -x (parallel): every ray through the block
  // takes the samples t_i = k_i step in [2R - n/2, 2R + n/2] (camera 2R from the centre), and composites
  // T_i alpha C (1 - cue z_i), z_i = (t_i - R) / (2R) the sample's depth through the bounding sphere of radius R.
  LitBlock       block;
  RenderSettings s = Settings(false);
  const double   step = 0.5, radius = block.geometry.radius, cue = 0.7;
  const double   alpha = Classification::OpacityForStep(0.2, step, 1.0);
  const double   colour[3] = { 0.8, 0.6, 0.4 };
  auto           expected = [&](double strength, int ch, double nearest = 0.0, double span = 0.0) {
    if (span == 0.0)
    {
      nearest = radius;
      span = 2.0 * radius;
    }
    double sum = 0.0, T = 1.0;
    for (long k = long(std::ceil((2.0 * radius - 0.5 * kN) / step)); k * step <= 2.0 * radius + 0.5 * kN; ++k)
    {
      const double z = std::clamp((k * step - nearest) / span, 0.0, 1.0);
      sum += T * alpha * colour[ch] * (1.0 - strength * z);
      T *= 1.0 - alpha;
    }
    return sum;
  };
  const auto plain = block.Render(s);
  s.depthCue = cue;
  const auto cued = block.Render(s);
  for (int row : { 8, 12, 15 })
    for (int col : { 8, 12, 15 })
    {
      const std::size_t i = (std::size_t(row) * kImage + col) * 4;
      for (int ch = 0; ch < 3; ++ch)
      {
        EXPECT_NEAR(plain[i + ch], expected(0.0, ch), 1e-6);
        EXPECT_NEAR(cued[i + ch], expected(cue, ch), 1e-6);
      }
      EXPECT_EQ(plain[i + 3], cued[i + 3]); // opacity is the transfer function's
    }
  EXPECT_LT(cued[(std::size_t(12) * kImage + 12) * 4], plain[(std::size_t(12) * kImage + 12) * 4] - 0.05f);
  // Cued depths given (the block's centre, a quarter of its side): z is 0 over its front quarter, rises through its
  // middle half and is 1 over its back quarter.
  RenderSettings own = s;
  own.depthCentre = block.geometry.centre;
  own.depthRadius = 0.25 * kN;
  const auto onBlock = block.Render(own);
  for (int ch = 0; ch < 3; ++ch)
    EXPECT_NEAR(
      onBlock[(std::size_t(12) * kImage + 12) * 4 + ch], expected(cue, ch, 2.0 * radius - 0.25 * kN, 0.5 * kN), 1e-6);
  own.depthRadius = -1.0;
  EXPECT_ONE_LINE_ERROR(block.Render(own));
  s.depthCue = 0.0;
  EXPECT_EQ(0, std::memcmp(plain.data(), block.Render(s).data(), plain.size() * sizeof(float)));
  s.depthCue = 1.5;
  EXPECT_ONE_LINE_ERROR(block.Render(s));
  s.depthCue = std::numeric_limits<double>::quiet_NaN();
  EXPECT_ONE_LINE_ERROR(block.Render(s));
}
