// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraError.h"
#include "obscuraFraming.h"
#include "obscuraInputs.h"
#include "obscuraScene.h"
#include "obscuraTestData.h"
#include "obscuraTestDevice.h"
#include "obscuraTestErrors.h"
#include "obscuraTestVolumes.h"
#include "obscuraTransferFunction.h"
#include "obscuraVTKConversions.h"
#include "obscuraVolumeIO.h"
#include "itkImageRegionIteratorWithIndex.h"
#include <png.h>
#include <gtest/gtest.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkDataArray.h>
#include <vtkImageData.h>
#include <vtkMatrix3x3.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

using namespace obscura;
namespace fs = std::filesystem;

namespace
{
bool
Runs(const std::vector<PlannedStage> & plan, const std::string & name)
{
  for (const PlannedStage & p : plan)
    if (p.name == name)
      return p.run;
  ADD_FAILURE() << "no stage " << name;
  return false;
}
Scene
RenderOnly()
{
  Scene s;
  s.volume = "v.nrrd";
  s.outputs.image = "out.png";
  s.shading = false;
  return s;
}
/** A 24^3 test volume with a bright ball, written as MetaImage, and a ramp transfer function. */
struct Fixture
{
  // One folder per test: ctest runs the tests of this file in parallel processes.
  std::string dir =
    obscura_test::TempDir() + "/scene-" + ::testing::UnitTest::GetInstance()->current_test_info()->name();
  std::string volume = dir + "/ball.mha";
  std::string tf = dir + "/ramp.vp.json";
  Fixture()
  {
    fs::remove_all(dir);
    fs::create_directories(dir);
    auto v = obscura_test::MakeVolume(24, 24, 24, 1.5, [](int x, int y, int z) {
      return float(100.0 * (std::hypot(x - 11.5, y - 11.5, z - 11.5) < 8.0));
    });
    WriteImage(v.GetPointer(), volume);
    TransferFunction::Ramp(10.0, 100.0, 0.8).WriteVolumePropertyJson(tf);
  }
};
} // namespace

TEST(ScenePlanner, AnUnshadedRenderWithA1DFunctionComputesNoGradientNoVisibilityNoMask)
{
  const auto plan = PlanScene(RenderOnly(), false);
  EXPECT_TRUE(Runs(plan, "read volume"));
  EXPECT_TRUE(Runs(plan, "render"));
  EXPECT_FALSE(Runs(plan, "gradient"));
  EXPECT_FALSE(Runs(plan, "gradient magnitude"));
  EXPECT_FALSE(Runs(plan, "visibility pass"));
  EXPECT_FALSE(Runs(plan, "read mask"));
  EXPECT_FALSE(Runs(plan, "read ambient volume"));
}

TEST(ScenePlanner, EachOutputOrEffectAddsOnlyItsStages)
{
  Scene shaded = RenderOnly();
  shaded.shading = true;
  EXPECT_TRUE(Runs(PlanScene(shaded, false), "gradient"));
  Scene mip = shaded;
  mip.blend = BlendMode::MaximumIntensity; // MIP is never shaded
  EXPECT_FALSE(Runs(PlanScene(mip, false), "gradient"));
  EXPECT_TRUE(Runs(PlanScene(RenderOnly(), true), "gradient")); // gradient opacity needs the gradient

  Scene visibilityOnly;
  visibilityOnly.volume = "v.nrrd";
  visibilityOnly.outputs.visibility = "vis.nrrd";
  const auto plan = PlanScene(visibilityOnly, true);
  EXPECT_TRUE(Runs(plan, "visibility pass"));
  EXPECT_TRUE(Runs(plan, "gradient magnitude")); // only the magnitude: no image is shaded
  EXPECT_FALSE(Runs(plan, "gradient"));
  EXPECT_FALSE(Runs(plan, "render"));

  Scene segment = visibilityOnly;
  segment.mask = "m.nrrd";
  segment.outputs.segmentVisibility = true;
  EXPECT_TRUE(Runs(PlanScene(segment, false), "read mask"));
  Scene ambient = RenderOnly();
  ambient.ambientVolume = "ao.nrrd";
  EXPECT_TRUE(Runs(PlanScene(ambient, false), "read ambient volume"));

  // An importance volume is read only for an effect that uses it.
  Scene importance = RenderOnly();
  importance.importance.volume = "dd.nrrd";
  EXPECT_FALSE(Runs(PlanScene(importance, false), "read importance volume"));
  importance.importance.stipple = true;
  EXPECT_TRUE(Runs(PlanScene(importance, false), "read importance volume"));
  importance.outputs.image.clear();
  EXPECT_FALSE(Runs(PlanScene(importance, false), "read importance volume"));
  Scene saliency = RenderOnly();
  saliency.saliencyVolume = "s.nrrd";
  EXPECT_TRUE(Runs(PlanScene(saliency, false), "read saliency volume"));
  EXPECT_FALSE(Runs(PlanScene(RenderOnly(), false), "read saliency volume"));
}

