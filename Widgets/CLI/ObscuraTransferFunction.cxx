/** \file
 * \brief ObscuraTransferFunction: automatic transfer functions by informational divergence with importance from
 * intensity ranges and segmentation masks (thesis ch. 8). A thin front end over obscura::RunTransferFunctionDesign;
 * the report's plots (figs. 8.3 and 8.4) are drawn here, in the Widgets layer. */
#include "ObscuraTransferFunctionDescription.h"
#include "obscuraModule.h"
#include "obscuraPlot.h"
#include "obscuraTransferFunctionDesignLogic.h"
#include <filesystem>

int main(int argc, char ** argv)
{
  obscura::Module module("ObscuraTransferFunction", kModuleDescription);
  obscura::TransferFunctionDesignJob job;
  std::string segments, intensityImportance, target = "occurrence", divergence = "global", gradient = "thesis";
  CLI::App & app = module.App();
  app.add_option("inputVolume", job.volume, "Volume file or DICOM study directory")->required();
  app.add_option("outputVolumeProperty", job.output, "Output: Slicer volume property (.vp.json)")->required();
  app.add_option("--seriesUID", job.series, "DICOM series UID");
  app.add_option("--target", target, "uniform|occurrence|depth|intensity|gradient, joined by *");
  app.add_option("--mask", job.mask, "Label map or .seg.nrrd");
  app.add_option("--segments", segments, "Name=importance,...,*=context importance");
  app.add_option("--intensityImportance", intensityImportance, "lo:hi=importance,...,*=importance");
  app.add_option("--divergence", divergence, "global|viewpoint|euclidean")
    ->check(CLI::IsMember({ "global", "viewpoint", "euclidean" }));
  app.add_option("--viewpoint", job.viewpoint, "Viewpoint index for the viewpoint divergence");
  app.add_option("--gradient", gradient, "exact|thesis")->check(CLI::IsMember({ "exact", "thesis" }));
  app.add_option("--beta", job.beta, "Weight of the opacity term")->check(CLI::Range(0.0, 1.0));
  app.add_option("--viewpoints", job.viewpoints, "Viewpoints")->check(CLI::IsMember({ 6, 12, 20, 42, 162, 642 }));
  app.add_option("--bins", job.bins, "Intensity bins; 0: the data's own levels (at most 4096) or 256");
  app.add_option("--gradientBins", job.gradientBins, "Gradient-magnitude bins; 0: 1D");
  app.add_option("--threshold", job.threshold, "Stop below this divergence")->check(CLI::PositiveNumber);
  app.add_option("--maxIterations", job.maxIterations, "Iteration cap")->check(CLI::NonNegativeNumber);
  app.add_option("--initialTransferFunction", job.initialTransferFunction, "Start from this .vp.json or preset");
  app.add_option("--color", job.color, "Colour function from this .vp.json or preset");
  app.add_option("--report", job.report, "Output: report folder (CSV and SVG)");
  app.add_option("--augmentedVolume", job.augmentedVolume, "Output: volume with the segment offsets (with --mask)");
  app.add_option("--raySpacing", job.raySpacing, "mm between rays; 0: smallest spacing")->check(CLI::NonNegativeNumber);
  app.add_option("--sampleDistance", job.sampleDistance, "mm between samples; 0: smallest spacing")
    ->check(CLI::NonNegativeNumber);

  return module.Run(argc, argv, [&](obscura::Module & m) {
    job.segments = obscura::ParseSegmentImportance(segments, "segments");
    job.intensityImportance = obscura::ParseIntensityImportance(intensityImportance, "intensityImportance");
    job.target = obscura::ParseTarget(target);
    job.divergence = obscura::ParseDivergence(divergence, "divergence");
    job.gradient = obscura::ParseGradientModel(gradient, "gradient");
    m.RegisterOutput(job.output);
    if (!job.augmentedVolume.empty())
      m.RegisterOutput(job.augmentedVolume);
    const std::filesystem::path report(job.report);
    if (!job.report.empty())
      for (const char * f : { "objective.svg", "distributions.svg" })
        m.RegisterOutput((report / f).string());
    std::string running;
    const obscura::TransferFunctionDesignOutcome outcome =
      obscura::RunTransferFunctionDesign(job, [&](const std::string & stage, double fraction) {
        if (stage != running)
          m.Progress().Start(running = stage);
        m.Progress().Update(fraction);
      });
    if (!job.report.empty())
    {
      m.Progress().Start("plots");
      // Fig. 8.4: the objective per iteration; fig. 8.3: target, initial and final visibility distributions.
      obscura::PlotSeries curve{ job.beta > 0.0 ? "F(A)" : "divergence", {}, {} };
      bool positive = true;
      for (const auto & h : outcome.history)
      {
        curve.x.push_back(h.iteration);
        curve.y.push_back(job.beta > 0.0 ? h.objective : h.divergence);
        positive &= curve.y.back() > 0.0;
      }
      obscura::WriteLinePlot((report / "objective.svg").string(),
                             "Objective per iteration (" + divergence + ", " + target + ")", "iteration",
                             job.divergence == obscura::DivergenceKind::Euclidean ? "||p - q||" : "bits", { curve }, false, positive);
      std::vector<obscura::PlotSeries> dist{ { "target q", {}, {} }, { "initial p", {}, {} }, { "final p", {}, {} } };
      for (std::size_t b = 0; b < outcome.target.size(); ++b)
        for (int s = 0; s < 3; ++s)
        {
          dist[s].x.push_back(double(b));
          dist[s].y.push_back(s == 0 ? outcome.target[b] : s == 1 ? outcome.initial[b] : outcome.final[b]);
        }
      obscura::WriteLinePlot((report / "distributions.svg").string(), "Visibility distributions (" + target + ")",
                             "bin", "probability", dist);
    }
    for (const auto & [name, value] : outcome.results)
      m.Results().Set(name, value);
  });
}
