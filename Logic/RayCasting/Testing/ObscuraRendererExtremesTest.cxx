// SPDX-License-Identifier: BSD-3-Clause
// The CPU renderer on extreme numbers: denormal, 1e30-sized and near-float-maximum intensities, constant,
// transparent and opaque volumes, a one-voxel object, spacings from 1e-6 to 1e6 mm and a 0.1 x 0.1 x 10 mm grid.
#include "itkCentralDifferenceGradientImageFilter.h"
#include "obscuraBackground.h"
#include "obscuraTestExtremes.h"
#include "obscuraVolumeRenderer.h"
#include <glm/geometric.hpp>
#include <gtest/gtest.h>
#include <cmath>
#include <cstring>

using namespace obscura;
using obscura_test::MakeClassification;
using obscura_test::MakeVolume;
using obscura_test::ScaledShellClassification;
using obscura_test::ScaledShells;

namespace
{
/** An unshaded image of `size`^2 pixels, no early termination, samples `step` mm apart (0: the default). */
std::vector<float>
RenderImage(const VolumeType * volume, const Classification & c, const glm::dvec3 & direction, int size = 24,
            double step = 0.0)
{
  RenderSettings settings;
  settings.width = settings.height = size;
  settings.shade = false;
  settings.earlyTermination = 0.0;
  settings.sampleDistance = step;
  VolumeRenderer renderer;
  renderer.SetVolume(volume);
  renderer.SetClassification(c);
  return renderer.Render(Camera::LookingAt(VolumeGeometry::FromImage(volume), direction, true), settings);
}

bool
AllFinite(const std::vector<float> & image)
{
  return std::all_of(image.begin(), image.end(), [](float v) { return std::isfinite(v); });
}

/** The image is not trivial: some pixel sees the object, some only the background. */
void
ExpectObjectAndBackground(const std::vector<float> & image)
{
  float lo = 1.f, hi = 0.f;
  for (std::size_t i = 3; i < image.size(); i += 4)
  {
    lo = std::min(lo, image[i]);
    hi = std::max(hi, image[i]);
  }
  EXPECT_EQ(lo, 0.f);
  EXPECT_GT(hi, 0.5f);
}
} // namespace

TEST(RendererExtremes, PowerOfTwoIntensityScalesGiveTheSameImageBitForBit)
{
  // Interpolation and classification run in double, where (s - min) * (n - 1) / (max - min) is invariant under a
  // power-of-two scale of s, min and max: denormal voxels (3 * 2^-140 < 2^-126, float's smallest normal),
  // voxels near 1e30 (2^100) and near float's maximum (1.97 * 2^127 = 3.35e38, and its negative) must give the
  // unscaled image exactly, with no NaN.
  const glm::dvec3 view = glm::normalize(glm::dvec3(0.3, -0.4, 1.0));
  const auto       reference = RenderImage(ScaledShells(1.0), ScaledShellClassification(1.0), view);
  ExpectObjectAndBackground(reference);
  for (const int exponent : { -140, 100, 127 })
  {
    const double scale = std::ldexp(1.0, exponent);
    auto         volume = ScaledShells(scale);
    if (exponent == -140)
    {
      ASSERT_EQ(std::fpclassify(volume->GetBufferPointer()[0]), FP_SUBNORMAL);
    }
    if (exponent == 127)
    {
      ASSERT_GT(std::abs(volume->GetBufferPointer()[0]), 3.3e38f);
    }
    const auto image = RenderImage(volume, ScaledShellClassification(scale), view);
    EXPECT_TRUE(AllFinite(image)) << "2^" << exponent;
    EXPECT_EQ(0, std::memcmp(image.data(), reference.data(), image.size() * sizeof(float))) << "2^" << exponent;
  }
}