TEST(SceneFile, IllustrativeEffectsAreRead)
{
  Fixture           f;
  const std::string path = f.dir + "/effects.json";
  std::ofstream(path) << R"({"volume": "a.nrrd", "ambientVolume": "o.nrrd", "ambientMode": "obscurance",
    "ambientLow": 0.4, "ambientHigh": 0.6,
    "importance": {"volume": "dd.nrrd", "color": "absolute", "lambda": -5,
                   "opacity": {"tl": 0.5, "th": 0.9, "kl": 2, "kh": 3}, "stipple": {"threshold": 0.8, "density": 2, "seed": 9}},
    "saliency": {"volume": "s.nrrd", "threshold": 0.3, "gain": 2}})";
  const Scene s = ReadScene(path);
  EXPECT_EQ(s.ambientMode, Scene::AmbientMode::Obscurance);
  EXPECT_EQ(s.ambientLow, 0.4);
  EXPECT_EQ(s.ambientHigh, 0.6);
  EXPECT_EQ(s.importance.volume, f.dir + "/dd.nrrd");
  EXPECT_EQ(s.importance.color, Scene::Importance::Color::Absolute);
  EXPECT_EQ(s.importance.lambda, -5.0);
  EXPECT_TRUE(s.importance.opacity);
  EXPECT_EQ(s.importance.tl, 0.5);
  EXPECT_EQ(s.importance.kh, 3.0);
  EXPECT_TRUE(s.importance.stipple);
  EXPECT_EQ(s.importance.stippleDensity, 2.0);
  EXPECT_EQ(s.importance.stippleSeed, 9u);
  EXPECT_EQ(s.saliencyVolume, f.dir + "/s.nrrd");
  EXPECT_EQ(s.saliencyGain, 2.0);

  Scene bad = s;
  bad.ambientLow = 0.7; // above high
  EXPECT_ONE_LINE_ERROR(bad.Validate("x"));
  bad = s;
  bad.importance.volume.clear(); // effects without their volume
  EXPECT_ONE_LINE_ERROR(bad.Validate("x"));

  // The data-driven settings: ambientHigh "auto" (low 0 only) and a stipple coverage in (0, 1).
  std::ofstream(path) << R"({"volume": "a.nrrd", "ambientVolume": "o.nrrd", "ambientMode": "obscurance",
    "ambientHigh": "auto", "importance": {"volume": "dd.nrrd", "stipple": {"coverage": 0.4}}})";
  const Scene automatic = ReadScene(path);
  EXPECT_TRUE(automatic.ambientHighFromSurface);
  EXPECT_EQ(automatic.importance.stippleCoverage, 0.4);
  bad = automatic;
  bad.ambientLow = 0.1;
  EXPECT_ONE_LINE_ERROR(bad.Validate("x"));
  bad = automatic;
  bad.importance.stippleCoverage = 1.0;
  EXPECT_ONE_LINE_ERROR(bad.Validate("x"));
  std::ofstream(path) << R"({"volume": "a.nrrd", "ambientHigh": "bright"})";
  EXPECT_ONE_LINE_ERROR(ReadScene(path));
}

TEST(SceneRun, ReportListsWhatRanAndWritesOnlyTheRequestedOutputs)
{
  Fixture f;
  Scene   s;
  s.volume = f.volume;
  s.transferFunction = f.tf;
  s.width = s.height = 48;
  s.direction = glm::dvec3(0, 0, 1);
  s.outputs.image = f.dir + "/render.png";
  s.outputs.report = f.dir + "/report.json";
  const SceneReport report = RunScene(s);
  EXPECT_TRUE(fs::exists(s.outputs.image));
  EXPECT_FALSE(fs::exists(f.dir + "/vis.nrrd"));
  int computed = 0;
  for (const auto & st : report.stages)
  {
    computed += st.run;
    if (st.name == "gradient" || st.name == "visibility pass" || st.name == "read mask")
    {
      EXPECT_FALSE(st.run) << st.name;
    }
    if (!st.run)
    {
      EXPECT_EQ(st.seconds, 0.0);
    }
  }
  EXPECT_EQ(computed, 4); // read volume, classify, detect background (framing and fog), render
  std::ifstream in(s.outputs.report);
  const auto    j = nlohmann::json::parse(in);
  EXPECT_EQ(j["stages"].size(), report.stages.size());
}

