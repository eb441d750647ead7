// SPDX-License-Identifier: BSD-3-Clause
/** \file
 * \brief Visibility channel benchmark (thesis ch. 3): VOMI + AO with 42 viewpoints on CT_AVM and ch2better
 * against the goals and the thesis' GPU anchors (table 3.1: 26-40 s for 42 viewpoints on 16-43 M voxels), and AO
 * error against run time for 12, 42, 162 and 642 viewpoints versus a 2562-viewpoint reference (mean and 99th
 * percentile absolute error of normalised AO over the voxels the reference sees), on half-resolution CT_AVM and ch2
 * so that the 2562-viewpoint reference stays affordable. JSON on stdout.
 * `--quick` after the shared folder: the error-against-time tables alone, small (QuickMode), for ctest. */
#include "obscuraBenchUtilities.h"
#include "obscuraInputs.h"
#include "obscuraPlot.h"
#include "obscuraViewpointSphere.h"
#include "obscuraVisibilityChannel.h"
#include "obscuraVolumeIO.h"
#include "itkBinShrinkImageFilter.h"
#include "itkMultiThreaderBase.h"
#include <nlohmann/json.hpp>
#include <algorithm>
#include <cstdlib>
#include <chrono>
#include <fstream>
#include <iostream>
#include <sys/stat.h>

using namespace obscura;
using json = nlohmann::json;

namespace
{
using namespace obscura_bench;

/** AO of `volume` under `cls` from a sphere of `count` viewpoints, and the seconds it took. */
std::vector<float>
AmbientOcclusion(const VolumeType * volume, const Classification & cls, int count, double & seconds,
                 std::vector<double> * seenBy = nullptr)
{
  VisibilityRayCaster caster;
  caster.SetVolume(volume);
  caster.SetClassification(cls);
  VisibilityChannel channel;
  channel.SetCaster(&caster);
  channel.SetViewpoints(ViewpointSphere(count).Directions());
  std::vector<float> ao;
  seconds = Seconds([&] {
    channel.Compute(ChannelRequest{});
    ao = channel.AmbientOcclusion();
  });
  if (seenBy) // voxels the channel saw: VOMI below the unseen value, or any seen voxel when all tie
  {
    seenBy->assign(ao.size(), 0.0);
    const auto & I = channel.VoxelInformation();
    for (std::size_t z = 0; z < ao.size(); ++z)
      (*seenBy)[z] = I[z] < channel.MaximumVoxelInformation() ? 1.0 : 0.0;
  }
  return ao;
}

/** AO error against run time: for each count of `counts`, the mean and 99th percentile |AO - AO(reference)| over
 * the voxels the reference sees, with the seconds it took. */
json
ErrorVsViewpoints(const VolumeType * volume, const Classification & cls, const std::vector<int> & counts,
                  int referenceCount)
{
  double                   refSeconds = 0.0;
  std::vector<double>      seen;
  const std::vector<float> reference = AmbientOcclusion(volume, cls, referenceCount, refSeconds, &seen);
  json                     rows = json::array();
  for (int count : counts)
  {
    double                   seconds = 0.0;
    const std::vector<float> ao = AmbientOcclusion(volume, cls, count, seconds);
    std::vector<double>      errors;
    for (std::size_t z = 0; z < ao.size(); ++z)
      if (seen[z] > 0.0)
        errors.push_back(std::abs(double(ao[z]) - double(reference[z])));
    std::sort(errors.begin(), errors.end());
    double mean = 0.0;
    for (double e : errors)
      mean += e;
    mean /= std::max<std::size_t>(1, errors.size());
    rows.push_back({ { "viewpoints", count },
                     { "seconds", seconds },
                     { "mean_abs_error", mean },
                     { "p99_abs_error", errors.empty() ? 0.0 : errors[errors.size() * 99 / 100] } });
  }
  const auto sz = volume->GetLargestPossibleRegion().GetSize();
  return { { "size", { sz[0], sz[1], sz[2] } },
           { "reference_viewpoints", referenceCount },
           { "reference_seconds", refSeconds },
           { "voxels_compared", std::count(seen.begin(), seen.end(), 1.0) },
           { "rows", rows } };
}

/** The quick table (QuickMode): the phantom under a ramp that leaves air transparent, 12, 42 and 162 viewpoints
 * against 642, and the reference count itself (its error against itself must be 0). */
json
QuickTables()
{
  VolumeType::Pointer  volume = QuickPhantom();
  const Classification cls =
    obscura_test::MakeClassification(0.0, 60.0, 61, [](double s) { return s < 1.0 ? 0.f : float(0.05 + s / 200.0); });
  json table = ErrorVsViewpoints(volume, cls, { 12, 42, 162, 642 }, 642);
  table["dataset"] = "quick phantom";
  return { { "threads", itk::MultiThreaderBase::GetGlobalDefaultNumberOfThreads() },
           { "ao_error_vs_time", json::array({ table }) } };
}
} // namespace

