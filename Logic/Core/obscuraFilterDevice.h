// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraFilterDevice_h
#define obscuraFilterDevice_h
/** \file
 * \brief How an Obscura filter runs on a device: it holds the run's DeviceChoice (obscuraCudaDevice.h, default the
 * CPU); when the choice has kernels, GenerateData() calls the filter's plain-array kernel entry (cuda/) on the
 * whole image instead of the CPU threads. */
#include "obscuraCudaDevice.h"
#include "obscuraEnumNames.h"
#include "obscuraKernelBackend.h"

#include <stdexcept>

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

/** The launch a choice with kernels uses: the GPU, or the CPU-emulated launch (OBSCURA_CUDA_EMULATE=1). */
inline kernels::Backend
KernelBackendOf(const DeviceChoice & device)
{
  return device.emulated ? kernels::Backend::Emulated : kernels::Backend::Device;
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
