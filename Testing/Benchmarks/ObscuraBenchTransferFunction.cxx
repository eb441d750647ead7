// SPDX-License-Identifier: BSD-3-Clause
/** \file
 * \brief Automatic transfer functions (thesis ch. 8): GID with 6 viewpoints to 0.001 on CT_AVM (occurrence target)
 * and on ch2 with the aal hippocampus at importance 1 and the rest 0.2, against the goal (< 10 s) and the thesis'
 * anchor (table 8.1: 5-56 s with a GTX 280 doing the visibility); one objective + gradient evaluation on ch2better
 * (goal < 1.5 s); and the error-vs-time table on ch2 + aal: divergence reached, the same transfer function's
 * divergence re-measured by a reference (42 viewpoints, rays and samples 1 voxel apart) and the hippocampus'
 * visibility share, for thresholds 0.01/0.001/0.0001, 6/20/42 viewpoints and ray spacing 1/2/4 voxels; and the
 * optimiser's extras on and off (OptimiserExtras). JSON on stdout; `argv[1]` is ../shared, `argv[2]`
 * --optimiser-extras runs that table alone. `--quick` after the shared folder: the error-against-time tables alone,
 * small (QuickMode), for ctest. */
#include "obscuraBenchUtilities.h"
#include "obscuraPlot.h"
#include "obscuraTransferFunctionDesignLogic.h"
#include "itkMultiThreaderBase.h"
#include <nlohmann/json.hpp>
#include <cstdlib>
#include <ctime>
#include <iostream>

using namespace obscura;
using json = nlohmann::json;

namespace
{
using namespace obscura_bench;
const std::string kTemplates = "/usr/share/mricron/templates";

struct Run
{
  double seconds = 0.0, cpuSeconds = 0.0; // wall, and process CPU (all threads): the machine is shared
  TransferFunctionOptimizer::Result result;
};

/** The optimiser's extras beyond sec. 8.4.3 (TransferFunctionOptimizer); the defaults are Options' own. */
struct Extras
{
  double stepGrowth = TransferFunctionOptimizer::Options().stepGrowth;
  bool   restart = TransferFunctionOptimizer::Options().restart;
  int    stallWindow = TransferFunctionOptimizer::Options().stallWindow;
  bool   pinBackground = false; ///< as OptimiseDesign runs it: background bins start and stay transparent
};

Run
Optimise(TransferFunctionDesign & d, double threshold, int maxIterations = 50, const Extras & extras = {})
{
  TransferFunctionOptimizer          optimizer;
  TransferFunctionOptimizer::Options o;
  o.threshold = threshold;
  o.maxIterations = maxIterations;
  o.stepGrowth = extras.stepGrowth;
  o.restart = extras.restart;
  o.stallWindow = extras.stallWindow;
  std::vector<double> start = InitialOpacities(d, nullptr);
  if (extras.pinBackground)
  {
    o.pinned = d.pinned;
    for (std::size_t b = 0; b < d.pinned.size(); ++b)
      if (d.pinned[b])
        start[b] = 0.0; // pinned bins keep their start: transparent, as OptimiseDesign starts them
  }
  optimizer.SetOptions(o);
  Run                run;
  const std::clock_t c0 = std::clock();
  run.seconds = Seconds([&] { run.result = optimizer.Run(d.objective, start); });
  run.cpuSeconds = double(std::clock() - c0) / CLOCKS_PER_SEC;
  return run;
}

double
Share(const TransferFunctionDesign & d, const std::vector<double> & p)
{
  const std::vector<double> s = SlotShares(d, p);
  double                    sum = 0.0;
  for (std::size_t k = 1; k < s.size(); ++k)
    sum += s[k];
  return sum;
}

TransferFunctionDesignJob
Ch2Job(const std::string & segments = "Hippocampus_L=1,Hippocampus_R=1,*=0.2", const std::string & volume = "ch2")
{
  TransferFunctionDesignJob job;
  job.volume = kTemplates + "/" + volume + ".nii.gz";
  job.mask = kTemplates + "/aal.nii.gz";
  job.segments = ParseSegmentImportance(segments, "segments");
  return job;
}

/** A design problem of a table: the job, and the volume and mask it reads (null: the job's files). */
struct DesignInput
{
  std::string                   name;
  TransferFunctionDesignJob     job;
  VolumeType::Pointer           volume;
  std::shared_ptr<Segmentation> segmentation;
};
std::unique_ptr<TransferFunctionDesign>
Prepare(const DesignInput & in, const TransferFunctionDesignJob & job)
{
  return PrepareDesign(job, in.volume, in.segmentation.get());
}

/** The quick tables' design: the phantom with its dense blob as the focus (importance 1, the rest 0.2). */
DesignInput
QuickDesign()
{
  DesignInput in{ "quick phantom, blob 1, rest 0.2", {}, QuickPhantom(), std::make_shared<Segmentation>() };
  in.segmentation->labelMap = AllocateLike<LabelMapType>(in.volume.GetPointer());
  const float *    value = in.volume->GetBufferPointer();
  unsigned short * label = in.segmentation->labelMap->GetBufferPointer();
  for (std::size_t i = 0; i < in.volume->GetLargestPossibleRegion().GetNumberOfPixels(); ++i)
    label[i] = value[i] > 52.f ? 1 : 0; // above the ramp's middle: only the dense blob (the rest is below 45)
  in.segmentation->table.source = "quick phantom labels";
  in.segmentation->table.segments = { { "Blob", 1, std::array<double, 3>{ 1.0, 0.5, 0.0 }, SegmentColorSource::None } };
  in.job.volume = "quick phantom";
  in.job.mask = "quick phantom labels";
  in.job.segments = ParseSegmentImportance("Blob=1,*=0.2", "segments");
  return in;
}
} // namespace

