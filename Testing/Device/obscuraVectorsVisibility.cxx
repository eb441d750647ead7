/** \file
 * \brief Vectors of the visibility ray caster kernel: the production caster (obscura::VisibilityRayCaster on the
 * CPU) on CT_AVM at half resolution (vis(z|v) per voxel, CT-Angio) and on the ch2better slab (vis(b|v) over 64
 * intensity bins times two slots, MR-Brain), with the kernel's parameters and host tables for each cast, and those
 * of the slab tiled along z to ch2better's 316 slices for the size-scaled timing. */
#include "itkImageRegionIterator.h"
#include "obscuraDeviceVectors.h"
#include "obscuraInputs.h"
#include "obscuraVisibilityRayCaster.h"

#include <cstring>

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
