// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraJsonInputs_h
#define obscuraJsonInputs_h
#include "obscuraError.h"
#include "obscuraInputs.h"
#include <glm/vec3.hpp>
#include <nlohmann/json.hpp>
#include <fstream>
#include <string>
#include <vector>

namespace obscura
{
/** \brief What scene and session files share: reading the JSON, resolving paths, and the study entries. */

/** Parses a JSON file; a missing or malformed file is an obscura::Error naming it. */
inline nlohmann::json
ReadJsonFile(const std::string & path, const std::string & what)
{
  std::ifstream in(path);
  if (!in)
    throw Error(path, "cannot open the " + what);
  try
  {
    nlohmann::json j;
    in >> j;
    return j;
  }
  catch (const nlohmann::json::exception & e)
  {
    throw Error(path, std::string("is not valid JSON (") + e.what() + ")");
  }
}

/** The folder of a file ("." for a bare name). */
inline std::string
FolderOf(const std::string & path)
{
  const std::size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? "." : path.substr(0, slash);
}

/** A path relative to `base` unless absolute (or empty). */
inline std::string
ResolvePath(const std::string & base, const std::string & p)
{
  if (p.empty() || p[0] == '/' || base.empty())
    return p;
  return base + "/" + p;
}

/** `n` numbers under `key` of `j` (e.g. a size or a colour); an error names the file and the key. */
inline std::vector<double>
JsonNumbers(const nlohmann::json & j, const char * key, std::size_t n, const std::string & path)
{
  const auto v = j.at(key).get<std::vector<double>>();
  if (v.size() != n)
    throw Error(path, std::string(key) + " needs " + std::to_string(n) + " numbers");
  return v;
}

/** The study entries of a scene or session: name, volume, series, mask {path, segments, contextOpacity} and the
 * transfer function, paths resolved against `base`. */
template <typename TStudy>
void
ReadStudyEntries(const nlohmann::json & j, const std::string & base, TStudy & s)
{
  s.name = j.value("name", s.name);
  s.volume = ResolvePath(base, j.at("volume").get<std::string>());
  s.series = j.value("series", "");
  if (j.contains("mask"))
  {
    s.mask = ResolvePath(base, j["mask"].at("path").get<std::string>());
    s.segments = j["mask"].value("segments", "");
    s.contextOpacity = j["mask"].value("contextOpacity", s.contextOpacity);
  }
  s.transferFunction = j.value("transferFunction", s.transferFunction);
  if (!IsPresetName(s.transferFunction))
    s.transferFunction = ResolvePath(base, s.transferFunction);
}
/** The image entries of a "render" object shared by scenes and sessions: size [w, h] and background [r, g, b]. */
template <typename TStudy>
void
ReadImageEntries(const nlohmann::json & r, const std::string & path, TStudy & s)
{
  if (r.contains("size"))
  {
    const auto sz = JsonNumbers(r, "size", 2, path);
    s.width = int(sz[0]);
    s.height = int(sz[1]);
  }
  if (r.contains("background"))
  {
    const auto b = JsonNumbers(r, "background", 3, path);
    s.background = glm::dvec3(b[0], b[1], b[2]);
  }
}
} // namespace obscura
#endif
