// SPDX-License-Identifier: BSD-3-Clause
// What every benchmark program shares: timing, medians, memory figures, the machine line.
#pragma once
#include <algorithm>
#include <chrono>
#include <fstream>
#include <functional>
#include <string>
#include <sys/stat.h>
#include <vector>

namespace obscura_bench
{
inline double
Median(std::vector<double> v)
{
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : (v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]));
}
inline double
Milliseconds(const std::function<void()> & f)
{
  const auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}
inline double
Seconds(const std::function<void()> & f)
{
  return Milliseconds(f) / 1000.0;
}
/** A memory figure of this process from /proc/self/status in MiB: "VmHWM:" (peak resident set since the last
 * ResetPeak()) or "VmRSS:" (resident now). */
inline double
StatusMiB(const std::string & key)
{
  std::ifstream status("/proc/self/status");
  std::string   line;
  while (std::getline(status, line))
    if (line.rfind(key, 0) == 0)
      return std::stod(line.substr(key.size())) / 1024.0;
  return 0.0;
}
/** Starts a new peak-RSS measurement (Linux clear_refs). */
inline void
ResetPeak()
{
  std::ofstream("/proc/self/clear_refs") << "5";
}
inline std::string
Machine()
{
  std::ifstream cpu("/proc/cpuinfo");
  std::string   line;
  while (std::getline(cpu, line))
    if (line.rfind("model name", 0) == 0)
      return line.substr(line.find(':') + 2);
  return "unknown";
}
inline bool
Exists(const std::string & p)
{
  struct stat st;
  return ::stat(p.c_str(), &st) == 0;
}
} // namespace obscura_bench
