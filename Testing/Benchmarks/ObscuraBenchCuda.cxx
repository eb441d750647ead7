/** \file
 * \brief `./obscura bench ObscuraBenchCuda`: each workload that has a CUDA kernel (issue 16), its production CPU path
 * always and, when a GPU answers, the same filter with the device choice on the GPU, side by side in one run, on
 * ch2better (35 M voxels, the goals table), 2 CPU threads, median ms of several runs. The GPU rows time the
 * whole filter call (transfers included); Testing/Device/run.sh times the kernels alone. Without a device the GPU
 * rows say why. JSON on stdout. */
#include "itkCentralDifferenceGradientImageFilter.h"
#include "itkMultiThreaderBase.h"
#include "obscuraBenchUtilities.h"
#include "obscuraCudaDevice.h"
#include "obscuraVolumeIO.h"
#include <nlohmann/json.hpp>
#include <functional>
#include <iostream>

using namespace obscura;
using json = nlohmann::json;
using namespace obscura_bench;

namespace
{
constexpr int kRuns = 3;

/** A workload: what it is, and how to run it on a device choice. */
struct Workload
{
  std::string                               name;
  std::function<void(const DeviceChoice &)> run;
};

std::vector<Workload>
Workloads(const VolumeType::Pointer & volume)
{
  return {
    { "gradient (renderer's central differences)",
      [volume](const DeviceChoice & device) {
        auto filter = itk::CentralDifferenceGradientImageFilter<VolumeType>::New();
        filter->SetInput(volume);
        filter->SetDevice(device);
        filter->Update();
      } },
  };
}

double
MedianMs(const std::function<void()> & f, bool warmUp)
{
  if (warmUp)
    f();
  std::vector<double> ms;
  for (int r = 0; r < kRuns; ++r)
    ms.push_back(Milliseconds(f));
  return Median(ms);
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
  out["runs"] = kRuns;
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
  for (const Workload & w : Workloads(volume))
  {
    json row;
    row["cpu_ms"] = MedianMs([&] { w.run(DeviceChoice{}); }, false);
    if (gpu)
    {
      row["gpu_ms"] = MedianMs([&] { w.run(gpuChoice); }, true);
      row["cpu_over_gpu"] = row["cpu_ms"].get<double>() / row["gpu_ms"].get<double>();
    }
    else
      row["gpu_ms"] = nullptr;
    out["workloads"][w.name] = row;
  }
  (void)argc;
  (void)argv;
  std::cout << out.dump(2) << std::endl;
  return 0;
}
