// SPDX-License-Identifier: BSD-3-Clause
/** \file
 * \brief obscura-kernel-check: runs every kernel (or the cases named) on the chosen backend over the test vectors
 * the CPU build made, compares each output with the CPU reference, times it, and writes one JSON object.
 *
 *   obscura-kernel-check --vectors DIR [--backend emulated|device] [--runs N] [--json FILE] [--list] [CASE...]
 *
 * The vectors' STAMP file names the kernel sources' checksum of the build that made them (obscuraKernelStamp.h);
 * vectors made by other kernels are refused. Each case's time at ch2better size is set beside its goal on one
 * H100 (issue 16's table) where the table has one.
 *
 * Exit status: 0 when every case passes, 1 when one fails or cannot run, 2 on a bad command line or stale vectors,
 * 77 (ctest's SKIP) when the device is asked for and this build or machine has none. */
#include "obscuraCheckSupport.h"
#include "obscuraCudaDevice.h"
#include "obscuraKernelStamp.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>

namespace
{
std::string
Quoted(const std::string & s)
{
  std::string out = "\"";
  for (char c : s)
  {
    if (c == '"' || c == '\\')
      out += '\\';
    out += c == '\n' ? ' ' : c;
  }
  return out + "\"";
}

double
Median(std::vector<double> v)
{
  if (v.empty())
    return 0.0;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

/** What the command line asks. */
struct Options
{
  obscura::check::CheckContext context;
  std::string                  json;
  std::vector<std::string>     only; ///< the cases named (empty: every case)
  bool                         list = false;
};

/** Reads the command line into \a o; 0, or exit status 2 after the message for a bad one. */
int
ParseArguments(int argc, char ** argv, Options & o)
{
  using obscura::check::Backend;
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    auto              value = [&]() -> std::string {
      if (i + 1 >= argc)
      {
        std::cerr << "obscura-kernel-check: " << a << " needs a value\n";
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--vectors")
      o.context.vectors = value();
    else if (a == "--backend")
    {
      const std::string b = value();
      if (b != "emulated" && b != "device")
      {
        std::cerr << "obscura-kernel-check: --backend: '" << b << "' is not emulated or device\n";
        return 2;
      }
      o.context.backend = b == "device" ? Backend::Device : Backend::Emulated;
    }
    else if (a == "--runs")
      o.context.runs = std::max(1, std::atoi(value().c_str()));
    else if (a == "--json")
      o.json = value();
    else if (a == "--list")
      o.list = true;
    else if (!a.empty() && a[0] == '-')
    {
      std::cerr << "obscura-kernel-check: unknown option " << a << "\n";
      return 2;
    }
    else
      o.only.push_back(a);
  }
  return 0;
}

/** The vectors' STAMP ("kernels=<checksum>", "commit=<what made them>"): "" when its checksum is this build's,
 * else the one-line reason to refuse them. */
std::string
StaleVectors(const std::string & folder, std::string & commit)
{
  std::ifstream stamp(folder + "/STAMP");
  std::string   line, kernels;
  while (std::getline(stamp, line))
    if (line.rfind("kernels=", 0) == 0)
      kernels = line.substr(8);
    else if (line.rfind("commit=", 0) == 0)
      commit = line.substr(7);
  const std::string remake = "; remake them with ./obscura device-vectors";
  if (kernels.empty())
    return folder + "/STAMP: missing or without a kernels checksum (vectors of an older or unfinished run)" + remake;
  if (kernels != obscura::KernelSourceChecksum())
    return folder + ": made by other kernels (commit " + (commit.empty() ? "unknown" : commit) + ", checksum " +
           kernels.substr(0, 12) + "; this build " + std::string(obscura::KernelSourceChecksum()).substr(0, 12) + ")" +
           remake;
  return "";
}

/** Issue 16's goals on one H100, for the cases timed at ch2better size (`kernel_ms_ch2better`): 0 where the
 * table has no row for the case. */
double
GoalMs(const std::string & name)
{
  static const std::map<std::string, double> goals = { { "visibility-voxel", 10.0 },  // one visibility pass
                                                       { "obscurance", 1000.0 },      // 162 directions
                                                       { "spatial-importance", 5.0 }, // R = 10
                                                       { "ao-cdf", 10.0 },            // volumetric AO, R = 10
                                                       { "render-shaded", 10.0 } };   // 512^2 shaded render
  const auto                                 it = goals.find(name);
  return it == goals.end() ? 0.0 : it->second;
}

/** Runs one case; an exception is its failure. */
obscura::check::CaseResult
RunCase(obscura::check::CheckFunction function, const obscura::check::CheckContext & context)
{
  obscura::check::CaseResult r;
  try
  {
    r = function(context);
  }
  catch (const std::exception & e)
  {
    r.pass = false;
    r.detail = std::string("error: ") + e.what();
  }
  return r;
}

/** One case's line on the console and its object in the JSON \a out. */
void
ReportCase(const std::string & name, const obscura::check::CaseResult & r, bool firstCase, std::ostream & out)
{
  std::cout << (r.pass ? "PASS " : "FAIL ") << name << ": " << r.detail;
  if (!r.kernelMs.empty())
    std::cout << "; kernel " << Median(r.kernelMs) << " ms (median of " << r.kernelMs.size() << "), CPU path "
              << r.cpuMs << " ms";
  std::cout << "\n";
  out << (firstCase ? "\n" : ",\n") << "    {\"name\": " << Quoted(name)
      << ", \"pass\": " << (r.pass ? "true" : "false") << ", \"detail\": " << Quoted(r.detail)
      << ", \"max_abs_error\": " << r.maxAbsError << ", \"bound\": " << r.bound
      << ", \"kernel_ms_median\": " << Median(r.kernelMs) << ", \"kernel_ms\": [";
  for (std::size_t k = 0; k < r.kernelMs.size(); ++k)
    out << (k ? ", " : "") << r.kernelMs[k];
  out << "], \"cpu_ms\": " << r.cpuMs;
  for (const auto & [key, value] : r.extra)
    out << ", " << Quoted(key) << ": " << value;
  const auto   big = r.extra.find("kernel_ms_ch2better");
  const double goal = GoalMs(name);
  if (goal > 0.0 && big != r.extra.end())
  {
    const bool meets = std::stod(big->second) < goal;
    out << ", \"goal_ms_ch2better\": " << goal << ", \"meets_goal\": " << (meets ? "true" : "false");
    std::cout << "  at ch2better size " << big->second << " ms, goal < " << goal
              << " ms: " << (meets ? "met" : "not met") << "\n";
  }
  out << "}";
}

/** Writes \a text to \a path through a temporary file, so a reader never sees half a file; false on failure. */
bool
WriteWhole(const std::string & path, const std::string & text)
{
  const std::string partial = path + ".partial";
  std::ofstream     file(partial);
  file << text;
  file.close();
  return file && std::rename(partial.c_str(), path.c_str()) == 0;
}
} // namespace

int
main(int argc, char ** argv)
{
  using namespace obscura::check;
  Options o;
  if (const int status = ParseArguments(argc, argv, o); status != 0)
    return status;
  CheckContext & context = o.context;
  const auto &   checks = RegisteredChecks();
  if (o.list)
  {
    for (const auto & [name, f] : checks)
      std::cout << name << "\n";
    return 0;
  }
  for (const std::string & name : o.only)
    if (std::none_of(checks.begin(), checks.end(), [&](const auto & c) { return c.first == name; }))
    {
      std::cerr << "obscura-kernel-check: no case '" << name << "' (--list shows them)\n";
      return 2;
    }
  if (context.vectors.empty())
  {
    std::cerr << "obscura-kernel-check: --vectors DIR is required\n";
    return 2;
  }
  if (std::ifstream missing(context.vectors + "/MISSING-DATA"); missing)
  {
    std::string why;
    std::getline(missing, why);
    std::cout << "obscura-kernel-check: SKIP: " << why << "\n";
    return 77;
  }
  std::string commit;
  if (const std::string stale = StaleVectors(context.vectors, commit); !stale.empty())
  {
    std::cerr << "obscura-kernel-check: " << stale << "\n";
    return 2;
  }
  std::string device = "CPU-emulated launch";
  if (context.backend == Backend::Device)
  {
    std::string reason;
    if (!obscura::CudaDeviceAvailable(reason))
    {
      std::cout << "obscura-kernel-check: SKIP: " << reason << "\n";
      return 77;
    }
    device = obscura::CudaDeviceName();
  }

  std::ostringstream out;
  out << std::setprecision(9)
      << "{\n  \"backend\": " << Quoted(context.backend == Backend::Device ? "device" : "emulated")
      << ",\n  \"device\": " << Quoted(device) << ",\n  \"vectors_commit\": " << Quoted(commit)
      << ",\n  \"kernels_checksum\": " << Quoted(obscura::KernelSourceChecksum()) << ",\n  \"runs\": " << context.runs
      << ",\n  \"cases\": [";
  bool allPass = true, firstCase = true;
  for (const auto & [name, function] : checks)
  {
    if (!o.only.empty() && std::find(o.only.begin(), o.only.end(), name) == o.only.end())
      continue;
    const CaseResult r = RunCase(function, context);
    allPass = allPass && r.pass;
    ReportCase(name, r, firstCase, out);
    firstCase = false;
  }
  out << "\n  ],\n  \"all_pass\": " << (allPass ? "true" : "false") << "\n}\n";
  if (!o.json.empty() && !WriteWhole(o.json, out.str()))
  {
    std::cerr << "obscura-kernel-check: " << o.json << ": cannot write\n";
    return 1;
  }
  return allPass ? 0 : 1;
}
