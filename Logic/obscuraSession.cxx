// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraSession.h"
#include "obscuraSessionRun.h"
#include "obscuraError.h"
#include "obscuraFilterDevice.h"
#include "obscuraObscuranceLogic.h"
#include "obscuraSpatialImportanceLogic.h"
#include "obscuraVisibilityChannelLogic.h"
#include "obscuraVolumetricAOLogic.h"
#include "obscuraDicomStudy.h"
#include "obscuraInputs.h"
#include "obscuraStudyDefaults.h"
#include "obscuraVTKConversions.h"
#include "obscuraViewpointSphere.h"
#include <vtkPolyData.h>
#include <algorithm>
#include <filesystem>
#include <iomanip>
#include <sstream>

namespace obscura
{
const std::set<std::string> kPictureMeasures{ "fogLevel", "objectLuminance", "objectOpacity", "objectSpan" };

std::string
ResultId(std::string name)
{
  std::replace(name.begin(), name.end(), '-', '_');
  return name;
}

std::string
Brief(double v)
{
  std::ostringstream s;
  s << std::setprecision(4) << v;
  return s.str();
}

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

} // namespace

SessionRun::SessionRun(const Session & s, const std::string & dir, const StageProgress & progress)
  : m_Session(s)
  , m_Dir(dir)
  , m_Graph(DeclareSessionStages(s, this, &m_StudyStages))
  , m_Needed(m_Graph.Needed(SessionRequests(s)))
  , m_Run(m_Graph.Plan(SessionRequests(s)), m_Report.run, progress)
{
  try
  {
    m_Device = ResolveComputeDevice(s.device);
  }
  catch (const std::runtime_error & e)
  {
    throw Error("session " + s.name, e.what());
  }
  m_Device.context = DeviceContextFor(m_Device); // the volume uploaded once for every stage and render
  m_Cache.deviceContext = m_Device.context;
  m_Run.Fallbacks(m_Device.fallbacks);
  m_Run.Result("computeDevice", DeviceSummary(m_Device)); // Finish() adds the stages' fallbacks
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

SessionRun::FolderCleanup::~FolderCleanup()
{
  for (auto f = folders.rbegin(); f != folders.rend() && !keep; ++f)
  {
    std::error_code ec;
    std::filesystem::remove(*f, ec); // only when empty: never a folder the user had filled
  }
}

void
SessionRun::Run()
{
  m_Graph.Run(m_Run, 0, m_StudyStages);
  ReportViewDirection();
  m_Graph.Run(m_Run, m_StudyStages, m_Graph.Stages().size());
  if (!m_Device.context)
    return;
  m_Run.Result("deviceUploads", DeviceUploadsInWords(*m_Device.context));
  m_Device.context->Release(); // no later stage
}

void
SessionRun::ReportViewDirection()
{
  auto text = [](const glm::dvec3 & d) {
    return FormatNumber(d.x) + "," + FormatNumber(d.y) + "," + FormatNumber(d.z);
  };
  m_Run.Result("viewDirection", text(m_ViewDirection));
  if (m_FocusViewDirection)
    m_Run.Result("focusViewDirection", text(*m_FocusViewDirection));
}

SessionReport
SessionRun::Finish(const SessionFinish & finish)
{
  for (auto & [name, value] : m_Report.run.results)
    if (name == "computeDevice")
      value = DeviceSummary(m_Device);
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

std::string
SessionRun::Output(const std::string & file)
{
  const std::string path = m_Dir + "/" + file;
  EnsureNotAnInput(path, m_Inputs);
  m_Guard.Add(path);
  m_Run.Written(path);
  return path;
}

std::string
SessionRun::WriteVolume(const VolumeType * v, const std::string & file, const std::string & title,
                        const std::string & caption)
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

void
SessionRun::ReadInputs()
{
  const Session & s = m_Session;
  VolumeReadNotes notes;
  m_Volume = ReadVolume(s.volume, s.series, &notes);
  m_Cache.volumes[s.volume] = m_Volume;
  m_KeptVolume.Keep(m_Device, m_Volume.GetPointer());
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
  settings.ambientOcclusion = Needed(SessionOutput::VomiAO);
  settings.measures = Needed(SessionOutput::ViewpointMeasures);
  // The measures restricted to the focus segments' voxels (thesis sec. 3.5 on a region of interest), from the
  // same casts: the view most representative of the focus, which the whole brain's best view (from above) is not.
  const bool focusRendered = std::any_of(s.renders.begin(), s.renders.end(), [](const Session::Render & r) {
    return r.effect == RenderEffect::MaskFocus || r.effect == RenderEffect::DesignedTF;
  });
  const bool focus =
    settings.measures && !s.mask.empty() && !s.segments.empty() && focusRendered; // ReadInputs read the mask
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
    m_Written[SessionOutput::VomiAO] = WriteVolume(out.ambientOcclusion,
                                                   "vomi-ao.nrrd",
                                                   "Ambient occlusion from VOMI (ch. 3)",
                                                   std::to_string(s.viewpoints) + " viewpoints; 1 - normalised I(z;V)");
  if (!settings.measures)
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
  settings.density = Needed(SessionOutput::ColorBleeding) ? itk::ObscuranceEnums::Density::Opacity
                                                          : itk::ObscuranceEnums::Density::Intensity;
  settings.colorBleeding = Needed(SessionOutput::ColorBleeding);
  settings.saliency = Needed(SessionOutput::Saliency);
  settings.device = Device();
  const ObscuranceOutputs out = ComputeObscurances(m_Volume, m_Classification, settings);
  m_Run.Device(Device().label);
  for (const auto & [k, v] : out.results)
    m_Run.Result(k, v);
  const std::string setting = std::to_string(s.obscurance.directions) + " directions, d_max " +
                              Brief(s.obscurance.dmax) + " voxels, rho " + RhoName(s.obscurance.rho);
  m_Written[SessionOutput::Obscurance] = WriteVolume(out.obscurance, "obscurance.nrrd", "Obscurance (ch. 5)", setting);
  if (out.saliency)
    m_Written[SessionOutput::Saliency] =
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
  settings.aoGradient = Needed(SessionOutput::AOGradient);
  settings.device = Device();
  const VolumetricAOOutputs out = ComputeVolumetricAO(m_Volume, settings);
  m_Run.Device(Device().label);
  for (const auto & [k, v] : out.results)
    m_Run.Result("volumetricAO_" + k, v);
  m_Written[SessionOutput::VolumetricAO] = WriteVolume(out.ambientOcclusion,
                                                       "volumetric-ao.nrrd",
                                                       "Volumetric ambient occlusion (ch. 6)",
                                                       VolumetricAOMethodName(s.volumetricAO.method) + ", radius " +
                                                         std::to_string(s.volumetricAO.radius) + " voxels");
  if (out.aoGradient)
    m_Written[SessionOutput::AOGradient] =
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
  m_Written[SessionOutput::SpatialImportance] =
    WriteVolume(out.delta,
                "spatial-importance.nrrd",
                "Spatial importance ΔD = G*V - V (eq. 7.1)",
                "radius " + std::to_string(s.spatialImportance.radius) + " voxels");
}


SessionReport
RunSession(const Session & s, const std::string & dir, const StageProgress & progress, const SessionFinish & finish)
{
  s.Validate("session " + s.name);
  SessionRun session(s, dir, progress);
  session.Run();
  return session.Finish(finish);
}
} // namespace obscura
