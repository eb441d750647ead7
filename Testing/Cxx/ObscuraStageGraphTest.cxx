// SPDX-License-Identifier: BSD-3-Clause
// The planners of scenes and sessions, derived from their stage graphs, against two references: the hand-written
// tables they replace (every combination of settings gives the same plan, reasons included), and a brute-force
// reachability over the graph's edges (asking for one artefact runs exactly the stages it is reachable from).
#include "obscuraError.h"
#include "obscuraScene.h"
#include "obscuraSession.h"
#include "obscuraTestData.h"
#include "obscuraTestErrors.h"
#include <gtest/gtest.h>
#include <algorithm>
#include <fstream>
#include <map>
#include <set>

using namespace obscura;

namespace
{
/** The scene planner as a table of conditions, as it was written before the graph (the reference). */
std::vector<PlannedStage>
TablePlanScene(const Scene & s, bool tfUsesGradient)
{
  const bool mip = s.blend == BlendMode::MaximumIntensity;
  const bool render = !s.outputs.image.empty();
  const bool shading = render && !mip && s.shading.value_or(false) && s.ambientMode != Scene::AmbientMode::Only;
  const bool visibility = !s.outputs.visibility.empty() || s.outputs.segmentVisibility;
  const bool mask = (render && s.maskFocus) || s.outputs.segmentVisibility;
  const bool gradientVector = shading || (render && !mip && tfUsesGradient);
  const bool gradientMagnitude = visibility && tfUsesGradient && !gradientVector;
  const bool composite = render && !mip;
  return {
    PlanStage("read volume", true, "every output needs the volume", ""),
    PlanStage("classify",
              render || visibility,
              "sample the transfer function for the volume's range",
              "no render and no visibility"),
    PlanStage("read mask", mask, "mask focus or segment visibility", "no output or effect uses a mask"),
    PlanStage("read slot map",
              render && !s.slotMap.empty(),
              "the designed transfer function's slot per voxel",
              "no slot map given"),
    PlanStage("detect background",
              composite || (render && s.framing == Scene::Framing::Object),
              "framing on the object and the fog measure",
              "no composited render"),
    PlanStage("read ambient volume",
              render && !s.ambientVolume.empty(),
              "ambient term of the render",
              "no ambient effect requested"),
    PlanStage("read opacity modulation",
              render && !s.opacityModulationVolume.empty(),
              "per-voxel opacity factor of the render",
              "no opacity modulation requested"),
    PlanStage("read importance volume",
              render && s.importance.Used(),
              "spatial-importance colour, opacity or stippling",
              "no spatial-importance effect requested"),
    PlanStage("read saliency volume",
              render && !s.saliencyVolume.empty(),
              "saliency opacity modulation",
              "no saliency effect requested"),
    PlanStage("gradient",
              gradientVector,
              "shading or gradient opacity of the render",
              "unshaded render with a 1D transfer function, or no render"),
    PlanStage("gradient magnitude", gradientMagnitude, "gradient opacity of the visibility pass", "not needed"),
    PlanStage("best view",
              render && s.turntable > 0 && s.turntableStart == Scene::TurntableStart::Best,
              "the turntable starts from the best view",
              "no turntable, or it starts from the scene's view"),
    PlanStage(
      "visibility pass", visibility, "visibility volume or segment visibility requested", "no visibility output"),
    PlanStage("render", render, "image output requested", "no image output"),
    PlanStage(
      "viewpoint sphere", !s.outputs.viewpointSphere.empty(), "viewpoint sphere output requested", "no sphere output"),
  };
}

/** The session planner as its table of needs, as it was written before the graph (the reference). */
std::vector<PlannedStage>
TablePlanSession(const Session & s)
{
  auto wants = [&](SessionOutput o) { return std::find(s.outputs.begin(), s.outputs.end(), o) != s.outputs.end(); };
  auto renders = [&](std::initializer_list<RenderEffect> effects) {
    for (const Session::Render & r : s.renders)
      for (RenderEffect e : effects)
        if (r.effect == e)
          return true;
    return false;
  };
  using O = SessionOutput;
  using E = RenderEffect;
  const bool ao = wants(O::VomiAO) || renders({ E::VomiAO });
  const bool measures = wants(O::ViewpointMeasures);
  const bool obscurance = wants(O::Obscurance) || renders({ E::Obscurance }) || wants(O::Saliency) ||
                          renders({ E::Saliency }) || wants(O::ColorBleeding);
  const bool volumetricAO =
    wants(O::VolumetricAO) || renders({ E::VolumetricAO }) || wants(O::AOGradient) || renders({ E::AOGradient });
  const bool importance =
    wants(O::SpatialImportance) || renders({ E::ImportanceColor, E::ImportanceOpacity, E::Stipple, E::StippleOpacity });
  const bool                design = wants(O::DesignedTransferFunction) || renders({ E::DesignedTF });
  const bool                exploded = wants(O::ExplodedView) || renders({ E::Exploded });
  std::vector<PlannedStage> plan{
    PlanStage("read volume", true, "everything needs it", ""),
    PlanStage("visibility channel",
              ao || measures,
              "VOMI ambient occlusion or the best view is asked for",
              "no VOMI output, effect or best view asked for"),
    PlanStage("obscurances", obscurance, "an obscurance output or effect", "no obscurance output or effect"),
    PlanStage("volumetric AO", volumetricAO, "a volumetric AO output or effect", "no volumetric AO output or effect"),
    PlanStage("spatial importance",
              importance,
              "a spatial-importance output or effect",
              "no spatial-importance output or effect"),
    PlanStage("transfer function design",
              design,
              "the designed transfer function is asked for or rendered",
              "no designed transfer function asked for"),
    PlanStage("exploded view", exploded, "an exploded view is asked for or rendered", "no exploded view asked for"),
  };
  for (const Session::Render & r : s.renders)
    plan.push_back(
      PlanStage("render " + r.name,
                true,
                r.effect == E::Exploded ? "requested render (drawn by the exploded-view stage)" : "requested render",
                ""));
  for (const Session::LeftOut & l : s.leftOut)
    plan.push_back(PlanStage(l.name, false, "", l.reason));
  return plan;
}

/** The plans side by side: names, run and reasons, in order. */
void
ExpectSamePlan(const std::vector<PlannedStage> & derived, const std::vector<PlannedStage> & table,
               const std::string & what)
{
  ASSERT_EQ(derived.size(), table.size()) << what;
  for (std::size_t i = 0; i < derived.size(); ++i)
  {
    EXPECT_EQ(derived[i].name, table[i].name) << what;
    EXPECT_EQ(derived[i].run, table[i].run) << what << ": " << derived[i].name;
    EXPECT_EQ(derived[i].reason, table[i].reason) << what << ": " << derived[i].name;
  }
}

/** Bit `b` of `mask`. */
bool
Bit(unsigned mask, int b)
{
  return (mask >> b) & 1u;
}

/** The scene with the settings chosen by the bits of `mask` (16 of them). */
Scene
SceneOf(unsigned mask)
{
  Scene s;
  s.volume = "v.nrrd";
  s.outputs.image = Bit(mask, 0) ? "image.png" : "";
  s.outputs.visibility = Bit(mask, 1) ? "vis.nrrd" : "";
  s.outputs.segmentVisibility = Bit(mask, 2);
  s.outputs.viewpointSphere = Bit(mask, 3) ? "sphere.vtp" : "";
  s.blend = Bit(mask, 4) ? BlendMode::MaximumIntensity : BlendMode::Composite;
  if (Bit(mask, 5))
    s.shading = true;
  s.ambientMode = Bit(mask, 6) ? Scene::AmbientMode::Only : Scene::AmbientMode::Scale;
  s.maskFocus = Bit(mask, 7);
  s.slotMap = Bit(mask, 8) ? "slots.nrrd" : "";
  s.framing = Bit(mask, 9) ? Scene::Framing::Volume : Scene::Framing::Object;
  s.ambientVolume = Bit(mask, 10) ? "ao.nrrd" : "";
  s.opacityModulationVolume = Bit(mask, 11) ? "om.nrrd" : "";
  s.importance.volume = "dd.nrrd";
  s.importance.stipple = Bit(mask, 12);
  s.saliencyVolume = Bit(mask, 13) ? "s.nrrd" : "";
  s.turntable = Bit(mask, 14) ? 12 : 0;
  s.turntableStart = Bit(mask, 15) ? Scene::TurntableStart::View : Scene::TurntableStart::Best;
  return s;
}

/** The stages `target` is reachable from in `graph` (Warshall's closure over stage i -> stage j when j consumes
 * what i produces), computed without the planner. */
template <class A>
std::set<std::string>
StagesReaching(const StageGraph<A> & graph, const A & target)
{
  const auto &                   stages = graph.Stages();
  const std::size_t              n = stages.size();
  std::vector<std::vector<bool>> reaches(n, std::vector<bool>(n, false));
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j)
      for (const A & a : stages[i].produces)
        if (std::find(stages[j].consumes.begin(), stages[j].consumes.end(), a) != stages[j].consumes.end())
          reaches[i][j] = true;
  for (std::size_t k = 0; k < n; ++k)
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = 0; j < n; ++j)
        if (reaches[i][k] && reaches[k][j])
          reaches[i][j] = true;
  std::set<std::string> run;
  for (std::size_t t = 0; t < n; ++t)
    if (std::find(stages[t].produces.begin(), stages[t].produces.end(), target) != stages[t].produces.end())
    {
      run.insert(stages[t].name);
      for (std::size_t i = 0; i < n; ++i)
        if (reaches[i][t])
          run.insert(stages[i].name);
    }
  return run;
}

