// SPDX-License-Identifier: BSD-3-Clause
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
 * Then, on CT_AVM and ch2 at full resolution, R = 5 and 10: mean and 99th-percentile |AO - exact| of each
 * estimator and erf variant, with and without the tie mass, over all voxels and over visible (non-background)
 * voxels, against the exact count on a 100 000-voxel sample, with their run times (and the CDF reconstruction's tie
 * mass as before issue #15, the remainder over the box's own ends); the centred against the tangent sphere (eq. 6.4)
 * on a 20 000-voxel sample (also on ch2bet); and the Gaussian truncated at 3 sigma against 12 sigma. JSON on stdout;
 * machines are noisy: read medians and ratios. `--quick` after the shared folder: the error-against-time tables alone,
 * small (QuickMode), for ctest. */
#include "itkBoxMeanImageFilter.h"
#include "itkBoxMeanVarianceImageFilter.h"
#include "itkBoxMinimumMaximumImageFilter.h"
#include "itkClampedGaussianImageFilter.h"
#include "itkDiscreteGaussianImageFilter.h"
#include "itkMultiThreaderBase.h"
#include "itkSmoothingRecursiveGaussianImageFilter.h"
#include "itkSpatialImportanceImageFilter.h"
#include "itkVolumetricAmbientOcclusionImageFilter.h"
#include "obscuraBenchUtilities.h"
#include "obscuraThreaderExecutor.h"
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
  const double        before = StatusMiB("VmRSS:");
  ResetPeak();
  for (int i = 0; i < runs; ++i)
  {
    auto       f = make();
    const auto t0 = std::chrono::steady_clock::now();
    f->Update();
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  return { { "median_ms", Median(ms) },
           { "runs_ms", ms },
           { "peak_rss_beyond_before_MiB", StatusMiB("VmHWM:") - before } };
}

json
BenchDataset(const VolumeType * v, unsigned radius, int runs, bool discrete)
{
  const double sigma = radius / 3.0;
  const double volumeMiB = double(v->GetLargestPossibleRegion().GetNumberOfPixels()) * 4 / (1 << 20);
  json         j;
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
    const double        before = StatusMiB("VmRSS:");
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
    return json{ { "median_ms", Median(ms) },
                 { "runs_ms", ms },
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
  j["ratios"] = { { "recursive_gaussian_over_spatial_importance",
                    ms("itk_smoothing_recursive_gaussian") / ms("spatial_importance") },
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

double
MeanOf(const std::vector<double> & e)
{
  double s = 0;
  for (double x : e)
    s += x;
  return e.empty() ? 0.0 : s / e.size();
}

/** Mean and 99th percentile of |a - b| at \p at (linear indices), over all of them and over those where the
 * input is not the background value (the visible voxels: CT air and MRI background are what a transfer
 * function makes transparent). */
json
ErrorsAt(const float * a, const std::vector<double> & reference, const std::vector<std::size_t> & at, const float * in,
         float background)
{
  std::vector<double> all, visible;
  for (std::size_t k = 0; k < at.size(); ++k)
  {
    const double e = std::abs(double(a[at[k]]) - reference[k]);
    all.push_back(e);
    if (in[at[k]] != background)
      visible.push_back(e);
  }
  return { { "mean_abs_error_all", MeanOf(all) },
           { "p99_abs_error_all", Percentile(all, 0.99) },
           { "mean_abs_error_visible", MeanOf(visible) },
           { "p99_abs_error_visible", Percentile(visible, 0.99) },
           { "visible_share", all.empty() ? 0.0 : double(visible.size()) / all.size() } };
}

/** The voxels an error table samples, one at a random place (xorshift from a seed) in each run of n / samples
 * voxels, and the background value (the volume's minimum). */
struct Sample
{
  std::vector<std::size_t> at;
  float                    background;
};
Sample
SampleOf(const VolumeType * v, std::size_t samples, uint64_t seed)
{
  const std::size_t n = v->GetLargestPossibleRegion().GetNumberOfPixels();
  const float *     in = v->GetBufferPointer();
  const std::size_t step = std::max<std::size_t>(1, n / samples);
  Sample            sample{ {}, *std::min_element(in, in + n) };
  for (std::size_t first = 0; first + step <= n; first += step)
  {
    seed ^= seed << 13, seed ^= seed >> 7, seed ^= seed << 17;
    sample.at.push_back(first + seed % step);
  }
  return sample;
}
/** fn(x, y, z) at each sampled voxel, in parallel; \p ms: its run time. */
template <class F>
std::vector<double>
AtSample(const VolumeType * v, const std::vector<std::size_t> & at, F && fn, double & ms)
{
  const auto          size = v->GetLargestPossibleRegion().GetSize();
  std::vector<double> out(at.size());
  const auto          t0 = std::chrono::steady_clock::now();
  itk::MultiThreaderBase::New()->ParallelizeArray(
    0,
    at.size(),
    [&](itk::SizeValueType k) {
      const std::size_t i = at[k];
      out[k] = fn(long(i % size[0]), long(i / size[0] % size[1]), long(i / (size[0] * size[1])));
    },
    nullptr);
  ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

/** The CDF reconstruction with the tie mass as it was before issue #15: the remainder's t^beta over the whole box
 * [v_min, v_max] (TieMass without the rest's ends), from the box filters' own outputs; its time is that of the
 * passes and the estimate. */
json
BoxEndsTieRow(const VolumeType * v, unsigned radius, const std::vector<double> & exact,
              const std::vector<std::size_t> & at, float background)
{
  const std::size_t n = v->GetLargestPossibleRegion().GetNumberOfPixels();
  const auto        size = v->GetLargestPossibleRegion().GetSize();
  const float *     in = v->GetBufferPointer();
  const auto        t0 = std::chrono::steady_clock::now();
  auto              minMax = itk::BoxMinimumMaximumImageFilter<VolumeType>::New();
  auto              moments = itk::BoxMeanVarianceImageFilter<VolumeType>::New();
  minMax->SetInput(v);
  moments->SetInput(v);
  minMax->SetRadius(radius);
  moments->SetRadius(radius);
  moments->ComputeVarianceOff();
  minMax->Update();
  moments->Update();
  std::vector<float> tied(n), out(n);
  const int          r[3] = { int(radius), int(radius), int(radius) };
  ThreaderExecutor   ex;
  auto               threader = itk::MultiThreaderBase::New();
  kernels::BoxMomentsOn(ex,
                        { int(size[0]), int(size[1]), int(size[2]) },
                        kernels::MomentValue<float>{ in, true, background },
                        r,
                        tied.data(),
                        static_cast<float *>(nullptr));
  const float * lo = minMax->GetMinimumOutput()->GetBufferPointer();
  const float * hi = minMax->GetMaximumOutput()->GetBufferPointer();
  const float * mean = moments->GetMeanOutput()->GetBufferPointer();
  threader->ParallelizeArray(
    0,
    n,
    [&](itk::SizeValueType i) {
      out[i] = float(CdfReconstructionOcclusion(in[i], lo[i], hi[i], mean[i], TieMass{ background, tied[i] }));
    },
    nullptr);
  json row = ErrorsAt(out.data(), exact, at, in, background);
  row["estimator"] = "a_cdf_reconstruction+tie_mass_box_ends (before #15)";
  row["ms"] = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return row;
}

/** Issue #15 item 8: the tangent sphere of eq. 6.4 (diameter R, touching p along the outward normal) against the
 * centred sphere of radius R. Errors against the exact tangent-sphere count at the sample: the exact centred count
 * (how far apart the two neighbourhoods are), the centred and the tangent box estimates. */
/** The exact method's row (Method::Exact over the whole volume, in `neighbourhood`): its error against the sampled
 * exact count is its float rounding, so the row checks that the reference is the count it names. */
json
ExactRow(const VolumeType * v, unsigned radius, AO::Neighbourhood neighbourhood, const std::vector<double> & exact,
         const Sample & sample)
{
  auto f = AO::New();
  f->SetInput(v);
  f->SetRadius(radius);
  f->SetMethod(AO::Method::Exact);
  f->SetNeighbourhood(neighbourhood);
  const auto t0 = std::chrono::steady_clock::now();
  f->Update();
  json row = ErrorsAt(f->GetOutput()->GetBufferPointer(), exact, sample.at, v->GetBufferPointer(), sample.background);
  row["estimator"] = neighbourhood == AO::Neighbourhood::Centred ? "d_exact" : "d_exact_tangent";
  row["ms"] = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return row;
}

json
TangentTable(const VolumeType * v, unsigned radius, std::size_t samples, bool exactRow = false)
{
  const Sample   sample = SampleOf(v, samples, 2463534242ull);
  const auto &   at = sample.at;
  const float *  in = v->GetBufferPointer();
  const float    background = sample.background;
  AO::RadiusType r;
  r.Fill(radius);
  const auto sphere = AO::SphereRows(r);
  double     exactMs = 0.0, centredMs = 0.0;
  const auto tangent = AtSample(
    v, at, [&](long x, long y, long z) { return AO::ExactTangentOcclusionAt(v, r, x, y, z); }, exactMs);
  const auto centred = AtSample(
    v, at, [&](long x, long y, long z) { return AO::ExactOcclusionAt(v, sphere, x, y, z); }, centredMs);
  json rows = json::array();
  {
    std::vector<float> full(v->GetLargestPossibleRegion().GetNumberOfPixels(), 0.0f);
    for (std::size_t k = 0; k < at.size(); ++k)
      full[at[k]] = float(centred[k]);
    json row = ErrorsAt(full.data(), tangent, at, in, background);
    row["estimator"] = "d_exact_centred_sphere";
    row["ms"] = centredMs;
    rows.push_back(row);
  }
  for (auto neighbourhood : { AO::Neighbourhood::Centred, AO::Neighbourhood::Tangent })
    for (auto method : { AO::Method::CDFReconstruction, AO::Method::GaussianCDF })
    {
      auto f = AO::New();
      f->SetInput(v);
      f->SetRadius(radius);
      f->SetMethod(method);
      f->SetNeighbourhood(neighbourhood);
      const auto t1 = std::chrono::steady_clock::now();
      f->Update();
      json row = ErrorsAt(f->GetOutput()->GetBufferPointer(), tangent, at, in, background);
      row["estimator"] =
        std::string(method == AO::Method::CDFReconstruction ? "a_cdf+tie_mass" : "b_gaussian+tie_mass") +
        (neighbourhood == AO::Neighbourhood::Centred ? "_centred_box" : "_tangent_box");
      row["ms"] = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t1).count();
      rows.push_back(row);
    }
  if (exactRow)
    rows.push_back(ExactRow(v, radius, AO::Neighbourhood::Tangent, tangent, sample));
  return { { "radius_voxels", radius },
           { "reference", "exact count over the tangent sphere" },
           { "d_exact_tangent_sampled_ms", exactMs },
           { "sampled_voxels", at.size() },
           { "estimators", rows } };
}

/** AO estimators (a)-(c), each erf variant, with and without the tie mass: full-volume run time and error against
 * the exact count (d) at a sample of \p samples voxels (one at a random place in each run of n / samples voxels;
 * the exact count over every voxel is O(R^3) per voxel, minutes at R = 10). */
json
ErrorTable(const VolumeType * v, unsigned radius, std::size_t samples, bool exactRow = false)
{
  const Sample   sample = SampleOf(v, samples, 88172645463325252ull);
  const auto &   at = sample.at;
  const float *  in = v->GetBufferPointer();
  const float    background = sample.background;
  const auto     n = v->GetLargestPossibleRegion().GetNumberOfPixels();
  AO::RadiusType r;
  r.Fill(radius);
  const auto sphere = AO::SphereRows(r);
  double     exactMs = 0.0;
  const auto exact = AtSample(
    v, at, [&](long x, long y, long z) { return AO::ExactOcclusionAt(v, sphere, x, y, z); }, exactMs);

  json rows = json::array();
  rows.push_back(BoxEndsTieRow(v, radius, exact, at, background));
  struct Variant
  {
    const char * name;
    AO::Method   method;
    bool         approx, ties;
  };
  for (const Variant & c : { Variant{ "a_cdf_reconstruction", AO::Method::CDFReconstruction, true, false },
                             Variant{ "a_cdf_reconstruction+tie_mass", AO::Method::CDFReconstruction, true, true },
                             Variant{ "b_gaussian_winitzki", AO::Method::GaussianCDF, true, false },
                             Variant{ "b_gaussian_std_erf", AO::Method::GaussianCDF, false, false },
                             Variant{ "b_gaussian_winitzki+tie_mass", AO::Method::GaussianCDF, true, true },
                             Variant{ "b_gaussian_std_erf+tie_mass", AO::Method::GaussianCDF, false, true },
                             Variant{ "c_chebyshev_penner", AO::Method::Chebyshev, true, false } })
  {
    auto f = AO::New();
    f->SetInput(v);
    f->SetRadius(radius);
    f->SetMethod(c.method);
    f->SetApproximateErf(c.approx);
    f->SetTieCorrection(c.ties);
    const auto t1 = std::chrono::steady_clock::now();
    f->Update();
    json row = ErrorsAt(f->GetOutput()->GetBufferPointer(), exact, at, in, background);
    row["estimator"] = c.name;
    row["ms"] = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t1).count();
    rows.push_back(row);
  }
  if (exactRow)
    rows.push_back(ExactRow(v, radius, AO::Neighbourhood::Centred, exact, sample));
  return { { "radius_voxels", radius },
           { "reference", "exact count over the sphere" },
           { "background_value", background },
           { "sampled_voxels", at.size() },
           { "d_exact_sampled_ms", exactMs },
           { "d_exact_whole_volume_ms_extrapolated", exactMs * double(n) / double(at.size()) },
           { "estimators", rows } };
}

/** The thesis' Gaussian (sigma = R/3 truncated at R = 3 sigma) against the same sigma truncated at 12 sigma
 * (weights beyond are below 1e-31 of the centre: untruncated in float): |Delta D_3sigma - Delta D_12sigma| over
 * every voxel, and both run times. */
json
TruncationTable(const VolumeType * v, unsigned radius)
{
  const std::size_t n = v->GetLargestPossibleRegion().GetNumberOfPixels();
  const auto        size = v->GetLargestPossibleRegion().GetSize();
  auto              run = [&](unsigned truncation, std::vector<float> & out) {
    out.resize(n);
    const auto          k = separable::GaussianHalfKernel(truncation, radius / 3.0);
    const float * const half[3] = { k.data(), k.data(), k.data() };
    const int           r[3] = { int(truncation), int(truncation), int(truncation) };
    ThreaderExecutor    ex;
    const auto          t0 = std::chrono::steady_clock::now();
    kernels::RunClampedGaussian(
      ex, { int(size[0]), int(size[1]), int(size[2]) }, v->GetBufferPointer(), half, r, true, out.data());
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  };
  std::vector<float>  truncated, wide;
  const double        msTruncated = run(radius, truncated), msWide = run(4 * radius, wide);
  std::vector<double> e(n);
  double              maxAbs = 0;
  for (std::size_t i = 0; i < n; ++i)
  {
    e[i] = std::abs(double(truncated[i]) - wide[i]);
    maxAbs = std::max(maxAbs, e[i]);
  }
  const float * in = v->GetBufferPointer();
  const auto [lo, hi] = std::minmax_element(in, in + n);
  return { { "radius_voxels", radius },
           { "sigma_voxels", radius / 3.0 },
           { "truncated_3sigma_ms", msTruncated },
           { "truncated_12sigma_ms", msWide },
           { "mean_abs_difference", MeanOf(e) },
           { "p99_abs_difference", Percentile(e, 0.99) },
           { "max_abs_difference", maxAbs },
           { "intensity_range", double(*hi) - double(*lo) } };
}
/** The quick tables (QuickMode): the three error tables on the phantom at R = 3 and 5, every voxel sampled, with
 * the exact method's own row in each AO table. */
json
QuickTables()
{
  VolumeType::Pointer v = QuickPhantom();
  const std::size_t   n = v->GetLargestPossibleRegion().GetNumberOfPixels();
  json                out = { { "threads", itk::MultiThreaderBase::GetGlobalDefaultNumberOfThreads() } };
  for (unsigned radius : { 3u, 5u })
  {
    json table = ErrorTable(v, radius, n, true);
    table["dataset"] = "quick phantom";
    out["ao_error_vs_time"].push_back(table);
    json tangent = TangentTable(v, radius, n, true);
    tangent["dataset"] = "quick phantom";
    out["ao_tangent_sphere_error_vs_time"].push_back(tangent);
    json truncation = TruncationTable(v, radius);
    truncation["dataset"] = "quick phantom";
    out["gaussian_truncation"].push_back(truncation);
  }
  return out;
}
} // namespace

int
main(int argc, char ** argv)
{
  if (QuickMode(argc, argv))
    return PrintQuickTables("ObscuraBenchSeparable", QuickTables);
  const std::string                                shared = argc > 1 ? argv[1] : "";
  const int                                        runs = argc > 2 ? std::atoi(argv[2]) : 3;
  json                                             out = { { "machine", Machine() },
                                                           { "threads", itk::MultiThreaderBase::GetGlobalDefaultNumberOfThreads() },
                                                           { "goals",
                                                             { { "spatial_importance_R10_CT_AVM_vs_recursive_gaussian_ratio", 4.0 },
                                                               { "spatial_importance_R10_CT_AVM_vs_discrete_gaussian_ratio", 10.0 },
                                                               { "spatial_importance_R10_ch2better_ms", 500 },
                                                               { "four_box_moments_R10_CT_AVM_vs_box_mean_ratio", 1.0 },
                                                               { "ao_cdf_or_gaussian_R10_ch2better_ms", 1000 } } } };
  std::vector<std::pair<std::string, std::string>> datasets;
  const std::string                                ct = shared + "/data/CT_AVM.nii.gz";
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
      const auto          sz = v->GetLargestPossibleRegion().GetSize();
      json                entry = BenchDataset(v, 10, runs, name == "CT_AVM");
      entry["dataset"] = name;
      entry["size"] = { sz[0], sz[1], sz[2] };
      out["datasets"].push_back(entry);
      std::cerr << "bench separable: " << name << " done" << std::endl;
    }
    // Error against time for R = 5 and 10 on CT_AVM and ch2 (full resolution; the exact count on a sample).
    std::vector<std::pair<std::string, std::string>> tables;
    if (Exists(ct))
      tables.emplace_back("CT_AVM", ct);
    tables.emplace_back("ch2", "/usr/share/mricron/templates/ch2.nii.gz");
    tables.emplace_back("ch2bet", "/usr/share/mricron/templates/ch2bet.nii.gz");
    for (const auto & [name, path] : tables)
    {
      if (!Exists(path))
        continue;
      VolumeType::Pointer v = ReadVolume(path);
      for (unsigned radius : { 5u, 10u })
      {
        json table = ErrorTable(v, radius, 100000);
        table["dataset"] = name;
        out["ao_error_vs_time"].push_back(table);
        json tangent = TangentTable(v, radius, 20000);
        tangent["dataset"] = name;
        out["ao_tangent_sphere_error_vs_time"].push_back(tangent);
        json truncation = TruncationTable(v, radius);
        truncation["dataset"] = name;
        out["gaussian_truncation"].push_back(truncation);
      }
      std::cerr << "bench separable: error tables on " << name << " done" << std::endl;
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
