// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraCheckSupport_h
#define obscuraCheckSupport_h
/** \file
 * \brief The kernel check's plumbing (plain C++, no ITK): reading the test vectors the CPU build made
 * (Testing/Device/ObscuraMakeDeviceVectors), comparing a kernel's output with the CPU reference, timing it, and the
 * registry every family's check file adds its cases to.
 *
 * A vector folder holds raw arrays (`<name>.f32`, `<name>.u8`, `<name>.u32`, `<name>.f64`, little-endian, buffer
 * order), a volume's grid beside it (`<name>.grid`: "extent X Y Z", "spacing a b c", "direction 9 numbers") and one
 * `<case>.case` per case: `key=value` lines, the parameters the reference was made with and `cpu_ms`, the
 * production CPU path's time when it was made. */
#include "obscuraKernelBackend.h"
#include "obscuraKernelCompare.h"
#include "obscuraKernelLaunch.h"

#include <cmath>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace obscura::check
{
using kernels::Backend;
using kernels::Extent3;

/** A volume on its grid. */
struct Grid
{
  Extent3 extent;
  double  spacing[3] = { 1, 1, 1 };
  double  direction[9] = { 1, 0, 0, 0, 1, 0, 0, 0, 1 };
  double  origin[3] = { 0, 0, 0 };
};

/** One case's parameters (its .case file). Get() throws naming the case and the missing key. */
struct CaseFile
{
  std::string                        name;
  std::map<std::string, std::string> values;
  std::string
  Get(const std::string & key) const;
  double
  Number(const std::string & key) const;
  int
  Integer(const std::string & key) const;
  std::vector<double>
  Numbers(const std::string & key) const; ///< comma-separated
};

/** What a case reports: whether it passed, how far the kernel was from the reference, and its times. */
struct CaseResult
{
  bool                               pass = false;
  std::string                        detail; ///< one line: the comparison and its bound
  double                             maxAbsError = 0.0;
  double                             bound = 0.0; ///< the stated bound (0: bit-identical)
  std::vector<double>                kernelMs;    ///< the timed runs (after one warm-up on the device)
  double                             cpuMs = 0.0; ///< the production CPU path, from the .case file
  std::map<std::string, std::string> extra;       ///< further numbers for the JSON (e.g. "voxels")
};

/** What a case is given: the folder, the backend, how many timed runs. */
struct CheckContext
{
  std::string vectors;
  Backend     backend = Backend::Emulated;
  int         runs = 1;
  CaseFile
  Case(const std::string & name) const;
  std::vector<float>
  Floats(const std::string & name, std::size_t count) const;
  std::vector<std::uint8_t>
  Bytes(const std::string & name, std::size_t count) const;
  std::vector<std::uint32_t>
  Words(const std::string & name, std::size_t count) const;
  std::vector<double>
  Doubles(const std::string & name, std::size_t count) const;
  Grid
  ReadGrid(const std::string & name) const;
  /** Calls `run(timing)` once as a warm-up, then `runs` times, and returns each timed run's kernel time. */
  std::vector<double>
  Time(const std::function<void(kernels::KernelTiming &)> & run) const;
};

using kernels::MaxAbsDifference; // obscuraKernelCompare.h, shared with the self-check
/** Fills `r` from a comparison: pass when maxAbs <= bound; `what` names the output in the detail line. */
void
Judge(CaseResult & r, const std::string & what, double maxAbs, double bound);

using CheckFunction = CaseResult (*)(const CheckContext &);
/** Adds a case to the registry (at static initialisation, through OBSCURA_KERNEL_CHECK). */
bool
RegisterCheck(const char * name, CheckFunction function);
const std::vector<std::pair<std::string, CheckFunction>> &
RegisteredChecks();
} // namespace obscura::check

/** Registers `function` as the check case `name` (one line in each family's check file). */
#define OBSCURA_KERNEL_CHECK(name, function)                                                                           \
  static const bool obscuraCheckRegistered_##function = ::obscura::check::RegisterCheck(name, function)
#endif