/** For each artefact a stage of `graph` produces: planning for it alone runs exactly the stages it is reachable
 * from, and its producer. */
template <class A>
void
ExpectEachOutputRunsItsPath(const StageGraph<A> & graph, const std::string & what)
{
  int outputs = 0;
  for (const auto & stage : graph.Stages())
    for (const A & a : stage.produces)
    {
      std::set<std::string> run;
      for (const PlannedStage & p : graph.Plan({ a }))
        if (p.run)
          run.insert(p.name);
      EXPECT_EQ(run, StagesReaching(graph, a)) << what << ": " << ArtefactName(a);
      ++outputs;
    }
  EXPECT_GT(outputs, 0) << what;
}

Session
SessionWith(std::vector<SessionOutput> outputs, std::vector<Session::Render> renders)
{
  Session s;
  s.volume = "v.nrrd";
  s.mask = "m.nrrd";
  s.outputs = std::move(outputs);
  s.renders = std::move(renders);
  return s;
}
} // namespace

TEST(ScenePlanner, TheGraphGivesTheTablesPlanForEveryCombinationOfSettings)
{
  for (unsigned mask = 0; mask < (1u << 16); ++mask)
    for (bool gradientOpacity : { false, true })
    {
      const Scene s = SceneOf(mask);
      ExpectSamePlan(
        PlanScene(s, gradientOpacity), TablePlanScene(s, gradientOpacity), "settings " + std::to_string(mask));
      if (HasFailure())
        return;
    }
}

