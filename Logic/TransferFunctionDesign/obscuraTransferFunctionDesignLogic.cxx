// SPDX-License-Identifier: BSD-3-Clause
// Running a design job: its outputs guarded, the design prepared and optimised, the opacity scale chosen, the
// volume property, the report and the results written.
#include "obscuraTransferFunctionDesignLogic.h"
#include "obscuraError.h"
#include "obscuraInputs.h"
#include "obscuraVolumeIO.h"
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <optional>

namespace obscura
{
namespace
{
/** The report folder's files, in the order the report writes them; none without a report. */
std::vector<std::string>
ReportFiles(const TransferFunctionDesignJob & job)
{
  std::vector<std::string> reportFiles;
  if (!job.report.empty())
  {
    for (const char * f : { "objective.csv", "distributions.csv", "segments.csv", "opacities.csv" })
      reportFiles.push_back((std::filesystem::path(job.report) / f).string());
  }
  return reportFiles;
}

/** Registers every output with `guard` once it is known not to be an input; refuses the outputs that need a mask
 * without one. */
void
GuardDesignOutputs(const TransferFunctionDesignJob & job, const std::vector<std::string> & reportFiles,
                   OutputGuard & guard)
{
  std::vector<std::string> inputs{ job.volume };
  for (const std::string * s : { &job.mask, &job.initialTransferFunction, &job.color, &job.appearance })
    if (!s->empty() && !IsPresetName(*s))
      inputs.push_back(*s);
  std::vector<std::string> outputs = reportFiles;
  outputs.push_back(job.output);
  if (!job.augmentedVolume.empty())
    outputs.push_back(job.augmentedVolume);
  if (!job.slotMap.empty())
    outputs.push_back(job.slotMap);
  for (const std::string & o : outputs)
  {
    EnsureNotAnInput(o, inputs);
    guard.Add(o);
  }
  if (!job.augmentedVolume.empty() && job.mask.empty())
    throw Error("augmentedVolume", "needs a --mask (without one the volume itself is what the transfer function maps)");
  if (!job.slotMap.empty() && job.mask.empty())
    throw Error("slotMap", "needs a --mask (without one every voxel is context, slot 0)");
}

/** The transfer functions a job names (each unset when not named). */
struct DesignFunctions
{
  std::optional<TransferFunction> initial, colourFrom, appearanceFrom;
};

/** Reads the job's transfer functions; called before the volume work, so that a bad file fails fast. */
DesignFunctions
LoadDesignFunctions(const TransferFunctionDesignJob & job)
{
  DesignFunctions f;
  if (!job.initialTransferFunction.empty())
    f.initial = LoadTransferFunction(job.initialTransferFunction);
  if (!job.color.empty())
    f.colourFrom = LoadTransferFunction(job.color);
  if (!job.appearance.empty())
    f.appearanceFrom = LoadTransferFunction(job.appearance);
  return f;
}

/** Per slot, the shares of the distributions a report gives; `voxels` the volume's voxel count. */
struct DesignSlotShares
{
  std::vector<double> initial, final, target, voxelShares;
  double              voxels = 0.0;
};

DesignSlotShares
ComputeSlotShares(const TransferFunctionDesign & d, const TransferFunctionOptimizer::Result & r)
{
  DesignSlotShares s;
  s.initial = SlotShares(d, r.initial.p);
  s.final = SlotShares(d, r.best.p);
  s.target = SlotShares(d, d.target);
  s.voxelShares = SlotShares(d, d.stats.occurrence);
  for (double o : d.stats.occurrence)
    s.voxels += o;
  return s;
}

/** The listed segments' share (slots s > 0) of the per-slot `shares`, divided by `norm`. */
double
SegmentShare(const std::vector<double> & shares, double norm)
{
  double sum = 0.0;
  for (std::size_t k = 1; k < shares.size(); ++k)
    sum += shares[k];
  return sum / norm;
}

/** The report folder (made only now, so that a run failing earlier leaves no folder behind) and its four CSV
 * files: the objective per iteration, the distributions and the opacities per bin, the shares per slot. */
void
WriteDesignReport(const TransferFunctionDesignJob & job, const std::vector<std::string> & reportFiles,
                  const TransferFunctionDesign & d, const TransferFunctionOptimizer::Result & r,
                  const std::vector<double> & alpha0, const std::vector<double> & written,
                  const DesignSlotShares & shares)
{
  std::error_code ec;
  std::filesystem::create_directories(job.report, ec);
  if (ec || !std::filesystem::is_directory(job.report))
    throw Error(job.report, "cannot create the report folder");
  const BinLayout & L = d.layout;
  WriteTextAtomically(reportFiles[0], [&](std::ostream & out) {
    out << "iteration,seconds,objective,divergence,energy,energyFraction\n";
    for (const auto & h : r.history)
      out << h.iteration << ',' << h.seconds << ',' << h.objective << ',' << h.divergence << ',' << h.energy << ','
          << h.energy / std::max(1.0, r.best.maximumEnergy) << '\n';
  });
  WriteTextAtomically(reportFiles[1], [&](std::ostream & out) {
    out << "bin,slot,intensity,gradient,occurrence,target,initial,final\n";
    for (int b = 0; b < L.BinCount(); ++b)
      out << b << ',' << L.Slot(b) << ',' << L.IntensityCentre(b) << ','
          << (L.gradientBins > 1 ? L.GradientCentre(b) : 0.0) << ',' << d.stats.occurrence[b] << ',' << d.target[b]
          << ',' << r.initial.p[b] << ',' << r.best.p[b] << '\n';
  });
  WriteTextAtomically(reportFiles[2], [&](std::ostream & out) {
    out << "slot,name,importance,voxelShare,targetShare,initialShare,finalShare\n";
    for (int s = 0; s < L.slotCount; ++s)
      out << s << ',' << d.slotNames[s] << ',' << d.slotImportance[s] << ',' << shares.voxelShares[s] / shares.voxels
          << ',' << shares.target[s] << ',' << shares.initial[s] << ',' << shares.final[s] << '\n';
  });
  WriteTextAtomically(reportFiles[3], [&](std::ostream & out) {
    out << "bin,initialOpacity,finalOpacity,finalGradient,writtenOpacity\n";
    for (int b = 0; b < L.BinCount(); ++b)
      out << b << ',' << alpha0[b] << ',' << r.alpha[b] << ',' << r.best.gradient[b] << ',' << written[b] << '\n';
  });
}

/** The scalar results of a run (see RunTransferFunctionDesign). */
NamedResults
DesignResults(const TransferFunctionDesignJob & job, const TransferFunctionDesign & d,
              const TransferFunctionOptimizer::Result & r, const DesignSlotShares & shares, const OpacityScale & scale,
              bool measuredScale, const TransferFunctionObjective::Value & scaled, double seconds)
{
  NamedResults out = { { "divergence", FormatNumber(r.best.divergence) },
                       { "initialDivergence", FormatNumber(r.initial.divergence) },
                       { "objective", FormatNumber(r.best.objective) },
                       { "iterations", std::to_string(r.iterations) },
                       { "converged", r.converged ? "true" : "false" },
                       { "stopReason", r.stopReason },
                       { "bins", std::to_string(d.layout.BinCount()) },
                       { "visibleEnergyFraction", FormatNumber(r.best.energy / std::max(1.0, r.best.maximumEnergy)) },
                       { "seconds", FormatNumber(seconds) } };
  if (d.layout.slotCount > 1)
  {
    out.emplace_back("segmentVisibilityShare", FormatNumber(SegmentShare(shares.final, 1.0)));
    out.emplace_back("initialSegmentVisibilityShare", FormatNumber(SegmentShare(shares.initial, 1.0)));
    out.emplace_back("segmentVoxelShare", FormatNumber(SegmentShare(shares.voxelShares, shares.voxels)));
  }
  const IntensityRange & bg = d.background.range;
  out.emplace_back("backgroundRange", bg.Empty() ? "none" : FormatNumber(bg.lo) + ":" + FormatNumber(bg.hi));
  out.emplace_back("backgroundVoxelShare", FormatNumber(BinShare(d.pinned, d.stats.occurrence) / shares.voxels));
  if (!d.focus.empty())
  {
    if (job.focusShare)
      out.emplace_back("focusShareAsked", FormatNumber(*job.focusShare));
    out.emplace_back("focusShareTarget", FormatNumber(BinShare(d.focus, d.target)));
    out.emplace_back("initialFocusShare", FormatNumber(BinShare(d.focus, r.initial.p)));
    out.emplace_back("focusShareReached", FormatNumber(BinShare(d.focus, r.best.p)));
    out.emplace_back("focusShareScaled", FormatNumber(BinShare(d.focus, scaled.p)));
  }
  out.emplace_back("opacityScale", FormatNumber(scale.scale));
  if (measuredScale)
  {
    out.emplace_back("luminance", FormatNumber(scale.luminance));
    out.emplace_back("presetLuminance", FormatNumber(scale.presetLuminance));
  }
  out.emplace_back("finalDivergenceScaled", FormatNumber(scaled.divergence));
  return out;
}
} // namespace

TransferFunctionDesignOutcome
RunTransferFunctionDesign(const TransferFunctionDesignJob & job, const StageProgress & progress)
{
  CheckDesignJob(job);
  OutputGuard                    guard;
  const std::vector<std::string> reportFiles = ReportFiles(job);
  GuardDesignOutputs(job, reportFiles, guard);
  auto stage = [&](const std::string & name, double f) {
    if (progress)
      progress(name, f);
  };
  const auto t0 = std::chrono::steady_clock::now();
  stage("prepare bins and target", 0.0);
  const DesignFunctions                   functions = LoadDesignFunctions(job);
  const std::optional<TransferFunction> & initial = functions.initial;
  const std::optional<TransferFunction> & colourFrom = functions.colourFrom;
  std::unique_ptr<TransferFunctionDesign> d = PrepareDesign(job);
  // Only the opacity is designed: shading, lighting, interpolation and gradient opacity come from the function
  // the design starts from (initial, else color, else appearance); the colours from color, else (with a mask)
  // the focus+context colours, else from that same function.
  const std::optional<TransferFunction> & reference = initial      ? initial
                                                      : colourFrom ? colourFrom
                                                                   : functions.appearanceFrom;
  TransferFunction appearance = reference ? *reference : TransferFunction::Ramp(d->minimum, d->maximum);
  if (colourFrom)
    appearance.SetColorPoints(colourFrom->GetColorPoints());
  const bool focusColours = !colourFrom && d->layout.slotCount > 1;
  stage("optimise", 0.0);
  const DesignResult run = OptimiseDesign(*d, job, initial ? &*initial : nullptr, appearance, progress);
  const TransferFunctionOptimizer::Result & r = run.result;
  stage("opacity scale", 0.0);
  OpacityScale scale;
  if (job.opacityScale > 0.0)
    scale.scale = job.opacityScale;
  else if (reference)
    scale = LegibleOpacityScale(*d, r.alpha, *reference, focusColours, d->directions.front());
  const std::vector<double>              written = ScaleOpacities(r.alpha, scale.scale);
  const TransferFunctionObjective::Value scaled = scale.scale == 1.0 ? r.best : d->objective.Evaluate(written, false);
  stage("write outputs", 0.0);
  const TransferFunction tf = WrittenTransferFunction(*d, written, appearance, focusColours);
  tf.WriteVolumePropertyJson(job.output);
  if (!job.augmentedVolume.empty())
    WriteImage(AugmentedVolume(*d).GetPointer(), job.augmentedVolume);
  if (!job.slotMap.empty())
    WriteImage(SlotMap(*d).GetPointer(), job.slotMap);
  const DesignSlotShares shares = ComputeSlotShares(*d, r);
  if (!job.report.empty())
    WriteDesignReport(job, reportFiles, *d, r, run.alpha0, written, shares);
  guard.Commit();
  const double                  seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  TransferFunctionDesignOutcome outcome;
  outcome.history = r.history;
  outcome.target = d->target;
  outcome.initial = r.initial.p;
  outcome.final = r.best.p;
  outcome.results = DesignResults(job, *d, r, shares, scale, reference && scale.renders > 0, scaled, seconds);
  return outcome;
}
} // namespace obscura
