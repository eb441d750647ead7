// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraCheckSupport.h"

#include <algorithm>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace obscura::check
{
namespace
{
template <class T>
std::vector<T>
ReadArray(const std::string & path, std::size_t count)
{
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw std::runtime_error(path + ": cannot open the test vector (run ./obscura device-vectors first)");
  std::vector<T> v(count);
  in.read(reinterpret_cast<char *>(v.data()), static_cast<std::streamsize>(count * sizeof(T)));
  if (in.gcount() != static_cast<std::streamsize>(count * sizeof(T)) || in.peek() != EOF)
    throw std::runtime_error(path + ": holds other than " + std::to_string(count) + " values");
  return v;
}
} // namespace

std::string
CaseFile::Get(const std::string & key) const
{
  const auto it = values.find(key);
  if (it == values.end())
    throw std::runtime_error(name + ".case: no '" + key + "'");
  return it->second;
}

double
CaseFile::Number(const std::string & key) const
{
  return std::stod(Get(key));
}

int
CaseFile::Integer(const std::string & key) const
{
  return std::stoi(Get(key));
}

std::vector<double>
CaseFile::Numbers(const std::string & key) const
{
  std::vector<double> out;
  std::stringstream   s(Get(key));
  for (std::string item; std::getline(s, item, ',');)
    out.push_back(std::stod(item));
  return out;
}

CaseFile
CheckContext::Case(const std::string & name) const
{
  const std::string path = vectors + "/" + name + ".case";
  std::ifstream     in(path);
  if (!in)
    throw std::runtime_error(path + ": cannot open the case (run ./obscura device-vectors first)");
  CaseFile c;
  c.name = name;
  for (std::string line; std::getline(in, line);)
    if (const auto eq = line.find('='); eq != std::string::npos)
      c.values[line.substr(0, eq)] = line.substr(eq + 1);
  return c;
}

std::vector<float>
CheckContext::Floats(const std::string & name, std::size_t count) const
{
  return ReadArray<float>(vectors + "/" + name + ".f32", count);
}
std::vector<std::uint8_t>
CheckContext::Bytes(const std::string & name, std::size_t count) const
{
  return ReadArray<std::uint8_t>(vectors + "/" + name + ".u8", count);
}
std::vector<std::uint32_t>
CheckContext::Words(const std::string & name, std::size_t count) const
{
  return ReadArray<std::uint32_t>(vectors + "/" + name + ".u32", count);
}
std::vector<double>
CheckContext::Doubles(const std::string & name, std::size_t count) const
{
  return ReadArray<double>(vectors + "/" + name + ".f64", count);
}

Grid
CheckContext::ReadGrid(const std::string & name) const
{
  const std::string path = vectors + "/" + name + ".grid";
  std::ifstream     in(path);
  if (!in)
    throw std::runtime_error(path + ": cannot open the grid (run ./obscura device-vectors first)");
  Grid g;
  for (std::string key; in >> key;)
  {
    if (key == "extent")
      in >> g.extent.x >> g.extent.y >> g.extent.z;
    else if (key == "spacing")
      in >> g.spacing[0] >> g.spacing[1] >> g.spacing[2];
    else if (key == "origin")
      in >> g.origin[0] >> g.origin[1] >> g.origin[2];
    else if (key == "direction")
      for (double & d : g.direction)
        in >> d;
    else
      throw std::runtime_error(path + ": unknown key '" + key + "'");
  }
  if (!in.eof() || g.extent.Count() == 0)
    throw std::runtime_error(path + ": not a grid");
  return g;
}

std::vector<double>
CheckContext::Time(const std::function<void(kernels::KernelTiming &)> & run) const
{
  kernels::KernelTiming warmUp;
  if (backend == Backend::Device)
    run(warmUp); // first launches pay for module loading and allocation
  std::vector<double> ms;
  for (int r = 0; r < std::max(1, runs); ++r)
  {
    kernels::KernelTiming t;
    run(t);
    ms.push_back(t.kernelMs);
  }
  return ms;
}

void
Judge(CaseResult & r, const std::string & what, double maxAbs, double bound)
{
  r.maxAbsError = std::max(r.maxAbsError, maxAbs);
  r.bound = std::max(r.bound, bound);
  const bool         pass = maxAbs <= bound;
  std::ostringstream line;
  line << what << ": max |kernel - CPU| = " << maxAbs << (bound == 0.0 ? " (bit-identical required)" : "")
       << (bound > 0.0 ? " (bound " + std::to_string(bound) + ")" : "");
  const bool first = r.detail.empty(); // a case passes when every output it judged is within its bound
  r.detail += (first ? "" : "; ") + line.str();
  r.pass = (first || r.pass) && pass;
}

static std::vector<std::pair<std::string, CheckFunction>> &
Registry()
{
  static std::vector<std::pair<std::string, CheckFunction>> checks;
  return checks;
}

bool
RegisterCheck(const char * name, CheckFunction function)
{
  Registry().emplace_back(name, function);
  return true;
}

const std::vector<std::pair<std::string, CheckFunction>> &
RegisteredChecks()
{
  auto & r = Registry();
  std::sort(r.begin(), r.end(), [](const auto & a, const auto & b) { return a.first < b.first; });
  return r;
}
} // namespace obscura::check