TEST(ScenePlanner, TheSceneFilesPlanAsTheTableDid)
{
  for (const std::string & file : { obscura_test::kResourcesDir + "/Scenes/focus-context.json",
                                    obscura_test::kSourceDir + "/Testing/Data/test-scene.json" })
  {
    const Scene s = ReadScene(file);
    for (bool gradientOpacity : { false, true })
      ExpectSamePlan(PlanScene(s, gradientOpacity), TablePlanScene(s, gradientOpacity), file);
  }
}

TEST(ScenePlanner, EachSingleOutputRunsExactlyTheStagesOnItsPath)
{
  // Every effect on, so that every edge of the graph is there.
  Scene s = SceneOf(0xffffu & ~(1u << 4) & ~(1u << 6) & ~(1u << 15)); // composite, shaded, turntable from the best view
  s.importance.color = Scene::Importance::Color::Absolute;
  for (bool gradientOpacity : { false, true })
    ExpectEachOutputRunsItsPath(SceneStageGraph(s, gradientOpacity), "scene");
  // The image of that scene reads every input it shows, and casts no visibility.
  std::set<std::string> image;
  for (const PlannedStage & p : SceneStageGraph(s, false).Plan({ SceneArtefact::Image }))
    if (p.run)
      image.insert(p.name);
  for (const char * stage : { "read mask", "read slot map", "read importance volume", "best view", "render" })
    EXPECT_EQ(image.count(stage), 1u) << stage;
  for (const char * stage : { "gradient magnitude", "visibility pass", "viewpoint sphere" })
    EXPECT_EQ(image.count(stage), 0u) << stage;
}