namespace
{
/** The PNG's pixels (RGB 8 bit), row 0 at the top. */
std::vector<unsigned char>
ReadPng(const std::string & path, int & width, int & height)
{
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&image, path.c_str()))
    return {};
  image.format = PNG_FORMAT_RGB;
  std::vector<unsigned char> rgb(PNG_IMAGE_SIZE(image));
  if (!png_image_finish_read(&image, nullptr, rgb.data(), 0, nullptr))
    return {};
  width = int(image.width);
  height = int(image.height);
  return rgb;
}
/** Columns and rows spanned by pixels that are not the (black) background, as a fraction of the image side. */
std::pair<double, double>
ObjectSpan(const std::string & png)
{
  int                              w = 0, h = 0;
  const std::vector<unsigned char> rgb = ReadPng(png, w, h);
  int                              x0 = w, x1 = -1, y0 = h, y1 = -1;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
    {
      const unsigned char * p = &rgb[3 * (std::size_t(y) * w + x)];
      if (p[0] + p[1] + p[2] > 0)
      {
        x0 = std::min(x0, x);
        x1 = std::max(x1, x);
        y0 = std::min(y0, y);
        y1 = std::max(y1, y);
      }
    }
  return { x1 >= x0 ? double(x1 - x0 + 1) / w : 0.0, y1 >= y0 ? double(y1 - y0 + 1) / h : 0.0 };
}
std::string
Result(const SceneReport & r, const std::string & key)
{
  for (const auto & [k, v] : r.results)
    if (k == key)
      return v;
  return "";
}
/** A small ball (radius 5 voxels) off-centre in a 48^3 box of zeros, and a label map of its core. */
struct SmallObject
{
  std::string dir =
    obscura_test::TempDir() + "/scene-object-" + ::testing::UnitTest::GetInstance()->current_test_info()->name();
  std::string volume = dir + "/small.mha", labels = dir + "/labels.nrrd", tf = dir + "/ramp.vp.json";
  SmallObject()
  {
    fs::remove_all(dir);
    fs::create_directories(dir);
    auto v = obscura_test::MakeVolume(48, 48, 48, 1.0, [](int x, int y, int z) {
      return float(100.0 * (std::hypot(x - 30.0, y - 20.0, z - 24.0) < 5.0));
    });
    WriteImage(v.GetPointer(), volume);
    auto l = LabelMapType::New();
    l->CopyInformation(v);
    l->SetRegions(v->GetLargestPossibleRegion());
    l->Allocate();
    itk::ImageRegionIteratorWithIndex<LabelMapType> it(l, l->GetLargestPossibleRegion());
    for (; !it.IsAtEnd(); ++it)
    {
      const auto i = it.GetIndex();
      it.Set(std::hypot(i[0] - 30.0, i[1] - 20.0, i[2] - 24.0) < 2.5 ? 1 : 0);
    }
    WriteImage(l.GetPointer(), labels);
    TransferFunction::Ramp(10.0, 100.0, 0.8).WriteVolumePropertyJson(tf);
  }
};
} // namespace

TEST(SceneRun, ObjectFramingMakesTheVisibleObjectSpanTheImage)
{
  // A ball of diameter 10 in a 48 mm box: framed on the volume it spans 10 / (2 x bounding radius 41.6) ~ 12% of
  // the image; framed on the object, its box projects (axis view, parallel) onto exactly kFramingFill of the side.
  SmallObject f;
  Scene       s;
  s.volume = f.volume;
  s.transferFunction = f.tf;
  s.width = s.height = 96;
  s.shading = false;
  s.direction = glm::dvec3(0, 0, 1);
  s.outputs.image = f.dir + "/object.png";
  const SceneReport object = RunScene(s);
  EXPECT_EQ(Result(object, "framing"), "object");
  const auto [ox, oy] = ObjectSpan(s.outputs.image);
  // The framed box is the cells of the voxels inside radius 5, grown by the half voxel trilinear samples reach
  // beyond them; the ramp from 10 shows samples up to 0.9 voxel beyond the outer voxels' centres, so the ball
  // spans kFramingFill of the image within a pixel.
  EXPECT_GE(std::min(ox, oy), 0.70);
  EXPECT_LE(std::max(ox, oy), kFramingFill + 1.5 / 96);
  s.framing = Scene::Framing::Volume;
  s.outputs.image = f.dir + "/volume.png";
  const SceneReport volume = RunScene(s);
  EXPECT_EQ(Result(volume, "framing"), "volume");
  const auto [vx, vy] = ObjectSpan(s.outputs.image);
  EXPECT_LT(std::max(vx, vy), 0.2);
  s.zoom = 2.0;
  s.outputs.image = f.dir + "/zoomed.png";
  RunScene(s);
  const auto [zx, zy] = ObjectSpan(s.outputs.image);
  EXPECT_NEAR(zx, 2.0 * vx, 2.5 / 96);
  EXPECT_NEAR(zy, 2.0 * vy, 2.5 / 96);
}