/** Convergence with and without each extra of the optimiser (step growth, restart, the beta > 0 stall window), at
 * beta = 0 (the default design: the stall window never applies) and beta = 0.5 (where it is the stop): iterations,
 * time, and the result's divergence and F re-measured at a 42-viewpoint reference (rays 2 voxels apart, as the
 * error-vs-time table's 42-viewpoint row: 1 voxel runs past minutes here). One run each (the optimiser is
 * deterministic; seconds are one wall time on a shared machine). */
json
OptimiserExtras(std::vector<DesignInput> sets)
{
  const std::vector<std::pair<std::string, Extras>> variants{
    { "growth 1.2 + stall 5", { 1.2, false, 5, true } },
    { "growth 1.2 + restart + stall 5", { 1.2, true, 5, true } },
    { "no step growth (sec. 8.4.3 alone)", { 1.0, false, 5, true } },
    { "restart without growth", { 1.0, true, 5, true } },
    { "no stall window", { 1.2, false, 0, true } },
  };
  const TransferFunctionOptimizer::Options defaults;
  json                                     datasets = json::array();
  for (DesignInput & set : sets)
  {
    auto & job = set.job;
    json   rows = json::array();
    for (double beta : { 0.0, 0.5 })
    {
      job.beta = beta;
      job.viewpoints = 6;
      auto d = Prepare(set, job);
      job.viewpoints = 42;
      auto reference = Prepare(set, job);
      reference->caster.SetRaySpacing(2.0 * reference->caster.GetGeometry().MinSpacing());
      for (const auto & [variant, extras] : variants)
      {
        if (beta == 0.0 && extras.stallWindow == 0)
          continue; // at beta = 0 the stall window never applies: that row would repeat the default
        const Run  run = Optimise(*d, 0.001, 100, extras);
        const auto ref = reference->objective.Evaluate(run.result.alpha, false);
        rows.push_back({ { "variant", variant },
                         { "beta", beta },
                         { "default",
                           extras.stepGrowth == defaults.stepGrowth && extras.restart == defaults.restart &&
                             extras.stallWindow == defaults.stallWindow },
                         { "seconds", run.seconds },
                         { "iterations", run.result.iterations },
                         { "converged", run.result.converged },
                         { "stop", run.result.stopReason },
                         { "divergence_reached", run.result.best.divergence },
                         { "objective_reached", run.result.best.objective },
                         { "divergence_reference", ref.divergence },
                         { "objective_reference", ref.objective } });
        std::cerr << "bench: extras " << set.name << " beta " << beta << " " << variant << ": " << run.seconds << " s, "
                  << run.result.iterations << " iterations, D_ref " << ref.divergence << std::endl;
      }
    }
    datasets.push_back(
      { { "dataset", set.name }, { "reference", "42 viewpoints, rays 2 voxels apart" }, { "rows", rows } });
  }
  return datasets;
}

