#include "obscuraSession.h"
#include "obscuraError.h"
#include "obscuraExplodedViewLogic.h"
#include "obscuraTransferFunctionDesignLogic.h"
#include "obscuraObscuranceLogic.h"
#include "obscuraSpatialImportanceLogic.h"
#include "obscuraVisibilityChannelLogic.h"
#include "obscuraVolumetricAOLogic.h"
#include "obscuraInputs.h"
#include "obscuraJsonInputs.h"
#include "obscuraSliceImage.h"
#include "obscuraVTKConversions.h"
#include "obscuraViewpointSphere.h"
#include "obscuraVolumeIO.h"
#include <nlohmann/json.hpp>
#include <vtkPolyData.h>
#include <vtkXMLPolyDataWriter.h>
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
const std::set<std::string> kOutputs{ "vomiAO", "viewpointMeasures", "obscurance", "colorBleeding", "saliency",
                                      "volumetricAO", "aoGradient", "spatialImportance", "designedTransferFunction",
                                      "explodedView" };
const std::set<std::string> kEffects{ "shaded", "maskFocus", "vomiAO", "obscurance", "saliency", "volumetricAO", "aoGradient",
                                      "importanceColor", "importanceOpacity", "stipple", "stippleOpacity", "designedTF",
                                      "exploded" };

/** What the session's outputs and renders need computed. */
struct Needs
{
  bool ao = false, measures = false, obscurance = false, colorBleeding = false, saliency = false, volumetricAO = false,
       aoGradient = false, importance = false, mask = false, design = false, exploded = false;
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
    importance = wants("spatialImportance") || renders({ "importanceColor", "importanceOpacity", "stipple", "stippleOpacity" });
    mask = renders({ "maskFocus" });
    design = wants("designedTransferFunction") || renders({ "designedTF" });
    exploded = wants("explodedView") || renders({ "exploded" });
  }
};

/** A number for a caption: 4 significant digits (report.json and the results keep the full value). */
std::string Brief(double v)
{
  std::ostringstream s;
  s << std::setprecision(4) << v;
  return s.str();
}
} // namespace

void Session::Validate(const std::string & origin) const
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
    if (r.name.empty() || r.name.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789-_") != std::string::npos)
      throw Error(origin, "render names must be letters, digits, '-' or '_', not '" + r.name + "'");
    if (!names.insert(r.name).second)
      throw Error(origin, "two renders are named '" + r.name + "'");
    if (r.effect == "maskFocus" && mask.empty())
      throw Error(origin, "render '" + r.name + "': maskFocus needs a mask");
  }
  if (!(contextOpacity >= 0.0 && contextOpacity <= 1.0))
    throw Error(origin, "contextOpacity must be in [0, 1]");
  if (!segments.empty() && mask.empty())
    throw Error(origin, "segments are given without a mask");
  if (!(obscurance.dmax > 0.0))
    throw Error(origin, "obscurance dmax must be positive");
}

Session ReadSession(const std::string & path)
{
  const json j = ReadJsonFile(path, "session file");
  Session s;
  try
  {
    ReadStudyEntries(j, FolderOf(path), s);
    s.viewpoints = j.value("viewpoints", s.viewpoints);
    s.raySpacing = j.value("raySpacing", s.raySpacing);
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
      s.obscurance.rho = j["obscurance"].value("rho", s.obscurance.rho);
    }
    if (j.contains("volumetricAO"))
    {
      s.volumetricAO.method = j["volumetricAO"].value("method", s.volumetricAO.method);
      s.volumetricAO.radius = j["volumetricAO"].value("radius", s.volumetricAO.radius);
    }
    if (j.contains("spatialImportance"))
    {
      s.spatialImportance.radius = j["spatialImportance"].value("radius", s.spatialImportance.radius);
      s.spatialImportance.lambda = j["spatialImportance"].value("lambda", s.spatialImportance.lambda);
    }
    if (j.contains("design"))
    {
      const json & d = j["design"];
      s.design.segments = d.value("segments", s.design.segments);
      s.design.target = d.value("target", s.design.target);
      s.design.viewpoints = d.value("viewpoints", s.design.viewpoints);
      s.design.threshold = d.value("threshold", s.design.threshold);
      s.design.maxIterations = d.value("maxIterations", s.design.maxIterations);
      s.design.raySpacing = d.value("raySpacing", s.design.raySpacing);
    }
    if (j.contains("exploded"))
    {
      s.exploded.strategy = j["exploded"].value("strategy", s.exploded.strategy);
      s.exploded.slabs = j["exploded"].value("slabs", s.exploded.slabs);
      s.exploded.viewpoints = j["exploded"].value("viewpoints", s.exploded.viewpoints);
    }
    s.outputs = j.value("outputs", std::vector<std::string>{});
    for (const json & r : j.value("renders", json::array()))
      s.renders.push_back({ r.at("name").get<std::string>(), r.at("effect").get<std::string>() });
  }
  catch (const json::exception & e)
  {
    throw Error(path, std::string("bad session entry (") + e.what() + ")");
  }
  s.Validate(path);
  return s;
}

