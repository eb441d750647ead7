// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraSession.h"
#include "obscuraAnimatedImage.h"
#include "obscuraError.h"
#include "obscuraExplodedViewLogic.h"
#include "obscuraTransferFunctionDesignLogic.h"
#include "obscuraObscuranceLogic.h"
#include "obscuraSpatialImportanceLogic.h"
#include "obscuraVisibilityChannelLogic.h"
#include "obscuraVolumetricAOLogic.h"
#include "obscuraDicomStudy.h"
#include "obscuraInputs.h"
#include "obscuraJsonInputs.h"
#include "obscuraStudyDefaults.h"
#include "obscuraSliceImage.h"
#include "obscuraVTKConversions.h"
#include "obscuraViewpointSphere.h"
#include "obscuraVolumeIO.h"
#include <nlohmann/json.hpp>
#include <vtkPolyData.h>
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <cstdlib>
#include <set>
#include <sstream>

namespace obscura
{
using json = nlohmann::json;

namespace
{
/// The share of the exposed surface a default stipple render draws white: 0.4 leaves it a stippled grey, not a white
/// silhouette (Session::spatialImportance.stippleDensity 0).
constexpr double kStippleSurfaceCoverage = 0.4;
/// What every render's picture is measured by (fog, and PictureMeasures), reported per render.
const std::set<std::string> kPictureMeasures{ "fogLevel", "objectLuminance", "objectOpacity", "objectSpan" };

/// A render's name as a result key's suffix: results are identifiers.
std::string
ResultId(std::string name)
{
  std::replace(name.begin(), name.end(), '-', '_');
  return name;
}

const std::set<std::string> kOutputs{ "vomiAO",        "viewpointMeasures", "obscurance",
                                      "colorBleeding", "saliency",          "volumetricAO",
                                      "aoGradient",    "spatialImportance", "designedTransferFunction",
                                      "explodedView" };
const std::set<std::string> kEffects{
  "shaded",          "maskFocus",         "vomiAO",  "obscurance",     "saliency",   "volumetricAO", "aoGradient",
  "importanceColor", "importanceOpacity", "stipple", "stippleOpacity", "designedTF", "exploded"
};

/** What the session's outputs and renders need computed. */
struct Needs
{
  bool ao = false, measures = false, obscurance = false, colorBleeding = false, saliency = false, volumetricAO = false,
       aoGradient = false, importance = false, mask = false, design = false, exploded = false;
  bool focusView = false; ///< the focus renders get the best view of the focus segments
  explicit Needs(const Session & s)
  {
    auto wants = [&](const char * o) { return std::find(s.outputs.begin(), s.outputs.end(), o) != s.outputs.end(); };
    auto renders = [&](std::initializer_list<const char *> effects) {
      for (const Session::Render & r : s.renders)
        for (const char * e : effects)
          if (r.effect == e)
            return true;
      return false;
    };
    ao = wants("vomiAO") || renders({ "vomiAO" });
    measures = wants("viewpointMeasures");
    saliency = wants("saliency") || renders({ "saliency" });
    colorBleeding = wants("colorBleeding");
    obscurance = wants("obscurance") || renders({ "obscurance" }) || saliency || colorBleeding;
    aoGradient = wants("aoGradient") || renders({ "aoGradient" });
    volumetricAO = wants("volumetricAO") || renders({ "volumetricAO" }) || aoGradient;
    importance =
      wants("spatialImportance") || renders({ "importanceColor", "importanceOpacity", "stipple", "stippleOpacity" });
    mask = renders({ "maskFocus" });
    design = wants("designedTransferFunction") || renders({ "designedTF" });
    exploded = wants("explodedView") || renders({ "exploded" });
    focusView = measures && !s.mask.empty() && !s.segments.empty() && renders({ "maskFocus", "designedTF" });
  }
};

/** A number for a caption: 4 significant digits (report.json and the results keep the full value). */
std::string
Brief(double v)
{
  std::ostringstream s;
  s << std::setprecision(4) << v;
  return s.str();
}
/** A render's image-space focus measures (obscuraFocusMeasures.h) for its caption; "-" where one is undefined. */
std::string
MeasuresInWords(const std::map<std::string, std::string> & measured, bool focus)
{
  auto brief = [&](const char * k) {
    const auto it = measured.find(k);
    return it == measured.end() ? std::string("-") : Brief(std::stod(it->second));
  };
  const std::string context = "context kept " + brief("contextCoverage") + ", fog " + brief("fogLevel");
  if (!focus)
    return context;
  return "focus covered " + brief("focusCoverage") + " of its silhouette (image share " + brief("focusImageShare") +
         "), " + context;
}
} // namespace

void
Session::Validate(const std::string & origin) const
{
  if (volume.empty())
    throw Error(origin, "no input volume given");
  if (!ViewpointSphere::IsValidCount(viewpoints) || !ViewpointSphere::IsValidCount(obscurance.directions))
    throw Error(origin, "viewpoints and obscurance directions must be 12, 42, 162, 642 or 2562");
  for (const std::string & o : outputs)
    if (!kOutputs.count(o))
      throw Error(origin, "unknown output '" + o + "'");
  std::set<std::string> names;
  for (const Render & r : renders)
  {
    if (!kEffects.count(r.effect))
      throw Error(origin, "render '" + r.name + "': unknown effect '" + r.effect + "'");
    if (r.name.empty() || r.name.find_first_not_of(
                            "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789-_") != std::string::npos)
      throw Error(origin, "render names must be letters, digits, '-' or '_', not '" + r.name + "'");
    if (!names.insert(r.name).second)
      throw Error(origin, "two renders are named '" + r.name + "'");
    if (r.effect == "maskFocus" && mask.empty())
      throw Error(origin, "render '" + r.name + "': maskFocus needs a mask");
    if (r.turntable != 0 && (r.turntable < 2 || r.turntable > 360 || r.effect == "exploded"))
      throw Error(origin, "render '" + r.name + "': turntable must be 2..360 frames of a render that is not exploded");
  }
  if (!(contextOpacity >= 0.0 && contextOpacity <= 1.0))
    throw Error(origin, "contextOpacity must be in [0, 1]");
  if (focusContext != "cutaway" && focusContext != "uniform")
    throw Error(origin, "focusContext must be cutaway or uniform, not '" + focusContext + "'");
  if (!segments.empty() && mask.empty())
    throw Error(origin, "segments are given without a mask");
  if (!(obscurance.dmax >= 0.0))
    throw Error(origin, "obscurance dmax must not be negative (0: from the object's size)");
  if (!(obscurance.high >= 0.0 && obscurance.high <= 1.0))
    throw Error(origin, "obscurance high must be in [0, 1] (0: from the exposed surface)");
  if (!(spatialImportance.stippleDensity >= 0.0))
    throw Error(origin, "spatialImportance stippleDensity must not be negative (0: half the surface white)");
}

Session
ReadSession(const std::string & path)
{
  const json j = ReadJsonFile(path, "session file");
  Session    s;
  try
  {
    ReadStudyEntries(j, FolderOf(path), s);
    if (j.contains("mask"))
      s.focusContext = j["mask"].value("focusContext", s.focusContext);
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
    if (j.contains("obscurance"))
    {
      s.obscurance.directions = j["obscurance"].value("directions", s.obscurance.directions);
      s.obscurance.dmax = j["obscurance"].value("dmax", s.obscurance.dmax);
      s.obscurance.high = j["obscurance"].value("high", s.obscurance.high);
      if (j["obscurance"].contains("rho"))
        s.obscurance.rho = ParseRho(j["obscurance"]["rho"].get<std::string>(), "rho");
    }
    if (j.contains("volumetricAO"))
    {
      if (j["volumetricAO"].contains("method"))
        s.volumetricAO.method = ParseVolumetricAOMethod(j["volumetricAO"]["method"].get<std::string>(), "method");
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
        s.design.segments = ParseSegmentImportance(d["segments"].get<std::string>(), "segments");
      if (d.contains("target"))
        s.design.target = ParseTarget(d["target"].get<std::string>());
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
        s.exploded.strategy = ParseSlabStrategy(j["exploded"]["strategy"].get<std::string>(), "strategy");
      s.exploded.slabs = j["exploded"].value("slabs", s.exploded.slabs);
      s.exploded.viewpoints = j["exploded"].value("viewpoints", s.exploded.viewpoints);
    }
    s.outputs = j.value("outputs", std::vector<std::string>{});
    for (const json & r : j.value("renders", json::array()))
      s.renders.push_back(
        { r.at("name").get<std::string>(), r.at("effect").get<std::string>(), r.value("turntable", 0) });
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
    if (r.effect == "maskFocus")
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

std::vector<PlannedStage>
PlanSession(const Session & s)
{
  const Needs               needs(s);
  std::vector<PlannedStage> plan{
    PlanStage("read volume", true, "everything needs it", ""),
    PlanStage("visibility channel",
              needs.ao || needs.measures,
              "VOMI ambient occlusion or the best view is asked for",
              "no VOMI output, effect or best view asked for"),
    PlanStage("obscurances", needs.obscurance, "an obscurance output or effect", "no obscurance output or effect"),
    PlanStage(
      "volumetric AO", needs.volumetricAO, "a volumetric AO output or effect", "no volumetric AO output or effect"),
    PlanStage("spatial importance",
              needs.importance,
              "a spatial-importance output or effect",
              "no spatial-importance output or effect"),
    PlanStage("transfer function design",
              needs.design,
              "the designed transfer function is asked for or rendered",
              "no designed transfer function asked for"),
    PlanStage(
      "exploded view", needs.exploded, "an exploded view is asked for or rendered", "no exploded view asked for"),
  };
  for (const Session::Render & r : s.renders)
    plan.push_back(
      PlanStage("render " + r.name,
                true,
                r.effect == "exploded" ? "requested render (drawn by the exploded-view stage)" : "requested render",
                ""));
  for (const Session::LeftOut & l : s.leftOut)
    plan.push_back(PlanStage(l.name, false, "", l.reason));
  return plan;
}

namespace
{
/** The viewpoint table of the session: index, direction and the three measures, one row per viewpoint. */
void
WriteViewpointTable(const std::string & path, const std::vector<glm::dvec3> & directions, const ViewpointMeasures & m)
{
  WriteTextAtomically(path, [&](std::ostream & f) {
    f << "index,x,y,z,VE,VMI,INF\n";
    for (std::size_t v = 0; v < directions.size(); ++v)
      f << v << ',' << directions[v].x << ',' << directions[v].y << ',' << directions[v].z << ',' << m.entropy[v] << ','
        << m.mutualInformation[v] << ',' << m.informativeness[v] << '\n';
  });
}

/** A CSV table as a report shows it: header and rows of cells, numbers with a decimal point shortened (Brief). */
SessionReport::Table
ReadTableForReport(const std::string & title, const std::string & path)
{
  SessionReport::Table table{ title, path, {}, {} };
  std::ifstream        csv(path);
  std::string          line;
  auto                 cells = [](const std::string & l) {
    std::vector<std::string> c;
    std::istringstream       in(l);
    for (std::string x; std::getline(in, x, ',');)
    {
      // Numbers as a reader wants them on the page (the CSV keeps every digit).
      char *       end = nullptr;
      const double v = std::strtod(x.c_str(), &end);
      c.push_back(!x.empty() && *end == '\0' && x.find('.') != std::string::npos ? Brief(v) : x);
    }
    return c;
  };
  if (std::getline(csv, line))
    table.header = cells(line);
  while (std::getline(csv, line))
    table.rows.push_back(cells(line));
  return table;
}

/** \brief One session run: the output folder and its guard, what the stages computed for the later ones, and the
 * report. Each stage of RunSession is one member function. */
class SessionRun
{
public:
  SessionRun(const Session & s, const std::string & dir, const StageProgress & progress)
    : m_Session(s)
    , m_Dir(dir)
    , m_Needs(s)
    , m_Run(PlanSession(s), m_Report.run, progress)
  {
    try
    {
      m_Device = ResolveComputeDevice(s.device);
    }
    catch (const std::runtime_error & e)
    {
      throw Error("session " + s.name, e.what());
    }
    m_Run.Result("computeDevice",
                 m_Device.notice.empty() ? m_Device.label : m_Device.label + " (" + m_Device.notice + ")");
    std::error_code ec;
    if (!std::filesystem::exists(dir))
      m_Cleanup.folders.push_back(dir);
    std::filesystem::create_directories(dir, ec);
    if (ec)
      throw Error(dir, "cannot create the output directory (" + ec.message() + ")");
    m_Inputs.push_back(s.volume);
    if (!s.mask.empty())
      m_Inputs.push_back(s.mask);
    if (s.direction)
      m_ViewDirection = *s.direction;
  }

  StageRunner &
  Stages()
  {
    return m_Run;
  }
  /** The run's device (Session::device resolved once); a stage with a kernel passes it to its filter and names it
   * with m_Run.Device(). */
  const DeviceChoice &
  Device() const
  {
    return m_Device;
  }

  void
  ReadInputs();
  /** The "auto" settings from the study's data (StudyDefaults), each choice and its override in the report. */
  void
  ChooseDefaults(const Background & background);
  /** The channel's outputs and viewpoint measures, and from the same casts the focus segments' own best view
   * (minimum VMI over their voxels), added to the viewpoint table. */
  void
  VisibilityChannel();
  void
  Obscurances();
  void
  VolumetricAO();
  void
  SpatialImportance();
  void
  DesignTransferFunction();
  void
  ExplodedView();
  void
  Render(const Session::Render & r);

  /** The view direction every render uses (the best view when the viewpoint measures ran), as a result. */
  void
  ReportViewDirection()
  {
    auto text = [](const glm::dvec3 & d) {
      return FormatNumber(d.x) + "," + FormatNumber(d.y) + "," + FormatNumber(d.z);
    };
    m_Run.Result("viewDirection", text(m_ViewDirection));
    if (m_FocusViewDirection)
      m_Run.Result("focusViewDirection", text(*m_FocusViewDirection));
  }

  /** Calls `finish` (the report pages, each registered with the guard), then keeps the run's outputs. */
  SessionReport
  Finish(const SessionFinish & finish)
  {
    if (finish)
      finish(m_Report, [&](const std::string & file) {
        const std::string path = m_Dir + "/" + file;
        EnsureNotAnInput(path, m_Inputs);
        m_Guard.Add(path);
        return path;
      });
    m_Guard.Commit();
    m_Cleanup.keep = true;
    return m_Report;
  }

private:
  /** Registers `file` in the output directory as an output of this run; returns its path. */
  std::string
  Output(const std::string & file)
  {
    const std::string path = m_Dir + "/" + file;
    EnsureNotAnInput(path, m_Inputs);
    m_Guard.Add(path);
    m_Run.Written(path);
    return path;
  }
  /** Writes a volume, remembers it for the renders, and adds its mid-slice figure. */
  std::string
  WriteVolume(const VolumeType * v, const std::string & file, const std::string & title, const std::string & caption)
  {
    const std::string path = Output(file);
    WriteImage(v, path);
    m_Cache.volumes[path] = const_cast<VolumeType *>(v);
    const std::string slices = Output("slices-" + std::filesystem::path(file).stem().string() + ".png");
    const ValueRange  range = WriteMidSlices(v, m_Viridis, slices);
    m_Report.figures.push_back(
      { title, slices, "slices", caption, range.minimum, range.maximum, m_Viridis.CssGradient(), "", "" });
    return path;
  }

  Session                  m_Session; // its "auto" settings resolved by ReadInputs()
  const std::string        m_Dir;
  const Needs              m_Needs;
  SessionReport            m_Report;
  StageRunner              m_Run;
  DeviceChoice             m_Device;
  std::vector<std::string> m_Inputs;
  // Folders the run makes go too when it fails, innermost first, after the guard has removed their files (the
  // guard is declared later, so it is destroyed first).
  struct FolderCleanup
  {
    std::vector<std::string> folders;
    bool                     keep = false;
    ~FolderCleanup()
    {
      for (auto f = folders.rbegin(); f != folders.rend() && !keep; ++f)
      {
        std::error_code ec;
        std::filesystem::remove(*f, ec); // only when empty: never a folder the user had filled
      }
    }
  } m_Cleanup;
  OutputGuard         m_Guard;
  SceneCache          m_Cache; // every volume the renders read, by the path it is written to, and the gradient
  VolumeType::Pointer m_Volume;
  Classification      m_Classification;
  const ColorMap      m_Viridis = ColorMap::Load("viridis");
  glm::dvec3 m_ViewDirection{ 0.55, -0.45, 0.7 }; // the camera direction unless the session or the best view gives one
  std::optional<glm::dvec3>          m_FocusViewDirection; // the focus renders' view: the focus' best (min VMI)
  LabelMapType::Pointer              m_Labels;             // the session's mask on the volume's grid, read once
  std::vector<unsigned short>        m_Selection;          // its focus segments' labels
  std::map<std::string, std::string> m_Written;            // output name -> path
  std::string                        m_DesignedTF, m_DesignedSlots, m_DesignCaption;
  std::string           m_ChosenTransferFunction; ///< what "auto" chose, for captions (the file it wrote is no name)
  SessionReport::Figure m_ExplodedFigure;         // shown with the renders, in the order the session lists them
};

void
SessionRun::ReadInputs()
{
  const Session & s = m_Session;
  VolumeReadNotes notes;
  m_Volume = ReadVolume(s.volume, s.series, &notes);
  m_Cache.volumes[s.volume] = m_Volume;
  if (notes.regularised)
    m_Run.Result("volumeRegularised", notes.notice);
  // The background every render of this volume uses: for the mask check and the defaults, found once.
  std::shared_ptr<const Background> background;
  auto                              objectOf = [&]() -> const Background & {
    if (!background)
    {
      background = std::make_shared<const Background>(DetectBackground(m_Volume));
      m_Cache.backgrounds[SceneCache::BackgroundKey(s.volume, std::nullopt)] = background;
    }
    return *background;
  };
  if (!s.mask.empty())
  {
    // A mask of another study (an atlas in another space) is refused before anything is computed.
    m_Labels = LoadMask(s.mask, s.segments, m_Volume, m_Selection);
    m_Run.Result("maskShareInObject",
                 FormatNumber(CheckMaskInObject(m_Labels, m_Selection, objectOf().object, s.mask, s.volume)));
  }
  if (s.transferFunction == "auto" || s.volumetricAO.radius == 0 || s.obscurance.dmax == 0.0 ||
      s.spatialImportance.radius == 0)
    ChooseDefaults(objectOf());
  m_Classification = ClassifyVolume(LoadTransferFunction(s.transferFunction), m_Volume, s.transferFunction, s.volume);
  const auto size = m_Volume->GetLargestPossibleRegion().GetSize();
  m_Run.Result("dimensions", std::to_string(size[0]) + "x" + std::to_string(size[1]) + "x" + std::to_string(size[2]));
}

void
SessionRun::ChooseDefaults(const Background & background)
{
  Session &       s = m_Session;
  std::string     modality = s.modality;
  std::error_code ec;
  if (modality.empty() && std::filesystem::is_directory(s.volume, ec))
  {
    int slices = -1; // the series read: the named one, else the largest (as ReadVolume picks it)
    for (const DicomSeriesInfo & info : ListDicomSeries(s.volume))
      if (s.series.empty() ? info.sliceCount > slices : info.uid == s.series)
      {
        modality = info.modality;
        slices = info.sliceCount;
      }
  }
  const StudyDefaults d = ChooseStudyDefaults(m_Volume, modality, background);
  if (s.transferFunction == "auto")
  {
    s.transferFunction = Output("study-transfer-function.vp.json");
    d.transferFunction.WriteVolumePropertyJson(s.transferFunction);
    m_ChosenTransferFunction = d.preset.empty() ? std::string("grey ramp") : d.preset;
    m_Run.Result("transferFunctionChosen", m_ChosenTransferFunction);
    m_Report.notes.push_back(d.presetReason);
  }
  if (s.volumetricAO.radius == 0 || s.obscurance.dmax == 0.0 || s.spatialImportance.radius == 0)
    m_Report.notes.push_back(d.sizeReason);
  if (s.volumetricAO.radius == 0)
    s.volumetricAO.radius = d.volumetricAORadius;
  if (s.obscurance.dmax == 0.0)
    s.obscurance.dmax = d.obscuranceDmax;
  if (s.spatialImportance.radius == 0)
    s.spatialImportance.radius = d.spatialImportanceRadius;
  m_Run.Result("objectSizeMm", FormatNumber(d.objectSizeMm));
}

void
SessionRun::VisibilityChannel()
{
  const Session &           s = m_Session;
  const ViewpointSphere     sphere(s.viewpoints);
  VisibilityChannelSettings settings;
  for (int v = 0; v < sphere.Size(); ++v)
    settings.directions.push_back(sphere.Direction(v));
  settings.raySpacing = s.raySpacing;
  settings.ambientOcclusion = m_Needs.ao;
  settings.measures = m_Needs.measures;
  // The measures restricted to the focus segments' voxels (thesis sec. 3.5 on a region of interest), from the
  // same casts: the view most representative of the focus, which the whole brain's best view (from above) is not.
  const bool focus = m_Needs.measures && m_Needs.focusView; // focusView needs a mask: ReadInputs read it
  if (focus)
  {
    settings.focusLabels = m_Labels;
    settings.focusSelection = m_Selection;
  }
  settings.device = Device();
  const VisibilityChannelOutputs out = ComputeVisibilityChannel(m_Volume, m_Classification, nullptr, {}, settings);
  m_Run.Device(Device().label);
  m_Run.Result("mutualInformation", FormatNumber(out.mutualInformation));
  if (out.ambientOcclusion)
    m_Written["vomiAO"] = WriteVolume(out.ambientOcclusion,
                                      "vomi-ao.nrrd",
                                      "Ambient occlusion from VOMI (ch. 3)",
                                      std::to_string(s.viewpoints) + " viewpoints; 1 - normalised I(z;V)");
  if (!m_Needs.measures)
    return;
  const ViewpointMeasures & m = out.measures;
  auto &                    t = m_Report.viewpoints;
  t.directions = settings.directions;
  t.names = { "VE", "VMI", "INF" };
  t.values = { m.entropy, m.mutualInformation, m.informativeness };
  const bool largest[3] = { true, false, true };
  for (int k = 0; k < 3; ++k)
  {
    const auto & v = t.values[k];
    t.best.push_back(
      int((largest[k] ? std::max_element(v.begin(), v.end()) : std::min_element(v.begin(), v.end())) - v.begin()));
    m_Run.Result("bestView" + t.names[k], std::to_string(t.best.back()));
  }
  t.chosen = t.best[1]; // minimum VMI: the most representative view (thesis sec. 3.5)
  m_ViewDirection = sphere.Direction(t.chosen);
  WriteViewpointTable(Output("viewpoints.csv"), t.directions, m);
  const VolumeGeometry geometry = VolumeGeometry::FromImage(m_Volume.GetPointer());
  auto                 poly =
    ViewpointSphereToPolyData(sphere,
                              { { "VE", m.entropy }, { "VMI", m.mutualInformation }, { "INF", m.informativeness } },
                              geometry.radius,
                              geometry.centre);
  WritePolyDataAtomically(poly, Output("viewpoints.vtp"));
  if (!focus)
    return;
  const std::vector<double> & focusVMI = out.focusMeasures.mutualInformation;
  if (focusVMI.empty())
  {
    m_Run.Result("bestViewVMIFocus", "none (no viewpoint sees the focus; its renders use the best view)");
    return;
  }
  t.names.push_back("VMI (focus)");
  t.values.push_back(focusVMI);
  t.best.push_back(int(std::min_element(focusVMI.begin(), focusVMI.end()) - focusVMI.begin()));
  t.focusChosen = t.best.back();
  m_FocusViewDirection = settings.directions[t.focusChosen];
  m_Run.Result("bestViewVMIFocus", std::to_string(t.focusChosen));
}

void
SessionRun::Obscurances()
{
  const Session &    s = m_Session;
  ObscuranceSettings settings;
  settings.directions = s.obscurance.directions;
  settings.dmax = s.obscurance.dmax;
  settings.rho = s.obscurance.rho;
  settings.density =
    m_Needs.colorBleeding ? itk::ObscuranceEnums::Density::Opacity : itk::ObscuranceEnums::Density::Intensity;
  settings.colorBleeding = m_Needs.colorBleeding;
  settings.saliency = m_Needs.saliency;
  settings.device = Device();
  const ObscuranceOutputs out = ComputeObscurances(m_Volume, m_Classification, settings);
  m_Run.Device(Device().label);
  for (const auto & [k, v] : out.results)
    m_Run.Result(k, v);
  const std::string setting = std::to_string(s.obscurance.directions) + " directions, d_max " +
                              Brief(s.obscurance.dmax) + " voxels, rho " + RhoName(s.obscurance.rho);
  m_Written["obscurance"] = WriteVolume(out.obscurance, "obscurance.nrrd", "Obscurance (ch. 5)", setting);
  if (out.saliency)
    m_Written["saliency"] =
      WriteVolume(out.saliency, "saliency.nrrd", "Obscurance saliency |grad O| (eq. 5.4)", "scaled to [0, 1]");
  if (out.colorBleeding)
  {
    const std::string path = Output("color-bleeding.nrrd");
    WriteImage(out.colorBleeding.GetPointer(), path);
    const std::string slices = Output("slices-color-bleeding.png");
    WriteMidSlices(out.colorBleeding.GetPointer(), slices);
    m_Report.figures.push_back(
      { "Colour bleeding (eq. 5.3)", slices, "rgbSlices", setting + "; opacity density", 0, 0, "", "", "" });
  }
}

void
SessionRun::VolumetricAO()
{
  const Session &      s = m_Session;
  VolumetricAOSettings settings;
  settings.method = s.volumetricAO.method;
  settings.radius = s.volumetricAO.radius;
  settings.aoGradient = m_Needs.aoGradient;
  settings.device = Device();
  const VolumetricAOOutputs out = ComputeVolumetricAO(m_Volume, settings);
  m_Run.Device(Device().label);
  for (const auto & [k, v] : out.results)
    m_Run.Result("volumetricAO_" + k, v);
  m_Written["volumetricAO"] = WriteVolume(out.ambientOcclusion,
                                          "volumetric-ao.nrrd",
                                          "Volumetric ambient occlusion (ch. 6)",
                                          VolumetricAOMethodName(s.volumetricAO.method) + ", radius " +
                                            std::to_string(s.volumetricAO.radius) + " voxels");
  if (out.aoGradient)
    m_Written["aoGradient"] =
      WriteVolume(out.aoGradient, "ao-gradient.nrrd", "AO gradient (sec. 6.4.2)", "scaled to [0, 1]");
}

void
SessionRun::SpatialImportance()
{
  const Session &                s = m_Session;
  const SpatialImportanceOutputs out = ComputeSpatialImportance(m_Volume, s.spatialImportance.radius, 0.0, Device());
  m_Run.Device(Device().label);
  for (const auto & [k, v] : out.results)
    m_Run.Result("spatialImportance_" + k, v);
  m_Written["spatialImportance"] = WriteVolume(out.delta,
                                               "spatial-importance.nrrd",
                                               "Spatial importance ΔD = G*V - V (eq. 7.1)",
                                               "radius " + std::to_string(s.spatialImportance.radius) + " voxels");
}

void
SessionRun::DesignTransferFunction()
{
  const Session &           s = m_Session;
  TransferFunctionDesignJob job;
  job.volume = s.volume;
  job.series = s.series;
  job.target = s.design.target;
  job.viewpoints = s.design.viewpoints;
  job.threshold = s.design.threshold;
  job.maxIterations = s.design.maxIterations;
  job.raySpacing = s.design.raySpacing;
  // Only the opacity is designed: shading, lighting and gradient opacity are the session preset's; the colours are
  // the focus segments' over a grey context with a mask (fig. 8.7), the preset's without one.
  job.appearance = s.transferFunction;
  job.segments = s.design.segments;
  job.focusShare = s.design.focusShare;
  if (job.segments.empty() && !s.segments.empty())
  {
    // Each focus segment important, the rest context (thesis sec. 8.4.1.2); the focus share sets their ratio.
    job.segments = ParseSegmentImportance(s.segments, "segments");
    job.segments.push_back({ "*", 0.2 });
  }
  if (!job.segments.empty())
  {
    job.mask = s.mask;
    job.augmentedVolume = Output("designed-volume.nrrd");
    job.slotMap = m_DesignedSlots = Output("designed-slots.nrrd");
    m_DesignCaption = s.design.focusShare ? ", focus segments given " + Brief(*s.design.focusShare) +
                                              " of the target visibility, in colour over a grey context"
                                          : ", focus segments weighted 1, the rest 0.2";
  }
  else
    job.color = s.transferFunction;
  job.output = m_DesignedTF = Output("designed-transfer-function.vp.json");
  job.report = m_Dir + "/transfer-function";
  m_Cleanup.folders.push_back(job.report);
  for (const char * f : { "objective.csv", "distributions.csv", "segments.csv", "opacities.csv" })
    Output(std::string("transfer-function/") + f);
  job.device = Device();
  const TransferFunctionDesignOutcome outcome = RunTransferFunctionDesign(job);
  m_Run.Device(Device().label);
  for (const auto & [k, v] : outcome.results)
    m_Run.Result("design_" + k, v);
  SessionReport::Design & d = m_Report.design;
  for (const auto & it : outcome.history)
  {
    d.iteration.push_back(it.iteration);
    d.objective.push_back(it.objective);
    d.divergence.push_back(it.divergence);
  }
  d.target = outcome.target;
  d.initial = outcome.initial;
  d.final = outcome.final;
}

void
SessionRun::ExplodedView()
{
  const Session & s = m_Session;
  ExplodedViewJob job;
  job.volume = s.volume;
  job.series = s.series;
  if (!s.mask.empty() && !s.segments.empty())
  {
    job.mask = s.mask;
    job.labels = s.segments;
  }
  job.strategy = s.exploded.strategy;
  job.slabs = s.exploded.slabs;
  job.viewpoints = s.exploded.viewpoints;
  job.transferFunction = s.transferFunction;
  job.width = s.width;
  job.height = s.height;
  job.background = s.background;
  job.slabTable = Output("slabs.csv");
  job.planes = Output("slab-planes.vtp");
  job.viewpointTable = Output("entropy-rates.csv");
  job.device = Device();
  const bool render =
    std::any_of(s.renders.begin(), s.renders.end(), [](const Session::Render & r) { return r.effect == "exploded"; });
  if (render)
    job.render = Output("render-exploded.png");
  if (render && !job.mask.empty())
    job.coverageMap = Output("coverage-exploded.png");
  std::map<std::string, std::string> measured;
  const auto                         rendered =
    std::find_if(s.renders.begin(), s.renders.end(), [](const Session::Render & r) { return r.effect == "exploded"; });
  const NamedResults exploded = RunExplodedView(job);
  m_Run.Device(Device().label); // the most structured view's block counting (the session's N^L is dense)
  for (const auto & [k, v] : exploded)
  {
    m_Run.Result("exploded_" + k, v);
    measured[k] = v;
    // The render's picture measures under its own name, as every other render's.
    if (rendered != s.renders.end() && kPictureMeasures.count(k))
      m_Run.Result(k + "_" + ResultId(rendered->name), v);
  }
  m_Report.tables.push_back(ReadTableForReport("Slabs of the exploded view (" + SlabStrategyName(s.exploded.strategy) +
                                                 ", most structured view by entropy rate)",
                                               job.slabTable));
  if (render)
    m_ExplodedFigure =
      SessionReport::Figure{ "exploded",
                             job.render,
                             "render",
                             std::to_string(s.exploded.slabs) + " slabs " + SlabStrategyName(s.exploded.strategy) +
                               " along the most structured view" + (job.mask.empty() ? "" : " of " + s.segments) +
                               ", seen from the side",
                             0,
                             0,
                             "",
                             job.coverageMap,
                             "" };
  if (!job.coverageMap.empty())
  {
    m_ExplodedFigure.measures = MeasuresInWords(measured, true) + "; context in front of the focus at opacity x " +
                                (measured.count("contextOpacity") ? Brief(std::stod(measured["contextOpacity"])) : "-");
  }
}

void
SessionRun::Render(const Session::Render & r)
{
  const Session & s = m_Session;
  if (r.effect == "exploded")
  {
    m_Report.figures.push_back(m_ExplodedFigure); // drawn by the exploded-view stage
    return;
  }
  Scene scene;
  scene.name = r.name;
  scene.device = s.device;
  scene.volume = s.volume;
  scene.series = s.series;
  scene.transferFunction = s.transferFunction;
  // Renders of the focus look from the focus' best view; the others from the whole volume's.
  const bool focused = r.effect == "maskFocus" || (r.effect == "designedTF" && !m_DesignedSlots.empty());
  scene.direction = focused && m_FocusViewDirection ? *m_FocusViewDirection : m_ViewDirection;
  if (focused)
    scene.outputs.coverageMap = Output("coverage-" + r.name + ".png");
  scene.perspective = true;
  scene.width = s.width;
  scene.height = s.height;
  scene.background = s.background;
  scene.shading = true;
  scene.outputs.image = Output("render-" + r.name + ".png");
  std::string caption =
    "shaded, transfer function " +
    (m_ChosenTransferFunction.empty() ? s.transferFunction : m_ChosenTransferFunction + " (chosen from the data)");
  const std::string & e = r.effect;
  if (e == "maskFocus")
  {
    scene.mask = s.mask;
    scene.segments = s.segments;
    scene.maskFocus = true;
    scene.contextOpacity = s.contextOpacity;
    scene.focusContext = s.focusContext;
    caption = "focus on " + (s.segments.empty() ? std::string("the mask") : s.segments) + " in colour, context " +
              (s.focusContext == "cutaway" ? "cut away to opacity " + Brief(s.contextOpacity) + " where it hides them"
                                           : "opacity x " + Brief(s.contextOpacity));
  }
  else if (e == "vomiAO" || e == "volumetricAO")
  {
    scene.ambientVolume = m_Written.at(e);
    scene.ambientMode = "additive";
    caption = "ambient occlusion added to Blinn-Phong (eq. 3.7, weight 0.5)";
  }
  else if (e == "obscurance")
  {
    scene.ambientVolume = m_Written.at(e);
    scene.ambientMode = "obscurance";
    scene.ambientHighFromSurface = s.obscurance.high == 0.0;
    scene.ambientHigh = scene.ambientHighFromSurface ? 1.0 : s.obscurance.high;
    caption = "Blinn-Phong times obscurance (eq. 5.5), remapped to 1 above high = " +
              (scene.ambientHighFromSurface ? std::string("the exposed surface's lower quartile (obscurance.high 0)")
                                            : Brief(s.obscurance.high));
  }
  else if (e == "saliency" || e == "aoGradient")
  {
    scene.saliencyVolume = m_Written.at(e);
    scene.saliencyThreshold = 0.1;
    scene.saliencyGain = 2.0;
    caption = "opacity by saliency: below 0.1 transparent, the most salient doubled";
  }
  else if (e == "designedTF")
  {
    // The plain volume with the design's slot map: each sample classified by its nearest voxel's slot, so the
    // segment borders do not mix slots as the augmented volume's trilinear samples would.
    scene.transferFunction = m_DesignedTF;
    scene.slotMap = m_DesignedSlots;
    scene.focusContext = s.focusContext;
    scene.contextOpacity = s.contextOpacity;
    scene.shading.reset(); // the designed property's own shade flag (kept from the preset it started from)
    caption = "transfer function designed by informational divergence (ch. 8)" + m_DesignCaption;
  }
  else if (e != "shaded")
  {
    scene.importance.volume = m_Written.at("spatialImportance");
    if (e == "importanceColor")
    {
      scene.importance.color = "absolute";
      scene.importance.lambda = s.spatialImportance.lambda;
      caption = "I + λ|ΔD| (eq. 7.4), λ = " + Brief(s.spatialImportance.lambda);
    }
    if (e == "importanceOpacity" || e == "stippleOpacity")
    {
      scene.importance.opacity = true;
      scene.importance.kl = 2.0;
      caption = "opacity by |ΔD| (eq. 7.5: t_l = t_h = 1, k_l = 2)";
    }
    if (e == "stipple" || e == "stippleOpacity")
    {
      scene.importance.stipple = true;
      scene.importance.stippleDensity =
        s.spatialImportance.stippleDensity > 0.0 ? s.spatialImportance.stippleDensity : 1.0;
      scene.importance.stippleCoverage = s.spatialImportance.stippleDensity > 0.0 ? 0.0 : kStippleSurfaceCoverage;
      scene.shading = false;
      caption =
        std::string(e == "stipple" ? "" : caption + "; ") + "stippling by |ΔD| (eq. 7.6: t = 1, f = " +
        (s.spatialImportance.stippleDensity > 0.0 ? Brief(s.spatialImportance.stippleDensity)
                                                  : std::string("chosen for 40% of the exposed surface white")) +
        ")";
    }
  }
  const SceneReport sr = RunScene(scene, {}, &m_Cache);
  // The values chosen from the data, in the caption beside the rule that chose them.
  for (const auto & [k, v] : sr.results)
    if (k == "ambientHigh")
      caption += " = " + Brief(std::stod(v));
    else if (k == "stippleDensity")
      caption += ": f = " + Brief(std::stod(v));
  if (r.turntable > 0)
  {
    // The turntable at half the render's size (a quarter of its time a frame), with its own small still.
    Scene turn = scene;
    turn.width = std::max(1, s.width / 2);
    turn.height = std::max(1, s.height / 2);
    turn.outputs = {};
    turn.outputs.image = Output("turntable-" + r.name + ".png");
    turn.turntable = r.turntable;
    turn.turntableStart = "view"; // the session's own view, already chosen
    turn.outputs.turntable = Output("turntable-" + r.name + ".gif");
    turn.outputs.turntableFrames = true;
    std::vector<std::string> frames;
    for (int k = 0; k < r.turntable; ++k)
      frames.push_back(Output(AnimationFramePath("turntable-" + r.name + ".gif", k)));
    const SceneReport tr = RunScene(turn, {}, &m_Cache);
    for (const auto & [k, v] : tr.results)
      if (k == "turntableSeconds")
      {
        m_Run.Result("turntableSeconds_" + ResultId(r.name), v);
      }
    m_Report.turntables.push_back({ r.name, turn.outputs.turntable, frames });
  }
  SessionReport::Figure figure{
    r.name, scene.outputs.image, "render", caption, 0, 0, "", scene.outputs.coverageMap, ""
  };
  const std::string                  id = ResultId(r.name);
  std::map<std::string, std::string> measured;
  for (const auto & [k, v] : sr.results)
    if (kPictureMeasures.count(k) || k == "renderSamples" || k == "focusCoverage" || k == "focusImageShare" ||
        k == "contextCoverage" || k == "ambientHigh" || k == "stippleDensity")
    {
      m_Run.Result(k + "_" + id, v);
      measured[k] = v;
    }
  if (focused || measured.count("fogLevel"))
    figure.measures = MeasuresInWords(measured, focused);
  m_Report.figures.push_back(figure);
}
} // namespace

SessionReport
RunSession(const Session & s, const std::string & dir, const StageProgress & progress, const SessionFinish & finish)
{
  s.Validate("session " + s.name);
  SessionRun    session(s, dir, progress);
  StageRunner & run = session.Stages();
  run.Run("read volume", [&] { session.ReadInputs(); });
  run.Run("visibility channel", [&] { session.VisibilityChannel(); });
  run.Run("obscurances", [&] { session.Obscurances(); });
  run.Run("volumetric AO", [&] { session.VolumetricAO(); });
  run.Run("spatial importance", [&] { session.SpatialImportance(); });
  run.Run("transfer function design", [&] { session.DesignTransferFunction(); });
  run.Run("exploded view", [&] { session.ExplodedView(); });
  session.ReportViewDirection();
  for (const Session::Render & r : s.renders)
    run.Run("render " + r.name, [&] { session.Render(r); });
  for (const Session::LeftOut & l : s.leftOut)
    run.Run(l.name, [] {}); // reported as not computed, with its reason
  return session.Finish(finish);
}
} // namespace obscura
