// SPDX-License-Identifier: BSD-3-Clause
// What the tests of the emulated device share: an environment variable set for a scope (the device choice reads
// OBSCURA_CUDA_EMULATE), and a fixture that clears the injected faults and the counters around each test.
#pragma once
#include "obscuraEmulatedExecutor.h"
#include <gtest/gtest.h>
#include <cstdlib>
#include <string>
#include <utility>

namespace obscura_test
{
/** Sets an environment variable for one scope. */
struct ScopedEnvironment
{
  std::string name;
  ScopedEnvironment(std::string n, const char * value)
    : name(std::move(n))
  {
    setenv(name.c_str(), value, 1);
  }
  ~ScopedEnvironment() { unsetenv(name.c_str()); }
};

/** Faults set for one test and cleared after it, whatever it asserts; the counters start from zero. */
class EmulatedDeviceTest : public ::testing::Test
{
protected:
  void
  SetUp() override
  {
    obscura::kernels::EmulatedDeviceFaults() = obscura::kernels::EmulatedFaults{};
    obscura::kernels::EmulatedDeviceCounters().Reset();
  }
  void
  TearDown() override
  {
    obscura::kernels::EmulatedDeviceFaults() = obscura::kernels::EmulatedFaults{};
  }
};
} // namespace obscura_test
