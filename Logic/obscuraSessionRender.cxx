// SPDX-License-Identifier: BSD-3-Clause
// The session stages that draw: the transfer-function design, the exploded view and the renders.
#include "obscuraSessionRun.h"
#include "obscuraAnimatedImage.h"
#include "obscuraError.h"
#include "obscuraExplodedViewLogic.h"
#include "obscuraTransferFunctionDesignLogic.h"
#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace obscura
{
namespace
{
/// The share of the exposed surface a default stipple render draws white: 0.4 leaves it a stippled grey, not a white
/// silhouette (Session::spatialImportance.stippleDensity 0).
constexpr double kStippleSurfaceCoverage = 0.4;

SessionReport::Table
ReadTableForReport(const std::string & title, const std::string & path)
{
  SessionReport::Table table{ title, path, {}, {} };
  std::ifstream        csv(path);
  std::string          line;
  auto                 cells = [](const std::string & l) {
    std::vector<std::string> c;
    std::istringstream       in(l);
    for (std::string x; std::getline(in, x, ',');)
    {
      // Numbers as a reader wants them on the page (the CSV keeps every digit).
      char *       end = nullptr;
      const double v = std::strtod(x.c_str(), &end);
      c.push_back(!x.empty() && *end == '\0' && x.find('.') != std::string::npos ? Brief(v) : x);
    }
    return c;
  };
  if (std::getline(csv, line))
    table.header = cells(line);
  while (std::getline(csv, line))
    table.rows.push_back(cells(line));
  return table;
}
} // namespace

void
SessionRun::DesignTransferFunction()
{
  const Session &           s = m_Session;
  TransferFunctionDesignJob job;
  job.volume = s.volume;
  job.series = s.series;
  job.target = s.design.target;
  job.viewpoints = s.design.viewpoints;
  job.threshold = s.design.threshold;
  job.maxIterations = s.design.maxIterations;
  job.raySpacing = s.design.raySpacing;
  // Only the opacity is designed: shading, lighting and gradient opacity are the session preset's; the colours are
  // the focus segments' over a grey context with a mask (fig. 8.7), the preset's without one.
  job.appearance = s.transferFunction;
  job.segments = s.design.segments;
  job.focusShare = s.design.focusShare;
  if (job.segments.empty() && !s.segments.empty())
  {
    // Each focus segment important, the rest context (thesis sec. 8.4.1.2); the focus share sets their ratio.
    job.segments = ParseSegmentImportance(s.segments, "segments");
    job.segments.push_back({ "*", 0.2 });
  }
  if (!job.segments.empty())
  {
    job.mask = s.mask;
    job.augmentedVolume = Output("designed-volume.nrrd");
    job.slotMap = m_DesignedSlots = Output("designed-slots.nrrd");
    m_DesignCaption = s.design.focusShare ? ", focus segments given " + Brief(*s.design.focusShare) +
                                              " of the target visibility, in colour over a grey context"
                                          : ", focus segments weighted 1, the rest 0.2";
  }
  else
    job.color = s.transferFunction;
  job.output = m_DesignedTF = Output("designed-transfer-function.vp.json");
  job.report = m_Dir + "/transfer-function";
  m_Cleanup.folders.push_back(job.report);
  for (const char * f : { "objective.csv", "distributions.csv", "segments.csv", "opacities.csv" })
    Output(std::string("transfer-function/") + f);
  job.device = Device();
  const TransferFunctionDesignOutcome outcome = RunTransferFunctionDesign(job);
  m_Run.Device(Device().label);
  for (const auto & [k, v] : outcome.results)
    m_Run.Result("design_" + k, v);
  SessionReport::Design & d = m_Report.design;
  for (const auto & it : outcome.history)
  {
    d.iteration.push_back(it.iteration);
    d.objective.push_back(it.objective);
    d.divergence.push_back(it.divergence);
  }
  d.target = outcome.target;
  d.initial = outcome.initial;
  d.final = outcome.final;
}

void
SessionRun::ExplodedView()
{
  const Session & s = m_Session;
  ExplodedViewJob job;
  job.volume = s.volume;
  job.series = s.series;
  if (!s.mask.empty() && !s.segments.empty())
  {
    job.mask = s.mask;
    job.labels = s.segments;
  }
  job.strategy = s.exploded.strategy;
  job.slabs = s.exploded.slabs;
  job.viewpoints = s.exploded.viewpoints;
  job.transferFunction = s.transferFunction;
  job.width = s.width;
  job.height = s.height;
  job.background = s.background;
  job.slabTable = Output("slabs.csv");
  job.planes = Output("slab-planes.vtp");
  job.viewpointTable = Output("entropy-rates.csv");
  job.device = Device();
  const bool render = std::any_of(
    s.renders.begin(), s.renders.end(), [](const Session::Render & r) { return r.effect == RenderEffect::Exploded; });
  if (render)
    job.render = Output("render-exploded.png");
  if (render && !job.mask.empty())
    job.coverageMap = Output("coverage-exploded.png");
  std::map<std::string, std::string> measured;
  const auto                         rendered = std::find_if(
    s.renders.begin(), s.renders.end(), [](const Session::Render & r) { return r.effect == RenderEffect::Exploded; });
  const NamedResults exploded = RunExplodedView(job);
  m_Run.Device(Device().label); // the most structured view's block counting (the session's N^L is dense)
  for (const auto & [k, v] : exploded)
  {
    m_Run.Result("exploded_" + k, v);
    measured[k] = v;
    // The render's picture measures under its own name, as every other render's.
    if (rendered != s.renders.end() && kPictureMeasures.count(k))
      m_Run.Result(k + "_" + ResultId(rendered->name), v);
  }
  m_Report.tables.push_back(ReadTableForReport("Slabs of the exploded view (" + SlabStrategyName(s.exploded.strategy) +
                                                 ", most structured view by entropy rate)",
                                               job.slabTable));
  if (render)
    m_ExplodedFigure =
      SessionReport::Figure{ "exploded",
                             job.render,
                             "render",
                             std::to_string(s.exploded.slabs) + " slabs " + SlabStrategyName(s.exploded.strategy) +
                               " along the most structured view" + (job.mask.empty() ? "" : " of " + s.segments) +
                               ", seen from the side",
                             0,
                             0,
                             "",
                             job.coverageMap,
                             "" };
  if (!job.coverageMap.empty())
  {
    m_ExplodedFigure.measures = MeasuresInWords(measured, true) + "; context in front of the focus at opacity x " +
                                (measured.count("contextOpacity") ? Brief(std::stod(measured["contextOpacity"])) : "-");
  }
}

Scene
SessionRun::RenderScene(const Session::Render & r, bool focused, std::string & caption)
{
  const Session & s = m_Session;
  Scene           scene;
  scene.name = r.name;
  scene.device = s.device;
  scene.volume = s.volume;
  scene.series = s.series;
  scene.transferFunction = s.transferFunction;
  // Renders of the focus look from the focus' best view; the others from the whole volume's.
  scene.direction = focused && m_FocusViewDirection ? *m_FocusViewDirection : m_ViewDirection;
  if (focused)
    scene.outputs.coverageMap = Output("coverage-" + r.name + ".png");
  scene.projection = Scene::Projection::Perspective;
  scene.width = s.width;
  scene.height = s.height;
  scene.background = s.background;
  scene.shading = true;
  scene.outputs.image = Output("render-" + r.name + ".png");
  caption =
    "shaded, transfer function " +
    (m_ChosenTransferFunction.empty() ? s.transferFunction : m_ChosenTransferFunction + " (chosen from the data)");
  ApplyEffect(r.effect, scene, caption);
  scene.depthCue = r.depthCue;
  if (r.depthCue > 0.0)
    caption += "; depth cued: colour darker with depth, to " + Brief(1.0 - r.depthCue) + " at the far side";
  return scene;
}

void
SessionRun::ApplyEffect(RenderEffect e, Scene & scene, std::string & caption) const
{
  using E = RenderEffect;
  const Session & s = m_Session;
  if (e == E::MaskFocus)
  {
    scene.mask = s.mask;
    scene.segments = s.segments;
    scene.maskFocus = true;
    scene.contextOpacity = s.contextOpacity;
    scene.focusContext = s.focusContext;
    caption = "focus on " + (s.segments.empty() ? std::string("the mask") : s.segments) + " in colour, context " +
              (s.focusContext == Scene::FocusContext::Cutaway
                 ? "cut away to opacity " + Brief(s.contextOpacity) + " where it hides them"
                 : "opacity x " + Brief(s.contextOpacity));
  }
  else if (e == E::VomiAO || e == E::VolumetricAO)
  {
    scene.ambientVolume = m_Written.at(*EffectInput(e));
    scene.ambientMode = Scene::AmbientMode::Additive;
    caption = "ambient occlusion added to Blinn-Phong (eq. 3.7, weight 0.5)";
  }
  else if (e == E::Obscurance)
  {
    scene.ambientVolume = m_Written.at(SessionOutput::Obscurance);
    scene.ambientMode = Scene::AmbientMode::Obscurance;
    scene.ambientHighFromSurface = s.obscurance.high == 0.0;
    scene.ambientHigh = scene.ambientHighFromSurface ? 1.0 : s.obscurance.high;
    caption = "Blinn-Phong times obscurance (eq. 5.5), remapped to 1 above high = " +
              (scene.ambientHighFromSurface ? std::string("the exposed surface's lower quartile (obscurance.high 0)")
                                            : Brief(s.obscurance.high));
  }
  else if (e == E::Saliency || e == E::AOGradient)
  {
    scene.saliencyVolume = m_Written.at(*EffectInput(e));
    scene.saliencyThreshold = 0.1;
    scene.saliencyGain = 2.0;
    caption = "opacity by saliency: below 0.1 transparent, the most salient doubled";
  }
  else if (e == E::DesignedTF)
  {
    // The plain volume with the design's slot map: each sample classified by its nearest voxel's slot, so the
    // segment borders do not mix slots as the augmented volume's trilinear samples would.
    scene.transferFunction = m_DesignedTF;
    scene.slotMap = m_DesignedSlots;
    scene.focusContext = s.focusContext;
    scene.contextOpacity = s.contextOpacity;
    scene.shading.reset(); // the designed property's own shade flag (kept from the preset it started from)
    caption = "transfer function designed by informational divergence (ch. 8)" + m_DesignCaption;
  }
  else if (EffectInput(e) == SessionOutput::SpatialImportance)
    ApplyImportance(e, scene, caption);
}

void
SessionRun::ApplyImportance(RenderEffect e, Scene & scene, std::string & caption) const
{
  using E = RenderEffect;
  const Session & s = m_Session;
  scene.importance.volume = m_Written.at(SessionOutput::SpatialImportance);
  if (e == E::ImportanceColor)
  {
    scene.importance.color = Scene::Importance::Color::Absolute;
    scene.importance.lambda = s.spatialImportance.lambda;
    caption = "I + λ|ΔD| (eq. 7.4), λ = " + Brief(s.spatialImportance.lambda);
  }
  if (e == E::ImportanceOpacity || e == E::StippleOpacity)
  {
    scene.importance.opacity = true;
    scene.importance.kl = 2.0;
    caption = "opacity by |ΔD| (eq. 7.5: t_l = t_h = 1, k_l = 2)";
  }
  if (e == E::Stipple || e == E::StippleOpacity)
  {
    const double density = s.spatialImportance.stippleDensity;
    scene.importance.stipple = true;
    scene.importance.stippleDensity = density > 0.0 ? density : 1.0;
    scene.importance.stippleCoverage = density > 0.0 ? 0.0 : kStippleSurfaceCoverage;
    scene.shading = false;
    caption = std::string(e == E::Stipple ? "" : caption + "; ") + "stippling by |ΔD| (eq. 7.6: t = 1, f = " +
              (density > 0.0 ? Brief(density) : std::string("chosen for 40% of the exposed surface white")) + ")";
  }
}

void
SessionRun::RenderTurntable(const Session::Render & r, const Scene & scene)
{
  // The turntable at half the render's size (a quarter of its time a frame), with its own small still.
  Scene turn = scene;
  turn.width = std::max(1, m_Session.width / 2);
  turn.height = std::max(1, m_Session.height / 2);
  turn.outputs = {};
  turn.outputs.image = Output("turntable-" + r.name + ".png");
  turn.turntable = r.turntable;
  turn.turntableStart = Scene::TurntableStart::View; // the session's own view, already chosen
  turn.outputs.turntable = Output("turntable-" + r.name + ".gif");
  turn.outputs.turntableFrames = true;
  std::vector<std::string> frames;
  for (int k = 0; k < r.turntable; ++k)
    frames.push_back(Output(AnimationFramePath("turntable-" + r.name + ".gif", k)));
  const SceneReport tr = RunScene(turn, {}, &m_Cache);
  for (const auto & [k, v] : tr.results)
    if (k == "turntableSeconds")
      m_Run.Result("turntableSeconds_" + ResultId(r.name), v);
  m_Report.turntables.push_back({ r.name, turn.outputs.turntable, frames });
}

void
SessionRun::Render(const Session::Render & r)
{
  if (r.effect == RenderEffect::Exploded)
  {
    m_Report.figures.push_back(m_ExplodedFigure); // drawn by the exploded-view stage
    return;
  }
  const bool focused =
    r.effect == RenderEffect::MaskFocus || (r.effect == RenderEffect::DesignedTF && !m_DesignedSlots.empty());
  std::string       caption;
  const Scene       scene = RenderScene(r, focused, caption);
  const SceneReport sr = RunScene(scene, {}, &m_Cache);
  // The values chosen from the data, in the caption beside the rule that chose them.
  for (const auto & [k, v] : sr.results)
    if (k == "ambientHigh")
      caption += " = " + Brief(std::stod(v));
    else if (k == "stippleDensity")
      caption += ": f = " + Brief(std::stod(v));
  if (r.turntable > 0)
    RenderTurntable(r, scene);
  SessionReport::Figure figure{
    r.name, scene.outputs.image, "render", caption, 0, 0, "", scene.outputs.coverageMap, ""
  };
  const std::string                  id = ResultId(r.name);
  std::map<std::string, std::string> measured;
  for (const auto & [k, v] : sr.results)
    if (kPictureMeasures.count(k) || k == "renderSamples" || k == "focusCoverage" || k == "focusImageShare" ||
        k == "contextCoverage" || k == "ambientHigh" || k == "stippleDensity")
    {
      m_Run.Result(k + "_" + id, v);
      measured[k] = v;
    }
  if (focused || measured.count("fogLevel"))
    figure.measures = MeasuresInWords(measured, focused);
  m_Report.figures.push_back(figure);
}
} // namespace obscura
