// SPDX-License-Identifier: BSD-3-Clause
// Shading and image geometry of the volume renderer against their formulas: Blinn-Phong's diffuse and specular
// terms with the headlight (sample colour (k_a + k_d N.L) C + k_s (N.H)^n, L = H = the view direction), the
// specular table's interpolation error, the image's left/right and up/down orientation and the perspective
// projection, on phantoms whose normals and positions are known. Only the renderer's public API is used.
#include "obscuraTestVolumes.h"
#include "obscuraVolumeRenderer.h"
#include <gtest/gtest.h>
#include <glm/geometric.hpp>
#include <cmath>

using namespace obscura;
using obscura_test::MakeClassification;
using obscura_test::MakeVolume;

namespace
{
/** A constant gradient on the volume's grid: every sample's normal is `n` (trilinear weights sum to 1). */
GradientImageType::Pointer
ConstantGradient(const VolumeType * volume, const glm::dvec3 & n)
{
  auto gradient = GradientImageType::New();
  gradient->CopyInformation(volume);
  gradient->SetRegions(volume->GetLargestPossibleRegion());
  gradient->Allocate();
  itk::CovariantVector<float, 3> g;
  for (int k = 0; k < 3; ++k)
    g[k] = float(n[k]);
  gradient->FillBuffer(g);
  return gradient;
}

/** The colour of one sample of a uniform medium whose normal is n: every sample is alike, so the premultiplied
 * pixel is that colour times its alpha, whatever the number of samples and their compositing. */
glm::dvec3
SampleColour(const glm::dvec3 & n, const RenderSettings & shading, const glm::dvec3 & colour)
{
  const int      n3 = 6;
  auto           volume = MakeVolume(n3, n3, n3, 1.0, [](int, int, int) { return 0.5f; });
  auto           gradient = ConstantGradient(volume, n);
  VolumeRenderer renderer;
  renderer.SetVolume(volume);
  renderer.SetGradient(gradient);
  renderer.SetClassification(MakeClassification(
    0, 1, 3, [](double) { return 0.3f; }, float(colour.x), float(colour.y), float(colour.z)));
  RenderSettings s = shading;
  s.width = s.height = 3;
  s.shade = true;
  s.earlyTermination = 0.0;
  // Looking down -z (the camera on +z): the view direction, and so the headlight's L and H, is (0, 0, -1).
  const auto img =
    renderer.Render(Camera::LookingAt(VolumeGeometry::FromImage(volume.GetPointer()), { 0, 0, 1 }, true), s);
  const float * p = &img[(1 * 3 + 1) * 4];
  EXPECT_GT(p[3], 0.5f);
  return glm::dvec3(p[0], p[1], p[2]) / double(p[3]);
}

/** The alpha-weighted centre of the image's pixels (x = col + 0.5, y = row + 0.5, row 0 at the top) over rows
 * [rowBegin, rowEnd). */
glm::dvec2
Centroid(const std::vector<float> & img, int w, int rowBegin, int rowEnd)
{
  glm::dvec2 sum(0.0);
  double     total = 0.0;
  for (int r = rowBegin; r < rowEnd; ++r)
    for (int c = 0; c < w; ++c)
    {
      const double a = img[(std::size_t(r) * w + c) * 4 + 3];
      sum += a * glm::dvec2(c + 0.5, r + 0.5);
      total += a;
    }
  EXPECT_GT(total, 1.0) << "nothing rendered in rows " << rowBegin << ".." << rowEnd;
  return sum / total;
}

/** Where a physical point lands in a w x h image of `camera`, by vtkCamera's conventions written out here: the
 * image's right is direction-of-projection x view-up, its top is view-up; parallel: offsets in mm over
 * parallelScale (half the height); perspective: offsets over depth, over tan(viewAngle / 2). */
glm::dvec2
Project(const Camera & camera, const glm::dvec3 & point, int w, int h)
{
  const glm::dvec3 forward = glm::normalize(camera.focalPoint - camera.position);
  const glm::dvec3 right = glm::normalize(glm::cross(forward, camera.viewUp));
  const glm::dvec3 up = glm::cross(right, forward);
  const glm::dvec3 v = point - camera.position;
  double           x = glm::dot(v, right), y = glm::dot(v, up), half = camera.parallelScale;
  if (!camera.parallel)
  {
    x /= glm::dot(v, forward);
    y /= glm::dot(v, forward);
    half = std::tan(0.5 * camera.viewAngle * M_PI / 180.0);
  }
  return { 0.5 * w * (1.0 + x / (half * w / h)), 0.5 * h * (1.0 - y / half) };
}

/** Cubes of `side` voxels (value 1, opaque) at the given index-space corners in an n^3 volume of zeros; spacing 1,
 * origin 0, identity direction: index = physical (LPS, mm). */
VolumeType::Pointer
Blobs(int n, const std::vector<glm::ivec3> & corners, int side)
{
  return MakeVolume(n, n, n, 1.0, [&](int x, int y, int z) {
    for (const glm::ivec3 & c : corners)
      if (x >= c.x && x < c.x + side && y >= c.y && y < c.y + side && z >= c.z && z < c.z + side)
        return 1.f;
    return 0.f;
  });
}

std::vector<float>
RenderBlobs(const VolumeType * volume, const Camera & camera, int size)
{
  VolumeRenderer renderer;
  renderer.SetVolume(volume);
  renderer.SetClassification(MakeClassification(0, 1, 11, [](double v) { return float(v); }));
  RenderSettings s;
  s.width = s.height = size;
  s.shade = false;
  s.earlyTermination = 0.0;
  return renderer.Render(camera, s);
}
} // namespace

