// SPDX-License-Identifier: BSD-3-Clause
/** \file
 * \brief ObscuraSession: runs a study session JSON (what `./obscura demo` runs) and writes its outputs, figures and
 * report.html / report.json. */
#include "ObscuraSessionDescription.h"
#include "obscuraError.h"
#include "obscuraModule.h"
#include "obscuraSession.h"
#include "obscuraSessionReport.h"
#include <filesystem>

int
main(int argc, char ** argv)
{
  obscura::Module module("ObscuraSession", kModuleDescription);
  std::string     sessionFile, outputDirectory, volume, series, mask, segments, transferFunction, modality;
  module.Bind("sessionFile", sessionFile);
  module.Bind("outputDirectory", outputDirectory);
  module.Bind("volume", volume);
  module.Bind("seriesUID", series);
  module.Bind("mask", mask);
  module.Bind("segments", segments);
  module.Bind("transferFunction", transferFunction);
  module.Bind("modality", modality);

  bool compress = false;
  module.Bind("compress", compress);

  obscura::ComputeDevice device{};
  module.Bind("device", device);

  return module.Run(argc, argv, [&](obscura::Module & m) {
    obscura::SetDefaultWriteCompression(compress ? obscura::WriteCompression::Gzip : obscura::WriteCompression::Raw);
    const std::string dir = outputDirectory.empty() ? std::filesystem::current_path().string() : outputDirectory;
    obscura::Session  session = obscura::ReadSession(sessionFile);
    if (!volume.empty())
      session = obscura::StudySession(session, volume, series, mask, segments, transferFunction);
    else
    {
      if (!series.empty())
        throw obscura::Error("seriesUID", "picks a series of a --volume DICOM study; no --volume given");
      if (!mask.empty())
        session.mask = mask;
      if (!segments.empty())
        session.segments = segments;
      if (!transferFunction.empty())
        session.transferFunction = transferFunction;
    }
    if (!modality.empty())
      session.modality = modality;     // what "auto" reads before the intensities: a NIfTI file has none of its own
    if (m.App().count("--device") > 0) // given on the command line: it overrides the session file's "device"
      session.device = device;
    m.Device(session.device);
    session.Validate(sessionFile);
    // The pages are written inside the run, so a failure while writing them removes every output of the run.
    const obscura::SessionReport report = obscura::RunSession(
      session,
      dir,
      m.StageProgress(obscura::Module::ProgressFractions::OfTheRun),
      [&](const obscura::SessionReport & r, const std::function<std::string(const std::string &)> & output) {
        m.Progress().Start("report");
        for (const char * plot : { "design-objective.svg", "design-distributions.svg" })
          if (!r.design.iteration.empty())
            output(plot);
        obscura::WriteSessionReport(session, r, output("report.html"));
        obscura::WriteSessionReportJson(session, r, output("report.json"));
      });
    m.Progress().End();
    for (const auto & [name, value] : report.run.results)
      m.Results().Set(name, value);
  });
}
