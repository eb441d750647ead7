// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraFilterDevice_h
#define obscuraFilterDevice_h
/** \file
 * \brief How an Obscura filter runs on a device: it holds the run's DeviceChoice (obscuraCudaDevice.h, default the
 * CPU); when the choice has kernels, GenerateData() calls the filter's plain-array kernel entry (cuda/) on the
 * whole image instead of the CPU threads. */
#include "obscuraCudaDevice.h"
#include "obscuraDeviceContext.h"
#include "obscuraDeviceMemory.h"
#include "obscuraEnumNames.h"
#include "obscuraKernelBackend.h"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <vector>

namespace obscura
{
template <>
struct EnumNames<ComputeDevice>
{
  static constexpr EnumName<ComputeDevice> entries[] = { { ComputeDevice::Auto, "auto" },
                                                         { ComputeDevice::Cpu, "cpu" },
                                                         { ComputeDevice::Cuda, "cuda" } };
};

/** Parses "auto", "cpu" or "cuda"; throws std::invalid_argument("<what>: ...") naming the text otherwise (a
 * scene or session file adds its path). */
inline ComputeDevice
ParseComputeDevice(const std::string & text, const std::string & what = "--device")
{
  for (const EnumName<ComputeDevice> & e : EnumNames<ComputeDevice>::entries)
    if (text == e.name)
      return e.value;
  throw std::invalid_argument(what + ": '" + text + "' is not a device (" + ListOfNames<ComputeDevice>() + ")");
}
inline const char *
ToString(ComputeDevice device)
{
  return NameOf(device);
}

/** The launch a choice with kernels uses: the GPU, or the CPU-emulated launch (OBSCURA_CUDA_EMULATE=1), with the
 * choice's device context. */
inline kernels::Backend
KernelBackendOf(const DeviceChoice & device)
{
  return { device.emulated ? kernels::Backend::Emulated : kernels::Backend::Device, device.context.get() };
}

/** \brief Keeps an image's buffer on the device of a choice's scene or session (its device context, when it has
 * one) while the keep lives: every later stage reuses the one upload. The holder keeps the image unchanged
 * meanwhile; the device copy is freed with the keep, unless the context kept that buffer before (a session's
 * volume, which a scene of the session reads from its cache). */
class DeviceKeep
{
public:
  DeviceKeep() = default;
  DeviceKeep(const DeviceKeep &) = delete;
  DeviceKeep &
  operator=(const DeviceKeep &) = delete;
  ~DeviceKeep() { Reset(); }

