/** \file
 * \brief `./obscura bench ObscuraBenchSeparable`: the separable-filter family (thesis ch. 6 and 7) side by side with
 * the ITK filters a user would otherwise call, in one run, and the AO error-versus-time table.
 *
 * Per dataset (CT_AVM from ../shared when present, ch2better from mricron-data), R = 10 voxels, median ms of
 * several runs:
 *  - spatial importance (G*V - V) against ITK's SmoothingRecursiveGaussianImageFilter and
 *    DiscreteGaussianImageFilter (sigma = R/3 voxels, kernel width 2R+1), blur only on the ITK side;
 *  - the four box moments (min, max, mean, variance) against ITK's BoxMeanImageFilter (mean only);
 *  - AO by the CDF reconstruction and the Gaussian CDF;
 *  - the peak resident memory of each, beyond the input volume.
 * Then, on CT_AVM at half resolution (or ch2 without it), R = 5: mean and 99th-percentile |AO - exact| of each
 * estimator and erf variant, with and without the tie mass, over all voxels and over non-background voxels, and
 * their run times. JSON on stdout; machines are noisy: read medians and ratios. */
#include "itkBoxMeanImageFilter.h"
#include "itkBoxMeanVarianceImageFilter.h"
#include "itkBoxMinimumMaximumImageFilter.h"
#include "itkDiscreteGaussianImageFilter.h"
#include "itkMultiThreaderBase.h"
#include "itkShrinkImageFilter.h"
#include "itkSmoothingRecursiveGaussianImageFilter.h"
#include "itkSpatialImportanceImageFilter.h"
#include "itkVolumetricAmbientOcclusionImageFilter.h"
#include "obscuraBenchUtilities.h"
#include "obscuraVolumeIO.h"
#include <nlohmann/json.hpp>
#include <algorithm>
#include <chrono>
#include <fstream>
#include <iostream>
#include <sys/stat.h>

using namespace obscura;
using json = nlohmann::json;
using namespace obscura_bench;
using AO = itk::VolumetricAmbientOcclusionImageFilter<VolumeType>;

