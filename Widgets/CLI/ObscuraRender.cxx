/** \file
 * \brief ObscuraRender: direct volume rendering of a volume or DICOM study into a PNG (thesis sec. 2.3).
 *
 * A thin front end: the command line becomes an obscura::Scene with one image output, and RunScene plans and
 * computes only what that image needs. */
#include "ObscuraRenderDescription.h"
#include "obscuraModule.h"
#include "obscuraScene.h"

int main(int argc, char ** argv)
{
  obscura::Module module("ObscuraRender", kModuleDescription);
  obscura::Scene scene;
  scene.name = "ObscuraRender";
  std::string preset = "MR-Brain", tfFile, projection = "parallel", blend = "composite";
  std::vector<int> size{ 512, 512 };
  std::vector<double> direction, background{ 0, 0, 0 };
  CLI::App & app = module.App();
  app.add_option("inputVolume", scene.volume, "Volume file or DICOM study directory")->required();
  app.add_option("outputImage", scene.outputs.image, "Rendered image (PNG)")->required();
  app.add_option("--seriesUID", scene.series, "DICOM series UID");
  app.add_option("--transferFunction", tfFile, "Slicer volume property (.vp.json)");
  app.add_option("--preset", preset, "Built-in transfer function")
    ->check(CLI::IsMember({ "MR-Brain", "CT-Bone", "CT-Angio", "CT-Bone-Gradient", "MRA-Vessels" }));
  app.add_option("--size", size, "width,height")->delimiter(',')->expected(2);
  app.add_option("--viewpoints", scene.viewpoints, "Viewpoint sphere size")
    ->check(CLI::IsMember({ 12, 42, 162, 642, 2562 }));
  app.add_option("--viewpoint", scene.viewpoint, "Viewpoint index")->check(CLI::NonNegativeNumber);
  app.add_option("--direction", direction, "x,y,z towards the camera")->delimiter(',')->expected(3);
  app.add_option("--projection", projection, "parallel|perspective")->check(CLI::IsMember({ "parallel", "perspective" }));
  app.add_option("--sampleDistance", scene.sampleDistance, "mm; 0: half the smallest spacing")->check(CLI::NonNegativeNumber);
  app.add_option("--blend", blend, "composite|mip")->check(CLI::IsMember({ "composite", "mip" }));
  app.add_option("--background", background, "r,g,b")->delimiter(',')->expected(3);
  app.add_option("--ambient", scene.ambientVolume, "Per-voxel ambient volume");
  app.add_option("--ambientMode", scene.ambientMode, "scale|additive|only|obscurance")
    ->check(CLI::IsMember({ "scale", "additive", "only", "obscurance" }));
  app.add_option("--ambientLow", scene.ambientLow, "Ambient values below become 0")->check(CLI::Range(0.0, 1.0));
  app.add_option("--ambientHigh", scene.ambientHigh, "Ambient values above become 1")->check(CLI::Range(0.0, 1.0));
  app.add_option("--ambientWeight", scene.ambientWeight, "Weight of the additive ambient term")->check(CLI::Range(0.0, 1.0));
  app.add_option("--opacityModulation", scene.opacityModulationVolume, "Per-voxel opacity factor volume");
  app.add_option("--mask", scene.mask, "Label map or .seg.nrrd for mask focus+context");
  app.add_option("--segments", scene.segments, "Focus segments (names or values)");
  app.add_option("--contextOpacity", scene.contextOpacity, "Opacity factor outside the focus")->check(CLI::Range(0.0, 1.0));
  obscura::Scene::Importance & im = scene.importance;
  app.add_option("--importance", im.volume, "Spatial importance volume (ΔD)");
  app.add_option("--importanceColor", im.color, "none|raw|absolute")->check(CLI::IsMember({ "none", "raw", "absolute" }));
  app.add_option("--importanceLambda", im.lambda, "λ of eqs. 7.3-7.4");
  app.add_flag("--importanceOpacity", im.opacity, "Opacity modulation by |ΔD| (eq. 7.5)");
  app.add_option("--tl", im.tl, "t_l of eq. 7.5");
  app.add_option("--th", im.th, "t_h of eq. 7.5");
  app.add_option("--kl", im.kl, "k_l of eq. 7.5")->check(CLI::NonNegativeNumber);
  app.add_option("--kh", im.kh, "k_h of eq. 7.5")->check(CLI::NonNegativeNumber);
  app.add_flag("--stipple", im.stipple, "Stippling by |ΔD| (eq. 7.6)");
  app.add_option("--stippleThreshold", im.stippleThreshold, "t of eq. 7.6");
  app.add_option("--stippleDensity", im.stippleDensity, "f of eq. 7.6")->check(CLI::NonNegativeNumber);
  app.add_option("--stippleSeed", im.stippleSeed, "Seed of the stipple random numbers");
  app.add_option("--saliency", scene.saliencyVolume, "Saliency volume in [0,1]");
  app.add_option("--saliencyThreshold", scene.saliencyThreshold, "Saliency below it: transparent")->check(CLI::Range(0.0, 1.0));
  app.add_option("--saliencyGain", scene.saliencyGain, "Opacity factor at saliency 1")->check(CLI::NonNegativeNumber);

  return module.Run(argc, argv, [&](obscura::Module & m) {
    scene.transferFunction = tfFile.empty() ? preset : tfFile;
    scene.width = size[0];
    scene.height = size[1];
    if (!direction.empty())
      scene.direction = glm::dvec3(direction[0], direction[1], direction[2]);
    scene.perspective = projection == "perspective";
    scene.mip = blend == "mip";
    scene.background = glm::dvec3(background[0], background[1], background[2]);
    scene.maskFocus = !scene.mask.empty();
    scene.Validate("command line");
    m.RegisterOutput(scene.outputs.image);
    const obscura::SceneReport report =
      obscura::RunScene(scene, [&](const std::string & stage, double) { m.Progress().Start(stage); });
    m.Progress().End();
    for (const auto & [name, value] : report.results)
      m.Results().Set(name, value);
  });
}