int
main(int argc, char ** argv)
{
  using namespace obscura_bench;
  const std::string shared = argc > 1 ? argv[1] : "";
  if (QuickMode(argc, argv))
    return PrintQuickTables("ObscuraBenchVisibilityChannel", QuickTables);
  json out = { { "threads", itk::MultiThreaderBase::GetGlobalDefaultNumberOfThreads() },
               { "goals_s", { { "CT_AVM_42_viewpoints", 10 }, { "ch2better_42_viewpoints", 40 } } },
               { "thesis_anchor_table_3_1_s",
                 { { "body_256x256x415_GPU", 29.716 }, { "beetle_416x416x247_GPU", 40.184 } } } };
  struct Dataset
  {
    std::string name, path, preset;
  };
  std::vector<Dataset> full = { { "ch2better", "/usr/share/mricron/templates/ch2better.nii.gz", "MR-Brain" } };
  std::vector<Dataset> halves = { { "ch2", "/usr/share/mricron/templates/ch2.nii.gz", "MR-Brain" } };
  if (!shared.empty() && Exists(shared + "/data/CT_AVM.nii.gz"))
  {
    full.insert(full.begin(), { "CT_AVM", shared + "/data/CT_AVM.nii.gz", "CT-Angio" });
    halves.insert(halves.begin(), { "CT_AVM", shared + "/data/CT_AVM.nii.gz", "CT-Angio" });
  }
  std::vector<PlotSeries> plotted;
  try
  {
    for (const Dataset & d : full)
    {
      if (!Exists(d.path))
        continue;
      VolumeType::Pointer  volume = ReadVolume(d.path);
      const Classification cls = ClassifyVolume(LoadTransferFunction(d.preset), volume, d.preset, d.path);
      const double         before = StatusMiB("VmRSS:");
      ResetPeak();
      double seconds = 0.0;
      AmbientOcclusion(volume, cls, 42, seconds);
      const double voxels = double(volume->GetLargestPossibleRegion().GetNumberOfPixels());
      out["vomi_ao_42_viewpoints"].push_back(
        { { "dataset", d.name },
          { "voxels", voxels },
          { "seconds", seconds },
          { "runs", 1 },
          { "peak_beyond_rss_before_MiB", StatusMiB("VmHWM:") - before },
          { "doubles_per_voxel_at_peak", (StatusMiB("VmHWM:") - before) * 1048576.0 / (8.0 * voxels) } });
      std::cerr << "bench: " << d.name << " 42 viewpoints done" << std::endl;
    }
    for (const Dataset & d : halves)
    {
      if (!Exists(d.path))
        continue;
      auto shrink = itk::BinShrinkImageFilter<VolumeType, VolumeType>::New();
      shrink->SetInput(ReadVolume(d.path));
      shrink->SetShrinkFactors(2);
      shrink->Update();
      VolumeType::Pointer  volume = shrink->GetOutput();
      const Classification cls = ClassifyVolume(LoadTransferFunction(d.preset), volume, d.preset, d.path);
      json                 table = ErrorVsViewpoints(volume, cls, { 12, 42, 162, 642 }, 2562);
      PlotSeries           curve{ d.name + " (half resolution)", {}, {} };
      for (const auto & row : table["rows"])
      {
        curve.x.push_back(row["seconds"].get<double>());
        curve.y.push_back(std::max(1e-6, row["mean_abs_error"].get<double>()));
      }
      plotted.push_back(curve);
      table["dataset"] = d.name + " (half resolution)";
      out["ao_error_vs_time"].push_back(table);
      std::cerr << "bench: " << d.name << " error vs time done" << std::endl;
    }
  }
  catch (const std::exception & e)
  {
    std::cerr << "ObscuraBenchVisibilityChannel: error: " << e.what() << std::endl;
    return 1;
  }
  // The plot of the table: error against time, one curve per dataset (12, 42, 162, 642 viewpoints).
  if (!plotted.empty())
  {
    const char *      dir = std::getenv("OBSCURA_BENCH_OUT");
    const std::string plot = std::string(dir ? dir : ".") + "/ao-error-vs-time.svg";
    WriteLinePlot(plot,
                  "VOMI AO: error against run time (12, 42, 162, 642 viewpoints vs 2562)",
                  "seconds",
                  "mean |AO - AO(2562)|",
                  plotted,
                  true,
                  true);
    out["ao_error_vs_time_plot"] = plot;
  }
  std::cout << out.dump(2) << std::endl;
  return 0;
}