TEST(SessionPlanner, TheGraphGivesTheTablesPlanForEveryOutputSetAndRender)
{
  const std::size_t outputCount = NamesOf<SessionOutput>().size();
  const std::size_t effectCount = NamesOf<RenderEffect>().size();
  for (unsigned mask = 0; mask < (1u << outputCount); ++mask)
    for (std::size_t effect = 0; effect <= effectCount; ++effect)
    {
      std::vector<SessionOutput> outputs;
      for (std::size_t o = 0; o < outputCount; ++o)
        if (Bit(mask, int(o)))
          outputs.push_back(SessionOutput(o));
      std::vector<Session::Render> renders;
      if (effect < effectCount)
        renders = { { "a", RenderEffect(effect) }, { "b", RenderEffect((effect * 7 + 3) % effectCount) } };
      Session s = SessionWith(outputs, renders);
      if (effect % 3 == 0)
        s.leftOut = { { "render c", "needs a mask" } };
      ExpectSamePlan(PlanSession(s), TablePlanSession(s), "outputs " + std::to_string(mask));
      if (HasFailure())
        return;
    }
}

TEST(SessionPlanner, TheSessionFilesPlanAsTheTableDid)
{
  for (const std::string & file : { obscura_test::kResourcesDir + "/Scenes/demo.json",
                                    obscura_test::kSourceDir + "/Testing/Data/test-session.json",
                                    obscura_test::kSourceDir + "/Testing/Data/corpus-session.json" })
  {
    const Session s = ReadSession(file);
    ExpectSamePlan(PlanSession(s), TablePlanSession(s), file);
    // On a study of its own, without a mask: the mask renders left out, with their reason.
    const Session study = StudySession(s, "/study/ct.nrrd", "", "", "");
    ExpectSamePlan(PlanSession(study), TablePlanSession(study), file + " on a study");
  }
}

TEST(SessionPlanner, EachSingleOutputRunsExactlyTheStagesOnItsPath)
{
  std::vector<Session::Render> renders;
  for (std::size_t e = 0; e < NamesOf<RenderEffect>().size(); ++e)
    renders.push_back({ "r" + std::to_string(e), RenderEffect(e) });
  Session s = SessionWith({}, renders);
  s.leftOut = { { "design focus share 0.5", "needs a mask" } };
  ExpectEachOutputRunsItsPath(SessionStageGraph(s), "session");
  // A stipple render needs the spatial importance and nothing else (besides the volume).
  std::set<std::string> run;
  const std::string     stipple = "r" + std::to_string(int(RenderEffect::Stipple));
  for (const PlannedStage & p : SessionStageGraph(s).Plan({ SessionArtefact::RenderNamed(stipple) }))
    if (p.run)
      run.insert(p.name);
  EXPECT_EQ(run, (std::set<std::string>{ "read volume", "spatial importance", "render " + stipple }));
}