TEST(RendererExtremes, ShadingLightsDenormalVolumesAsNormalOnes)
{
  // Shaded (Blinn-Phong on central-difference normals): the shells' differences at 2^-140 are denormals that float
  // holds exactly, so the normals, and the image, are the unscaled ones to rounding (1e-6). Only an exactly zero
  // gradient is flat: a threshold in intensity per mm lit every sample of this volume by its ambient term alone.
  const glm::dvec3   view = glm::normalize(glm::dvec3(0.3, -0.4, 1.0));
  std::vector<float> images[2];
  for (int k = 0; k < 2; ++k)
  {
    const double scale = k ? std::ldexp(1.0, -140) : 1.0;
    auto         volume = ScaledShells(scale);
    auto         gradient = itk::CentralDifferenceGradientImageFilter<VolumeType, GradientImageType>::New();
    gradient->SetInput(volume);
    gradient->Update();
    RenderSettings settings;
    settings.width = settings.height = 24;
    VolumeRenderer renderer;
    renderer.SetVolume(volume);
    renderer.SetGradient(gradient->GetOutput());
    renderer.SetClassification(ScaledShellClassification(scale));
    images[k] =
      renderer.Render(Camera::LookingAt(VolumeGeometry::FromImage(volume.GetPointer()), view, true), settings);
  }
  ExpectObjectAndBackground(images[0]);
  double worst = 0.0;
  for (std::size_t i = 0; i < images[0].size(); ++i)
    worst = std::max(worst, double(std::abs(images[0][i] - images[1][i])));
  EXPECT_LT(worst, 1e-6);
}

TEST(RendererExtremes, SpacingsFromAMicrometreToAKilometreGiveTheSameImage)
{
  // Every length scales with the spacing (sample distance half the spacing, opacity per spacing, the camera framing
  // the bounding sphere), so the image is the 1 mm one up to the rounding of sample positions: within 1e-5.
  const glm::dvec3 view = glm::normalize(glm::dvec3(0.3, -0.4, 1.0));
  const auto       reference = RenderImage(ScaledShells(1.0), ScaledShellClassification(1.0), view);
  for (const double spacing : { 1e-6, 1e-3, 0.02, 1e3, 1e6 })
  {
    const auto image = RenderImage(ScaledShells(1.0, spacing), ScaledShellClassification(1.0, spacing), view);
    ASSERT_EQ(image.size(), reference.size());
    double worst = 0.0;
    for (std::size_t i = 0; i < image.size(); ++i)
      worst = std::max(worst, double(std::abs(image[i] - reference[i])));
    EXPECT_LT(worst, 1e-5) << "spacing " << spacing;
  }
}

TEST(RendererExtremes, AnisotropicGridMatchesTheClosedFormAlongEachAxis)
{
  // A constant medium on 0.1 x 0.1 x 10 mm voxels (20 x 20 x 4: a 2 x 2 x 40 mm box), opacity a per mm, samples
  // 0.05 mm apart on the camera's depth grid: the centre ray's alpha is 1 - (1 - a_step)^N over the N samples
  // inside the box along its axis, a_step = 1 - (1 - a)^0.05.
  auto                             volume = MakeVolume(20, 20, 4, 1.0, [](int, int, int) { return 0.5f; });
  obscura::VolumeType::SpacingType spacing;
  spacing[0] = spacing[1] = 0.1;
  spacing[2] = 10.0;
  volume->SetSpacing(spacing);
  const double         a = 0.02, step = 0.05;
  const VolumeGeometry geometry = VolumeGeometry::FromImage(volume.GetPointer());
  for (const int axis : { 0, 2 })
  {
    glm::dvec3 direction(0.0);
    direction[axis] = 1.0;
    const Camera camera = Camera::LookingAt(geometry, direction, true);
    const auto   image =
      RenderImage(volume, MakeClassification(0, 1, 3, [=](double) { return float(a); }), direction, 33, step);
    const double  distance = glm::length(camera.position - camera.focalPoint);
    const double  half = axis == 2 ? 20.0 : 1.0;
    const long    N = long(std::floor((distance + half) / step)) - long(std::ceil((distance - half) / step)) + 1;
    const double  alpha = 1.0 - std::pow(std::pow(1.0 - a, step), double(N));
    const float * centre = &image[(16 * 33 + 16) * 4];
    EXPECT_NEAR(centre[3], alpha, 1e-5) << "axis " << axis;
    EXPECT_NEAR(centre[0], alpha, 1e-5) << "axis " << axis;
  }
}

