// SPDX-License-Identifier: BSD-3-Clause
/** \file
 * \brief Exploded-view benchmark (thesis ch. 4) on ch2, ch2better and CT_AVM (when ../shared is present): the most
 * structured view over 42 viewpoints (goal 3 s; thesis table 4.1: 111 s for a 256x256x415 CT), top-down partition
 * into 8 slabs (goal 0.5 s; thesis P(8) 2.0 s), bottom-up grouping to 8 slabs (goal 2 s; thesis G(8) 28.9 s) and
 * the joint histograms' memory (goal 256 MiB on ch2better), with ITK's ResampleImageFilter on the same slab grid
 * as the anchor of the resampling step. Then the error of the entropy rate and of the chosen axis against run time
 * when the ray spacing x, sample distance y and bin count N are varied one at a time around the defaults, each
 * against the densest setting of its sweep. JSON on stdout; medians of several runs. `--quick` after the shared folder:
 * the error-against-time tables alone, small (QuickMode), for ctest. */
#include "obscuraBenchUtilities.h"
#include "obscuraEntropyRate.h"
#include "obscuraSlabPartition.h"
#include "obscuraViewpointSphere.h"
#include "obscuraVolumeIO.h"
#include "itkLinearInterpolateImageFunction.h"
#include "itkMultiThreaderBase.h"
#include "itkResampleImageFilter.h"
#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>
#include <cmath>
#include <ctime>
#include <iostream>

using namespace obscura;
using namespace obscura_bench;
using json = nlohmann::json;

namespace
{
/** ITK's resampler on the slab grid (origin, spacing, direction [u w axis]): what a user would otherwise call. */
double
ItkResampleSeconds(const VolumeType * volume, const SlabGrid & g)
{
  using Filter = itk::ResampleImageFilter<VolumeType, VolumeType>;
  auto f = Filter::New();
  f->SetInput(volume);
  f->SetInterpolator(itk::LinearInterpolateImageFunction<VolumeType, double>::New());
  VolumeType::SizeType size = { { itk::SizeValueType(g.nu), itk::SizeValueType(g.nw), itk::SizeValueType(g.slices) } };
  VolumeType::SpacingType spacing;
  spacing.Fill(g.spacing);
  VolumeType::DirectionType direction;
  const glm::dvec3          cols[3] = { g.u, g.w, g.axis };
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r)
      direction[r][c] = cols[c][r];
  const glm::dvec3 o =
    g.volumeCentre + g.firstOffset * g.axis - 0.5 * (g.nu - 1) * g.spacing * g.u - 0.5 * (g.nw - 1) * g.spacing * g.w;
  VolumeType::PointType origin;
  for (int a = 0; a < 3; ++a)
    origin[a] = o[a];
  f->SetSize(size);
  f->SetOutputSpacing(spacing);
  f->SetOutputDirection(direction);
  f->SetOutputOrigin(origin);
  return Seconds([&] { f->Update(); });
}

/** CPU seconds of this process (all threads): on a shared machine, wall time / CPU time shows the contention. */
double
CpuSeconds()
{
  return double(std::clock()) / CLOCKS_PER_SEC;
}

double
AngleDegrees(const glm::dvec3 & a, const glm::dvec3 & b)
{
  // Axes: v and -v are the same axis.
  return std::acos(std::min(1.0, std::abs(glm::dot(a, b)))) * 180.0 / M_PI;
}
/** Error of the entropy rates and of the chosen axis against run time, one parameter of `e` (on `volume`) at a
 * time around the defaults, against the densest setting of its sweep (the first row of each, error 0); each row
 * says whether it is the default. `e` is left at the defaults. */