/** The optimiser-extras table's designs: ch2bet + aal and CT_AVM, those present. */
std::vector<DesignInput>
ExtrasDesigns(const std::string & shared)
{
  std::vector<DesignInput> sets;
  if (Exists(kTemplates + "/ch2bet.nii.gz") && Exists(kTemplates + "/aal.nii.gz"))
    sets.push_back({ "ch2bet + aal hippocampus 1, rest 0.2",
                     Ch2Job("Hippocampus_L=1,Hippocampus_R=1,*=0.2", "ch2bet"),
                     nullptr,
                     nullptr });
  if (!shared.empty() && Exists(shared + "/data/CT_AVM.nii.gz"))
  {
    TransferFunctionDesignJob ct;
    ct.volume = shared + "/data/CT_AVM.nii.gz";
    sets.push_back({ "CT_AVM occurrence", ct, nullptr, nullptr });
  }
  return sets;
}

/** Error against time of a design: divergence reached and the same transfer function's divergence at the
 * reference (42 viewpoints, rays and samples 1 voxel apart) for thresholds 0.01/0.001/0.0001, 6/20/42 viewpoints
 * (the 42-viewpoint row's rays `spacingAt42` voxels apart) and ray spacing 1/2/4 voxels, the threshold and spacing
 * rows at `baseViewpoints`; one curve per knob. */
json
ErrorVsTime(const DesignInput & in, double spacingAt42, std::vector<PlotSeries> & curves, int baseViewpoints = 6)
{
  TransferFunctionDesignJob refJob = in.job;
  refJob.viewpoints = 42;
  auto reference = Prepare(in, refJob);
  json table = json::array();
  auto row = [&](const std::string & knob, double value, int viewpoints, double spacing, double threshold) {
    TransferFunctionDesignJob job = in.job;
    job.viewpoints = viewpoints;
    auto         d = Prepare(in, job);
    const double mm = d->caster.GetGeometry().MinSpacing();
    d->caster.SetRaySpacing(spacing * mm);
    const Run  run = Optimise(*d, threshold);
    const auto ref = reference->objective.Evaluate(run.result.alpha, false);
    table.push_back({ { "knob", knob },
                      { "threshold", threshold },
                      { "viewpoints", viewpoints },
                      { "ray_spacing_voxels", spacing },
                      { "seconds", run.seconds },
                      { "cpu_seconds", run.cpuSeconds },
                      { "iterations", run.result.iterations },
                      { "converged", run.result.converged },
                      { "divergence_reached", run.result.best.divergence },
                      { "divergence_reference", ref.divergence },
                      { "segment_share", Share(*d, run.result.best.p) },
                      { "segment_share_reference", Share(*reference, ref.p) } });
    std::cerr << "bench: " << knob << " " << value << " " << run.seconds << " s" << std::endl;
    return std::make_pair(run.seconds, ref.divergence);
  };
  for (const auto & [knob, values] :
       std::vector<std::pair<std::string, std::vector<double>>>{ { "threshold", { 0.01, 0.001, 0.0001 } },
                                                                 { "viewpoints", { 6, 20, 42 } },
                                                                 { "ray_spacing_voxels", { 1, 2, 4 } } })
  {
    PlotSeries curve{ knob, {}, {} };
    for (double v : values)
    {
      const double spacing = knob == "ray_spacing_voxels" ? v : knob == "viewpoints" && v == 42 ? spacingAt42 : 1.0;
      const auto [s, e] =
        row(knob, v, knob == "viewpoints" ? int(v) : baseViewpoints, spacing, knob == "threshold" ? v : 0.001);
      curve.x.push_back(s);
      curve.y.push_back(std::max(1e-9, e));
    }
    curves.push_back(curve);
  }
  return { { "reference", "42 viewpoints, rays and samples 1 voxel apart" }, { "rows", table } };
}

