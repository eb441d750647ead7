// SPDX-License-Identifier: BSD-3-Clause
/** \file
 * \brief Obscurance benchmark (thesis sec. 5.3, table 5.1): the stack sweep of itk::VolumetricObscuranceImageFilter.
 *
 * Prints JSON: the machine and thread count; for CT_AVM (argv[1]/data/CT_AVM.nii.gz) and ch2better (mricron-data)
 * when present, 162 directions with d_max = 64 (median of several runs, peak resident memory beyond the input);
 * on CT_AVM the time for d_max 8, 64 and 256 at 42 directions (the cost must not grow with d_max); and on CT_AVM
 * shrunk by 2 per axis, error (mean, RMS, max |O - O_2562|) against time for 12, 42, 162 and 642 directions
 * against a 2562-direction reference. There is no ITK or VTK obscurance filter to run side by side; the anchor is
 * the thesis' table 5.1 (6:56 for 162 directions on a 256^3 volume, quad-core 2008), and the brute-force march
 * (O(d_max) per voxel and direction) is timed on a small crop for scale. Machines are shared: read medians.
 *
 * Issue 15's measurements: eq. 5.1's hemisphere against the sphere mean (time, and the obscurance on the exposed
 * surface of the voxels above an Otsu threshold: mean, lower quartile, median), and the tie rule (strictly denser
 * occludes, Obscura's, against the authors' equal-or-denser) by the brute-force reference on a 48^3 crop.
 * `--quick` after the shared folder: the error-against-time tables alone, small (QuickMode), for ctest. */
#include "itkVolumetricObscuranceImageFilter.h"
#include "itkMultiThreaderBase.h"
#include "itkOtsuThresholdCalculator.h"
#include "itkImageToHistogramFilter.h"
#include "itkRegionOfInterestImageFilter.h"
#include "itkShrinkImageFilter.h"
#include "obscuraBenchUtilities.h"
#include "obscuraObscuranceBruteForce.h"
#include "obscuraExposure.h"
#include "obscuraVolumeIO.h"
#include <nlohmann/json.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iostream>
#include <sys/stat.h>

using namespace obscura;
using json = nlohmann::json;
using Filter = itk::VolumetricObscuranceImageFilter<>;
using namespace obscura_bench;