TEST(Shading, DiffuseTermIsKdTimesTheCosineToTheHeadlight)
{
  RenderSettings s;
  s.ambient = 0.1;
  s.diffuse = 0.7;
  s.specular = 0.0;
  const glm::dvec3 colour(1.0, 0.5, 0.25);
  for (double degrees : { 0.0, 20.0, 45.0, 60.0, 80.0, 90.0, 135.0, 180.0 })
  {
    const double     theta = degrees * M_PI / 180.0;
    const glm::dvec3 n(std::sin(theta), 0.0, 2.0 * std::cos(theta)); // unnormalised on purpose
    // N.L with L = (0, 0, -1); the headlight lights both faces (|N.L|), as a gradient's sign is arbitrary.
    const double     nl = std::abs(n.z) / glm::length(n);
    const glm::dvec3 c = SampleColour(n, s, colour);
    for (int ch = 0; ch < 3; ++ch)
      EXPECT_NEAR(c[ch], (s.ambient + s.diffuse * nl) * colour[ch], 2e-7) << degrees << " degrees, channel " << ch;
  }
}

TEST(Shading, SpecularTermIsKsTimesTheCosinePowerWithinTheTablesBound)
{
  // The specular term comes from a 1024-entry table of k_s x^n, linearly interpolated: its error is at most
  // h^2 / 8 max |f''| = k_s n (n - 1) / (8 1024^2) (f = k_s x^n, h = 1 / 1024; f'' is largest at x = 1). The
  // renderer's comment says "below 1e-5 for p <= 10": true at the default k_s = 0.2 (2.1e-6), but at k_s = 1,
  // n = 10 the error reaches 1.06e-5 (the bound 1.07e-5): the statement needs k_s <= 0.93.
  for (const auto & [ks, power] : std::vector<std::pair<double, double>>{ { 0.2, 10.0 }, { 1.0, 10.0 }, { 0.5, 3.0 } })
  {
    RenderSettings s;
    s.ambient = 0.0;
    s.diffuse = 0.0;
    s.specular = ks;
    s.specularPower = power;
    const double bound = ks * power * (power - 1.0) / (8.0 * 1024.0 * 1024.0);
    double       worst = 0.0;
    // N.H on a grid dense near 1, where the table's error is largest, and on entries' midpoints.
    for (int i = 0; i <= 60; ++i)
    {
      const double     nh = i < 40 ? i / 40.0 : 1.0 - (60 - i + 0.5) / 1024.0;
      const glm::dvec3 n(std::sqrt(std::max(0.0, 1.0 - nh * nh)), 0.0, nh);
      const glm::dvec3 c = SampleColour(n, s, { 1.0, 0.5, 0.25 });
      const double     expected = ks * std::pow(nh, power); // white: k_s adds to every channel alike
      for (int ch = 0; ch < 3; ++ch)
      {
        EXPECT_NEAR(c[ch], expected, bound + 2e-7) << "k_s " << ks << ", n " << power << ", N.H " << nh;
        worst = std::max(worst, std::abs(c[ch] - expected));
      }
    }
    std::cout << "k_s " << ks << ", n " << power << ": worst specular error " << worst << " (bound " << bound << ")"
              << std::endl;
    EXPECT_GT(worst, 0.2 * bound); // the grid reaches the table's worst intervals: the check has teeth
  }
}