json
ErrorVsParameters(EntropyRateEstimator & e, const VolumeType * volume, const ViewpointSphere & sphere)
{
  const double s0 = VolumeGeometry::FromImage(volume).MinSpacing();
  e.SetParameters({});
  const double defaults[3] = { e.GetRaySpacing(), e.GetSampleDistance(), double(EntropyRateParameters().bins) };
  struct Sweep
  {
    std::string         name;
    std::vector<double> values;
  };
  const std::vector<Sweep> sweeps = { { "raySpacing_x_mm", { 0.5 * s0, s0, 2 * s0, 4 * s0 } },
                                      { "sampleDistance_y_mm", { 0.5 * s0, s0, 2 * s0, 4 * s0 } },
                                      { "bins_N", { 128, 64, 32, 16, 8 } } };
  json                     table = json::array();
  for (std::size_t s = 0; s < sweeps.size(); ++s)
  {
    const Sweep &                     sw = sweeps[s];
    EntropyRateEstimator::SphereRates ref;
    for (std::size_t k = 0; k < sw.values.size(); ++k)
    {
      EntropyRateParameters p;
      if (sw.name[0] == 'r')
        p.raySpacing = sw.values[k];
      else if (sw.name[0] == 's')
        p.sampleDistance = sw.values[k];
      else
        p.bins = int(sw.values[k]);
      e.SetParameters(p);
      EntropyRateEstimator::SphereRates rr;
      const double                      sec = Seconds([&] { rr = e.Sphere(sphere); });
      if (k == 0)
        ref = rr;
      double maxRel = 0.0, meanAbs = 0.0;
      for (int v = 0; v < sphere.Size(); ++v)
      {
        meanAbs += std::abs(rr.rate[v] - ref.rate[v]) / sphere.Size();
        maxRel = std::max(maxRel, std::abs(rr.rate[v] - ref.rate[v]) / std::max(1e-12, ref.rate[v]));
      }
      // Rank agreement: how many of the reference's 5 lowest-rate axes (pairs) stay among the 5 lowest.
      auto lowest = [&](const std::vector<double> & rate) {
        std::vector<int> idx;
        for (int v = 0; v < sphere.Size(); ++v)
          if (sphere.Antipode(v) > v)
            idx.push_back(v);
        std::stable_sort(idx.begin(), idx.end(), [&](int a, int b) { return rate[a] < rate[b]; });
        idx.resize(5);
        return idx;
      };
      const auto a = lowest(ref.rate), b = lowest(rr.rate);
      int        common = 0;
      for (int x : a)
        common += std::count(b.begin(), b.end(), x) ? 1 : 0;
      table.push_back({ { "parameter", sw.name },
                        { "value", sw.values[k] },
                        { "default", sw.values[k] == defaults[s] },
                        { "seconds", sec },
                        { "best", rr.best },
                        { "axis_error_deg", AngleDegrees(sphere.Direction(rr.best), sphere.Direction(ref.best)) },
                        { "best_rate", rr.rate[rr.best] },
                        { "mean_abs_rate_error_bits", meanAbs },
                        { "max_rel_rate_error", maxRel },
                        { "top5_axes_shared", common } });
    }
  }
  e.SetParameters({});
  return table;
}
} // namespace