  template <class TImage>
  void
  Keep(const DeviceChoice & device, const TImage * image)
  {
    if (image)
      Keep(device,
           image->GetBufferPointer(),
           image->GetLargestPossibleRegion().GetNumberOfPixels() * sizeof(*image->GetBufferPointer()));
    else
      Reset();
  }
  void
  Keep(const DeviceChoice & device, const void * host, std::size_t bytes)
  {
    Reset();
    if (!device.context || !host || bytes == 0 || device.context->Find(host, bytes))
      return;
    device.context->Keep(host, bytes);
    m_Context = device.context;
    m_Host = host;
  }
  void
  Reset()
  {
    if (m_Context)
      m_Context->Forget(m_Host);
    m_Context.reset();
    m_Host = nullptr;
  }

private:
  std::shared_ptr<kernels::DeviceContext> m_Context;
  const void *                            m_Host = nullptr;
};

/** A device context for a choice with kernels (none for the CPU): the one of a scene or session. */
inline std::shared_ptr<kernels::DeviceContext>
DeviceContextFor(const DeviceChoice & device)
{
  return device.kernels ? std::make_shared<kernels::DeviceContext>() : nullptr;
}

/** \p device with a device context: its own (a scene's or session's), else a new one for the caller's stages;
 * none for the CPU. */
inline DeviceChoice
WithDeviceContext(DeviceChoice device)
{
  if (!device.context)
    device.context = DeviceContextFor(device);
  return device;
}

/** The host-to-device copies of the inputs a context kept, for a report: "1 (16777216 bytes)". */
inline std::string
DeviceUploadsInWords(const kernels::DeviceContext & context)
{
  return std::to_string(context.Uploads()) + " (" + std::to_string(context.UploadedBytes()) + " bytes)";
}

/** What ran a stage on the CPU: "CPU", with `notice` (why, when the kernels gave way), under the run's request. */
inline DeviceChoice
CpuChoice(const DeviceChoice & run, const std::string & notice = {})
{
  DeviceChoice cpu;
  cpu.label = CpuLabel();
  cpu.notice = notice;
  cpu.requested = run.requested;
  cpu.fallbacks = run.fallbacks;
  return cpu;
}

/** \brief The one switch between a stage's kernel path and its CPU path; returns what ran it.
 *
 * Without kernels in `device`, runs `cpuPath` and returns `device` as it is (its label and any resolution notice).
 * With kernels, runs `kernelPath`; when it throws a std::exception, a CUDA error or a kernel limit
 * (kernels::KernelLimit):
 * - under `auto` (DeviceChoice::FallsBack) it runs `cpuPath`, which must write every output afresh (what the
 *   kernels wrote is discarded), and returns the CPU with the one-line notice "<stage>: CUDA failed (<what>); ran
 *   on the CPU" (or "<stage>: <limit>; ran on the CPU"), also added to the run's DeviceChoice::fallbacks;
 * - otherwise (`cuda`) it throws std::runtime_error("<stage>: CUDA failed (<what>)"), one line (a limit names
 *   `--device auto` or `cpu`).
 * A CUDA error (not a limit, not a plan that finds too little free memory: both depend on the stage's size) marks
 * the device failed for the run (DeviceFallbacks::DeviceFailed): under `auto` every later stage runs `cpuPath` at
 * once, with "<stage>: the device failed earlier (<first failure>); ran on the CPU", so that a lost device is not
 * tried again viewpoint after viewpoint. The outputs after a fallback are the CPU path's bytes. */
template <class KernelPath, class CpuPath>
DeviceChoice
RunKernelsOrCpu(const DeviceChoice & device, const std::string & stage, KernelPath && kernelPath, CpuPath && cpuPath)
{
  if (!device.kernels)
  {
    cpuPath();
    return device.label.empty() ? CpuChoice(device, device.notice) : device;
  }
  const std::string failedEarlier =
    device.FallsBack() && device.fallbacks ? device.fallbacks->DeviceFailure() : std::string();
  if (!failedEarlier.empty())
  {
    const DeviceChoice cpu =
      CpuChoice(device, stage + ": the device failed earlier (" + failedEarlier + "); ran on the CPU");
    device.fallbacks->Add(cpu.notice);
    cpuPath();
    return cpu;
  }
  auto        firstLine = [](const char * what) { return std::string(what).substr(0, std::string(what).find('\n')); };
  std::string why;
  bool        limit = false, deviceFailed = false;
  try
  {
    kernelPath();
    return device;
  }
  catch (const kernels::KernelLimit & e)
  {
    why = stage + ": " + firstLine(e.what());
    limit = true;
  }
  catch (const kernels::DeviceMemoryShortfall & e)
  {
    why = stage + ": CUDA failed (" + firstLine(e.what()) + ")";
  }
  catch (const std::exception & e)
  {
    why = stage + ": CUDA failed (" + firstLine(e.what()) + ")";
    deviceFailed = true;
  }
  if (!device.FallsBack())
    throw std::runtime_error(limit ? why + " (--device auto or cpu runs it on the CPU)" : why);
  const DeviceChoice cpu = CpuChoice(device, why + "; ran on the CPU");
  if (device.fallbacks)
  {
    device.fallbacks->Add(cpu.notice);
    if (deviceFailed)
      device.fallbacks->DeviceFailed(why);
  }
  cpuPath();
  return cpu;
}

/** The run's device for a report: its label, auto's resolution notice and each distinct fallback of its stages,
 * "CPU (device auto: no CUDA device ...)", "CUDA (...) (render: CUDA failed (...); ran on the CPU)". */
inline std::string
DeviceSummary(const DeviceChoice & run)
{
  std::vector<std::string> notes;
  if (!run.notice.empty())
    notes.push_back(run.notice);
  if (run.fallbacks)
    for (const std::string & n : run.fallbacks->Notices())
      if (std::find(notes.begin(), notes.end(), n) == notes.end())
        notes.push_back(n);
  std::string text = run.label.empty() ? CpuLabel() : run.label;
  for (std::size_t i = 0; i < notes.size(); ++i)
    text += (i == 0 ? " (" : "; ") + notes[i];
  return notes.empty() ? text : text + ")";
}

/** The grid fields every kernel entry takes, from an ITK image: extent, spacing, direction (row-major). */
template <class TImage, class TGrid>
void
CopyGridInto(const TImage * image, TGrid & grid)
{
  const auto size = image->GetLargestPossibleRegion().GetSize();
  grid.extent = { static_cast<int>(size[0]), static_cast<int>(size[1]), static_cast<int>(size[2]) };
  for (unsigned int i = 0; i < 3; ++i)
  {
    grid.spacing[i] = image->GetSpacing()[i];
    for (unsigned int j = 0; j < 3; ++j)
      grid.direction[3 * i + j] = image->GetDirection()[i][j];
  }
}
} // namespace obscura
#endif
