/** \file
 * \brief ObscuraSession: runs a study session JSON (what `./obscura demo` runs) and writes its outputs, figures and
 * report.html / report.json. */
#include "ObscuraSessionDescription.h"
#include "obscuraError.h"
#include "obscuraModule.h"
#include "obscuraSession.h"
#include "obscuraSessionReport.h"
#include <filesystem>

int main(int argc, char ** argv)
{
  obscura::Module module("ObscuraSession", kModuleDescription);
  std::string sessionFile, outputDirectory, volume;
  CLI::App & app = module.App();
  app.add_option("sessionFile", sessionFile, "Session JSON")->required();
  app.add_option("--outputDirectory", outputDirectory, "Folder for the outputs and the report");
  app.add_option("--volume", volume, "Volume or DICOM study replacing the session's volume");

  return module.Run(argc, argv, [&](obscura::Module & m) {
    const std::string dir = outputDirectory.empty() ? std::filesystem::current_path().string() : outputDirectory;
    obscura::Session session = obscura::ReadSession(sessionFile);
    if (!volume.empty())
      session.volume = volume;
    session.Validate(sessionFile);
    const std::string html = dir + "/report.html", json = dir + "/report.json";
    for (const char * page : { "report.html", "report.json", "design-objective.svg", "design-distributions.svg" })
      m.RegisterOutput(dir + "/" + page);
    const obscura::SessionReport report =
      obscura::RunSession(session, dir, [&](const std::string & stage, double) { m.Progress().Start(stage); });
    m.Progress().End();
    obscura::WriteSessionReport(session, report, html);
    obscura::WriteSessionReportJson(session, report, json);
    for (const auto & [name, value] : report.run.results)
      m.Results().Set(name, value);
  });
}
