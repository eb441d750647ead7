// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraDeviceMemory_h
#define obscuraDeviceMemory_h
/** \file
 * \brief What a stage's device memory plan found, and the error of a stage that does not fit (the executors',
 * the runners' and the entry points' common words). */
#include <cstddef>
#include <stdexcept>
#include <string>

namespace obscura::kernels
{
/** What a call's device memory plan found (a dry run of its allocations, obscuraPlanningExecutor.h): the peak of
 * the bytes it holds at once, the least peak it can run with (its line passes one row of lines at a time), and the
 * most batches of rows a line pass runs in (1: the whole pass at once). */
struct DeviceMemoryPlan
{
  std::size_t peakBytes = 0;
  std::size_t leastBytes = 0;
  int         batches = 1;
};

/** Thrown before a stage allocates anything when it does not fit in the device's free memory even in batches:
 * the stage, its need (whole, and the least in batches) and the free bytes. */
struct DeviceMemoryShortfall : std::runtime_error
{
  DeviceMemoryShortfall(const std::string & stage, std::size_t need, std::size_t least, std::size_t free)
    : std::runtime_error(stage + ": needs " + std::to_string(need) + " bytes of device memory (" +
                         std::to_string(least) + " in batches), " + std::to_string(free) + " free")
    , stage(stage)
    , needBytes(need)
    , leastBytes(least)
    , freeBytes(free)
  {}
  std::string stage;
  std::size_t needBytes, leastBytes, freeBytes;
};
} // namespace obscura::kernels
#endif
