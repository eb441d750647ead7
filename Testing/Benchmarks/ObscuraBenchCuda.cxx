// SPDX-License-Identifier: BSD-3-Clause
/** \file
 * \brief `./obscura bench ObscuraBenchCuda`: each workload that has a CUDA kernel (issue 16), its production CPU path
 * always and, when a GPU answers, the same filter with the device choice on the GPU, side by side in one run, on
 * ch2better (35 M voxels, the goals table), 2 CPU threads, median ms of several runs. The GPU rows time the
 * whole filter call (transfers included); Testing/Device/run.sh times the kernels alone. Without a device the GPU
 * rows say why. JSON on stdout. */
#include "itkCentralDifferenceGradientImageFilter.h"
#include "itkMultiThreaderBase.h"
#include "itkSpatialImportanceImageFilter.h"
#include "itkVolumetricAmbientOcclusionImageFilter.h"
#include "itkVolumetricObscuranceImageFilter.h"
#include "obscuraBenchUtilities.h"
#include "obscuraCudaDevice.h"
#include "obscuraInputs.h"
#include "obscuraScene.h"
#include "obscuraTransferFunctionDesignLogic.h"
#include "obscuraViewpointSphere.h"
#include "obscuraVisibilityChannel.h"
#include "obscuraVolumeIO.h"
#include <nlohmann/json.hpp>
#include <filesystem>
#include <functional>
#include <iostream>

using namespace obscura;
using json = nlohmann::json;
using namespace obscura_bench;

namespace
{
constexpr int kRuns = 3;
/** A run longer than this is not repeated: the CPU's obscurances and 42-viewpoint channel take 15-20 s each. */
constexpr double kRepeatBelowMs = 5000.0;

/** A workload: what it is, and its milliseconds on a device (the CPU path when the choice has no kernels). */
struct Workload
{
  std::string                                 name;
  std::function<double(const DeviceChoice &)> run;
};

template <class TFilter>
double
FilterMs(const VolumeType::Pointer & volume, const DeviceChoice & device, const std::function<void(TFilter *)> & set)
{
  auto filter = TFilter::New();
  filter->SetInput(volume);
  filter->SetDevice(device);
  set(filter);
  return Milliseconds([&] { filter->Update(); });
}

/** The visibility channel of `viewpoints` directions under `cls` (VOMI and AO from the same casts). */
double
ChannelMs(const VolumeType * volume, const Classification & cls, int viewpoints, const DeviceChoice & device)
{
  VisibilityRayCaster caster;
  caster.SetVolume(volume);
  caster.SetClassification(cls);
  caster.SetDevice(device);
  if (viewpoints == 1) // one pass: vis(z|v) of every voxel from one viewpoint, what each channel cast does
    return Milliseconds([&] { caster.Cast({ 0.3, -1.0, 0.2 }, VisibilityRequest{}); });
  VisibilityChannel channel;
  channel.SetCaster(&caster);
  channel.SetViewpoints(ViewpointSphere(viewpoints).Directions());
  return Milliseconds([&] { channel.Compute(ChannelRequest{}); });
}

/** The transfer-function design of ObscuraBenchTransferFunction's goal (ch2 + aal, hippocampus 1, the rest 0.2,
 * 6 viewpoints, threshold 0.001): the optimisation only, its design prepared outside the clock. */
double
DesignMs(const DeviceChoice & device)
{
  const std::string         templates = "/usr/share/mricron/templates";
  TransferFunctionDesignJob job;
  job.volume = templates + "/ch2.nii.gz";
  job.mask = templates + "/aal.nii.gz";
  job.segments = ParseSegmentImportance("Hippocampus_L=1,Hippocampus_R=1,*=0.2", "segments");
  job.device = device;
  auto design = PrepareDesign(job);
  return Milliseconds([&] { OptimiseDesign(*design, job, nullptr, TransferFunction::Ramp(0, 255)); });
}

std::vector<Workload>
Workloads(const std::string & path, const VolumeType::Pointer & volume, const std::string & scratch)
{
  using Gradient = itk::CentralDifferenceGradientImageFilter<VolumeType>;
  using Importance = itk::SpatialImportanceImageFilter<VolumeType, VolumeType>;
  using AO = itk::VolumetricAmbientOcclusionImageFilter<VolumeType>;
  using Obscurance = itk::VolumetricObscuranceImageFilter<VolumeType>;
  auto                 none = [](auto *) {};
  const Classification cls = ClassifyVolume(LoadTransferFunction("MR-Brain"), volume, "MR-Brain", path);
  return {
    { "one visibility pass (vis(z|v), MR-Brain)",
      [=](const DeviceChoice & d) { return ChannelMs(volume, cls, 1, d); } },
    { "VOMI + AO, 42 viewpoints", [=](const DeviceChoice & d) { return ChannelMs(volume, cls, 42, d); } },
    { "obscurances, 162 directions, d_max = 64",
      [=](const DeviceChoice & d) {
        return FilterMs<Obscurance>(volume, d, [](Obscurance * f) {
          f->SetNumberOfDirections(162);
          f->SetMaximumDistance(64.0);
        });
      } },
    { "gradient (the renderer's central differences)",
      [=](const DeviceChoice & d) { return FilterMs<Gradient>(volume, d, none); } },
    { "spatial importance, R = 10",
      [=](const DeviceChoice & d) {
        return FilterMs<Importance>(volume, d, [](Importance * f) { f->SetRadius(10); });
      } },
    { "volumetric AO (CDF reconstruction), R = 10",
      [=](const DeviceChoice & d) { return FilterMs<AO>(volume, d, [](AO * f) { f->SetRadius(10); }); } },
    { "512^2 shaded render (MR-Brain), the scene's render stage",
      [=](const DeviceChoice & d) {
        Scene scene;
        scene.volume = path;
        scene.transferFunction = "MR-Brain";
        scene.shading = true;
        scene.device = d.kernels ? ComputeDevice::Cuda : ComputeDevice::Cpu;
        scene.outputs.image = scratch + "/render.png";
        SceneCache cache;
        cache.volumes[path] = volume;
        for (const auto & st : RunScene(scene, {}, &cache).stages)
          if (st.name == "render")
            return 1000.0 * st.seconds;
        return 0.0;
      } },
    { "transfer-function design to 0.001 (ch2 + aal)", [](const DeviceChoice & d) { return DesignMs(d); } },
  };
}

/** The median of up to kRuns runs (one when the first passes kRepeatBelowMs), and how many ran. */
std::pair<double, int>
MedianMs(const std::function<double()> & f, bool warmUp)
{
  if (warmUp)
    f();
  std::vector<double> ms{ f() };
  while (int(ms.size()) < kRuns && ms.front() < kRepeatBelowMs)
    ms.push_back(f());
  return { Median(ms), int(ms.size()) };
}
} // namespace