int
main(int argc, char ** argv)
{
  const std::string shared = argc > 1 ? argv[1] : "";
  const int         threads = itk::MultiThreaderBase::GetGlobalDefaultNumberOfThreads();
  json              out = { { "threads", threads },
                            { "machine", Machine() },
                            { "goals",
                              { { "most_structured_view_42_s", 3.0 },
                                { "top_down_8_s", 0.5 },
                                { "bottom_up_8_s", 2.0 },
                                { "joint_histograms_ch2better_MiB", 256 } } },
                            { "thesis_anchor_table_4_1_s",
                              { { "human_body_256x256x415", { { "best_view", 111.0 }, { "P8", 2.0 }, { "G8", 28.9 } } },
                                { "hematoma_512x512x45", { { "best_view", 55.5 }, { "P8", 1.2 }, { "G8", 6.3 } } } } } };
  struct Dataset
  {
    std::string name, path;
  };
  std::vector<Dataset> sets = { { "ch2", "/usr/share/mricron/templates/ch2.nii.gz" },
                                { "ch2better", "/usr/share/mricron/templates/ch2better.nii.gz" } };
  if (!shared.empty() && Exists(shared + "/data/CT_AVM.nii.gz"))
    sets.push_back({ "CT_AVM", shared + "/data/CT_AVM.nii.gz" });
  const ViewpointSphere sphere(42);
  if (QuickMode(argc, argv)) // the sweeps on the phantom
    return PrintQuickTables("ObscuraBenchExplodedView", [&] {
      VolumeType::Pointer  volume = QuickPhantom(64);
      EntropyRateEstimator e;
      e.SetVolume(volume);
      return json{ { "threads", threads },
                   { "quick phantom", { { "error_vs_time", ErrorVsParameters(e, volume, sphere) } } } };
    });
  try
  {
    for (const Dataset & d : sets)
    {
      if (!Exists(d.path) || (argc > 2 && d.name != argv[2])) // argv[2]: one data set only
        continue;
      // ch2better (35 M voxels at 0.5 mm) is here for the memory goal: one run of each step, no sweep.
      const bool          large = d.name == "ch2better";
      const int           runs = large ? 1 : 3;
      VolumeType::Pointer volume = ReadVolume(d.path);
      const auto          size = volume->GetLargestPossibleRegion().GetSize();
      json                r = { { "size", { size[0], size[1], size[2] } } };

      EntropyRateEstimator e;
      e.SetVolume(volume);
      e.SetParameters({});
      EntropyRateEstimator::SphereRates rates;
      std::vector<double>               t;
      const double                      cpu0 = CpuSeconds();
      for (int i = 0; i < runs; ++i)
        t.push_back(Seconds([&] { rates = e.Sphere(sphere); }));
      const double viewCpu = (CpuSeconds() - cpu0) / runs;
      r["most_structured_view"] = { { "median_s", Median(t) },
                                    { "viewpoints", 42 },
                                    { "cast", rates.evaluated },
                                    { "samples", rates.samples },
                                    { "cpu_s_per_run", viewCpu },
                                    { "best", rates.best },
                                    { "entropy_rate", rates.rate[rates.best] },
                                    { "ratio_vs_thesis_111s", 111.0 / Median(t) } };
      const glm::dvec3 axis = sphere.Direction(rates.best);

      SlabGrid            grid;
      std::vector<double> tr, ti, td, tb;
      for (int i = 0; i < runs; ++i)
      {
        tr.push_back(Seconds([&] { grid = ResampleAlongAxis(volume, axis, 32); }));
        ti.push_back(ItkResampleSeconds(volume, grid));
      }
      SlabPartition top, bottom;
      for (int i = 0; i < 5; ++i)
        td.push_back(Seconds([&] { top = TopDownPartition(SliceHistograms(grid), grid.bins, 8); }));
      ResetPeak();
      const double rssBefore = StatusMiB("VmRSS:");
      const double cpu1 = CpuSeconds();
      for (int i = 0; i < runs; ++i)
        tb.push_back(Seconds([&] { bottom = BottomUpGrouping(grid, 8); }));
      const double bottomCpu = (CpuSeconds() - cpu1) / runs;
      const double peak = StatusMiB("VmHWM:");
      r["slab_grid"] = { { "slices", grid.slices },
                         { "pixels_per_slice", grid.PixelsPerSlice() },
                         { "resample_median_s", Median(tr) },
                         { "itk_resample_filter_median_s", Median(ti) },
                         { "ratio_itk_over_ours", Median(ti) / Median(tr) } };
      r["top_down_8"] = { { "median_s", Median(td) },
                          { "with_resample_s", Median(td) + Median(tr) },
                          { "slabs", top.Slabs() },
                          { "starts", top.starts },
                          { "ratio_vs_thesis_P8_2s", 2.0 / (Median(td) + Median(tr)) } };
      r["bottom_up_8"] = { { "median_s", Median(tb) },
                           { "with_resample_s", Median(tb) + Median(tr) },
                           { "slabs", bottom.Slabs() },
                           { "starts", bottom.starts },
                           { "cpu_s_per_run", bottomCpu },
                           { "joint_histograms_MiB", bottom.histogramBytes / 1048576.0 },
                           { "peak_rss_growth_MiB", peak - rssBefore },
                           { "ratio_vs_thesis_G8_28.9s", 28.9 / (Median(tb) + Median(tr)) } };

      if (large || (argc > 3 && std::string(argv[3]) == "nosweep")) // argv[3] = nosweep: goals only
      {
        out[d.name] = r;
        continue;
      }
      r["error_vs_time"] = ErrorVsParameters(e, volume, sphere);
      out[d.name] = r;
    }
  }
  catch (const std::exception & ex)
  {
    out["error"] = ex.what();
    std::cout << out.dump(2) << std::endl;
    return 1;
  }
  std::cout << out.dump(2) << std::endl;
  return 0;
}
