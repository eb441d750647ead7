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

int
main(int argc, char ** argv)
{
  obscura::Module module("ObscuraRender", kModuleDescription);
  obscura::Scene  scene;
  scene.name = "ObscuraRender";
  std::string         preset, tfFile, projection, blend;
  std::vector<int>    size;
  std::vector<double> direction, background;
  module.Bind("inputVolume", scene.volume);
  module.Bind("outputImage", scene.outputs.image);
  module.Bind("seriesUID", scene.series);
  module.Bind("transferFunction", tfFile);
  module.Bind("preset", preset);
  module.Bind("size", size);
  module.Bind("viewpoints", scene.viewpoints);
  module.Bind("viewpoint", scene.viewpoint);
  module.Bind("direction", direction)->expected(3);
  module.Bind("projection", projection);
  module.Bind("sampleDistance", scene.sampleDistance)->check(CLI::NonNegativeNumber);
  module.Bind("blend", blend);
  module.Bind("depthCue", scene.depthCue)->check(CLI::Range(0.0, 1.0));
  module.Bind("background", background);
  module.Bind("ambient", scene.ambientVolume);
  std::string ambientMode, focusContext, framing, turntableStart, importanceColor;
  module.Bind("ambientMode", ambientMode);
  module.Bind("ambientLow", scene.ambientLow);
  module.Bind("ambientHigh", scene.ambientHigh);
  module.Bind("ambientWeight", scene.ambientWeight)->check(CLI::Range(0.0, 1.0));
  module.Bind("opacityModulation", scene.opacityModulationVolume);
  module.Bind("mask", scene.mask);
  module.Bind("segments", scene.segments);
  module.Bind("contextOpacity", scene.contextOpacity);
  module.Bind("focusContext", focusContext);
  std::string focusColors;
  module.Bind("focusColors", focusColors);
  module.Bind("focusRanges", scene.focusRanges);
  module.Bind("slotMap", scene.slotMap);
  module.Bind("framing", framing);
  module.Bind("zoom", scene.zoom)->check(CLI::PositiveNumber);
  module.Bind("turntable", scene.turntable);
  module.Bind("turntableStart", turntableStart);
  std::string backgroundRange;
  module.Bind("backgroundRange", backgroundRange);
  module.Bind("coverageMap", scene.outputs.coverageMap);
  obscura::Scene::Importance & im = scene.importance;
  module.Bind("importance", im.volume);
  module.Bind("importanceColor", importanceColor);
  module.Bind("importanceLambda", im.lambda);
  module.Bind("importanceOpacity", im.opacity);
  module.Bind("tl", im.tl);
  module.Bind("th", im.th);
  module.Bind("kl", im.kl)->check(CLI::NonNegativeNumber);
  module.Bind("kh", im.kh)->check(CLI::NonNegativeNumber);
  module.Bind("stipple", im.stipple);
  module.Bind("stippleThreshold", im.stippleThreshold);
  module.Bind("stippleDensity", im.stippleDensity)->check(CLI::NonNegativeNumber);
  module.Bind("stippleSeed", im.stippleSeed);
  module.Bind("saliency", scene.saliencyVolume);
  module.Bind("saliencyThreshold", scene.saliencyThreshold);
  module.Bind("saliencyGain", scene.saliencyGain)->check(CLI::NonNegativeNumber);

  obscura::ComputeDevice device{};
  module.Bind("device", device);

  return module.Run(argc, argv, [&](obscura::Module & m) {
    m.Device(device); // a one-line notice when auto falls back; cuda without a GPU fails here, before any work
    scene.device = device;
    scene.transferFunction = tfFile.empty() ? preset : tfFile;
    scene.width = size[0];
    scene.height = size[1];
    if (!direction.empty())
      scene.direction = glm::dvec3(direction[0], direction[1], direction[2]);
    // Each choice parsed once, where the command line enters (the description's elements have checked the names).
    scene.projection = obscura::ParseEnum<obscura::Scene::Projection>(projection, "--projection", "projection");
    scene.blend = obscura::ParseEnum<obscura::BlendMode>(blend, "--blend", "blend");
    scene.ambientMode = obscura::ParseEnum<obscura::Scene::AmbientMode>(ambientMode, "--ambientMode", "ambientMode");
    scene.focusContext =
      obscura::ParseEnum<obscura::Scene::FocusContext>(focusContext, "--focusContext", "focusContext");
    scene.framing = obscura::ParseEnum<obscura::Scene::Framing>(framing, "--framing", "framing");
    scene.turntableStart =
      obscura::ParseEnum<obscura::Scene::TurntableStart>(turntableStart, "--turntableStart", "turntableStart");
    im.color = obscura::ParseEnum<obscura::Scene::Importance::Color>(importanceColor, "--importanceColor", "color");
    scene.background = glm::dvec3(background[0], background[1], background[2]);
    scene.maskFocus = !scene.mask.empty();
    scene.focusColors = focusColors == "segments";
    if (backgroundRange != "auto")
      scene.backgroundRange = obscura::ParseIntensityRange(backgroundRange, "--backgroundRange");
    if (scene.turntable != 0) // beside the image: render.png gives render-turntable.gif
    {
      const std::string & image = scene.outputs.image;
      const bool          png = image.size() > 4 && image.compare(image.size() - 4, 4, ".png") == 0;
      scene.outputs.turntable = image.substr(0, image.size() - (png ? 4 : 0)) + "-turntable.gif";
    }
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
