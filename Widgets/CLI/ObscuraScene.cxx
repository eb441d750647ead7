// SPDX-License-Identifier: BSD-3-Clause
/** \file
 * \brief ObscuraScene: runs a scene JSON (what `./obscura demo` runs on the built-in scene) and writes its
 * outputs plus report.json / report.html saying what was computed and how long each stage took. */
#include "ObscuraSceneDescription.h"
#include "obscuraError.h"
#include "obscuraHtmlReport.h"
#include "obscuraModule.h"
#include "obscuraScene.h"
#include <filesystem>

int
main(int argc, char ** argv)
{
  obscura::Module module("ObscuraScene", kModuleDescription);
  std::string     sceneFile, outputDirectory, volume;
  module.Bind("sceneFile", sceneFile);
  module.Bind("outputDirectory", outputDirectory);
  module.Bind("volume", volume);

  bool compress = false;
  module.Bind("compress", compress);

  obscura::ComputeDevice device{};
  module.Bind("device", device);

  return module.Run(argc, argv, [&](obscura::Module & m) {
    obscura::SetDefaultWriteCompression(compress ? obscura::WriteCompression::Gzip : obscura::WriteCompression::Raw);
    if (!outputDirectory.empty())
    {
      std::error_code ec;
      std::filesystem::create_directories(outputDirectory, ec);
      if (ec)
        throw obscura::Error(outputDirectory, "cannot create the output directory (" + ec.message() + ")");
    }
    // Relative outputs go to --outputDirectory, else to the working directory (never beside the scene file,
    // which may be read-only or shared).
    const std::string dir = outputDirectory.empty() ? std::filesystem::current_path().string() : outputDirectory;
    obscura::Scene    scene = obscura::ReadScene(sceneFile, dir);
    if (!volume.empty())
      scene.volume = volume;
    if (m.App().count("--device") > 0) // given on the command line: it overrides the scene file's "device"
      scene.device = device;
    m.Device(scene.device);
    scene.Validate(sceneFile);
    for (const std::string * o : { &scene.outputs.image,
                                   &scene.outputs.visibility,
                                   &scene.outputs.viewpointSphere,
                                   &scene.outputs.transferFunction,
                                   &scene.outputs.report })
      if (!o->empty())
        m.RegisterOutput(*o);
    const std::string html = dir + "/report.html";
    m.RegisterOutput(html);
    const obscura::SceneReport report =
      obscura::RunScene(scene, m.StageProgress(obscura::Module::ProgressFractions::OfTheRun));
    m.Progress().End();
    obscura::WriteHtmlReport(scene, report, html);
    for (const auto & [name, value] : report.results)
      m.Results().Set(name, value);
  });
}
