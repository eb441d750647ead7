// SPDX-License-Identifier: BSD-3-Clause
/** \file
 * \brief Vectors of the visibility ray caster kernel: the production caster (obscura::VisibilityRayCaster on the
 * CPU) on CT_AVM at half resolution (vis(z|v) per voxel, CT-Angio) and on the ch2better slab (vis(b|v) over 64
 * intensity bins times two slots, MR-Brain), with the kernel's parameters and host tables for each cast, and those
 * of the slab tiled along z to ch2better's 316 slices for the size-scaled timing. */
#include "itkImageRegionIterator.h"
#include "obscuraDeviceVectors.h"
#include "obscuraBinVisibilityRayCaster.h"
#include "obscuraInputs.h"
#include "obscuraVisibilityRayCaster.h"

#include <cstring>
#include <random>

namespace obscura::device
{
namespace
{
/** Not an axis: every ray crosses voxels obliquely, and the ray grid's frame is not the index frame. */
const glm::dvec3 kView(0.35, -0.8, 0.45);

void
WriteKernelCast(VectorWriter & out, const std::string & name, const VisibilityRayCaster::KernelCast & cast)
{
  out.Bytes(name + "-parameters",
            reinterpret_cast<const std::uint8_t *>(&cast.parameters),
            sizeof(kernels::VisibilityCastParameters));
  out.Doubles(name + "-alpha", cast.alphaTable.data(), cast.alphaTable.size());
  out.Bytes(name + "-blocks", cast.blockDistances.data(), cast.blockDistances.size());
}

/** The ray results every case compares: per ray energy and transparency (bit for bit). */
void
WriteRays(VectorWriter & out, const std::string & name, const VisibilityResult & r)
{
  out.Doubles(name + "-energy", r.rayEnergy.data(), r.rayEnergy.size());
  out.Doubles(name + "-transparency", r.rayTransparency.data(), r.rayTransparency.size());
}

void
MakeVoxelVisibilityVectors(VectorSources & sources, VectorWriter & out)
{
  const VolumeType::Pointer ct = sources.CtHalf();
  const std::string         input = out.SharedVolume("ct-half", ct);
  VisibilityRayCaster       caster;
  caster.SetVolume(ct);
  caster.SetClassification(ClassifyVolume(TransferFunction::Preset("CT-Angio"), ct, "CT-Angio", "ct-half"));
  VisibilityRequest request;
  VisibilityResult  result;
  const double      ms = MedianMilliseconds([&] { caster.Cast(kView, request, result); });
  const auto        cast = caster.PrepareKernelCast(kView, request);
  WriteKernelCast(out, "visibility-voxel", cast);
  WriteRays(out, "visibility-voxel", result);
  out.Doubles("visibility-voxel-reference", result.voxelVisibility.data(), result.voxelVisibility.size());
  out.Case("visibility-voxel",
           { { "input", input },
             { "rays", std::to_string(result.raysU) },
             { "blocks", std::to_string(cast.blockDistances.size()) },
             { "table", std::to_string(cast.alphaTable.size()) },
             { "total_energy", Exact(result.totalEnergy) },
             { "samples", std::to_string(result.samples) },
             { "cpu_ms", Exact(ms) } });
}

void
MakeBinVisibilityVectors(VectorSources & sources, VectorWriter & out)
{
  const VolumeType::Pointer slab = sources.Ch2Slab();
  const std::string         input = out.SharedVolume("ch2-slab", slab);
  const Classification      cls = ClassifyVolume(TransferFunction::Preset("MR-Brain"), slab, "MR-Brain", "ch2-slab");
  // Two slots: the patient's left half (x index below the middle) and the rest, as a segment mask would.
  const auto                size = slab->GetLargestPossibleRegion().GetSize();
  std::vector<std::uint8_t> slots(slab->GetLargestPossibleRegion().GetNumberOfPixels());
  for (std::size_t v = 0; v < slots.size(); ++v)
    slots[v] = (v % size[0]) < size[0] / 2 ? 1 : 0;
  BinLayout layout = BinLayout::Uniform(cls.scalarMin, cls.scalarMax, 64);
  layout.slotCount = 2;

  VisibilityRayCaster caster;
  caster.SetVolume(slab);
  caster.SetClassification(cls);
  caster.SetBinLayout(layout);
  caster.SetSlots(&slots);
  VisibilityRequest request;
  request.voxelVisibility = false;
  request.binVisibility = true;
  VisibilityResult result;
  const double     ms = MedianMilliseconds([&] { caster.Cast(kView, request, result); });
  const auto       cast = caster.PrepareKernelCast(kView, request);
  WriteKernelCast(out, "visibility-bins", cast);
  WriteRays(out, "visibility-bins", result);
  out.Bytes("visibility-bins-slots", slots.data(), slots.size());
  out.Doubles("visibility-bins-reference", result.binVisibility.data(), result.binVisibility.size());

  // The size-scaled timing: the slab repeated along z to ch2better's 316 slices (the check tiles it the same
  // way), cast with the voxel output as VOMI and AO cast it. Only its parameters and tables are written.
  auto tiled = VolumeType::New();
  auto region = slab->GetLargestPossibleRegion();
  region.SetSize(2, 316);
  tiled->CopyInformation(slab);
  tiled->SetRegions(region);
  tiled->Allocate();
  const std::size_t slice = size[0] * size[1], slabVoxels = slice * size[2];
  for (std::size_t z = 0; z < 316; ++z)
    std::memcpy(
      tiled->GetBufferPointer() + z * slice, slab->GetBufferPointer() + (z % size[2]) * slice, slice * sizeof(float));
  VisibilityRayCaster big;
  big.SetVolume(tiled);
  big.SetClassification(cls);
  const auto bigCast = big.PrepareKernelCast(kView, VisibilityRequest{});
  WriteKernelCast(out, "visibility-ch2better", bigCast);

  // The transfer-function optimiser's cast (coverage e_b and the adjoint's occlusion O_b) on the same slab, bins
  // and slots, with seeded per-bin opacities and signed weights, as an optimiser iteration casts them.
  std::mt19937                           rng(16);
  std::uniform_real_distribution<double> opacity(0.0, 0.2), signedWeight(-1.0, 1.0);
  std::vector<double>                    alpha(layout.BinCount()), weights(layout.BinCount());
  for (int b = 0; b < layout.BinCount(); ++b)
  {
    alpha[b] = b % 7 == 0 ? 0.0 : opacity(rng);
    weights[b] = signedWeight(rng);
  }
  BinVisibilityRayCaster design;
  design.SetVolume(slab);
  design.SetLayout(layout);
  design.SetSlots(&slots);
  BinVisibilityRayCaster::Result designed;
  const double                   designMs = MedianMilliseconds([&] { design.Cast(kView, alpha, designed, &weights); });
  const kernels::BinCastParameters designParameters = design.PrepareKernelCast(kView, 1.0);
  out.Bytes(
    "design-bins-parameters", reinterpret_cast<const std::uint8_t *>(&designParameters), sizeof(designParameters));
  out.Doubles("design-bins-alpha", alpha.data(), alpha.size());
  out.Doubles("design-bins-weights", weights.data(), weights.size());
  out.Doubles("design-bins-coverage", designed.coverage.data(), designed.coverage.size());
  out.Doubles("design-bins-occlusion", designed.occlusion.data(), designed.occlusion.size());
  std::vector<std::uint8_t> tiledSlots(tiled->GetLargestPossibleRegion().GetNumberOfPixels());
  for (std::size_t v = 0; v < tiledSlots.size(); ++v)
    tiledSlots[v] = slots[v % slabVoxels];
  BinVisibilityRayCaster bigDesign;
  bigDesign.SetVolume(tiled);
  bigDesign.SetLayout(layout);
  bigDesign.SetSlots(&tiledSlots);
  const kernels::BinCastParameters bigDesignParameters = bigDesign.PrepareKernelCast(kView, 1.0);
  out.Bytes("design-ch2better-parameters",
            reinterpret_cast<const std::uint8_t *>(&bigDesignParameters),
            sizeof(bigDesignParameters));
  out.Case("design-bins",
           { { "input", input },
             { "slots", "visibility-bins-slots" },
             { "bins", std::to_string(layout.BinCount()) },
             { "energy", Exact(designed.energy) },
             { "maximum_energy", Exact(designed.maximumEnergy) },
             { "samples", std::to_string(designed.samples) },
             { "cpu_ms", Exact(designMs) } });

  out.Case("visibility-bins",
           { { "input", input },
             { "rays", std::to_string(result.raysU) },
             { "blocks", std::to_string(cast.blockDistances.size()) },
             { "table", std::to_string(cast.alphaTable.size()) },
             { "bins", std::to_string(layout.BinCount()) },
             { "total_energy", Exact(result.totalEnergy) },
             { "samples", std::to_string(result.samples) },
             { "slab_voxels", std::to_string(slabVoxels) },
             { "tiled_blocks", std::to_string(bigCast.blockDistances.size()) },
             { "cpu_ms", Exact(ms) } });
}

void
MakeVisibilityVectors(VectorSources & sources, VectorWriter & out)
{
  MakeVoxelVisibilityVectors(sources, out);
  MakeBinVisibilityVectors(sources, out);
}
} // namespace
OBSCURA_DEVICE_VECTORS("visibility", MakeVisibilityVectors);
} // namespace obscura::device