TEST(RendererExtremes, ConstantTransparentAndOpaqueVolumes)
{
  const int        n = 10;
  const glm::dvec3 view{ 0, 0, 1 };
  const auto       constant = MakeVolume(n, n, n, 1.0, [](int, int, int) { return 3.0e38f; });
  // All background (every value maps to opacity 0): every pixel is the background, alpha exactly 0.
  const auto clear = RenderImage(constant,
                                 MakeClassification(
                                   0, 3.4e38, 5, [](double) { return 0.f; }, 1.f, 1.f, 1.f),
                                 view,
                                 16);
  for (float v : clear)
    EXPECT_EQ(v, 0.f);
  // Fully opaque (opacity 1 everywhere): the first sample stops the ray, so a pixel whose ray meets the box is the
  // colour itself with alpha exactly 1; the corner pixels miss the box (the view spans the bounding sphere).
  const auto    opaque = RenderImage(constant,
                                  MakeClassification(
                                    0, 3.4e38, 5, [](double) { return 1.f; }, 1.f, 0.5f, 0.25f),
                                  view,
                                  16);
  const float * centre = &opaque[(8 * 16 + 8) * 4];
  EXPECT_EQ(centre[0], 1.f);
  EXPECT_EQ(centre[1], 0.5f);
  EXPECT_EQ(centre[2], 0.25f);
  EXPECT_EQ(centre[3], 1.f);
  EXPECT_EQ(opaque[3], 0.f);
}

TEST(RendererExtremes, OneVoxelObjectIsSeenOnlyWhereItsRayPasses)
{
  // One voxel of value 1 at the centre of 9^3 zeros, opacity s per mm: the centre ray, through the voxel, is the
  // image's most opaque pixel (alpha > 0); a ray more than a voxel away samples only the zeros' interpolation
  // (alpha exactly 0); the image is symmetric under the view's mirrors.
  const int  n = 9;
  const auto volume =
    MakeVolume(n, n, n, 1.0, [](int x, int y, int z) { return x == 4 && y == 4 && z == 4 ? 1.f : 0.f; });
  const int  size = 27; // pixels 1/3 voxel apart; pixel 13 on the centre ray
  const auto image =
    RenderImage(volume, MakeClassification(0, 1, 2, [](double s) { return float(s); }), { 0, 0, 1 }, size);
  auto  alpha = [&](int x, int y) { return image[(std::size_t(y) * size + x) * 4 + 3]; };
  float most = 0.f;
  for (std::size_t i = 3; i < image.size(); i += 4)
    most = std::max(most, image[i]);
  EXPECT_GT(alpha(13, 13), 0.f);
  EXPECT_EQ(alpha(13, 13), most);
  EXPECT_EQ(alpha(13 + 7, 13), 0.f);
  EXPECT_EQ(alpha(13, 13 - 7), 0.f);
  for (int d = 1; d <= 3; ++d)
  {
    EXPECT_EQ(alpha(13 + d, 13), alpha(13 - d, 13)) << d;
    EXPECT_EQ(alpha(13, 13 + d), alpha(13, 13 - d)) << d;
  }
}

TEST(RendererExtremes, BackgroundClosingOnAMicrometreGrid)
{
  // The background's closing box is 4 mm: 4e6 voxels at 1e-6 mm, more than any axis. A box as long as the axis
  // already spans every line (the dilation sets it, the erosion clears it), so the detection is the one with a box
  // of exactly the axis' length, the object's own voxels kept; no "closing box wider than 65535 voxels" refusal.
  const int            n = 12;
  const auto           volume = MakeVolume(n, n, n, 1e-6, [](int x, int y, int z) {
    return (x - 5.5) * (x - 5.5) + (y - 5.5) * (y - 5.5) + (z - 5.5) * (z - 5.5) < 16 ? 100.f : 0.f;
  });
  const IntensityRange air{ -1.0, 1.0 };
  const Background     micro = BackgroundFromRange(volume, air, kBackgroundClosingRadius, 0.0);
  const Background     axisLong = BackgroundFromRange(volume, air, n * 1e-6, 0.0);
  EXPECT_EQ(micro.object, axisLong.object);
  EXPECT_EQ(micro.backgroundVoxels, axisLong.backgroundVoxels);
  EXPECT_GT(micro.backgroundVoxels, 0u);
  EXPECT_NO_THROW(DetectBackground(volume));
}