TEST(SceneRun, DepthCueOnlyDarkensAndIsChecked)
{
  // Depth cueing scales each sample's colour by 1 - cue z <= 1 and leaves opacity alone, so every channel of every
  // pixel over the black background can only fall, and the ball's far parts must fall.
  Fixture           f;
  const std::string path = f.dir + "/cued.json";
  std::ofstream(path) << R"({"volume": "ball.mha", "transferFunction": "ramp.vp.json",
    "camera": {"direction": [0, 0.3, 1]}, "render": {"size": [48, 48], "depthCue": 0.6},
    "outputs": {"image": "cued.png"}})";
  Scene cued = ReadScene(path);
  EXPECT_EQ(cued.depthCue, 0.6);
  RunScene(cued);
  Scene plain = cued;
  plain.depthCue = 0.0;
  plain.outputs.image = f.dir + "/plain.png";
  RunScene(plain);
  int                              w = 0, h = 0;
  const std::vector<unsigned char> a = ReadPng(cued.outputs.image, w, h), b = ReadPng(plain.outputs.image, w, h);
  ASSERT_EQ(a.size(), std::size_t(3 * 48 * 48));
  ASSERT_EQ(a.size(), b.size());
  long darker = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
  {
    EXPECT_LE(a[i], b[i]) << "channel " << i;
    darker += a[i] < b[i];
  }
  EXPECT_GT(darker, 48 * 3);

  Scene bad = cued;
  bad.depthCue = 1.5;
  EXPECT_ONE_LINE_ERROR(bad.Validate("x"));
  bad.depthCue = std::nan("");
  EXPECT_ONE_LINE_ERROR(bad.Validate("x"));
  bad.depthCue = 0.5;
  bad.blend = BlendMode::MaximumIntensity;
  EXPECT_ONE_LINE_ERROR(bad.Validate("x"));
}

TEST(SceneRun, FocusMeasuresAndTheCoverageMapAreReported)
{
  SmallObject f;
  Scene       s;
  s.volume = f.volume;
  s.transferFunction = f.tf;
  s.mask = f.labels;
  s.maskFocus = true;
  s.width = s.height = 64;
  s.direction = glm::dvec3(0, 0, 1);
  s.framing =
    Scene::Framing::Volume; // so that pixels lie outside the object (framed on it, its margin fills the image)
  s.outputs.image = f.dir + "/focus.png";
  s.outputs.coverageMap = f.dir + "/coverage.png";
  const SceneReport r = RunScene(s);
  for (const char * k : { "focusCoverage", "focusImageShare", "contextCoverage", "fogLevel", "backgroundRange" })
    EXPECT_FALSE(Result(r, k).empty()) << k;
  const double coverage = std::stod(Result(r, "focusCoverage"));
  EXPECT_GE(coverage, 0.0);
  EXPECT_LE(coverage, 1.0);
  // Outside the object (the ball and its 2 mm margin) every voxel is 0, which the ramp from 10 leaves transparent.
  EXPECT_EQ(std::stod(Result(r, "fogLevel")), 0.0);
  EXPECT_EQ(Result(r, "backgroundRange"), "0:0");
  int w = 0, h = 0;
  EXPECT_EQ(ReadPng(s.outputs.coverageMap, w, h).size(), std::size_t(3 * 64 * 64));
  EXPECT_EQ(w, 64);
  EXPECT_EQ(h, 64);
  // A MIP has no compositing to measure.
  s.blend = BlendMode::MaximumIntensity;
  EXPECT_ONE_LINE_ERROR(RunScene(s));
}