int
main(int argc, char ** argv)
{
  itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(2);
  const std::string ch2 = "/usr/share/mricron/templates/ch2better.nii.gz";
  json              out;
  out["machine"] = Machine();
  out["threads"] = 2;
  out["runs"] = "median of " + std::to_string(kRuns) + " runs, one for runs over " +
                std::to_string(int(kRepeatBelowMs / 1000)) + " s";
  if (!Exists(ch2))
  {
    out["skipped"] = ch2 + " is absent (mricron-data)";
    std::cout << out.dump(2) << std::endl;
    return 0;
  }
  const VolumeType::Pointer volume = ReadVolume(ch2);
  out["volume"] = ch2;
  out["voxels"] = volume->GetLargestPossibleRegion().GetNumberOfPixels();
  std::string  reason;
  const bool   gpu = CudaDeviceAvailable(reason) && std::getenv("OBSCURA_CUDA_EMULATE") == nullptr;
  DeviceChoice gpuChoice;
  if (gpu)
    gpuChoice = ResolveComputeDevice(ComputeDevice::Cuda);
  out["gpu"] = gpu ? gpuChoice.label : "none: " + reason;
  const std::string scratch = std::filesystem::temp_directory_path() / "obscura-bench-cuda";
  std::filesystem::create_directories(scratch);
  for (const Workload & w : Workloads(ch2, volume, scratch))
  {
    json row;
    const auto [cpuMs, cpuRuns] = MedianMs([&] { return w.run(DeviceChoice{}); }, false);
    row["cpu_ms"] = cpuMs;
    row["cpu_runs"] = cpuRuns;
    if (gpu)
    {
      const auto [gpuMs, gpuRuns] = MedianMs([&] { return w.run(gpuChoice); }, true);
      row["gpu_ms"] = gpuMs;
      row["gpu_runs"] = gpuRuns;
      row["cpu_over_gpu"] = cpuMs / gpuMs;
    }
    else
      row["gpu_ms"] = nullptr;
    out["workloads"][w.name] = row;
  }
  std::filesystem::remove_all(scratch);
  (void)argc;
  (void)argv;
  std::cout << out.dump(2) << std::endl;
  return 0;
}