namespace
{
/** Median ms of \p runs fresh filters made by \p make (each Update()d, output dropped), and the peak RSS
 * beyond what was resident before, in MiB. */
template <class Make>
json
Time(Make && make, int runs)
{
  std::vector<double> ms;
  const double before = StatusMiB("VmRSS:");
  ResetPeak();
  for (int i = 0; i < runs; ++i)
  {
    auto f = make();
    const auto t0 = std::chrono::steady_clock::now();
    f->Update();
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  return { { "median_ms", Median(ms) }, { "runs_ms", ms }, { "peak_rss_beyond_before_MiB", StatusMiB("VmHWM:") - before } };
}

json
BenchDataset(const VolumeType * v, unsigned radius, int runs, bool discrete)
{
  const double sigma = radius / 3.0;
  const double volumeMiB = double(v->GetLargestPossibleRegion().GetNumberOfPixels()) * 4 / (1 << 20);
  json j;
  j["float_volume_MiB"] = volumeMiB;
  j["radius_voxels"] = radius;
  j["spatial_importance"] = Time(
    [&] {
      auto f = itk::SpatialImportanceImageFilter<VolumeType>::New();
      f->SetInput(v);
      f->SetRadius(radius);
      return f;
    },
    runs);
  j["itk_smoothing_recursive_gaussian"] = Time(
    [&] {
      auto f = itk::SmoothingRecursiveGaussianImageFilter<VolumeType, VolumeType>::New();
      f->SetInput(v);
      f->SetSigmaArray([&] {
        itk::FixedArray<double, 3> s;
        for (int d = 0; d < 3; ++d)
          s[d] = sigma * v->GetSpacing()[d];
        return s;
      }());
      return f;
    },
    runs);
  if (discrete) // its goal is on CT_AVM only; on ch2better it alone would take most of the time budget
  {
    j["itk_discrete_gaussian"] = Time(
      [&] {
        auto f = itk::DiscreteGaussianImageFilter<VolumeType, VolumeType>::New();
        f->SetInput(v);
        f->SetVariance(sigma * sigma);
        f->SetUseImageSpacing(false);
        f->SetMaximumKernelWidth(2 * radius + 1);
        f->SetMaximumError(1e-6);
        return f;
      },
      1);
  }
  j["box_min_max_mean_variance"] = [&] {
    std::vector<double> ms;
    const double before = StatusMiB("VmRSS:");
    ResetPeak();
    for (int i = 0; i < runs; ++i)
    {
      auto a = itk::BoxMinimumMaximumImageFilter<VolumeType>::New();
      auto b = itk::BoxMeanVarianceImageFilter<VolumeType>::New();
      a->SetInput(v);
      b->SetInput(v);
      a->SetRadius(radius);
      b->SetRadius(radius);
      const auto t0 = std::chrono::steady_clock::now();
      a->Update();
      b->Update();
      ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    }
    return json{ { "median_ms", Median(ms) }, { "runs_ms", ms },
                 { "peak_rss_beyond_before_MiB", StatusMiB("VmHWM:") - before } };
  }();
  j["itk_box_mean"] = Time(
    [&] {
      auto f = itk::BoxMeanImageFilter<VolumeType, VolumeType>::New();
      f->SetInput(v);
      f->SetRadius(radius);
      return f;
    },
    runs);
  for (auto [name, method] : { std::pair{ "ao_cdf_reconstruction", AO::Method::CDFReconstruction },
                               std::pair{ "ao_gaussian_cdf", AO::Method::GaussianCDF } })
    j[name] = Time(
      [&, method = method] {
        auto f = AO::New();
        f->SetInput(v);
        f->SetRadius(radius);
        f->SetMethod(method);
        return f;
      },
      runs);
  auto ms = [&](const char * k) { return j[k]["median_ms"].get<double>(); };
  j["ratios"] = { { "recursive_gaussian_over_spatial_importance", ms("itk_smoothing_recursive_gaussian") / ms("spatial_importance") },
                  { "box_mean_over_four_box_moments", ms("itk_box_mean") / ms("box_min_max_mean_variance") } };
  if (discrete)
    j["ratios"]["discrete_gaussian_over_spatial_importance"] = ms("itk_discrete_gaussian") / ms("spatial_importance");
  return j;
}

double
Percentile(std::vector<double> v, double p)
{
  if (v.empty())
    return 0.0;
  const std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(p * (v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

json
ErrorTable(const VolumeType * v, unsigned radius)
{
  auto run = [&](AO::Method m, bool approx, bool ties, double & ms) {
    auto f = AO::New();
    f->SetInput(v);
    f->SetRadius(radius);
    f->SetMethod(m);
    f->SetApproximateErf(approx);
    f->SetTieCorrection(ties);
    const auto t0 = std::chrono::steady_clock::now();
    f->Update();
    ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    VolumeType::Pointer out = f->GetOutput();
    return out;
  };
  double exactMs = 0;
  VolumeType::Pointer exact = run(AO::Method::Exact, true, false, exactMs);
  const std::size_t n = v->GetLargestPossibleRegion().GetNumberOfPixels();
  const float * in = v->GetBufferPointer();
  const float background = *std::min_element(in, in + n);
  json rows = json::array();
  struct Variant
  {
    const char * name;
    AO::Method method;
    bool approx, ties;
  };
  for (const Variant & c : { Variant{ "cdf_reconstruction", AO::Method::CDFReconstruction, true, false },
                             Variant{ "cdf_reconstruction+tie_mass", AO::Method::CDFReconstruction, true, true },
                             Variant{ "gaussian_winitzki", AO::Method::GaussianCDF, true, false },
                             Variant{ "gaussian_std_erf", AO::Method::GaussianCDF, false, false },
                             Variant{ "gaussian_winitzki+tie_mass", AO::Method::GaussianCDF, true, true },
                             Variant{ "gaussian_std_erf+tie_mass", AO::Method::GaussianCDF, false, true },
                             Variant{ "chebyshev_penner", AO::Method::Chebyshev, true, false } })
  {
    double ms = 0;
    VolumeType::Pointer a = run(c.method, c.approx, c.ties, ms);
    std::vector<double> all, visible;
    all.reserve(n);
    for (std::size_t i = 0; i < n; ++i)
    {
      const double e = std::abs(double(a->GetBufferPointer()[i]) - exact->GetBufferPointer()[i]);
      all.push_back(e);
      if (in[i] != background)
        visible.push_back(e);
    }
    auto mean = [](const std::vector<double> & e) {
      double s = 0;
      for (double x : e)
        s += x;
      return e.empty() ? 0.0 : s / e.size();
    };
    rows.push_back({ { "estimator", c.name },
                     { "ms", ms },
                     { "mean_abs_error_all", mean(all) },
                     { "p99_abs_error_all", Percentile(all, 0.99) },
                     { "mean_abs_error_non_background", mean(visible) },
                     { "p99_abs_error_non_background", Percentile(visible, 0.99) } });
  }
  return { { "radius_voxels", radius },
           { "background_value", background },
           { "exact_ms", exactMs },
           { "estimators", rows } };
}
} // namespace

int
main(int argc, char ** argv)
{
  const std::string shared = argc > 1 ? argv[1] : "";
  const int runs = argc > 2 ? std::atoi(argv[2]) : 3;
  json out = { { "machine", Machine() },
               { "threads", itk::MultiThreaderBase::GetGlobalDefaultNumberOfThreads() },
               { "goals",
                 { { "spatial_importance_R10_CT_AVM_vs_recursive_gaussian_ratio", 4.0 },
                   { "spatial_importance_R10_CT_AVM_vs_discrete_gaussian_ratio", 10.0 },
                   { "spatial_importance_R10_ch2better_ms", 500 },
                   { "four_box_moments_R10_CT_AVM_vs_box_mean_ratio", 1.0 },
                   { "ao_cdf_or_gaussian_R10_ch2better_ms", 1000 } } } };
  std::vector<std::pair<std::string, std::string>> datasets;
  const std::string ct = shared + "/data/CT_AVM.nii.gz";
  if (!shared.empty() && Exists(ct))
    datasets.emplace_back("CT_AVM", ct);
  datasets.emplace_back("ch2better", "/usr/share/mricron/templates/ch2better.nii.gz");
  try
  {
    for (const auto & [name, path] : datasets)
    {
      if (!Exists(path))
        continue;
      VolumeType::Pointer v = ReadVolume(path);
      const auto sz = v->GetLargestPossibleRegion().GetSize();
      json entry = BenchDataset(v, 10, runs, name == "CT_AVM");
      entry["dataset"] = name;
      entry["size"] = { sz[0], sz[1], sz[2] };
      out["datasets"].push_back(entry);
      std::cerr << "bench separable: " << name << " done" << std::endl;
    }
    // Error table on a half-resolution volume so that the exact O(R^3) count stays cheap.
    const std::string small = Exists(ct) ? ct : "/usr/share/mricron/templates/ch2.nii.gz";
    if (Exists(small))
    {
      auto shrink = itk::ShrinkImageFilter<VolumeType, VolumeType>::New();
      shrink->SetInput(ReadVolume(small));
      shrink->SetShrinkFactors(2);
      shrink->Update();
      json table = ErrorTable(shrink->GetOutput(), 5);
      table["dataset"] = (Exists(ct) ? "CT_AVM" : "ch2") + std::string(" shrunk by 2");
      out["ao_error_vs_time"] = table;
    }
  }
  catch (const std::exception & e)
  {
    std::cerr << "ObscuraBenchSeparable: error: " << e.what() << std::endl;
    return 1;
  }
  std::cout << out.dump(2) << std::endl;
  return 0;
}