TEST(StageGraph, ABadGraphIsAOneLineErrorNamingTheStage)
{
  StageGraph<SceneArtefact> g;
  g.Add({ "read volume", {}, { SceneArtefact::Volume }, "", "", {} });
  obscura_test::ExpectMessage(obscura_test::ErrorOf([&] {
                                g.Add({ "render", { SceneArtefact::Gradient }, { SceneArtefact::Image }, "", "", {} });
                              }),
                              { "stage render: consumes gradient, which no earlier stage produces" });
  EXPECT_ONE_LINE_ERROR(g.Add({ "read volume", {}, { SceneArtefact::Mask }, "", "", {} }));
  EXPECT_ONE_LINE_ERROR(g.Add({ "read again", {}, { SceneArtefact::Volume }, "", "", {} }));
  EXPECT_ONE_LINE_ERROR(g.Bind("no such stage", [] {}));
  // A planned stage without a body is an error when run, not a silent skip.
  StageReport report;
  StageRunner runner(g.Plan({ SceneArtefact::Volume }), report);
  EXPECT_ONE_LINE_ERROR(g.Run(runner));
  int calls = 0;
  g.Bind("read volume", [&] { ++calls; });
  StageReport again;
  StageRunner rerun(g.Plan({ SceneArtefact::Volume }), again);
  g.Run(rerun);
  EXPECT_EQ(calls, 1);
  ASSERT_EQ(again.stages.size(), 1u);
  EXPECT_TRUE(again.stages[0].run);
}

TEST(SessionFile, BadChoicesAreOneLineErrorsNamingTheFileAndTheOption)
{
  const std::string                           path = obscura_test::TempDir() + "/session-choices.json";
  const std::pair<const char *, const char *> choices[] = {
    { R"({"volume": "a.nrrd", "outputs": ["everything"]})",
      "outputs must be vomiAO, viewpointMeasures, obscurance, colorBleeding, saliency, volumetricAO, aoGradient, "
      "spatialImportance, designedTransferFunction or explodedView, not 'everything'" },
    { R"({"volume": "a.nrrd", "renders": [{"name": "x", "effect": "sparkle"}]})",
      "render 'x' effect must be shaded, maskFocus, vomiAO, obscurance, saliency, volumetricAO, aoGradient, "
      "importanceColor, importanceOpacity, stipple, stippleOpacity, designedTF or exploded, not 'sparkle'" },
    { R"({"volume": "a.nrrd", "mask": {"path": "m.nrrd", "focusContext": "ghost"}})",
      "focusContext must be cutaway or uniform, not 'ghost'" },
    { R"({"volume": "a.nrrd", "obscurance": {"rho": "cubic"}})",
      "rho must be sqrt, linear, exponential or all-or-nothing, not 'cubic'" },
    { R"({"volume": "a.nrrd", "volumetricAO": {"method": "ssao"}})",
      "method must be cdf, gaussian, chebyshev or exact, not 'ssao'" },
    { R"({"volume": "a.nrrd", "exploded": {"strategy": "random"}})",
      "strategy must be top-down or bottom-up, not 'random'" },
    { R"({"volume": "a.nrrd", "design": {"target": "occurrence*colour"}})",
      "target 'colour' is not one of uniform, occurrence, depth, intensity, gradient (joined by *)" },
    { R"({"volume": "a.nrrd", "renders": [{"name": "x", "effect": "shaded", "depthCue": 2}]})",
      "render 'x': depthCue must be in [0, 1] (0: off), of a render that is not exploded" },
    { R"({"volume": "a.nrrd", "renders": [{"name": "x", "effect": "exploded", "depthCue": 0.5}]})",
      "render 'x': depthCue must be in [0, 1] (0: off), of a render that is not exploded" }
  };
  for (const auto & [text, message] : choices)
  {
    std::ofstream(path) << text;
    EXPECT_EQ(obscura_test::ErrorOf([&] { ReadSession(path); }), path + ": " + message) << text;
  }
}