TEST(Shading, AmbientDiffuseAndSpecularAddUp)
{
  // All three terms together: (k_a + k_d N.L) C + k_s (N.L)^n at N.L = cos 30 degrees, n = 1 (the table is exact
  // for a linear function).
  RenderSettings s;
  s.ambient = 0.2;
  s.diffuse = 0.5;
  s.specular = 0.3;
  s.specularPower = 1.0;
  const double     nl = std::cos(M_PI / 6.0);
  const glm::dvec3 colour(0.9, 0.6, 0.3);
  const glm::dvec3 c = SampleColour({ 0.5, 0.0, nl }, s, colour);
  for (int ch = 0; ch < 3; ++ch)
    EXPECT_NEAR(c[ch], (s.ambient + s.diffuse * nl) * colour[ch] + s.specular * nl, 2e-7) << "channel " << ch;
}

TEST(Shading, AnteriorViewShowsPatientLeftOnTheRightAndSuperiorOnTop)
{
  // LPS: +x is the patient's left, +z superior. Seen from the front (camera anterior, at -y, looking posterior with
  // superior up) the patient faces the viewer: their left is on the image's right, as in a radiological frontal
  // view. One blob on the left-superior side, a second on the right-inferior side; a mirrored image swaps them.
  const int    n = 31;
  auto         volume = Blobs(n, { { 20, 14, 20 }, { 6, 14, 6 } }, 4);
  const auto   geometry = VolumeGeometry::FromImage(volume.GetPointer());
  const Camera camera = Camera::LookingAt(geometry, { 0, -1, 0 }, true);
  ASSERT_NEAR(camera.viewUp.z, 1.0, 1e-12);
  const int        size = 96;
  const auto       img = RenderBlobs(volume, camera, size);
  const glm::dvec2 leftSuperior = Centroid(img, size, 0, size / 2);
  const glm::dvec2 rightInferior = Centroid(img, size, size / 2, size);
  EXPECT_GT(leftSuperior.x, size / 2.0); // patient left: image right
  EXPECT_LT(rightInferior.x, size / 2.0);
  // And where exactly: the projection of each blob's centre (index = physical here).
  const glm::dvec2 a = Project(camera, { 21.5, 15.5, 21.5 }, size, size);
  const glm::dvec2 b = Project(camera, { 7.5, 15.5, 7.5 }, size, size);
  EXPECT_NEAR(leftSuperior.x, a.x, 0.05);
  EXPECT_NEAR(leftSuperior.y, a.y, 0.05);
  EXPECT_NEAR(rightInferior.x, b.x, 0.05);
  EXPECT_NEAR(rightInferior.y, b.y, 0.05);
  // From behind (posterior camera) the same blob moves to the image's left.
  const Camera back = Camera::LookingAt(geometry, { 0, 1, 0 }, true);
  const auto   img2 = RenderBlobs(volume, back, size);
  EXPECT_LT(Centroid(img2, size, 0, size / 2).x, size / 2.0);
}

TEST(Shading, PerspectiveShrinksOffsetsWithDepth)
{
  // Two blobs at the same lateral offset (+12 mm in x from the centre), one near the anterior camera and one far:
  // a perspective camera draws the near one farther from the image centre, by offset / depth / tan(angle / 2);
  // a parallel camera would draw both in the same column.
  const int        n = 41;
  auto             volume = Blobs(n, { { 31, 3, 29 }, { 31, 34, 9 } }, 3);
  const auto       geometry = VolumeGeometry::FromImage(volume.GetPointer());
  const Camera     camera = Camera::LookingAt(geometry, { 0, -1, 0 }, false);
  const int        size = 128;
  const auto       img = RenderBlobs(volume, camera, size);
  const glm::dvec2 nearBlob = Centroid(img, size, 0, size / 2); // superior (z 29..31): top half
  const glm::dvec2 farBlob = Centroid(img, size, size / 2, size);
  const glm::dvec2 nearExpected = Project(camera, { 32.0, 4.0, 30.0 }, size, size);
  const glm::dvec2 farExpected = Project(camera, { 32.0, 35.0, 10.0 }, size, size);
  std::cout << "near blob at " << nearBlob.x << ", " << nearBlob.y << " (projected " << nearExpected.x << ", "
            << nearExpected.y << "); far at " << farBlob.x << ", " << farBlob.y << " (projected " << farExpected.x
            << ", " << farExpected.y << ")" << std::endl;
  EXPECT_GT(nearExpected.x - farExpected.x, 3.0); // the check can tell perspective from parallel
  EXPECT_NEAR(nearBlob.x, nearExpected.x, 0.2);
  EXPECT_NEAR(nearBlob.y, nearExpected.y, 0.2);
  EXPECT_NEAR(farBlob.x, farExpected.x, 0.2);
  EXPECT_NEAR(farBlob.y, farExpected.y, 0.2);
}
