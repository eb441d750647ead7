// SPDX-License-Identifier: BSD-3-Clause
// obscura-test-links: ObscuraRayCasting ObscuraTransferFunctions
// Per-slot classification in the renderer (VolumeRenderer::SetSlots) against the plain render and a brute-force
// march of the nearest-voxel rule, and the split of an augmented transfer function (SlotClassifications()).
#include "itkMultiThreaderBase.h"
#include "obscuraError.h"
#include "obscuraTestErrors.h"
#include "obscuraSlotClassification.h"
#include "obscuraTestVolumes.h"
#include "obscuraVolumeRenderer.h"
#include <gtest/gtest.h>
#include <glm/geometric.hpp>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>

using namespace obscura;
using obscura_test::MakeClassification;
using obscura_test::MakeVolume;

namespace
{
RenderSettings
Unshaded(int size)
{
  RenderSettings s;
  s.width = s.height = size;
  s.shade = false;
  s.earlyTermination = 0.0;
  s.sampleDistance = 0.5;
  return s;
}

bool
SameBits(const std::vector<float> & a, const std::vector<float> & b)
{
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

std::vector<std::uint8_t>
MapOf(const VolumeGeometry & g, const std::function<int(int, int, int)> & slot)
{
  std::vector<std::uint8_t> m(g.VoxelCount());
  std::size_t               i = 0;
  for (int z = 0; z < g.size[2]; ++z)
    for (int y = 0; y < g.size[1]; ++y)
      for (int x = 0; x < g.size[0]; ++x)
        m[i++] = static_cast<std::uint8_t>(slot(x, y, z));
  return m;
}

/** A central-difference gradient, so shading and gradient opacity see real normals. */
GradientImageType::Pointer
GradientOf(const VolumeType * volume)
{
  auto gradient = GradientImageType::New();
  gradient->CopyInformation(volume);
  gradient->SetRegions(volume->GetLargestPossibleRegion());
  gradient->Allocate();
  const auto    size = volume->GetLargestPossibleRegion().GetSize();
  const int     n[3] = { int(size[0]), int(size[1]), int(size[2]) };
  const float * v = volume->GetBufferPointer();
  auto          at = [&](int x, int y, int z) {
    x = std::clamp(x, 0, n[0] - 1);
    y = std::clamp(y, 0, n[1] - 1);
    z = std::clamp(z, 0, n[2] - 1);
    return v[(std::size_t(z) * n[1] + y) * n[0] + x];
  };
  auto * out = gradient->GetBufferPointer();
  for (int z = 0; z < n[2]; ++z)
    for (int y = 0; y < n[1]; ++y)
      for (int x = 0; x < n[0]; ++x, ++out)
      {
        (*out)[0] = 0.5f * (at(x + 1, y, z) - at(x - 1, y, z));
        (*out)[1] = 0.5f * (at(x, y + 1, z) - at(x, y - 1, z));
        (*out)[2] = 0.5f * (at(x, y, z + 1) - at(x, y, z - 1));
      }
  return gradient;
}

/** A smooth volume with structure everywhere (values in [0, 1]). */
VolumeType::Pointer
Blob(int n)
{
  return MakeVolume(n, n, n, 1.0, [n](int x, int y, int z) {
    const double r = std::hypot(x - 0.5 * n, y - 0.45 * n, z - 0.55 * n) / n;
    return float(std::clamp(1.1 - 1.6 * r + 0.1 * std::sin(0.9 * x + 0.4 * y), 0.0, 1.0));
  });
}

/** A rainbow classification: opacity and colour both vary with the value, so a wrong lookup shows. */
Classification
Rainbow(double gain)
{
  Classification c = MakeClassification(0, 1, 256, [gain](double v) { return float(std::min(1.0, gain * v)); });
  for (std::size_t i = 0; i < c.Size(); ++i)
  {
    const double t = double(i) / (c.Size() - 1);
    c.rgb[3 * i] = float(t);
    c.rgb[3 * i + 1] = float(1.0 - t);
    c.rgb[3 * i + 2] = float(0.5 + 0.5 * std::sin(6.0 * t));
  }
  return c;
}

/** The renderer's rule written out for one pixel: every sample on the depth grid t = k step inside the box, no
 * skipping, no early termination; a sample whose nearest voxel is in `dropped` contributes nothing, the others
 * are classified by `c` (unshaded, front to back). Returns premultiplied RGBA over a black background. */
std::array<double, 4>
BruteForcePixel(const VolumeType * volume, const std::vector<std::uint8_t> & slots, std::uint8_t dropped,
                const Classification & c, const Camera & cam, int w, int h, int col, int row, double step)
{
  const VolumeGeometry  g = VolumeGeometry::FromImage(volume);
  const glm::dvec3      forward = glm::normalize(cam.focalPoint - cam.position);
  const glm::dvec3      right = glm::normalize(glm::cross(forward, cam.viewUp));
  const glm::dvec3      up = glm::cross(right, forward);
  const double          halfH = cam.parallelScale, halfW = halfH * w / h;
  const double          px = halfW * (2.0 * (col + 0.5) / w - 1.0), py = halfH * (1.0 - 2.0 * (row + 0.5) / h);
  const glm::dvec3      o = g.PhysicalToIndex(cam.position + px * right + py * up), d = g.physicalToIndex * forward;
  std::array<double, 4> out{ 0, 0, 0, 0 };
  double                tEnter, tExit, T = 1.0;
  if (!g.ClipRay(o, d, tEnter, tExit))
    return out;
  for (long k = long(std::ceil(std::max(tEnter, 0.0) / step)); k * step <= tExit; ++k)
  {
    TrilinearStencil st;
    st.Set(o + (k * step) * d, g.size);
    if (slots[NearestVoxel(st)] == dropped)
      continue;
    const std::size_t e = c.ScalarIndex(st.Interpolate(volume->GetBufferPointer()));
    const double      a = Classification::OpacityForStep(c.opacity[e], step, c.unitDistance);
    for (int ch = 0; ch < 3; ++ch)
      out[ch] += T * a * c.rgb[3 * e + ch];
    T *= 1.0 - a;
  }
  out[3] = 1.0 - T;
  return out;
}
} // namespace

TEST(SlotClassification, OneSlotIsThePlainRender)
{
  const auto     volume = Blob(18);
  const auto     gradient = GradientOf(volume);
  VolumeRenderer r;
  r.SetVolume(volume);
  r.SetGradient(gradient);
  Classification c = Rainbow(0.6);
  c.gradientMax = 0.2;
  c.gradientOpacity = { 0.2f, 0.6f, 1.0f };
  r.SetClassification(c);
  const Camera   cam = Camera::LookingAt(VolumeGeometry::FromImage(volume.GetPointer()), { 0.3, -0.8, 0.5 }, false);
  RenderSettings s;
  s.width = s.height = 40;
  const auto plain = r.Render(cam, s);
  const auto zeros = std::vector<std::uint8_t>(std::size_t(18) * 18 * 18, 0);
  r.SetSlots(&zeros, { c });
  EXPECT_TRUE(SameBits(plain, r.Render(cam, s))); // shaded, gradient opacity
  s.blend = BlendMode::MaximumIntensity;
  r.SetSlots(nullptr, {});
  const auto mip = r.Render(cam, s);
  r.SetSlots(&zeros, { c });
  EXPECT_TRUE(SameBits(mip, r.Render(cam, s)));
  // Clearing the slots gives the plain classification back.
  r.SetSlots(nullptr, {});
  s.blend = BlendMode::Composite;
  EXPECT_TRUE(SameBits(plain, r.Render(cam, s)));
}

TEST(SlotClassification, TransparentSlotMatchesBruteForceNearestVoxelRule)
{
  const int  n = 16;
  const auto volume = Blob(n);
  const auto g = VolumeGeometry::FromImage(volume.GetPointer());
  // Slot 1: a ball off centre and a slab, so rays cross slot borders at many angles.
  const auto slots =
    MapOf(g, [](int x, int y, int z) { return std::hypot(x - 6.0, y - 9.0, z - 8.0) < 4.5 || z > 12 ? 1 : 0; });
  const Classification c = Rainbow(0.8);
  Classification       clear = c;
  std::fill(clear.opacity.begin(), clear.opacity.end(), 0.0f);
  VolumeRenderer r;
  r.SetVolume(volume);
  r.SetClassification(c);
  const Camera         cam = Camera::LookingAt(g, { 0.4, 0.7, -0.6 }, true);
  const RenderSettings s = Unshaded(24);
  const auto           plain = r.Render(cam, s);
  r.SetSlots(&slots, { c, clear });
  const auto image = r.Render(cam, s);
  double     worst = 0.0, changed = 0.0;
  for (int row = 0; row < s.height; ++row)
    for (int col = 0; col < s.width; ++col)
    {
      const auto    ref = BruteForcePixel(volume, slots, 1, c, cam, s.width, s.height, col, row, s.sampleDistance);
      const float * p = &image[(std::size_t(row) * s.width + col) * 4];
      for (int ch = 0; ch < 4; ++ch)
      {
        worst = std::max(worst, std::abs(p[ch] - ref[ch]));
        changed = std::max(changed, double(std::abs(p[ch] - plain[(std::size_t(row) * s.width + col) * 4 + ch])));
      }
    }
  EXPECT_LT(worst, 1e-5);  // float image against the double reference
  EXPECT_GT(changed, 0.1); // and slot 1 really is missing
}

TEST(SlotClassification, NoShellAtASlotBorder)
{
  // Both slots hold the same value v; slot 0 is opaque near v only, slot 1 transparent. The augmented volume would
  // read values between v and v + span across the border (other colours); the slots read v everywhere.
  const int      n = 16;
  const double   v = 0.3, span = 1.0;
  const auto     volume = MakeVolume(n, n, n, 1.0, [&](int, int, int) { return float(v); });
  const auto     g = VolumeGeometry::FromImage(volume.GetPointer());
  const auto     slots = MapOf(g, [](int x, int y, int) { return x + y > 15 ? 1 : 0; });
  Classification context =
    MakeClassification(0, 2 * span, 512, [&](double x) { return std::abs(x - v) < 0.02 ? 0.5f : 0.0f; });
  for (std::size_t i = 0; i < context.Size(); ++i)
    context.rgb[3 * i] = float(double(i) / (context.Size() - 1)); // red encodes the value
  Classification clear = context;
  std::fill(clear.opacity.begin(), clear.opacity.end(), 0.0f);
  VolumeRenderer r;
  r.SetVolume(volume);
  r.SetSlots(&slots, { context, clear });
  const Camera         cam = Camera::LookingAt(g, { 0.5, -0.3, 0.8 }, false);
  const RenderSettings s = Unshaded(48);
  const auto           image = r.Render(cam, s);
  const double         red = context.rgb[3 * context.ScalarIndex(v)];
  int                  seen = 0;
  for (std::size_t p = 0; p < image.size(); p += 4)
    if (image[p + 3] > 0.0f)
    {
      ++seen;
      EXPECT_NEAR(image[p] / image[p + 3], red, 1e-5) << "pixel " << p / 4; // colour / alpha: the value v's only
    }
  EXPECT_GT(seen, 100);

  // The augmented volume and one classification over both slots do show a shell of other values.
  const auto augmented = MakeVolume(n, n, n, 1.0, [&](int x, int y, int) { return float(v + (x + y > 15) * span); });
  VolumeRenderer a;
  a.SetVolume(augmented);
  Classification both = context;
  for (std::size_t i = 0; i < both.Size(); ++i)
  {
    const double x = both.scalarMin + (both.scalarMax - both.scalarMin) * i / (both.Size() - 1);
    both.opacity[i] = x < span ? 1.0f : 0.0f; // opaque on all of slot 0, as a shell shows
  }
  a.SetClassification(both);
  const auto shellBoth = a.Render(cam, s);
  double     farthest = 0.0;
  for (std::size_t p = 0; p < shellBoth.size(); p += 4)
    if (shellBoth[p + 3] > 1e-3f)
      farthest = std::max(farthest, double(std::abs(shellBoth[p] / shellBoth[p + 3] - red)));
  EXPECT_GT(farthest, 0.05);
}

TEST(SlotClassification, EmptySpaceSkippingSeesEverySlot)
{
  // Slot 0's classification is transparent where slot 1's voxels are: skipping by slot 0 alone would lose them.
  const int n = 24;
  // A ball of 0.8 (slot 1) in a shell of 0.1, zeros beyond: blocks of zeros are empty for both slots.
  const auto volume = MakeVolume(n, n, n, 1.0, [](int x, int y, int z) {
    const double r = std::hypot(x - 12.0, y - 12.0, z - 12.0);
    return r < 7.0 ? 0.8f : r < 10.0 ? 0.1f : 0.0f;
  });
  const auto g = VolumeGeometry::FromImage(volume.GetPointer());
  const auto slots = MapOf(g, [](int x, int y, int z) { return std::hypot(x - 12.0, y - 12.0, z - 12.0) < 7.0; });
  const Classification low = MakeClassification(0, 1, 256, [](double x) { return x > 0.05 && x < 0.3 ? 0.05f : 0.0f; });
  const Classification high = MakeClassification(
    0, 1, 256, [](double x) { return x > 0.5 ? 0.4f : 0.0f; }, 1, 0, 0);
  const Classification everywhere = MakeClassification(0, 1, 256, [](double) { return 1.0f; });
  VolumeRenderer       r;
  r.SetVolume(volume);
  const Camera         cam = Camera::LookingAt(g, { 0.3, 0.2, 0.9 }, false);
  const RenderSettings s = Unshaded(32);
  r.SetSlots(&slots, { low, high });
  const auto        skipping = r.Render(cam, s);
  const std::size_t skipped = r.LastSampleCount();
  // A third classification that no voxel uses, opaque everywhere: no block is empty any more, nothing else changes.
  r.SetSlots(&slots, { low, high, everywhere });
  const auto all = r.Render(cam, s);
  EXPECT_TRUE(SameBits(skipping, all));
  EXPECT_LT(skipped, r.LastSampleCount()); // skipping did skip
  double red = 0.0;
  for (std::size_t p = 0; p < all.size(); p += 4)
    red = std::max(red, double(all[p] - all[p + 1]));
  EXPECT_GT(red, 0.2); // slot 1's red ball is there
}

TEST(SlotClassification, BitIdenticalForAnyThreadCount)
{
  const auto     volume = Blob(20);
  const auto     g = VolumeGeometry::FromImage(volume.GetPointer());
  const auto     slots = MapOf(g, [](int x, int y, int z) { return (x / 5 + y / 7 + z / 3) % 3; });
  VolumeRenderer r;
  r.SetVolume(volume);
  const auto gradient = GradientOf(volume);
  r.SetGradient(gradient);
  r.SetSlots(&slots, { Rainbow(0.3), Rainbow(0.9), MakeClassification(0, 1, 64, [](double x) { return float(x); }) });
  const Camera   cam = Camera::LookingAt(g, { -0.2, 0.9, 0.4 }, false);
  RenderSettings s;
  s.width = s.height = 48;
  const auto                      saved = itk::MultiThreaderBase::GetGlobalDefaultNumberOfThreads();
  std::vector<std::vector<float>> images;
  for (int t : { 1, 3, 8 })
  {
    itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(t);
    images.push_back(r.Render(cam, s));
  }
  itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(saved);
  EXPECT_TRUE(SameBits(images[0], images[1]));
  EXPECT_TRUE(SameBits(images[0], images[2]));
}

TEST(SlotClassification, BadSlotsAreErrors)
{
  const auto     volume = Blob(8);
  const auto     c = Rainbow(0.5);
  VolumeRenderer r;
  const auto     slots = std::vector<std::uint8_t>(512, 0);
  EXPECT_ONE_LINE_ERROR(r.SetSlots(&slots, { c })); // no volume yet
  r.SetVolume(volume);
  const auto shortMap = std::vector<std::uint8_t>(511, 0);
  EXPECT_ONE_LINE_ERROR(r.SetSlots(&shortMap, { c }));
  auto high = slots;
  high[100] = 2;
  EXPECT_ONE_LINE_ERROR(r.SetSlots(&high, { c, c })); // slot 2 has no classification
  EXPECT_ONE_LINE_ERROR(r.SetSlots(&slots, {}));
  EXPECT_ONE_LINE_ERROR(r.SetSlots(&slots, { Classification{} }));
  try
  {
    r.SetSlots(&high, { c });
    FAIL() << "no error";
  }
  catch (const Error & e)
  {
    EXPECT_NE(std::string(e.what()).find("slot 2"), std::string::npos) << e.what();
  }
  // A valid map stays usable; a volume of another size afterwards is caught at render time.
  r.SetSlots(&slots, { c });
  const auto nine = Blob(9);
  r.SetVolume(nine);
  const Camera cam = Camera::LookingAt(VolumeGeometry::FromImage(nine.GetPointer()), { 0, 0, 1 }, true);
  EXPECT_ONE_LINE_ERROR(r.Render(cam, Unshaded(8)));
  // One voxel: the slot map of a 1 x 1 x 1 volume.
  const auto one = MakeVolume(1, 1, 1, 1.0, [](int, int, int) { return 0.7f; });
  r.SetVolume(one);
  const auto oneSlot = std::vector<std::uint8_t>{ 1 };
  r.SetSlots(&oneSlot, { MakeClassification(0, 1, 8, [](double) { return 0.0f; }), c });
  const auto image =
    r.Render(Camera::LookingAt(VolumeGeometry::FromImage(one.GetPointer()), { 0, 0, 1 }, true), Unshaded(4));
  EXPECT_GT(image[4 * 5 + 3], 0.0f); // slot 1's classification, not slot 0's transparent one
}

TEST(SlotClassifications, SplitsAnAugmentedTransferFunction)
{
  // Three slots of 4 bins of width 0.25 over [0, 1]: opacity nodes at the bin centres, as the design writes them.
  const double                                low = 0.0, width = 0.25, span = 1.0;
  const int                                   slotCount = 3, bins = 4;
  std::vector<TransferFunction::OpacityPoint> points;
  std::vector<TransferFunction::ColorPoint>   colours;
  for (int s = 0; s < slotCount; ++s)
  {
    for (int b = 0; b < bins; ++b)
      points.push_back({ low + s * span + (b + 0.5) * width, 0.1 + 0.2 * s + 0.05 * b, 0.5, 0.0 });
    colours.push_back({ low + s * span, 0.2 * s, 0.5, 1.0 - 0.3 * s, 0.5, 0.0 });
    colours.push_back({ low + (s + 1) * span - 1e-9 * span, 0.2 * s + 0.1, 0.5, 1.0 - 0.3 * s, 0.5, 0.0 });
  }
  TransferFunction augmented;
  augmented.SetScalarOpacityPoints(points);
  augmented.SetColorPoints(colours);
  const auto split = SlotClassifications(augmented, slotCount, low, span, 0.0, 1.0);
  ASSERT_EQ(split.size(), std::size_t(slotCount));
  for (int s = 0; s < slotCount; ++s)
  {
    const Classification & c = split[s];
    EXPECT_EQ(c.scalarMin, 0.0);
    EXPECT_EQ(c.scalarMax, 1.0);
    // Between the slot's first and last bin centres: the augmented function at v + s span (linear between nodes).
    for (int b = 0; b + 1 < bins; ++b)
      for (double f : { 0.0, 0.3, 0.7 })
      {
        const double v = (b + 0.5 + f) * width;
        const double expected = 0.1 + 0.2 * s + 0.05 * (b + f);
        EXPECT_NEAR(c.opacity[c.ScalarIndex(v)], expected, 1e-4) << s << " " << v; // table spacing: 1/4095
      }
    // Beyond the end nodes: the slot's own end values, not a blend with the neighbouring slots.
    EXPECT_NEAR(c.opacity.front(), 0.1 + 0.2 * s, 1e-6);
    EXPECT_NEAR(c.opacity.back(), 0.1 + 0.2 * s + 0.05 * (bins - 1), 1e-6);
    EXPECT_NEAR(c.rgb[0], 0.2 * s, 1e-6);
    EXPECT_NEAR(c.rgb[3 * (c.Size() - 1)], 0.2 * s + 0.1, 1e-6); // the top entry keeps slot s's colour
    EXPECT_NEAR(c.rgb[3 * (c.Size() - 1) + 2], 1.0 - 0.3 * s, 1e-6);
  }
  // The augmented function itself blends slots 0 and 1 at v = 1 (the border artefact the split avoids).
  const Classification whole = augmented.BuildClassification(0.0, 3.0, 3001);
  EXPECT_GT(whole.opacity[whole.ScalarIndex(1.0)], split[0].opacity.back() + 0.01);

  // A slot without its own nodes reads the augmented function there.
  TransferFunction sparse;
  sparse.SetScalarOpacityPoints({ { 0.5, 0.2, 0.5, 0.0 }, { 2.5, 0.6, 0.5, 0.0 } });
  sparse.SetColorPoints({ { 0.0, 1.0, 1.0, 1.0 } });
  const auto middle = SlotClassifications(sparse, 3, 0.0, 1.0, 0.0, 1.0);
  EXPECT_NEAR(middle[1].opacity[middle[1].ScalarIndex(0.5)], 0.4, 1e-3); // augmented(1.5)
  EXPECT_NEAR(middle[0].opacity.back(), 0.2, 1e-6);                      // slot 0 owns one node: flat
}

TEST(SlotClassifications, BadArgumentsAreErrors)
{
  const TransferFunction tf = TransferFunction::Ramp(0.0, 2.0);
  EXPECT_ONE_LINE_ERROR(SlotClassifications(tf, 0, 0.0, 1.0, 0.0, 1.0));
  EXPECT_ONE_LINE_ERROR(SlotClassifications(tf, 2, 0.0, 0.0, 0.0, 1.0));
  EXPECT_ONE_LINE_ERROR(SlotClassifications(tf, 2, 0.0, -1.0, 0.0, 1.0));
  EXPECT_ONE_LINE_ERROR(SlotClassifications(tf, 2, 0.0, 1.0, 1.0, 1.0));
  EXPECT_ONE_LINE_ERROR(SlotClassifications(tf, 2, 0.0, 1.0, 0.0, 1.5)); // beyond slot 0
  EXPECT_ONE_LINE_ERROR(SlotClassifications(tf, 2, 0.5, 1.0, 0.0, 1.0)); // below low
  EXPECT_ONE_LINE_ERROR(SlotClassifications(tf, 2, 0.0, std::nan(""), 0.0, 1.0));
  EXPECT_NO_THROW(SlotClassifications(tf, 1, 0.0, 1.0, 0.0, 1.0));
}