namespace
{
/** One obscurance computation: seconds, and the output kept in `out` when given. */
double
Run(const VolumeType * volume, unsigned directions, double dmax, std::vector<float> * out = nullptr,
    itk::ObscuranceEnums::Domain domain = itk::ObscuranceEnums::Domain::Hemisphere)
{
  auto f = Filter::New();
  f->SetInput(volume);
  f->SetDomain(domain);
  f->SetNumberOfDirections(directions);
  f->SetMaximumDistance(dmax);
  const auto t0 = std::chrono::steady_clock::now();
  f->Update();
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (out)
  {
    const float * p = f->GetOutput()->GetBufferPointer();
    out->assign(p, p + volume->GetLargestPossibleRegion().GetNumberOfPixels());
  }
  return s;
}

json
Main162(const VolumeType * volume, int runs)
{
  const double volumeMiB = double(volume->GetLargestPossibleRegion().GetNumberOfPixels()) * sizeof(float) / (1 << 20);
  const double before = StatusMiB("VmRSS:");
  ResetPeak();
  std::vector<double> s;
  for (int r = 0; r < runs; ++r)
    s.push_back(Run(volume, 162, 64.0));
  const double peak = StatusMiB("VmHWM:");
  return { { "directions", 162 },
           { "dmax_voxels", 64 },
           { "runs", runs },
           { "median_s", Median(s) },
           { "seconds", s },
           { "input_MiB", volumeMiB },
           { "peak_beyond_input_MiB", peak - before },
           { "peak_beyond_input_in_float_volumes", (peak - before) / volumeMiB } };
}

VolumeType::Pointer
Shrink(const VolumeType * volume, unsigned factor)
{
  auto shrink = itk::ShrinkImageFilter<VolumeType, VolumeType>::New();
  shrink->SetInput(volume);
  shrink->SetShrinkFactors(factor);
  shrink->Update();
  return shrink->GetOutput();
}

/** Brute-force march (the definition, obscura_test::BruteForce) on a crop, for scale: per voxel and direction up to
 * d_max steps, d_max in voxels as the filter takes it. */
double
BruteForceSeconds(const VolumeType * volume, unsigned directions, double dmax)
{
  obscura_test::ObscuranceSettings settings;
  settings.directions = directions;
  settings.dmax = dmax;
  const auto t0 = std::chrono::steady_clock::now();
  obscura_test::BruteForce(volume, settings);
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
/** Otsu's threshold of the intensities (256 bins). */
double
Otsu(const VolumeType * volume)
{
  using Histogram = itk::Statistics::ImageToHistogramFilter<VolumeType>;
  auto h = Histogram::New();
  h->SetInput(volume);
  Histogram::HistogramSizeType bins(1);
  bins[0] = 256;
  h->SetHistogramSize(bins);
  h->SetAutoMinimumMaximum(true);
  h->Update();
  auto otsu = itk::OtsuThresholdCalculator<Histogram::HistogramType, float>::New();
  otsu->SetInput(h->GetOutput());
  otsu->Compute();
  return otsu->GetThreshold();
}

/** The exposed surface of the voxels above `threshold`. */
std::vector<std::uint8_t>
Surface(const VolumeType * volume, double threshold)
{
  const std::size_t         n = volume->GetLargestPossibleRegion().GetNumberOfPixels();
  std::vector<std::uint8_t> shown(n);
  for (std::size_t i = 0; i < n; ++i)
    shown[i] = volume->GetBufferPointer()[i] > threshold;
  return ExposedSurface(VolumeGeometry::FromImage(volume), shown);
}

json
OnSurface(const std::vector<float> & o, const std::vector<std::uint8_t> & surface)
{
  double      sum = 0;
  std::size_t count = 0;
  for (std::size_t i = 0; i < o.size(); ++i)
    if (surface[i])
    {
      sum += o[i];
      ++count;
    }
  return { { "surface_voxels", count },
           { "mean", count ? sum / count : 0.0 },
           { "lower_quartile", QuantileOver(o.data(), surface, 0.25) },
           { "median", QuantileOver(o.data(), surface, 0.5) } };
}

/** Hemisphere against sphere at 42 directions, d_max 64, on the exposed surface above Otsu's threshold. */
json
DomainComparison(const VolumeType * volume)
{
  const double       threshold = Otsu(volume);
  const auto         surface = Surface(volume, threshold);
  std::vector<float> hemi, sphere;
  const double       th = Run(volume, 42, 64.0, &hemi, itk::ObscuranceEnums::Domain::Hemisphere);
  const double       ts = Run(volume, 42, 64.0, &sphere, itk::ObscuranceEnums::Domain::Sphere);
  return { { "directions", 42 },
           { "dmax_voxels", 64 },
           { "otsu_threshold", threshold },
           { "hemisphere", OnSurface(hemi, surface) },
           { "sphere", OnSurface(sphere, surface) },
           { "hemisphere_s", th },
           { "sphere_s", ts } };
}

/** The tie rule on a 48^3 crop at `start` (42 directions, d_max 16, sqrt): the brute-force reference with equal
 * density not occluding (Obscura) and occluding (the authors), on the crop's exposed surface above Otsu's
 * threshold and over all its voxels. */
json
TieRule(const VolumeType * volume, const std::array<long, 3> & start)
{
  auto roi = itk::RegionOfInterestImageFilter<VolumeType, VolumeType>::New();
  roi->SetInput(volume);
  roi->SetRegionOfInterest(VolumeType::RegionType({ { start[0], start[1], start[2] } }, { { 48, 48, 48 } }));
  roi->Update();
  VolumeType::Pointer              crop = roi->GetOutput();
  const auto                       surface = Surface(crop, Otsu(volume));
  obscura_test::ObscuranceSettings s;
  s.directions = 42;
  s.dmax = 16;
  const std::vector<float> strict = obscura_test::BruteForce(crop, s).o;
  s.tiesOcclude = true;
  const std::vector<float>  ties = obscura_test::BruteForce(crop, s).o;
  std::vector<std::uint8_t> all(strict.size(), 1);
  double                    changed = 0;
  for (std::size_t i = 0; i < strict.size(); ++i)
    changed += strict[i] != ties[i];
  return { { "crop_start", start },
           { "strict_surface", OnSurface(strict, surface) },
           { "ties_occlude_surface", OnSurface(ties, surface) },
           { "strict_all", OnSurface(strict, all) },
           { "ties_occlude_all", OnSurface(ties, all) },
           { "share_of_voxels_changed", changed / strict.size() } };
}
/** Obscurance error against run time: for each count of `counts` directions (d_max in voxels), the mean, RMS and
 * largest |O - O(reference)| over every voxel, with the seconds it took. */
json
ErrorVsDirections(const VolumeType * volume, const std::vector<unsigned> & counts, unsigned referenceCount, double dmax)
{
  std::vector<float> reference, o;
  const double       refSeconds = Run(volume, referenceCount, dmax, &reference);
  json               et = json::array();
  for (unsigned n : counts)
  {
    const double s = Run(volume, n, dmax, &o);
    double       sumAbs = 0, sumSq = 0, maxAbs = 0;
    for (std::size_t i = 0; i < o.size(); ++i)
    {
      const double e = std::abs(double(o[i]) - reference[i]);
      sumAbs += e;
      sumSq += e * e;
      maxAbs = std::max(maxAbs, e);
    }
    et.push_back({ { "directions", n },
                   { "seconds", s },
                   { "mean_abs_error", sumAbs / o.size() },
                   { "rms_error", std::sqrt(sumSq / o.size()) },
                   { "max_abs_error", maxAbs } });
  }
  const auto size = volume->GetLargestPossibleRegion().GetSize();
  return { { "size", { size[0], size[1], size[2] } },
           { "dmax_voxels", dmax },
           { "reference_directions", referenceCount },
           { "reference_seconds", refSeconds },
           { "runs", et } };
}
} // namespace

int
main(int argc, char ** argv)
{
  const std::string shared = argc > 1 ? argv[1] : "";
  // `--fidelity` after the shared folder: only issue 15's hemisphere and tie-rule measurements.
  const bool fidelityOnly = argc > 2 && std::string(argv[2]) == "--fidelity";
  if (QuickMode(argc, argv)) // the phantom, 12 to 642 directions against 642 (its error against itself must be 0)
    return PrintQuickTables("ObscuraBenchObscurances", [] {
      json table = ErrorVsDirections(QuickPhantom(), { 12, 42, 162, 642 }, 642, 16.0);
      table["volume"] = "quick phantom";
      return json{ { "threads", itk::MultiThreaderBase::GetGlobalDefaultNumberOfThreads() },
                   { "quick_phantom", { { "error_vs_time", table } } } };
    });
  json out = { { "machine", Machine() },
               { "threads", itk::MultiThreaderBase::GetGlobalDefaultNumberOfThreads() },
               { "goals",
                 { { "CT_AVM_162_dirs_dmax64_s", 5.0 },
                   { "ch2better_162_dirs_dmax64_s", 20.0 },
                   { "peak_beyond_input_in_float_volumes", 3.0 } } },
               { "anchor_thesis_table_5_1",
                 { { "aneurism_256^3_162_dirs_s", 416 },
                   { "CT_body_256x256x415_162_dirs_s", 902 },
                   { "cpu", "Core 2 Quad Q6600 2.4 GHz" } } } };
  try
  {
    const std::string ct = shared + "/data/CT_AVM.nii.gz";
    if (!shared.empty() && Exists(ct) && fidelityOnly)
    {
      VolumeType::Pointer volume = ReadVolume(ct);
      out["CT_AVM"] = { { "hemisphere_vs_sphere", DomainComparison(volume) },
                        { "tie_rule", TieRule(volume, { 104, 97, 53 }) } };
    }
    else if (!shared.empty() && Exists(ct))
    {
      VolumeType::Pointer volume = ReadVolume(ct);
      json                j = { { "size",
                                  { volume->GetLargestPossibleRegion().GetSize()[0],
                                    volume->GetLargestPossibleRegion().GetSize()[1],
                                    volume->GetLargestPossibleRegion().GetSize()[2] } } };
      j["162_directions"] = Main162(volume, 3);
      json dm = json::array();
      for (double dmax : { 8.0, 64.0, 256.0 })
        dm.push_back({ { "dmax_voxels", dmax }, { "directions", 42 }, { "seconds", Run(volume, 42, dmax) } });
      j["dmax_independence"] = dm;

      // Error against time, on the volume shrunk by 2 per axis so that the 2562-direction reference stays short.
      VolumeType::Pointer small = Shrink(volume, 2);
      j["error_vs_time"] = ErrorVsDirections(small, { 12, 42, 162, 642 }, 2562, 32.0);
      j["error_vs_time"]["volume"] = "CT_AVM shrunk x2";

      // The stack against the brute-force march on a 64^3 crop, d_max 64, 42 directions.
      auto roi = itk::RegionOfInterestImageFilter<VolumeType, VolumeType>::New();
      roi->SetInput(volume);
      VolumeType::RegionType crop({ { 96, 90, 45 } }, { { 64, 64, 64 } });
      roi->SetRegionOfInterest(crop);
      roi->Update();
      VolumeType::Pointer cropped = roi->GetOutput();
      j["stack_vs_brute_force_64^3_dmax64_42_dirs"] = {
        { "stack_s", Run(cropped, 42, 64.0) }, { "brute_force_single_thread_s", BruteForceSeconds(cropped, 42, 64.0) }
      };
      j["hemisphere_vs_sphere"] = DomainComparison(volume);
      j["tie_rule"] = TieRule(volume, { 104, 97, 53 });
      out["CT_AVM"] = j;
    }
    const std::string ch2 = "/usr/share/mricron/templates/ch2better.nii.gz";
    if (Exists(ch2) && fidelityOnly)
    {
      VolumeType::Pointer volume = ReadVolume(ch2);
      out["ch2better"] = { { "hemisphere_vs_sphere", DomainComparison(volume) },
                           { "tie_rule", TieRule(volume, { 66, 84, 66 }) } };
    }
    else if (Exists(ch2))
    {
      VolumeType::Pointer volume = ReadVolume(ch2);
      out["ch2better"] = { { "size",
                             { volume->GetLargestPossibleRegion().GetSize()[0],
                               volume->GetLargestPossibleRegion().GetSize()[1],
                               volume->GetLargestPossibleRegion().GetSize()[2] } },
                           { "162_directions", Main162(volume, 1) },
                           { "hemisphere_vs_sphere", DomainComparison(volume) },
                           { "tie_rule", TieRule(volume, { 66, 84, 66 }) } };
    }
  }
  catch (const std::exception & e)
  {
    out["error"] = e.what();
  }
  std::cout << out.dump(2) << std::endl;
  return out.contains("error") ? 1 : 0;
}