SessionReport RunSession(const Session & s, const std::string & dir, const SceneProgress & progress, const SessionFinish & finish)
{
  s.Validate("session " + s.name);
  const Needs needs(s);
  // Folders the run makes go too when it fails, innermost first, after the guard below has removed their files
  // (it is declared later, so it is destroyed first).
  struct FolderCleanup
  {
    std::vector<std::string> folders;
    bool keep = false;
    ~FolderCleanup()
    {
      for (auto f = folders.rbegin(); f != folders.rend() && !keep; ++f)
      {
        std::error_code ec;
        std::filesystem::remove(*f, ec); // only when empty: never a folder the user had filled
      }
    }
  } cleanup;
  std::vector<std::string> & createdFolders = cleanup.folders;
  std::error_code ec;
  if (!std::filesystem::exists(dir))
    createdFolders.push_back(dir);
  std::filesystem::create_directories(dir, ec);
  if (ec)
    throw Error(dir, "cannot create the output directory (" + ec.message() + ")");
  OutputGuard guard;
  std::vector<std::string> inputs{ s.volume };
  if (!s.mask.empty())
    inputs.push_back(s.mask);
  SessionReport report;
  auto output = [&](const std::string & file) {
    const std::string path = dir + "/" + file;
    EnsureNotAnInput(path, inputs);
    guard.Add(path);
    report.run.writtenFiles.push_back(path);
    return path;
  };

  struct Planned
  {
    std::string name;
    bool run;
    std::string reason;
  };
  const auto why = [](bool run, const char * yes, const char * no) { return Planned{ "", run, run ? yes : no }; };
  std::vector<Planned> plan;
  auto plan_ = [&](const char * name, Planned p) {
    p.name = name;
    plan.push_back(p);
  };
  plan_("read volume", why(true, "everything needs it", ""));
  plan_("visibility channel", why(needs.ao || needs.measures, "VOMI ambient occlusion or the best view is asked for",
                                  "no VOMI output, effect or best view asked for"));
  plan_("obscurances", why(needs.obscurance, "an obscurance output or effect", "no obscurance output or effect"));
  plan_("volumetric AO", why(needs.volumetricAO, "a volumetric AO output or effect", "no volumetric AO output or effect"));
  plan_("spatial importance", why(needs.importance, "a spatial-importance output or effect", "no spatial-importance output or effect"));
  plan_("transfer function design", why(needs.design, "the designed transfer function is asked for or rendered",
                                        "no designed transfer function asked for"));
  plan_("exploded view", why(needs.exploded, "an exploded view is asked for or rendered", "no exploded view asked for"));
  for (const Session::Render & r : s.renders)
    plan_(("render " + r.name).c_str(), why(true, r.effect == "exploded" ? "requested render (drawn by the exploded-view stage)" : "requested render", ""));
  std::size_t done = 0;
  auto run = [&](const std::string & name, const std::function<void()> & body) {
    const Planned & p = *std::find_if(plan.begin(), plan.end(), [&](const Planned & q) { return q.name == name; });
    SceneReport::Stage st{ p.name, p.run, p.reason, 0.0 };
    if (p.run)
    {
      if (progress)
        progress(name, double(done) / plan.size());
      const auto t0 = std::chrono::steady_clock::now();
      body();
      st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    }
    ++done;
    report.run.stages.push_back(st);
  };
  auto result = [&](const std::string & k, const std::string & v) { report.run.results.emplace_back(k, v); };

  SceneCache cache; // every volume the renders read, by the path it is written to, and the gradient
  VolumeType::Pointer volume;
  Classification classification;
  const ColorMap viridis = ColorMap::Load("viridis");
  auto writeVolume = [&](const VolumeType * v, const std::string & file, const std::string & title, const std::string & caption) {
    const std::string path = output(file);
    WriteImage(v, path);
    cache.volumes[path] = const_cast<VolumeType *>(v);
    const std::string slices = output("slices-" + std::filesystem::path(file).stem().string() + ".png");
    const ValueRange range = WriteMidSlices(v, viridis, slices);
    report.figures.push_back({ title, slices, "slices", caption, range.minimum, range.maximum, viridis.CssGradient() });
    return path;
  };
  std::map<std::string, std::string> written; // output name -> path

  run("read volume", [&] {
    volume = ReadVolume(s.volume, s.series);
    cache.volumes[s.volume] = volume;
    classification = ClassifyVolume(LoadTransferFunction(s.transferFunction), volume, s.transferFunction, s.volume);
    const auto size = volume->GetLargestPossibleRegion().GetSize();
    result("dimensions", std::to_string(size[0]) + "x" + std::to_string(size[1]) + "x" + std::to_string(size[2]));
  });
  const VolumeGeometry geometry = VolumeGeometry::FromImage(volume.GetPointer());
  glm::dvec3 viewDirection = s.direction ? *s.direction : glm::dvec3(0.55, -0.45, 0.7);

  run("visibility channel", [&] {
    const ViewpointSphere sphere(s.viewpoints);
    VisibilityChannelSettings settings;
    for (int v = 0; v < sphere.Size(); ++v)
      settings.directions.push_back(sphere.Direction(v));
    settings.raySpacing = s.raySpacing;
    settings.ambientOcclusion = needs.ao;
    settings.measures = needs.measures;
    const VisibilityChannelOutputs out = ComputeVisibilityChannel(volume, classification, nullptr, {}, settings);
    result("mutualInformation", FormatNumber(out.mutualInformation));
    if (out.ambientOcclusion)
      written["vomiAO"] = writeVolume(out.ambientOcclusion, "vomi-ao.nrrd", "Ambient occlusion from VOMI (ch. 3)",
                                      std::to_string(s.viewpoints) + " viewpoints; 1 - normalised I(z;V)");
    if (!needs.measures)
      return;
    const ViewpointMeasures & m = out.measures;
    auto & t = report.viewpoints;
    t.directions = settings.directions;
    t.names = { "VE", "VMI", "INF" };
    t.values = { m.entropy, m.mutualInformation, m.informativeness };
    const bool largest[3] = { true, false, true };
    for (int k = 0; k < 3; ++k)
    {
      const auto & v = t.values[k];
      t.best.push_back(int((largest[k] ? std::max_element(v.begin(), v.end()) : std::min_element(v.begin(), v.end())) - v.begin()));
      result("bestView" + t.names[k], std::to_string(t.best.back()));
    }
    t.chosen = t.best[1]; // minimum VMI: the most representative view (thesis sec. 3.5)
    viewDirection = sphere.Direction(t.chosen);
    const std::string csv = output("viewpoints.csv");
    WriteFileAtomically(csv, [&](const std::string & tmp) {
      std::ofstream f(tmp);
      f << "index,x,y,z,VE,VMI,INF\n" << std::setprecision(17);
      for (int v = 0; v < sphere.Size(); ++v)
        f << v << ',' << t.directions[v].x << ',' << t.directions[v].y << ',' << t.directions[v].z << ',' << m.entropy[v]
          << ',' << m.mutualInformation[v] << ',' << m.informativeness[v] << '\n';
      return bool(f.flush());
    });
    auto poly = ViewpointSphereToPolyData(sphere, { { "VE", m.entropy }, { "VMI", m.mutualInformation }, { "INF", m.informativeness } },
                                          geometry.radius, geometry.centre);
    const std::string vtp = output("viewpoints.vtp");
    WriteFileAtomically(vtp, [&](const std::string & tmp) {
      vtkNew<vtkXMLPolyDataWriter> writer;
      writer->SetFileName(tmp.c_str());
      writer->SetInputData(poly);
      return writer->Write() == 1;
    });
  });

  run("obscurances", [&] {
    ObscuranceSettings settings;
    settings.directions = s.obscurance.directions;
    settings.dmax = s.obscurance.dmax;
    settings.rho = s.obscurance.rho;
    settings.density = needs.colorBleeding ? "opacity" : "intensity";
    settings.colorBleeding = needs.colorBleeding;
    settings.saliency = needs.saliency;
    const ObscuranceOutputs out = ComputeObscurances(volume, classification, settings);
    for (const auto & [k, v] : out.results)
      result(k, v);
    const std::string setting = std::to_string(s.obscurance.directions) + " directions, d_max " + Brief(s.obscurance.dmax) +
                                " voxels, rho " + s.obscurance.rho;
    written["obscurance"] = writeVolume(out.obscurance, "obscurance.nrrd", "Obscurance (ch. 5)", setting);
    if (out.saliency)
      written["saliency"] = writeVolume(out.saliency, "saliency.nrrd", "Obscurance saliency |grad O| (eq. 5.4)", "scaled to [0, 1]");
    if (out.colorBleeding)
    {
      const std::string path = output("color-bleeding.nrrd");
      WriteImage(out.colorBleeding.GetPointer(), path);
      const std::string slices = output("slices-color-bleeding.png");
      WriteMidSlices(out.colorBleeding.GetPointer(), slices);
      report.figures.push_back({ "Colour bleeding (eq. 5.3)", slices, "rgbSlices", setting + "; opacity density", 0, 0, "" });
    }
  });

  run("volumetric AO", [&] {
    VolumetricAOSettings settings;
    settings.method = s.volumetricAO.method;
    settings.radius = s.volumetricAO.radius;
    settings.aoGradient = needs.aoGradient;
    const VolumetricAOOutputs out = ComputeVolumetricAO(volume, settings);
    for (const auto & [k, v] : out.results)
      result("volumetricAO_" + k, v);
    written["volumetricAO"] = writeVolume(out.ambientOcclusion, "volumetric-ao.nrrd", "Volumetric ambient occlusion (ch. 6)",
                                          s.volumetricAO.method + ", radius " + std::to_string(s.volumetricAO.radius) + " voxels");
    if (out.aoGradient)
      written["aoGradient"] = writeVolume(out.aoGradient, "ao-gradient.nrrd", "AO gradient (sec. 6.4.2)", "scaled to [0, 1]");
  });

  run("spatial importance", [&] {
    const SpatialImportanceOutputs out = ComputeSpatialImportance(volume, s.spatialImportance.radius);
    for (const auto & [k, v] : out.results)
      result("spatialImportance_" + k, v);
    written["spatialImportance"] = writeVolume(out.delta, "spatial-importance.nrrd", "Spatial importance ΔD = G*V - V (eq. 7.1)",
                                               "radius " + std::to_string(s.spatialImportance.radius) + " voxels");
  });

  std::string designedTF, designedVolume = s.volume;
  run("transfer function design", [&] {
    TransferFunctionDesignJob job;
    job.volume = s.volume;
    job.series = s.series;
    job.target = s.design.target;
    job.viewpoints = s.design.viewpoints;
    job.threshold = s.design.threshold;
    job.maxIterations = s.design.maxIterations;
    job.raySpacing = s.design.raySpacing;
    job.color = s.transferFunction;
    job.segments = s.design.segments;
    if (job.segments.empty() && !s.segments.empty())
    {
      // Each focus segment important, the rest context (thesis sec. 8.4.1.2).
      std::istringstream names(s.segments);
      for (std::string name; std::getline(names, name, ',');)
        job.segments += name + "=1,";
      job.segments += "*=0.2";
    }
    if (!job.segments.empty())
    {
      job.mask = s.mask;
      job.augmentedVolume = output("designed-volume.nrrd");
      designedVolume = job.augmentedVolume;
    }
    job.output = designedTF = output("designed-transfer-function.vp.json");
    job.report = dir + "/transfer-function";
    createdFolders.push_back(job.report);
    for (const char * f : { "objective.csv", "distributions.csv", "segments.csv", "opacities.csv" })
      output(std::string("transfer-function/") + f);
    const TransferFunctionDesignOutcome outcome = RunTransferFunctionDesign(job);
    for (const auto & [k, v] : outcome.results)
      result("design_" + k, v);
    SessionReport::Design & d = report.design;
    for (const auto & it : outcome.history)
    {
      d.iteration.push_back(it.iteration);
      d.objective.push_back(it.objective);
      d.divergence.push_back(it.divergence);
    }
    d.target = outcome.target;
    d.initial = outcome.initial;
    d.final = outcome.final;
  });

  SessionReport::Figure explodedFigure; // shown with the renders, in the order the session lists them
  run("exploded view", [&] {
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
    job.slabTable = output("slabs.csv");
    job.planes = output("slab-planes.vtp");
    job.viewpointTable = output("entropy-rates.csv");
    const bool render = std::any_of(s.renders.begin(), s.renders.end(), [](const Session::Render & r) { return r.effect == "exploded"; });
    if (render)
      job.render = output("render-exploded.png");
    for (const auto & [k, v] : RunExplodedView(job))
      result("exploded_" + k, v);
    SessionReport::Table table{ "Slabs of the exploded view (" + s.exploded.strategy + ", most structured view by entropy rate)", job.slabTable, {}, {} };
    std::ifstream csv(job.slabTable);
    std::string line;
    auto cells = [](const std::string & l) {
      std::vector<std::string> c;
      std::istringstream in(l);
      for (std::string x; std::getline(in, x, ',');)
      {
        // Numbers as a reader wants them on the page (the CSV keeps every digit).
        char * end = nullptr;
        const double v = std::strtod(x.c_str(), &end);
        c.push_back(!x.empty() && *end == '\0' && x.find('.') != std::string::npos ? Brief(v) : x);
      }
      return c;
    };
    if (std::getline(csv, line))
      table.header = cells(line);
    while (std::getline(csv, line))
      table.rows.push_back(cells(line));
    report.tables.push_back(table);
    if (render)
      explodedFigure = SessionReport::Figure{ "exploded", job.render, "render",
                                 std::to_string(s.exploded.slabs) + " slabs " + s.exploded.strategy + " along the most structured view" +
                                   (job.mask.empty() ? "" : " of " + s.segments) + ", seen from the side",
                                 0, 0, "" };
  });

  result("viewDirection", FormatNumber(viewDirection.x) + "," + FormatNumber(viewDirection.y) + "," + FormatNumber(viewDirection.z));
  for (const Session::Render & r : s.renders)
    run("render " + r.name, [&] {
      if (r.effect == "exploded")
      {
        report.figures.push_back(explodedFigure); // drawn by the exploded-view stage
        return;
      }
      Scene scene;
      scene.name = r.name;
      scene.volume = s.volume;
      scene.series = s.series;
      scene.transferFunction = s.transferFunction;
      scene.direction = viewDirection;
      scene.perspective = true;
      scene.width = s.width;
      scene.height = s.height;
      scene.background = s.background;
      scene.shading = true;
      scene.outputs.image = output("render-" + r.name + ".png");
      std::string caption = "shaded, transfer function " + s.transferFunction;
      const std::string & e = r.effect;
      if (e == "maskFocus")
      {
        scene.mask = s.mask;
        scene.segments = s.segments;
        scene.maskFocus = true;
        scene.contextOpacity = s.contextOpacity;
        caption = "focus on " + (s.segments.empty() ? std::string("the mask") : s.segments) + ", context opacity " + Brief(s.contextOpacity);
      }
      else if (e == "vomiAO" || e == "volumetricAO")
      {
        scene.ambientVolume = written.at(e);
        scene.ambientMode = "additive";
        caption = "ambient occlusion added to Blinn-Phong (eq. 3.7, weight 0.5)";
      }
      else if (e == "obscurance")
      {
        scene.ambientVolume = written.at(e);
        scene.ambientMode = "obscurance";
        caption = "Blinn-Phong times obscurance (eq. 5.5)";
      }
      else if (e == "saliency" || e == "aoGradient")
      {
        scene.saliencyVolume = written.at(e);
        scene.saliencyThreshold = 0.1;
        scene.saliencyGain = 2.0;
        caption = "opacity by saliency: below 0.1 transparent, the most salient doubled";
      }
      else if (e == "designedTF")
      {
        scene.volume = designedVolume;
        scene.transferFunction = designedTF;
        // Shaded with the anatomy's normals, not those of the segment offsets the augmented volume adds.
        if (auto g = cache.gradients.find(s.volume); g != cache.gradients.end())
          cache.gradients[designedVolume] = g->second;
        caption = "transfer function designed by informational divergence (ch. 8)" +
                  std::string(designedVolume == s.volume ? "" : ", focus segments weighted 1, the rest 0.2");
      }
      else if (e != "shaded")
      {
        scene.importance.volume = written.at("spatialImportance");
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
          scene.shading = false;
          caption = std::string(e == "stipple" ? "" : caption + "; ") + "stippling by |ΔD| (eq. 7.6: t = 1, f = 1)";
        }
      }
      const SceneReport sr = RunScene(scene, {}, &cache);
      report.figures.push_back({ r.name, scene.outputs.image, "render", caption, 0, 0, "" });
      for (const auto & [k, v] : sr.results)
        if (k == "renderSamples")
        {
          std::string id = r.name;
          std::replace(id.begin(), id.end(), '-', '_');
          result("renderSamples_" + id, v);
        }
    });
  if (finish)
    finish(report, [&](const std::string & file) {
      const std::string path = dir + "/" + file;
      EnsureNotAnInput(path, inputs);
      guard.Add(path);
      return path;
    });
  guard.Commit();
  cleanup.keep = true;
  return report;
}
} // namespace obscura
