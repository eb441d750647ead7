// SPDX-License-Identifier: BSD-3-Clause
// What every benchmark program shares: timing, medians, memory figures, the machine line, the quick tables' phantom.
#pragma once
#include "obscuraTestVolumes.h"
#include <algorithm>
#include <chrono>
#include <fstream>
#include <cmath>
#include <cstring>
#include <functional>
#include <iostream>
#include <stdexcept>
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
/** `--quick` after the shared folder: the program's error-against-time tables alone, on QuickPhantom() with few
 * settings (what ctest runs, Testing/Python/test_accuracy_quick.py); the full tables stay the default. */
inline bool
QuickMode(int argc, char ** argv)
{
  return argc > 2 && std::strcmp(argv[2], "--quick") == 0;
}
/** Prints the JSON `tables()` returns (the quick tables), or `<program>: error: <what>` and exit status 1. */
template <class Tables>
int
PrintQuickTables(const char * program, Tables && tables)
{
  try
  {
    std::cout << tables().dump(2) << std::endl;
    return 0;
  }
  catch (const std::exception & e)
  {
    std::cerr << program << ": error: " << e.what() << std::endl;
    return 1;
  }
}
/** The quick tables' volume: an n^3 phantom of 1 mm voxels with what the tables measure: air around a ball
 * (the background AO and the design leave out), oblique layers (a most structured axis for the entropy rate), a
 * dense (60) and a dim (44) blob that occlude the rest. Every edge is a two-voxel ramp, so the intensities between
 * the levels have voxels, as on a scan: otherwise views along the grid axes, which sample voxel centres, never see
 * the bins that oblique views see, and a bin count or a sample position changes the histograms abruptly. */
inline obscura::VolumeType::Pointer
QuickPhantom(int n = 32)
{
  const double c = 0.5 * (n - 1);
  return obscura_test::MakeVolume(n, n, n, 1.0, [=](int x, int y, int z) {
    // 1 inside the sphere, 0 outside, linear over the two voxels across its surface.
    auto inside = [&](double cx, double cy, double cz, double r) {
      return std::clamp(0.5 * (r - std::hypot(x - cx, y - cy, z - cz)) + 0.5, 0.0, 1.0);
    };
    double v = 20 + 8 * std::sin(0.5 * (x + 2 * y + 2 * z) / 3) + 4 * std::cos(0.45 * x - 0.3 * z);
    v += (60 - v) * inside(c + 0.15 * n, c, c - 0.1 * n, 0.16 * n);
    v += (44 - v) * inside(c - 0.18 * n, c + 0.1 * n, c + 0.12 * n, 0.12 * n);
    return float(v * inside(c, c, c, 0.47 * n));
  });
}
} // namespace obscura_bench
