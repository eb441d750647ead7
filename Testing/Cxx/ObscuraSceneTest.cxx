#include "obscuraError.h"
#include "obscuraScene.h"
#include "obscuraTestData.h"
#include "obscuraTestVolumes.h"
#include "obscuraTransferFunction.h"
#include "obscuraVTKConversions.h"
#include "obscuraVolumeIO.h"
#include "itkImageRegionIteratorWithIndex.h"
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
  mip.mip = true; // MIP is never shaded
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
  EXPECT_EQ(s.ambientMode, "obscurance");
  EXPECT_EQ(s.ambientLow, 0.4);
  EXPECT_EQ(s.ambientHigh, 0.6);
  EXPECT_EQ(s.importance.volume, f.dir + "/dd.nrrd");
  EXPECT_EQ(s.importance.color, "absolute");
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
  EXPECT_THROW(bad.Validate("x"), Error);
  bad = s;
  bad.importance.volume.clear(); // effects without their volume
  EXPECT_THROW(bad.Validate("x"), Error);
  bad = s;
  bad.importance.color = "loud";
  EXPECT_THROW(bad.Validate("x"), Error);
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
  EXPECT_EQ(computed, 3); // read volume, classify, render
  std::ifstream in(s.outputs.report);
  const auto    j = nlohmann::json::parse(in);
  EXPECT_EQ(j["stages"].size(), report.stages.size());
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
  EXPECT_THROW(RunScene(s), Error);
  EXPECT_FALSE(fs::exists(s.outputs.image));
  EXPECT_FALSE(fs::exists(s.outputs.visibility));
}

TEST(SceneFile, BadScenesAreOneLineErrorsNamingTheFile)
{
  Fixture           f;
  const std::string path = f.dir + "/bad.json";
  for (const char * text : { "{ not json",
                             R"({"outputs": {}})",
                             R"({"volume": "a.nrrd", "effects": ["sparkle"]})",
                             R"({"volume": "a.nrrd", "camera": {"viewpoints": 100}})",
                             R"({"volume": "a.nrrd", "render": {"size": [0, 10]}})" })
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
  EXPECT_THROW(LabelMapFromVTKImage(ToVTKImage(v), "m"), Error);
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
  EXPECT_THROW(ViewpointSphereToPolyData(sphere, { { "short", std::vector<double>(3) } }), Error);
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
