// SPDX-License-Identifier: BSD-3-Clause
/** \file
 * \brief Vectors of the entropy-rate block counting: obscura::EntropyRateEstimator::Sphere on CT_AVM at half
 * resolution (42 viewpoints, the thesis' N = 32, L = 3), without and with a mask (a label map made from the CT:
 * label 2 above its median, 1 below; label 2 selected), and the rates it finds. The probe's plain-array form
 * (grid, probe, each evaluated direction's bundle) is written beside them, and for the size-scaled timing the
 * same for the ch2better slab tiled along z to ch2better's 316 slices (the check tiles the slab the same way). */
#include "obscuraDeviceVectors.h"
#include "obscuraEntropyRate.h"

#include <algorithm>
#include <sstream>

namespace obscura::device
{
namespace
{
std::string
List(const double * values, int n)
{
  std::ostringstream text;
  for (int i = 0; i < n; ++i)
    text << (i ? "," : "") << Exact(values[i]);
  return text.str();
}

/** The estimator's probe as case keys and a bundle file (9 doubles per evaluated direction: u, w, step). */
void
ProbeKeys(VectorWriter & out, const std::string & name, const EntropyRateEstimator & e, const ViewpointSphere & sphere,
          std::map<std::string, std::string> & keys)
{
  const kernels::EntropyRateGrid  g = e.KernelGrid();
  const kernels::EntropyRateProbe p = e.KernelProbe();
  keys["origin"] = List(g.origin, 3);
  keys["centre"] = List(g.centre, 3);
  keys["physical_to_index"] = List(g.physicalToIndex, 9);
  keys["bins"] = std::to_string(p.bins);
  keys["block_length"] = std::to_string(p.blockLength);
  keys["ray_spacing"] = Exact(p.raySpacing);
  keys["rays"] = std::to_string(p.rays);
  keys["half"] = Exact(p.half);
  keys["k_max"] = std::to_string(p.kMax);
  keys["low"] = Exact(p.low);
  keys["scale"] = Exact(p.scale);
  std::vector<double> bundles;
  std::string         evaluated;
  for (int v = 0; v < sphere.Size(); ++v)
    if (sphere.Antipode(v) > v)
    {
      const kernels::EntropyRateBundle b = e.KernelBundle(sphere.Direction(v));
      bundles.insert(bundles.end(), b.u, b.u + 3);
      bundles.insert(bundles.end(), b.w, b.w + 3);
      bundles.insert(bundles.end(), b.step, b.step + 3);
      evaluated += (evaluated.empty() ? "" : ",") + std::to_string(v);
    }
  out.Doubles(name + "-bundles", bundles.data(), bundles.size());
  keys["bundles"] = name + "-bundles";
  keys["evaluated"] = evaluated;
}

void
MakeEntropyRateVectors(VectorSources & sources, VectorWriter & out)
{
  const VolumeType::Pointer ct = sources.CtHalf();
  const ViewpointSphere     sphere(42);
  // The mask: label 2 above the CT's median, 1 below (the air and soft tissue against bone and vessels).
  const std::size_t  n = ct->GetBufferedRegion().GetNumberOfPixels();
  std::vector<float> sorted(ct->GetBufferPointer(), ct->GetBufferPointer() + n);
  std::nth_element(sorted.begin(), sorted.begin() + n / 2, sorted.end());
  const float median = sorted[n / 2];
  auto        labels = LabelMapType::New();
  labels->CopyInformation(ct);
  labels->SetRegions(ct->GetLargestPossibleRegion());
  labels->Allocate();
  std::vector<std::uint8_t> labelBytes(n);
  for (std::size_t i = 0; i < n; ++i)
  {
    labelBytes[i] = ct->GetBufferPointer()[i] > median ? 2 : 1;
    labels->GetBufferPointer()[i] = labelBytes[i];
  }
  for (bool masked : { false, true })
  {
    const std::string                 name = masked ? "entropy-rate-mask" : "entropy-rate";
    EntropyRateEstimator              e;
    EntropyRateEstimator::SphereRates rates;
    e.SetVolume(ct);
    if (masked)
      e.SetMask(labels, { 2 });
    e.SetParameters({ 0.0, 0.0, 32, 3 });
    const double                       ms = MedianMilliseconds([&] { rates = e.Sphere(sphere); });
    std::map<std::string, std::string> keys{ { "input", out.SharedVolume("ct-half", ct) },
                                             { "reference", name + "-reference" },
                                             { "samples", std::to_string(rates.samples) },
                                             { "cpu_ms", Exact(ms) } };
    if (masked)
    {
      out.Bytes(name + "-labels", labelBytes.data(), n);
      keys["labels"] = name + "-labels";
      keys["selected"] = "2";
    }
    else
      keys["tile"] = out.SharedVolume("ch2-slab", sources.Ch2Slab());
    out.Doubles(name + "-reference", rates.rate.data(), rates.rate.size());
    ProbeKeys(out, name, e, sphere, keys);
    out.Case(name, keys);
  }
  {
    // The size-scaled timing's probe: the ch2better slab tiled along z to 316 slices (geometry only is written).
    const VolumeType::Pointer slab = sources.Ch2Slab();
    auto                      tiled = VolumeType::New();
    auto                      region = slab->GetLargestPossibleRegion();
    const std::size_t         plane = std::size_t(region.GetSize(0)) * region.GetSize(1), slices = region.GetSize(2);
    region.SetSize(2, 316);
    tiled->CopyInformation(slab);
    tiled->SetRegions(region);
    tiled->Allocate();
    for (std::size_t z = 0; z < 316; ++z)
      std::copy(slab->GetBufferPointer() + plane * (z % slices),
                slab->GetBufferPointer() + plane * (z % slices + 1),
                tiled->GetBufferPointer() + plane * z);
    EntropyRateEstimator e;
    e.SetVolume(tiled);
    e.SetParameters({ 0.0, 0.0, 32, 3 });
    std::map<std::string, std::string> keys{ { "slices", "316" } };
    ProbeKeys(out, "entropy-rate-tiled", e, sphere, keys);
    out.Case("entropy-rate-tiled", keys);
  }
}
} // namespace
OBSCURA_DEVICE_VECTORS("entropy-rate", MakeEntropyRateVectors);
} // namespace obscura::device
