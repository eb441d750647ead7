// SPDX-License-Identifier: BSD-3-Clause
// A design job as a user writes it: the importance, divergence and gradient options parsed, the job's numbers
// checked before any volume work.
#include "obscuraTransferFunctionDesignLogic.h"
#include "obscuraError.h"
#include <cmath>
#include <sstream>

namespace obscura
{
namespace
{

std::string
Trim(std::string s)
{
  s.erase(0, s.find_first_not_of(" \t"));
  s.erase(s.find_last_not_of(" \t") + 1);
  return s;
}

std::vector<std::string>
Split(const std::string & text, char c)
{
  std::vector<std::string> out;
  std::istringstream       in(text);
  std::string              item;
  while (std::getline(in, item, c))
    if (!Trim(item).empty())
      out.push_back(Trim(item));
  return out;
}

double
ParseWeight(const std::string & text, const std::string & what, const std::string & item)
{
  std::size_t used = 0;
  double      w = 0.0;
  try
  {
    w = std::stod(text, &used);
  }
  catch (const std::exception &)
  {
    used = 0;
  }
  if (used != text.size() || !std::isfinite(w) || w < 0.0)
    throw Error(what, "'" + item + "': the importance must be a number >= 0");
  return w;
}

} // namespace

std::vector<SegmentImportance>
ParseSegmentImportance(const std::string & text, const std::string & origin)
{
  std::vector<SegmentImportance> out;
  for (const std::string & item : Split(text, ','))
  {
    const std::size_t eq = item.find('=');
    out.push_back({ Trim(item.substr(0, eq)),
                    eq == std::string::npos ? 1.0 : ParseWeight(Trim(item.substr(eq + 1)), origin, item) });
  }
  return out;
}

IntensityImportance
ParseIntensityImportance(const std::string & text, const std::string & origin)
{
  IntensityImportance out;
  for (const std::string & item : Split(text, ','))
  {
    const std::size_t eq = item.find('=');
    if (eq == std::string::npos)
      throw Error(origin, "'" + item + "' is not lo:hi=w or *=w");
    const double      w = ParseWeight(Trim(item.substr(eq + 1)), origin, item);
    const std::string range = Trim(item.substr(0, eq));
    if (range == "*")
    {
      out.rest = w;
      continue;
    }
    const std::size_t          colon = range.find(':');
    IntensityImportance::Range r{ 0, 0, w };
    try
    {
      if (colon == std::string::npos)
        throw std::invalid_argument("no colon");
      std::size_t       u1 = 0, u2 = 0;
      const std::string a = Trim(range.substr(0, colon)), b = Trim(range.substr(colon + 1));
      r.low = std::stod(a, &u1);
      r.high = std::stod(b, &u2);
      if (u1 != a.size() || u2 != b.size() || !(r.low <= r.high))
        throw std::invalid_argument("bad");
    }
    catch (const std::exception &)
    {
      throw Error(origin, "'" + item + "' is not lo:hi=w with lo <= hi");
    }
    out.ranges.push_back(r);
  }
  return out;
}

void
CheckDesignJob(const TransferFunctionDesignJob & job)
{
  if (!(job.beta >= 0.0 && job.beta <= 1.0))
    throw Error("beta", "must lie in [0, 1]");
  if (!(job.threshold > 0.0))
    throw Error("threshold", "must be > 0");
  if (job.maxIterations < 0)
    throw Error("maxIterations", "must be >= 0");
  if (job.bins != 0 && (job.bins < 2 || job.bins > 4096))
    throw Error("bins", std::to_string(job.bins) + " is not 0 (automatic) or 2..4096");
  if (job.gradientBins < 0 || job.gradientBins > 256)
    throw Error("gradientBins", std::to_string(job.gradientBins) + " is not 0 (1D) or 1..256");
  if (job.viewpoint < 0 || job.viewpoint >= job.viewpoints)
    throw Error("viewpoint",
                std::to_string(job.viewpoint) + " is outside the " + std::to_string(job.viewpoints) + " viewpoints");
  if (!job.segments.empty() && job.mask.empty())
    throw Error("segments", "segment importance needs a --mask");
  if (job.raySpacing < 0.0 || job.sampleDistance < 0.0)
    throw Error("raySpacing", "ray spacing and sample distance must be >= 0");
  if (job.focusShare)
    FocusWeight(1.0, 1.0, *job.focusShare); // the share's own checks, before any volume work
  if (!(job.opacityScale == 0.0 || (job.opacityScale >= 1.0 && job.opacityScale <= kMaximumOpacityScale)))
    throw Error("opacityScale",
                FormatNumber(job.opacityScale) + " is not 0 (automatic) or in [1, " +
                  FormatNumber(kMaximumOpacityScale) + "]");
}
} // namespace obscura
