// SPDX-License-Identifier: BSD-3-Clause
/** \file
 * \brief ObscuraTransferFunction: automatic transfer functions by informational divergence with importance from
 * intensity ranges and segmentation masks (thesis ch. 8). A thin front end over obscura::RunTransferFunctionDesign;
 * the report's plots (figs. 8.3 and 8.4) are drawn here, in the Widgets layer. */
#include "ObscuraTransferFunctionDescription.h"
#include "obscuraModule.h"
#include "obscuraPlot.h"
#include "obscuraTransferFunctionDesignLogic.h"
#include <filesystem>

int
main(int argc, char ** argv)
{
  obscura::Module                    module("ObscuraTransferFunction", kModuleDescription);
  obscura::TransferFunctionDesignJob job;
  std::string                        segments, intensityImportance, target, background; // parsed into the job in Run
  double                             focusShare = 0.0;
  module.Bind("inputVolume", job.volume);
  module.Bind("outputVolumeProperty", job.output);
  module.Bind("seriesUID", job.series);
  module.Bind("target", target);
  module.Bind("mask", job.mask);
  module.Bind("segments", segments);
  module.Bind("intensityImportance", intensityImportance);
  module.Bind("divergence", job.divergence);
  module.Bind("viewpoint", job.viewpoint);
  module.Bind("gradient", job.gradient);
  module.Bind("beta", job.beta)->check(CLI::Range(0.0, 1.0));
  module.Bind("viewpoints", job.viewpoints);
  module.Bind("bins", job.bins);
  module.Bind("gradientBins", job.gradientBins);
  module.Bind("threshold", job.threshold)->check(CLI::PositiveNumber);
  module.Bind("maxIterations", job.maxIterations)->check(CLI::NonNegativeNumber);
  module.Bind("initialTransferFunction", job.initialTransferFunction);
  module.Bind("color", job.color);
  module.Bind("report", job.report);
  module.Bind("augmentedVolume", job.augmentedVolume);
  module.Bind("raySpacing", job.raySpacing)->check(CLI::NonNegativeNumber);
  module.Bind("sampleDistance", job.sampleDistance)->check(CLI::NonNegativeNumber);
  module.Bind("background", background);
  CLI::Option * focusShareOption = module.Bind("focusShare", focusShare);
  module.Bind("appearance", job.appearance);
  module.Bind("slotMap", job.slotMap);
  module.Bind("opacityScale", job.opacityScale);

  bool compress = false;
  module.Bind("compress", compress);

  obscura::ComputeDevice device{};
  module.Bind("device", device);

  return module.Run(argc, argv, [&](obscura::Module & m) {
    // The run's device: a one-line notice when auto falls back; cuda without a GPU fails here, before any work.
    job.device = m.Device(device);
    obscura::SetDefaultWriteCompression(compress ? obscura::WriteCompression::Gzip : obscura::WriteCompression::Raw);
    job.segments = obscura::ParseSegmentImportance(segments, "segments");
    job.intensityImportance = obscura::ParseIntensityImportance(intensityImportance, "intensityImportance");
    job.target = obscura::ParseTarget(target);
    if (!background.empty() && background != "auto")
      job.background = obscura::ParseIntensityRange(background, "background");
    if (focusShareOption->count() > 0)
      job.focusShare = focusShare;
    m.RegisterOutput(job.output);
    for (const std::string * path : { &job.augmentedVolume, &job.slotMap })
      if (!path->empty())
        m.RegisterOutput(*path);
    const std::filesystem::path report(job.report);
    if (!job.report.empty())
      for (const char * f : { "objective.svg", "distributions.svg" })
        m.RegisterOutput((report / f).string());
    const obscura::TransferFunctionDesignOutcome outcome = obscura::RunTransferFunctionDesign(job, m.StageProgress());
    if (!job.report.empty())
    {
      m.Progress().Start("plots");
      // Fig. 8.4: the objective per iteration; fig. 8.3: target, initial and final visibility distributions.
      obscura::PlotSeries curve{ job.beta > 0.0 ? "F(A)" : "divergence", {}, {} };
      bool                positive = true;
      for (const auto & h : outcome.history)
      {
        curve.x.push_back(h.iteration);
        curve.y.push_back(job.beta > 0.0 ? h.objective : h.divergence);
        positive &= curve.y.back() > 0.0;
      }
      obscura::WriteLinePlot((report / "objective.svg").string(),
                             "Objective per iteration (" + std::string(obscura::NameOf(job.divergence)) + ", " +
                               target + ")",
                             "iteration",
                             job.divergence == obscura::DivergenceKind::Euclidean ? "||p - q||" : "bits",
                             { curve },
                             false,
                             positive);
      std::vector<obscura::PlotSeries> dist{ { "target q", {}, {}, true },
                                             { "initial p", {}, {} },
                                             { "final p", {}, {} } };
      for (std::size_t b = 0; b < outcome.target.size(); ++b)
        for (int s = 0; s < 3; ++s)
        {
          dist[s].x.push_back(double(b));
          dist[s].y.push_back(s == 0 ? outcome.target[b] : s == 1 ? outcome.initial[b] : outcome.final[b]);
        }
      obscura::WriteLinePlot((report / "distributions.svg").string(),
                             "Visibility distributions (" + target + ")",
                             "bin",
                             "probability",
                             dist);
    }
    for (const auto & [name, value] : outcome.results)
      m.Results().Set(name, value);
  });
}
