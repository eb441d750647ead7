// SPDX-License-Identifier: BSD-3-Clause
// A session's checks, its JSON file (every choice becomes its enum here, where the file enters) and the session on
// a user's own study.
#include "obscuraFilterDevice.h"
#include "obscuraSessionRun.h"
#include "obscuraError.h"
#include "obscuraInputs.h"
#include "obscuraJsonInputs.h"
#include "obscuraViewpointSphere.h"
#include <nlohmann/json.hpp>
#include <filesystem>
#include <set>

namespace obscura
{
using json = nlohmann::json;

void
Session::Validate(const std::string & origin) const
{
  if (volume.empty())
    throw Error(origin, "no input volume given");
  if (!ViewpointSphere::IsValidCount(viewpoints) || !ViewpointSphere::IsValidCount(obscurance.directions))
    throw Error(origin, "viewpoints and obscurance directions must be 12, 42, 162, 642 or 2562");
  std::set<std::string> names;
  for (const Render & r : renders)
  {
    if (r.name.empty() || r.name.find_first_not_of(
                            "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789-_") != std::string::npos)
      throw Error(origin, "render names must be letters, digits, '-' or '_', not '" + r.name + "'");
    if (!names.insert(r.name).second)
      throw Error(origin, "two renders are named '" + r.name + "'");
    if (r.effect == RenderEffect::MaskFocus && mask.empty())
      throw Error(origin, "render '" + r.name + "': maskFocus needs a mask");
    if (r.turntable != 0 && (r.turntable < 2 || r.turntable > 360 || r.effect == RenderEffect::Exploded))
      throw Error(origin, "render '" + r.name + "': turntable must be 2..360 frames of a render that is not exploded");
    if (!(r.depthCue >= 0.0 && r.depthCue <= 1.0) || (r.depthCue > 0.0 && r.effect == RenderEffect::Exploded))
      throw Error(origin,
                  "render '" + r.name + "': depthCue must be in [0, 1] (0: off), of a render that is not exploded");
  }
  if (!(contextOpacity >= 0.0 && contextOpacity <= 1.0))
    throw Error(origin, "contextOpacity must be in [0, 1]");
  if (!segments.empty() && mask.empty())
    throw Error(origin, "segments are given without a mask");
  if (!(obscurance.dmax >= 0.0))
    throw Error(origin, "obscurance dmax must not be negative (0: from the object's size)");
  if (!(obscurance.high >= 0.0 && obscurance.high <= 1.0))
    throw Error(origin, "obscurance high must be in [0, 1] (0: from the exposed surface)");
  if (!(spatialImportance.stippleDensity >= 0.0))
    throw Error(origin, "spatialImportance stippleDensity must not be negative (0: half the surface white)");
}


namespace
{
/** The settings of the chapters: "obscurance", "volumetricAO", "spatialImportance", "design" and "exploded". */
void
ReadChapterSettings(const json & j, const std::string & path, Session & s)
{
  if (j.contains("obscurance"))
  {
    s.obscurance.directions = j["obscurance"].value("directions", s.obscurance.directions);
    s.obscurance.dmax = j["obscurance"].value("dmax", s.obscurance.dmax);
    s.obscurance.high = j["obscurance"].value("high", s.obscurance.high);
    if (j["obscurance"].contains("rho"))
      s.obscurance.rho = ParseRho(j["obscurance"]["rho"].get<std::string>(), path);
  }
  if (j.contains("volumetricAO"))
  {
    if (j["volumetricAO"].contains("method"))
      s.volumetricAO.method = ParseVolumetricAOMethod(j["volumetricAO"]["method"].get<std::string>(), path);
    s.volumetricAO.radius = j["volumetricAO"].value("radius", s.volumetricAO.radius);
  }
  if (j.contains("spatialImportance"))
  {
    s.spatialImportance.radius = j["spatialImportance"].value("radius", s.spatialImportance.radius);
    s.spatialImportance.lambda = j["spatialImportance"].value("lambda", s.spatialImportance.lambda);
    s.spatialImportance.stippleDensity =
      j["spatialImportance"].value("stippleDensity", s.spatialImportance.stippleDensity);
  }
  if (j.contains("design"))
  {
    const json & d = j["design"];
    if (d.contains("segments"))
      s.design.segments = ParseSegmentImportance(d["segments"].get<std::string>(), path + ": design segments");
    if (d.contains("target"))
      s.design.target = ParseTarget(d["target"].get<std::string>(), path);
    s.design.viewpoints = d.value("viewpoints", s.design.viewpoints);
    s.design.threshold = d.value("threshold", s.design.threshold);
    s.design.maxIterations = d.value("maxIterations", s.design.maxIterations);
    s.design.raySpacing = d.value("raySpacing", s.design.raySpacing);
    if (d.contains("focusShare"))
      s.design.focusShare = d["focusShare"].get<double>();
  }
  if (j.contains("exploded"))
  {
    if (j["exploded"].contains("strategy"))
      s.exploded.strategy = ParseSlabStrategy(j["exploded"]["strategy"].get<std::string>(), path);
    s.exploded.slabs = j["exploded"].value("slabs", s.exploded.slabs);
    s.exploded.viewpoints = j["exploded"].value("viewpoints", s.exploded.viewpoints);
  }
}
} // namespace

Session
ReadSession(const std::string & path)
{
  const json j = ReadJsonFile(path, "session file");
  Session    s;
  try
  {
    ReadStudyEntries(j, FolderOf(path), s);
    if (j.contains("mask") && j["mask"].contains("focusContext"))
      s.focusContext =
        ParseEnum<Scene::FocusContext>(j["mask"]["focusContext"].get<std::string>(), path, "focusContext");
    s.viewpoints = j.value("viewpoints", s.viewpoints);
    s.raySpacing = j.value("raySpacing", s.raySpacing);
    s.modality = j.value("modality", s.modality);
    if (j.contains("device"))
      s.device = ParseComputeDevice(j["device"].get<std::string>(), "device");
    if (j.contains("render"))
    {
      const json & r = j["render"];
      ReadImageEntries(r, path, s);
      if (r.contains("direction"))
      {
        const auto d = JsonNumbers(r, "direction", 3, path);
        s.direction = glm::dvec3(d[0], d[1], d[2]);
      }
    }
    ReadChapterSettings(j, path, s);
    for (const std::string & o : j.value("outputs", std::vector<std::string>{}))
      s.outputs.push_back(ParseEnum<SessionOutput>(o, path, "outputs"));
    for (const json & r : j.value("renders", json::array()))
    {
      const std::string name = r.at("name").get<std::string>();
      s.renders.push_back(
        { name,
          ParseEnum<RenderEffect>(r.at("effect").get<std::string>(), path, "render '" + name + "' effect"),
          r.value("turntable", 0),
          r.value("depthCue", 0.0) });
    }
  }
  catch (const json::exception & e)
  {
    throw Error(path, std::string("bad session entry (") + e.what() + ")");
  }
  catch (const std::invalid_argument & e)
  {
    throw Error(path, e.what());
  }
  s.Validate(path);
  return s;
}

Session
StudySession(Session s, const std::string & volume, const std::string & series, const std::string & mask,
             const std::string & segments, const std::string & transferFunction)
{
  if (volume.empty())
    throw Error("volume", "no study given");
  if (!segments.empty() && mask.empty())
    throw Error("segments", "are given without a --mask (the study's own label map or .seg.nrrd)");
  const std::string atlas = s.mask;
  s.volume = volume;
  s.series = series;
  s.mask = mask;
  s.segments = segments;
  std::filesystem::path name = std::filesystem::path(volume).lexically_normal();
  if (name.filename().empty())
    name = name.parent_path(); // a DICOM folder given with a trailing slash
  std::string file = name.filename().string();
  for (const std::string suffix : { ".gz", ".nii", ".nrrd", ".nhdr", ".mha", ".mhd" })
    if (file.size() > suffix.size() && file.compare(file.size() - suffix.size(), suffix.size(), suffix) == 0)
      file.erase(file.size() - suffix.size());
  s.name = "Study " + file + (series.empty() ? "" : " (series " + series + ")");
  s.transferFunction = transferFunction.empty() ? "auto" : transferFunction;
  s.modality.clear();
  s.volumetricAO.radius = 0;
  s.obscurance.dmax = 0.0;
  s.spatialImportance.radius = 0;
  if (!mask.empty())
    return s;
  const std::string            why = atlas.empty()
                                       ? std::string("needs a mask: give --mask FILE --segments NAMES (the study's own label map)")
                                       : "needs a mask: the session's atlas (" + std::filesystem::path(atlas).filename().string() +
                                ") belongs to its own volume, not to this study; give --mask FILE --segments NAMES";
  std::vector<Session::Render> kept;
  for (const Session::Render & r : s.renders)
    if (r.effect == RenderEffect::MaskFocus)
      s.leftOut.push_back({ "render " + r.name, why });
    else
      kept.push_back(r);
  s.renders = kept;
  if (s.design.focusShare)
    s.leftOut.push_back({ "design focus share " + Brief(*s.design.focusShare), why });
  s.design.focusShare.reset();
  s.design.segments.clear();
  return s;
}
} // namespace obscura