int
main(int argc, char ** argv)
{
  const std::string shared = argc > 1 ? argv[1] : "";
  // --quick: both tables on the phantom; its 42-viewpoint row is the reference's own setting. The threshold and
  // spacing sweeps run at 20 viewpoints: at 6 the viewpoints' own error at the reference hides theirs.
  if (QuickMode(argc, argv))
    return PrintQuickTables("ObscuraBenchTransferFunction", [] {
      std::vector<PlotSeries> curves;
      return json{ { "threads", itk::MultiThreaderBase::GetGlobalDefaultNumberOfThreads() },
                   { "error_vs_time_quick_phantom", ErrorVsTime(QuickDesign(), 1.0, curves, 20) },
                   { "optimiser_extras", OptimiserExtras({ QuickDesign() }) } };
    });
  if (argc > 2 && std::string(argv[2]) == "--optimiser-extras") // that table alone (minutes, not the whole bench)
  {
    try
    {
      std::cout << json({ { "threads", itk::MultiThreaderBase::GetGlobalDefaultNumberOfThreads() },
                          { "optimiser_extras", OptimiserExtras(ExtrasDesigns(shared)) } })
                     .dump(2)
                << std::endl;
      return 0;
    }
    catch (const std::exception & e)
    {
      std::cerr << "ObscuraBenchTransferFunction: error: " << e.what() << std::endl;
      return 1;
    }
  }
  json out = { { "threads", itk::MultiThreaderBase::GetGlobalDefaultNumberOfThreads() },
               { "machine", Machine() },
               { "goals_s", { { "GID_6_viewpoints_to_0.001", 10 }, { "objective_and_gradient_ch2better", 1.5 } } },
               { "thesis_anchor_table_8_1_s",
                 { { "CT-body_GID_Occ_0.001", 20.70 },
                   { "CT-tooth_GID_OccImp_0.001", 9.49 },
                   { "CT-head_GID_OccGradInt_0.001", 29.45 },
                   { "MRI-healthy_GID_OccImp_mask_0.001", 29.32 },
                   { "range", "5-56 s, Core 2 Quad Q9550 + GTX 280 (visibility on the GPU)" } } } };
  try
  {
    // 1. The goal runs: GID, 6 viewpoints, threshold 0.001, from the linear ramp; median of 3.
    std::vector<std::pair<std::string, TransferFunctionDesignJob>> goals;
    if (!shared.empty() && Exists(shared + "/data/CT_AVM.nii.gz"))
    {
      TransferFunctionDesignJob ct;
      ct.volume = shared + "/data/CT_AVM.nii.gz";
      goals.emplace_back("CT_AVM occurrence", ct);
    }
    goals.emplace_back("ch2 + aal hippocampus 1, rest 0.2", Ch2Job());
    for (auto & [name, job] : goals)
    {
      auto                d = PrepareDesign(job);
      std::vector<double> times;
      Run                 run;
      for (int k = 0; k < 3; ++k)
      {
        run = Optimise(*d, 0.001);
        times.push_back(run.seconds);
      }
      const auto sz = d->volume->GetLargestPossibleRegion().GetSize();
      json       row = { { "dataset", name },
                         { "size", { sz[0], sz[1], sz[2] } },
                         { "bins", d->layout.BinCount() },
                         { "own_levels", d->ownLevels },
                         { "median_seconds", Median(times) },
                         { "runs", times },
                         { "cpu_seconds_last_run", run.cpuSeconds },
                         { "iterations", run.result.iterations },
                         { "converged", run.result.converged },
                         { "initial_divergence", run.result.initial.divergence },
                         { "divergence", run.result.best.divergence },
                         { "seconds_per_iteration", Median(times) / std::max(1, run.result.iterations + 1) } };
      if (d->layout.slotCount > 1)
      {
        row["segment_share_initial"] = Share(*d, run.result.initial.p);
        row["segment_share_final"] = Share(*d, run.result.best.p);
        row["segment_voxel_share"] =
          Share(*d, d->stats.occurrence) / double(d->volume->GetLargestPossibleRegion().GetNumberOfPixels());
      }
      out["gid_6_viewpoints_to_0.001"].push_back(row);
      std::cerr << "bench: " << name << " " << Median(times) << " s" << std::endl;
    }
    // The unweighted run on the same bins, for the share comparison.
    {
      auto      d = PrepareDesign(Ch2Job("Hippocampus_L=1,Hippocampus_R=1,*=1"));
      const Run run = Optimise(*d, 0.001);
      out["ch2_unweighted_segment_share_final"] = Share(*d, run.result.best.p);
    }

    // 2. One objective + gradient evaluation on ch2better (GID, 6 viewpoints, linear ramp); median of 5.
    if (Exists(kTemplates + "/ch2better.nii.gz"))
    {
      TransferFunctionDesignJob job;
      job.volume = kTemplates + "/ch2better.nii.gz";
      auto                      d = PrepareDesign(job);
      const std::vector<double> alpha = InitialOpacities(*d, nullptr);
      std::vector<double>       times;
      for (int k = 0; k < 5; ++k)
        times.push_back(Seconds([&] { d->objective.Evaluate(alpha); }));
      const auto sz = d->volume->GetLargestPossibleRegion().GetSize();
      out["objective_and_gradient_ch2better"] = { { "size", { sz[0], sz[1], sz[2] } },
                                                  { "bins", d->layout.BinCount() },
                                                  { "median_seconds", Median(times) },
                                                  { "runs", times } };
      std::cerr << "bench: ch2better evaluation " << Median(times) << " s" << std::endl;
    }

    // 3. Error against time on ch2 + aal. 42 viewpoints with rays 1 voxel apart run past 12 minutes here: that row
    // casts rays 2 voxels apart (the ray-spacing rows show what that costs in divergence), and says so in its
    // ray_spacing_voxels.
    std::vector<PlotSeries> curves;
    out["error_vs_time_ch2_aal"] = ErrorVsTime({ "ch2 + aal", Ch2Job(), nullptr, nullptr }, 2.0, curves);
    const char *      dir = std::getenv("OBSCURA_BENCH_OUT");
    const std::string plot = std::string(dir ? dir : ".") + "/transfer-function-error-vs-time.svg";
    WriteLinePlot(plot,
                  "Automatic TF: reference divergence against run time (ch2 + aal)",
                  "seconds",
                  "D_KL at the reference (bits)",
                  curves,
                  true,
                  true);
    out["error_vs_time_plot"] = plot;
    out["optimiser_extras"] = OptimiserExtras(ExtrasDesigns(shared));
  }
  catch (const std::exception & e)
  {
    std::cerr << "ObscuraBenchTransferFunction: error: " << e.what() << std::endl;
    return 1;
  }
  std::cout << out.dump(2) << std::endl;
  return 0;
}