TEST(SceneRun, ASlotMapThatDoesNotFitIsAnErrorAndLeavesNothing)
{
  SmallObject f;
  Scene       s;
  s.volume = f.volume;
  s.transferFunction = f.tf; // a plain ramp over [10, 100]: no room for slot 1 on its axis
  s.slotMap = f.labels;
  s.width = s.height = 16;
  s.outputs.image = f.dir + "/slots.png";
  auto message = [&] {
    try
    {
      RunScene(s);
    }
    catch (const Error & e)
    {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message().find("holds slot 1 but the transfer function"), std::string::npos);
  EXPECT_FALSE(fs::exists(s.outputs.image));
  // A slot map on another grid.
  auto small = obscura_test::MakeVolume(8, 8, 8, 1.0, [](int, int, int) { return 0.f; });
  auto l = LabelMapType::New();
  l->CopyInformation(small);
  l->SetRegions(small->GetLargestPossibleRegion());
  l->Allocate();
  l->FillBuffer(0);
  s.slotMap = f.dir + "/small-slots.nrrd";
  WriteImage(l.GetPointer(), s.slotMap);
  EXPECT_NE(message().find("is not on the volume's voxel grid"), std::string::npos);
  EXPECT_FALSE(fs::exists(s.outputs.image));
}

TEST(SceneRun, FocusContextFramingAndBackgroundSettingsAreChecked)
{
  Scene s = RenderOnly();
  s.zoom = 0.0;
  EXPECT_ONE_LINE_ERROR(s.Validate("t"));
  s = RenderOnly();
  s.focusRanges = "250:563,x";
  EXPECT_ONE_LINE_ERROR(s.Validate("t"));
  s.focusRanges = "250:563,600:700";
  EXPECT_NO_THROW(s.Validate("t"));
  EXPECT_EQ(FocusRanges(s.focusRanges, "t").size(), 2u);
  s = RenderOnly();
  s.outputs.image.clear();
  s.outputs.coverageMap = "c.png";
  EXPECT_ONE_LINE_ERROR(s.Validate("t"));
}

TEST(SceneRun, SegmentVisibilityIsTheShareOfEnergyInsideTheMask)
{
  Fixture f;
  // The mask covers the half of the ball nearer the viewer (z >= 12, viewer on +z) and the half behind it in
  // turn: the two shares must add up to one, and the front half must dominate.
  double shares[2];
  for (int half = 0; half < 2; ++half)
  {
    auto labels = LabelMapType::New();
    auto v = ReadVolume(f.volume);
    labels->CopyInformation(v);
    labels->SetRegions(v->GetLargestPossibleRegion());
    labels->Allocate();
    for (itk::ImageRegionIteratorWithIndex<LabelMapType> it(labels, labels->GetLargestPossibleRegion()); !it.IsAtEnd();
         ++it)
      it.Set(((it.GetIndex()[2] >= 12) == (half == 0)) ? 5 : 0);
    const std::string mask = f.dir + "/half" + std::to_string(half) + ".nrrd";
    WriteImage(labels.GetPointer(), mask);
    Scene s;
    s.volume = f.volume;
    s.transferFunction = f.tf;
    s.mask = mask;
    s.direction = glm::dvec3(0, 0, 1);
    s.outputs.segmentVisibility = true;
    const SceneReport r = RunScene(s);
    for (const auto & [k, value] : r.results)
      if (k == "segmentVisibilityFraction")
        shares[half] = std::stod(value);
  }
  EXPECT_NEAR(shares[0] + shares[1], 1.0, 1e-9);
  EXPECT_GT(shares[0], 0.6);
}

TEST(SceneRun, ATransparentTransferFunctionIsAClearErrorAndLeavesNothing)
{
  Fixture           f;
  const std::string clear = f.dir + "/clear.vp.json";
  TransferFunction::Ramp(500.0, 600.0, 1.0).WriteVolumePropertyJson(clear); // above the data's range
  Scene s;
  s.volume = f.volume;
  s.transferFunction = clear;
  s.outputs.image = f.dir + "/never.png";
  try
  {
    RunScene(s);
    FAIL() << "expected an error";
  }
  catch (const Error & e)
  {
    EXPECT_NE(std::string(e.what()).find(clear), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("zero opacity"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(s.outputs.image));
}

TEST(SceneRun, AMaskThatMissesTheVolumeFailsWithoutPartialOutputs)
{
  Fixture f;
  auto    v = ReadVolume(f.volume);
  auto    labels = LabelMapType::New();
  labels->CopyInformation(v);
  auto origin = v->GetOrigin();
  origin[0] += 1000.0; // a metre away
  labels->SetOrigin(origin);
  labels->SetRegions(v->GetLargestPossibleRegion());
  labels->Allocate();
  labels->FillBuffer(1);
  const std::string mask = f.dir + "/far.nrrd";
  WriteImage(labels.GetPointer(), mask);
  Scene s;
  s.volume = f.volume;
  s.transferFunction = f.tf;
  s.mask = mask;
  s.maskFocus = true;
  s.outputs.image = f.dir + "/focus.png";
  s.outputs.visibility = f.dir + "/vis.nrrd";
  EXPECT_ONE_LINE_ERROR(RunScene(s));
  EXPECT_FALSE(fs::exists(s.outputs.image));
  EXPECT_FALSE(fs::exists(s.outputs.visibility));
}

TEST(MaskInObject, TheShareOfTheSelectedVoxelsInsideTheObjectDecides)
{
  // 10^3 voxels: label 3 on x < 5 (500 voxels), label 4 on the rest; the object is x < k.
  const int n = 10;
  auto      labels = LabelMapType::New();
  labels->SetRegions(LabelMapType::RegionType({ 0, 0, 0 }, { n, n, n }));
  labels->Allocate();
  for (itk::ImageRegionIteratorWithIndex<LabelMapType> it(labels, labels->GetLargestPossibleRegion()); !it.IsAtEnd();
       ++it)
    it.Set(it.GetIndex()[0] < 5 ? 3 : 4);
  auto objectBelow = [&](int k) {
    std::vector<std::uint8_t> object(std::size_t(n) * n * n);
    for (std::size_t i = 0; i < object.size(); ++i)
      object[i] = int(i % n) < k;
    return object;
  };
  // Exactly at the least share (400 of 500) the mask belongs; one slice fewer (300 of 500) it does not.
  EXPECT_DOUBLE_EQ(CheckMaskInObject(labels, { 3 }, objectBelow(4), "m.nrrd", "v.nrrd"), 0.8);
  EXPECT_DOUBLE_EQ(kMinimumMaskShareInObject, 0.8);
  obscura_test::ExpectMessage(
    obscura_test::ErrorOf([&] { CheckMaskInObject(labels, { 3 }, objectBelow(3), "m.nrrd", "v.nrrd"); }),
    { "m.nrrd: only 60.0% of the selected segments' voxels lie inside the object of v.nrrd",
      "does not belong to this study" });
  // The share is over the selected labels together: {3, 4} with the object x < 9 is 900 of 1000.
  EXPECT_DOUBLE_EQ(CheckMaskInObject(labels, { 3, 4 }, objectBelow(9), "m.nrrd", "v.nrrd"), 0.9);
  // No background found: the object is everywhere and any overlapping mask belongs.
  EXPECT_DOUBLE_EQ(CheckMaskInObject(labels, { 4 }, objectBelow(n), "m.nrrd", "v.nrrd"), 1.0);
  // A selection no voxel carries has share 0: refused (LoadMask says first that it does not overlap).
  EXPECT_ONE_LINE_ERROR(CheckMaskInObject(labels, { 7 }, objectBelow(n), "m.nrrd", "v.nrrd"));
  EXPECT_ONE_LINE_ERROR(CheckMaskInObject(labels, { 3 }, std::vector<std::uint8_t>(5, 1), "m.nrrd", "v.nrrd"));
}

TEST(SceneFile, BadScenesAreOneLineErrorsNamingTheFile)
{
  Fixture           f;
  const std::string path = f.dir + "/bad.json";
  for (const char * text : { "{ not json",
                             R"({"outputs": {}})",
                             R"({"volume": "a.nrrd", "effects": ["sparkle"]})",
                             R"({"volume": "a.nrrd", "camera": {"viewpoints": 100}})",
                             R"({"volume": "a.nrrd", "render": {"size": [0, 10]}})",
                             R"({"volume": "a.nrrd", "device": "gpu"})" })
  {
    std::ofstream(path) << text;
    try
    {
      ReadScene(path);
      ADD_FAILURE() << "accepted: " << text;
    }
    catch (const Error & e)
    {
      const std::string m = e.what();
      EXPECT_EQ(m.rfind(path, 0), 0u) << m;
      EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    }
  }
  // A choice with a name none of its values has: the file, the option, every value and the bad name, one line.
  const std::pair<const char *, const char *> choices[] = {
    { R"({"volume": "a.nrrd", "ambientMode": "bright"})",
      "ambientMode must be scale, additive, only or obscurance, not 'bright'" },
    { R"({"volume": "a.nrrd", "camera": {"framing": "sphere"}})", "framing must be object or volume, not 'sphere'" },
    { R"({"volume": "a.nrrd", "camera": {"turntableStart": "first"}})",
      "turntableStart must be best or view, not 'first'" },
    { R"({"volume": "a.nrrd", "camera": {"projection": "fisheye"}})",
      "projection must be parallel or perspective, not 'fisheye'" },
    { R"({"volume": "a.nrrd", "mask": {"path": "m.nrrd", "focusContext": "ghost"}})",
      "focusContext must be cutaway or uniform, not 'ghost'" },
    { R"({"volume": "a.nrrd", "importance": {"volume": "d.nrrd", "color": "loud"}})",
      "importance color must be none, raw or absolute, not 'loud'" },
    { R"({"volume": "a.nrrd", "effects": ["sparkle"]})",
      "effects must be shading, noShading, mip or maskFocus, not 'sparkle'" }
  };
  for (const auto & [text, message] : choices)
  {
    std::ofstream(path) << text;
    EXPECT_EQ(obscura_test::ErrorOf([&] { ReadScene(path); }), path + ": " + message) << text;
  }
}

TEST(VTKConversions, ImageRoundTripKeepsGeometryAndValues)
{
  auto v = obscura_test::MakeVolume(7, 5, 4, 1.0, [](int x, int y, int z) { return float(x + 10 * y + 100 * z); });
  VolumeType::SpacingType sp;
  sp[0] = 0.5;
  sp[1] = 0.7;
  sp[2] = 2.0;
  v->SetSpacing(sp);
  VolumeType::DirectionType d;
  d.Fill(0);
  d[0][1] = 1;
  d[1][0] = -1;
  d[2][2] = 1; // a rotation about z
  v->SetDirection(d);
  VolumeType::PointType o;
  o[0] = -3;
  o[1] = 4;
  o[2] = 50;
  v->SetOrigin(o);
  vtkSmartPointer<vtkImageData> image = ToVTKImage(v);
  EXPECT_EQ(image->GetDimensions()[0], 7);
  EXPECT_EQ(image->GetDirectionMatrix()->GetElement(1, 0), -1.0);
  // Physical point of voxel (2,3,1) agrees between VTK and ITK.
  double p[3];
  image->TransformIndexToPhysicalPoint(2, 3, 1, p);
  VolumeType::PointType q;
  v->TransformIndexToPhysicalPoint({ { 2, 3, 1 } }, q);
  for (int a = 0; a < 3; ++a)
    EXPECT_NEAR(p[a], q[a], 1e-12);
  auto back = FromVTKImage(image);
  EXPECT_EQ(back->GetOrigin(), v->GetOrigin());
  EXPECT_EQ(back->GetSpacing(), v->GetSpacing());
  EXPECT_EQ(back->GetDirection(), v->GetDirection());
  for (std::size_t i = 0; i < 7 * 5 * 4; ++i)
    EXPECT_EQ(back->GetBufferPointer()[i], v->GetBufferPointer()[i]);
}

TEST(VTKConversions, LabelMapsMustHoldLabels)
{
  auto v = obscura_test::MakeVolume(4, 4, 4, 1.0, [](int x, int, int) { return x == 2 ? 2.5f : 1.f; });
  EXPECT_ONE_LINE_ERROR(LabelMapFromVTKImage(ToVTKImage(v), "m"));
  auto ok = obscura_test::MakeVolume(4, 4, 4, 1.0, [](int x, int, int) { return float(x); });
  auto labels = LabelMapFromVTKImage(ToVTKImage(ok), "m");
  EXPECT_EQ(labels->GetBufferPointer()[3], 3);
}

TEST(VTKConversions, ViewpointSphereAsPolyDataCarriesItsMeasures)
{
  const ViewpointSphere sphere(42);
  std::vector<double>   measure(42);
  for (int i = 0; i < 42; ++i)
    measure[i] = 0.5 * i;
  auto poly = ViewpointSphereToPolyData(sphere, { { "ViewpointEntropy", measure } }, 10.0, { 1, 2, 3 });
  EXPECT_EQ(poly->GetNumberOfPoints(), 42);
  EXPECT_EQ(poly->GetNumberOfPolys(), 80);
  vtkDataArray * a = poly->GetPointData()->GetArray("ViewpointEntropy");
  ASSERT_NE(a, nullptr);
  EXPECT_EQ(a->GetTuple1(41), 20.5);
  double p[3];
  poly->GetPoint(5, p);
  EXPECT_NEAR(std::hypot(p[0] - 1, p[1] - 2, p[2] - 3), 10.0, 1e-12);
  EXPECT_ONE_LINE_ERROR(ViewpointSphereToPolyData(sphere, { { "short", std::vector<double>(3) } }));
}

TEST(VTKConversions, CameraKeepsPoseAndProjection)
{
  VolumeGeometry g;
  g.centre = { 10, 20, 30 };
  g.radius = 50;
  const Camera      c = Camera::LookingAt(g, { 1, 0, 0 }, false);
  vtkNew<vtkCamera> vc;
  ToVTKCamera(c, vc);
  EXPECT_NEAR(vc->GetFocalPoint()[1], 20.0, 1e-12);
  EXPECT_NEAR(vc->GetDistance(), 50.0 / std::sin(15.0 * M_PI / 180.0), 1e-9); // the sphere fills the 30 deg view
  EXPECT_FALSE(vc->GetParallelProjection());
  EXPECT_NEAR(vc->GetViewUp()[2], 1.0, 1e-12); // patient superior is up
}

namespace
{
std::string
FileBytes(const std::string & path)
{
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}
} // namespace

TEST(SceneRun, DataDrivenObscuranceHighRendersAsItsExplicitValue)
{
  // The ball's ambient volume: 0.2 + 0.6 x / 23 along x. "auto" must report the lower quartile of it over the
  // exposed surface of the shown ball (recomputed here by brute force) and render exactly as that value given.
  Fixture f;
  auto    ramp = obscura_test::MakeVolume(24, 24, 24, 1.5, [](int x, int, int) { return float(0.2 + 0.6 * x / 23.0); });
  const std::string ambient = f.dir + "/ambient.mha";
  WriteImage(ramp.GetPointer(), ambient);
  Scene s;
  s.volume = f.volume;
  s.transferFunction = f.tf;
  s.width = s.height = 48;
  s.direction = glm::dvec3(0, 0, 1);
  s.shading = true;
  s.ambientVolume = ambient;
  s.ambientMode = Scene::AmbientMode::Obscurance;
  s.ambientHighFromSurface = true;
  s.outputs.image = f.dir + "/auto.png";
  const double       high = std::stod(Result(RunScene(s), "ambientHigh"));
  std::vector<float> surfaceValues;
  auto               inside = [](int x, int y, int z) {
    return x >= 0 && y >= 0 && z >= 0 && x < 24 && y < 24 && z < 24 &&
           std::hypot(x - 11.5, y - 11.5, z - 11.5) < 8.0; // the ramp shows the ball (100), not the air (0)
  };
  for (int z = 0; z < 24; ++z)
    for (int y = 0; y < 24; ++y)
      for (int x = 0; x < 24; ++x)
        if (inside(x, y, z) && !(inside(x - 1, y, z) && inside(x + 1, y, z) && inside(x, y - 1, z) &&
                                 inside(x, y + 1, z) && inside(x, y, z - 1) && inside(x, y, z + 1)))
          surfaceValues.push_back(float(0.2 + 0.6 * x / 23.0));
  std::sort(surfaceValues.begin(), surfaceValues.end());
  EXPECT_FLOAT_EQ(float(high), surfaceValues[(surfaceValues.size() - 1) / 4]);
  Scene given = s;
  given.ambientHighFromSurface = false;
  given.ambientHigh = high;
  given.outputs.image = f.dir + "/given.png";
  RunScene(given);
  EXPECT_EQ(FileBytes(s.outputs.image), FileBytes(given.outputs.image));
}

using obscura_test::ScopedEnvironment;

// The device of each stage is in the report: the shading gradient has a kernel, the render (so far) does not. The
// emulated kernel computes the gradient's bits, so the image is byte-identical to the CPU run's.
TEST(SceneRun, TheReportNamesEachStagesDeviceAndTheKernelPathGivesTheSameImage)
{
  Fixture f;
  Scene   s;
  s.volume = f.volume;
  s.transferFunction = f.tf;
  s.width = s.height = 48;
  s.shading = true;
  s.direction = glm::dvec3(0.3, 0.2, 1);
  s.device = ComputeDevice::Cpu;
  s.outputs.image = f.dir + "/cpu.png";
  const SceneReport cpu = RunScene(s);
  auto              stage = [](const SceneReport & r, const std::string & name) {
    for (const auto & st : r.stages)
      if (st.name == name)
        return st;
    ADD_FAILURE() << "no stage " << name;
    return StageReport::Stage{};
  };
  EXPECT_TRUE(stage(cpu, "gradient").run);
  EXPECT_EQ(stage(cpu, "gradient").device, "CPU");
  EXPECT_EQ(Result(cpu, "computeDevice"), "CPU");

  ScopedEnvironment emulate("OBSCURA_CUDA_EMULATE", "1");
  s.device = ComputeDevice::Cuda;
  s.outputs.image = f.dir + "/kernels.png";
  const SceneReport kernels = RunScene(s);
  EXPECT_EQ(stage(kernels, "gradient").device, "CUDA kernels, emulated on the CPU");
  EXPECT_EQ(Result(kernels, "computeDevice"), "CUDA kernels, emulated on the CPU");
  EXPECT_EQ(FileBytes(s.outputs.image), FileBytes(f.dir + "/cpu.png"));
  // The report file carries each computed stage's device.
  s.outputs.report = f.dir + "/report.json";
  RunScene(s);
  const nlohmann::json j = nlohmann::json::parse(std::ifstream(s.outputs.report));
  for (const auto & st : j.at("stages"))
  {
    if (st.at("name") == "gradient")
    {
      EXPECT_EQ(st.at("device"), "CUDA kernels, emulated on the CPU");
    }
  }
}

// `cuda` without a GPU (and without emulation) is a one-line error before any work, and writes nothing.
TEST(SceneRun, CudaWithoutADeviceIsAOneLineErrorAndLeavesNothing)
{
  std::string reason;
  if (CudaDeviceAvailable(reason))
    GTEST_SKIP() << "this machine has a CUDA device";
  Fixture f;
  Scene   s;
  s.volume = f.volume;
  s.transferFunction = f.tf;
  s.width = s.height = 32;
  s.device = ComputeDevice::Cuda;
  s.outputs.image = f.dir + "/render.png";
  // A build without nvcc (the sanitizer builds) says so instead.
  obscura_test::ExpectMessage(
    obscura_test::ErrorOf([&] { RunScene(s); }),
    { "scene", CudaCompiledIn() ? "--device cuda: no CUDA device" : "--device cuda: built without CUDA" });
  EXPECT_FALSE(fs::exists(s.outputs.image));
}
