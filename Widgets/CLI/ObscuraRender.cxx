// SPDX-License-Identifier: BSD-3-Clause
/** \file
 * \brief ObscuraRender: direct volume rendering of a volume or DICOM study into a PNG (thesis sec. 2.3).
 *
 * A thin front end: the command line becomes an obscura::Scene with one image output, and RunScene plans and
 * computes only what that image needs. */
#include "ObscuraRenderDescription.h"
#include "obscuraModule.h"
#include "obscuraOptionNames.h"
#include "obscuraScene.h"

namespace
{
/** The command line's texts and vectors, parsed into the scene once the module has checked them. */
struct CommandLineChoices
{
  std::string preset, tfFile, projection, blend, ambientMode, focusContext, focusColors, framing, turntableStart,
    importanceColor, backgroundRange;
  std::vector<int>       size;
  std::vector<double>    direction, background;
  obscura::ComputeDevice device{};
};

/** The input, transfer function, camera and image parameters. */
void
BindView(obscura::Module & m, obscura::Scene & s, CommandLineChoices & c)
{
  m.Bind("inputVolume", s.volume);
  m.Bind("outputImage", s.outputs.image);
  m.Bind("seriesUID", s.series);
  m.Bind("transferFunction", c.tfFile);
  m.Bind("preset", c.preset);
  m.Bind("size", c.size);
  m.Bind("viewpoints", s.viewpoints);
  m.Bind("viewpoint", s.viewpoint);
  m.Bind("direction", c.direction)->expected(3);
  m.Bind("projection", c.projection);
  m.Bind("sampleDistance", s.sampleDistance)->check(CLI::NonNegativeNumber);
  m.Bind("blend", c.blend);
  m.Bind("depthCue", s.depthCue)->check(CLI::Range(0.0, 1.0));
  m.Bind("background", c.background);
}

/** The ambient, opacity, mask focus, framing and measures, spatial importance and saliency parameters, and the
 * device. */
void
BindIllustration(obscura::Module & m, obscura::Scene & s, CommandLineChoices & c)
{
  m.Bind("ambient", s.ambientVolume);
  m.Bind("ambientMode", c.ambientMode);
  m.Bind("ambientLow", s.ambientLow);
  m.Bind("ambientHigh", s.ambientHigh);
  m.Bind("ambientWeight", s.ambientWeight)->check(CLI::Range(0.0, 1.0));
  m.Bind("opacityModulation", s.opacityModulationVolume);
  m.Bind("mask", s.mask);
  m.Bind("segments", s.segments);
  m.Bind("contextOpacity", s.contextOpacity);
  m.Bind("focusContext", c.focusContext);
  m.Bind("focusColors", c.focusColors);
  m.Bind("focusRanges", s.focusRanges);
  m.Bind("slotMap", s.slotMap);
  m.Bind("framing", c.framing);
  m.Bind("zoom", s.zoom)->check(CLI::PositiveNumber);
  m.Bind("turntable", s.turntable);
  m.Bind("turntableStart", c.turntableStart);
  m.Bind("backgroundRange", c.backgroundRange);
  m.Bind("coverageMap", s.outputs.coverageMap);
  m.Bind("importance", s.importance.volume);
  m.Bind("importanceColor", c.importanceColor);
  m.Bind("importanceLambda", s.importance.lambda);
  m.Bind("importanceOpacity", s.importance.opacity);
  m.Bind("tl", s.importance.tl);
  m.Bind("th", s.importance.th);
  m.Bind("kl", s.importance.kl)->check(CLI::NonNegativeNumber);
  m.Bind("kh", s.importance.kh)->check(CLI::NonNegativeNumber);
  m.Bind("stipple", s.importance.stipple);
  m.Bind("stippleThreshold", s.importance.stippleThreshold);
  m.Bind("stippleDensity", s.importance.stippleDensity)->check(CLI::NonNegativeNumber);
  m.Bind("stippleSeed", s.importance.stippleSeed);
  m.Bind("saliency", s.saliencyVolume);
  m.Bind("saliencyThreshold", s.saliencyThreshold);
  m.Bind("saliencyGain", s.saliencyGain)->check(CLI::NonNegativeNumber);
  m.Bind("device", c.device);
}

/** The scene's choices from the command line: each parsed once, where it enters (the description's elements have
 * checked the names). */
void
ApplyChoices(const CommandLineChoices & c, obscura::Scene & s)
{
  s.device = c.device;
  s.transferFunction = c.tfFile.empty() ? c.preset : c.tfFile;
  s.width = c.size[0];
  s.height = c.size[1];
  if (!c.direction.empty())
    s.direction = glm::dvec3(c.direction[0], c.direction[1], c.direction[2]);
  s.projection = obscura::ParseEnum<obscura::Scene::Projection>(c.projection, "--projection", "projection");
  s.blend = obscura::ParseEnum<obscura::BlendMode>(c.blend, "--blend", "blend");
  s.ambientMode = obscura::ParseEnum<obscura::Scene::AmbientMode>(c.ambientMode, "--ambientMode", "ambientMode");
  s.focusContext = obscura::ParseEnum<obscura::Scene::FocusContext>(c.focusContext, "--focusContext", "focusContext");
  s.framing = obscura::ParseEnum<obscura::Scene::Framing>(c.framing, "--framing", "framing");
  s.turntableStart =
    obscura::ParseEnum<obscura::Scene::TurntableStart>(c.turntableStart, "--turntableStart", "turntableStart");
  s.importance.color =
    obscura::ParseEnum<obscura::Scene::Importance::Color>(c.importanceColor, "--importanceColor", "color");
  s.background = glm::dvec3(c.background[0], c.background[1], c.background[2]);
  s.maskFocus = !s.mask.empty();
  s.focusColors = c.focusColors == "segments";
  if (c.backgroundRange != "auto")
    s.backgroundRange = obscura::ParseIntensityRange(c.backgroundRange, "--backgroundRange");
}

/** The turntable's animation beside the image: render.png gives render-turntable.gif. */
void
NameTurntable(obscura::Scene & s)
{
  if (s.turntable != 0)
  {
    const std::string & image = s.outputs.image;
    const bool          png = image.size() > 4 && image.compare(image.size() - 4, 4, ".png") == 0;
    s.outputs.turntable = image.substr(0, image.size() - (png ? 4 : 0)) + "-turntable.gif";
  }
}
} // namespace

int
main(int argc, char ** argv)
{
  obscura::Module    module("ObscuraRender", kModuleDescription);
  obscura::Scene     scene;
  CommandLineChoices choices;
  scene.name = "ObscuraRender";
  BindView(module, scene, choices);
  BindIllustration(module, scene, choices);
  return module.Run(argc, argv, [&](obscura::Module & m) {
    m.Device(choices.device); // a one-line notice when auto falls back; cuda without a GPU fails here, before any work
    ApplyChoices(choices, scene);
    NameTurntable(scene);
    scene.Validate("command line");
    m.RegisterOutput(scene.outputs.image);
    if (!scene.outputs.turntable.empty())
      m.RegisterOutput(scene.outputs.turntable);
    if (!scene.outputs.coverageMap.empty())
      m.RegisterOutput(scene.outputs.coverageMap);
    const obscura::SceneReport report =
      obscura::RunScene(scene, m.StageProgress(obscura::Module::ProgressFractions::OfTheRun));
    m.Progress().End();
    for (const auto & [name, value] : report.results)
      m.Results().Set(name, value);
  });
}
