// SPDX-License-Identifier: BSD-3-Clause
/** \file
 * \brief Whole-process times as a user meets them (issue 14, item 4): each program run as a process, read to
 * written file, wall clock, 2 threads, medians of several runs, side by side in one run:
 *  - spatial_importance: `ObscuraSpatialImportance CT_AVM out.nrrd --radius 10` against the ITK pipeline a user
 *    would write (SmoothingRecursiveGaussianImageFilter at sigma = R/3 voxels minus the input, uncompressed NRRD);
 *    goal: at least 2x faster;
 *  - render: `ObscuraRender CT_AVM out.png` at 512x512 (read, classify, gradient, shade, render, write PNG) against a
 *    VTK program doing the same (vtkNIFTIImageReader, vtkFixedPointVolumeRayCastMapper, one offscreen frame,
 *    vtkPNGWriter) with the same preset and sample distance; goal: faster. The VTK side needs an X display
 *    (./obscura bench provides Xvfb);
 *  - gradient: the renderer's gradient of CT_AVM in this process, the fused pass against itk::GradientImageFilter
 *    (the same bits), the goal being tens of ms;
 *  - modules: every module on CT_AVM (a scene of a render and the visibility volume; the demo session, one run):
 *    its computation (the stages it reports, less those named read... and writ...) and the rest (process start,
 *    reading, writing, and writes inside a computing stage) as a share of the whole; goal: under 30%.
 * The ITK and VTK programs are this executable run with a hidden first argument, so every row is a process;
 * process_start_s gives what starting this program and a module costs before any work.
 * argv[1] is the shared folder (../shared); without CT_AVM the rows say so. */
#include "obscuraBenchUtilities.h"
#include "obscuraResources.h"
#include "obscuraTransferFunction.h"
#include "obscuraVolumeIO.h"
#include "obscuraVolumeRenderer.h"

#include "itkCentralDifferenceGradientImageFilter.h"
#include "itkGradientImageFilter.h"

#include "itkImageFileReader.h"
#include "itkImageFileWriter.h"
#include "itkMultiThreaderBase.h"
#include "itkSmoothingRecursiveGaussianImageFilter.h"
#include "itkSubtractImageFilter.h"
#include <nlohmann/json.hpp>
#include <vtkCamera.h>
#include <vtkColorTransferFunction.h>
#include <vtkFixedPointVolumeRayCastMapper.h>
#include <vtkImageData.h>
#include <vtkNIFTIImageReader.h>
#include <vtkNew.h>
#include <vtkPNGWriter.h>
#include <vtkPiecewiseFunction.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkVolume.h>
#include <vtkVolumeProperty.h>
#include <vtkWindowToImageFilter.h>

#include <algorithm>
#include <cstdlib>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <regex>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

// The OpenGL render window and volume mappers behind VTK's object factories, registered here rather than by CMake's
// vtk_module_autoinit, whose generated header would put the build folder's path into this file's compile flags.
#include <vtkAutoInit.h>
VTK_MODULE_INIT(vtkRenderingOpenGL2);
VTK_MODULE_INIT(vtkRenderingVolumeOpenGL2);

extern char ** environ;

using json = nlohmann::json;
using namespace obscura_bench;

namespace
{
constexpr int kThreads = 2;
constexpr int kRuns = 3;

/** The user's ITK pipeline for Delta D = G*V - V: read, recursive Gaussian (sigma = R/3 voxels, in mm per axis),
 * subtract the input, write an uncompressed NRRD. */
int
ItkSpatialImportance(const std::string & in, const std::string & out, int radius)
{
  using Image = itk::Image<float, 3>;
  auto reader = itk::ImageFileReader<Image>::New();
  reader->SetFileName(in);
  reader->UpdateOutputInformation();
  auto smooth = itk::SmoothingRecursiveGaussianImageFilter<Image, Image>::New();
  itk::SmoothingRecursiveGaussianImageFilter<Image, Image>::SigmaArrayType sigma;
  for (unsigned a = 0; a < 3; ++a)
    sigma[a] = radius / 3.0 * reader->GetOutput()->GetSpacing()[a];
  smooth->SetInput(reader->GetOutput());
  smooth->SetSigmaArray(sigma);
  auto subtract = itk::SubtractImageFilter<Image, Image, Image>::New();
  subtract->SetInput1(smooth->GetOutput());
  subtract->SetInput2(reader->GetOutput());
  auto writer = itk::ImageFileWriter<Image>::New();
  writer->SetInput(subtract->GetOutput());
  writer->SetFileName(out);
  writer->SetUseCompression(false);
  writer->Update();
  return 0;
}

/** The user's VTK program: the NIfTI file as VTK reads it (stored values; the preset's intensities are mapped into
 * them through the file's scale slope and intercept), the fixed-point ray caster at the preset's shading and half
 * the smallest spacing, one offscreen frame, written with vtkPNGWriter. */
int
VtkRender(const std::string & in, const std::string & preset, const std::string & out, int size)
{
  vtkNew<vtkNIFTIImageReader> reader;
  reader->SetFileName(in.c_str());
  reader->Update();
  const double                       slope = reader->GetRescaleSlope() != 0.0 ? reader->GetRescaleSlope() : 1.0;
  const double                       intercept = reader->GetRescaleIntercept();
  vtkSmartPointer<vtkVolumeProperty> property = obscura::TransferFunction::Preset(preset).ToVolumeProperty();
  auto                               toStored = [&](double value) { return (value - intercept) / slope; };
  vtkPiecewiseFunction *             opacity = property->GetScalarOpacity();
  for (int i = 0; i < opacity->GetSize(); ++i)
  {
    double node[4];
    opacity->GetNodeValue(i, node);
    node[0] = toStored(node[0]);
    opacity->SetNodeValue(i, node);
  }
  vtkColorTransferFunction * color = property->GetRGBTransferFunction();
  for (int i = 0; i < color->GetSize(); ++i)
  {
    double node[6];
    color->GetNodeValue(i, node);
    node[0] = toStored(node[0]);
    color->SetNodeValue(i, node);
  }
  const double *                           spacing = reader->GetOutput()->GetSpacing();
  const double                             step = 0.5 * std::min({ spacing[0], spacing[1], spacing[2] });
  vtkNew<vtkFixedPointVolumeRayCastMapper> mapper;
  mapper->SetInputConnection(reader->GetOutputPort());
  mapper->SetSampleDistance(step);
  mapper->SetInteractiveSampleDistance(step);
  mapper->SetImageSampleDistance(1.0);
  mapper->SetAutoAdjustSampleDistances(0);
  mapper->SetLockSampleDistanceToInputSpacing(0);
  mapper->SetNumberOfThreads(kThreads);
  vtkNew<vtkVolume> actor;
  actor->SetMapper(mapper);
  actor->SetProperty(property);
  vtkNew<vtkRenderer> renderer;
  renderer->AddVolume(actor);
  renderer->ResetCamera();
  renderer->GetActiveCamera()->Zoom(1.5); // ResetCamera frames the bounding sphere: fill the frame as Obscura does
  vtkNew<vtkRenderWindow> window;
  window->SetOffScreenRendering(1);
  window->SetSize(size, size);
  window->AddRenderer(renderer);
  window->Render();
  vtkNew<vtkWindowToImageFilter> grab;
  grab->SetInput(window);
  vtkNew<vtkPNGWriter> writer;
  writer->SetInputConnection(grab->GetOutputPort());
  writer->SetFileName(out.c_str());
  writer->Write();
  return 0;
}

/** A finished process: its wall time and what it printed on stdout. */
struct ProcessRun
{
  double      seconds = 0.0;
  int         status = -1;
  std::string stdoutText;
};

ProcessRun
Spawn(const std::vector<std::string> & argv, const std::string & stdoutFile)
{
  std::vector<char *> args;
  for (const std::string & a : argv)
    args.push_back(const_cast<char *>(a.c_str()));
  args.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, stdoutFile.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
  ProcessRun run;
  pid_t      pid = 0;
  run.seconds = Seconds([&] {
    if (posix_spawn(&pid, args[0], &actions, nullptr, args.data(), environ) == 0)
      waitpid(pid, &run.status, 0);
  });
  posix_spawn_file_actions_destroy(&actions);
  std::ifstream in(stdoutFile);
  run.stdoutText.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  return run;
}

/** The stages a module reported (Execution-Model filter-end lines) as (name, seconds). */
std::vector<std::pair<std::string, double>>
Stages(const std::string & text)
{
  static const std::regex end("<filter-end><filter-name>([^<]*)</filter-name><filter-time>([0-9.eE+-]+)");
  std::vector<std::pair<std::string, double>> stages;
  for (std::sregex_iterator it(text.begin(), text.end(), end), last; it != last; ++it)
    stages.emplace_back((*it)[1].str(), std::stod((*it)[2].str()));
  return stages;
}

/** Reading and writing files are not the computation. */
bool
IsInputOutput(const std::string & stage)
{
  std::string lower = stage;
  std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return std::tolower(c); });
  return lower.rfind("read", 0) == 0 || lower.rfind("writ", 0) == 0;
}

/** Median whole-process seconds of \a runs runs, with the last run's stages. */
json
Measure(const std::vector<std::string> & argv, const std::string & scratch, int runs = kRuns)
{
  std::vector<double> wall, compute;
  json                row;
  for (int r = 0; r < runs; ++r)
  {
    const ProcessRun run = Spawn(argv, scratch + "/stdout.txt");
    if (run.status != 0)
      return { { "error", "exit status " + std::to_string(run.status) } };
    wall.push_back(run.seconds);
    double inside = 0.0;
    json   stages = json::object();
    for (const auto & [name, seconds] : Stages(run.stdoutText))
    {
      stages[name] = seconds;
      inside += IsInputOutput(name) ? 0.0 : seconds;
    }
    compute.push_back(inside);
    row["stages_s_last_run"] = stages;
  }
  row["whole_process_s"] = Median(wall);
  row["runs_s"] = wall;
  row["computation_s"] = Median(compute);
  row["outside_computation_share"] = 1.0 - Median(compute) / Median(wall);
  return row;
}

/** Where the module executables are: the build tree's module folder (OBSCURA_MODULE_DIR in CMakeLists.txt) beside
 * this program's bin/, not whatever an older build left in bin/ itself. */
std::string
ModuleDirectory(const std::filesystem::path & self)
{
  return (self.parent_path().parent_path() / "lib" / "Obscura" / "cli-modules").string();
}
} // namespace

int
main(int argc, char ** argv)
{
  const std::string mode = argc > 1 ? argv[1] : "";
  try
  {
    if (mode == "--itk-spatial-importance" && argc == 5)
    {
      itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(kThreads);
      return ItkSpatialImportance(argv[2], argv[3], std::stoi(argv[4]));
    }
    if (mode == "--start-only") // what starting this program costs (its ITK and VTK libraries loaded), nothing else
      return 0;
    if (mode == "--vtk-render" && argc == 6)
      return VtkRender(argv[2], argv[3], argv[4], std::stoi(argv[5]));
  }
  catch (const std::exception & e)
  {
    std::cerr << "ObscuraBenchWholeProcess: error: " << e.what() << std::endl;
    return 1;
  }

  const std::string shared = mode;
  const std::string ct = shared + "/data/CT_AVM.nii.gz";
  json              out = { { "machine", Machine() }, { "threads", kThreads }, { "runs", kRuns }, { "volume", ct } };
  if (!Exists(ct))
  {
    out["skipped"] = ct + " is absent";
    std::cout << out.dump(2) << std::endl;
    return 0;
  }
  const std::filesystem::path self = std::filesystem::canonical("/proc/self/exe");
  const std::string           bin = ModuleDirectory(self);
  const std::string           dir = (std::filesystem::temp_directory_path() / "obscura-bench-whole-process").string();
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  setenv("ITK_GLOBAL_DEFAULT_NUMBER_OF_THREADS", std::to_string(kThreads).c_str(), 1);
  auto module = [&](const std::string & name, std::vector<std::string> args) {
    args.insert(args.begin(), bin + "/" + name);
    args.push_back("--threads");
    args.push_back(std::to_string(kThreads));
    return args;
  };

  // What starting a process costs before any work: the ITK and VTK rows below run this program, which loads
  // VTK's rendering libraries too, the modules load ITK, VTK and GDCM; read the rows with these beside them.
  out["process_start_s"] = { { "this_program", Measure({ self.string(), "--start-only" }, dir)["whole_process_s"] },
                             { "module_xml",
                               Measure({ bin + "/ObscuraSpatialImportance", "--xml" }, dir)["whole_process_s"] } };

  // (a) spatial importance, R = 10
  json si = {
    { "obscura", Measure(module("ObscuraSpatialImportance", { ct, dir + "/dd.nrrd", "--radius", "10" }), dir) },
    { "itk_pipeline", Measure({ self.string(), "--itk-spatial-importance", ct, dir + "/dd-itk.nrrd", "10" }, dir) }
  };
  if (si["obscura"].contains("whole_process_s") && si["itk_pipeline"].contains("whole_process_s"))
    si["itk_over_obscura"] =
      si["itk_pipeline"]["whole_process_s"].get<double>() / si["obscura"]["whole_process_s"].get<double>();
  out["spatial_importance_R10"] = si;
  std::cerr << "bench: spatial importance done" << std::endl;

  // (b) a 512x512 render, CT-Angio
  json render = {
    { "obscura",
      Measure(module("ObscuraRender", { ct, dir + "/render.png", "--preset", "CT-Angio", "--size", "512,512" }), dir) }
  };
  if (std::getenv("DISPLAY"))
  {
    render["vtk_fixed_point"] =
      Measure({ self.string(), "--vtk-render", ct, "CT-Angio", dir + "/render-vtk.png", "512" }, dir);
    if (render["vtk_fixed_point"].contains("whole_process_s") && render["obscura"].contains("whole_process_s"))
      render["vtk_over_obscura"] =
        render["vtk_fixed_point"]["whole_process_s"].get<double>() / render["obscura"]["whole_process_s"].get<double>();
  }
  else
    render["vtk_fixed_point"] = "skipped: no X display (run through ./obscura bench, which starts Xvfb)";
  out["render_512"] = render;
  std::cerr << "bench: render done" << std::endl;

  // The renderer's gradient alone, in this process: the fused pass and ITK's filter it replaces.
  {
    itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(kThreads);
    const obscura::VolumeType::Pointer volume = obscura::ReadVolume(ct);
    auto                               time = [&](auto makeFilter) {
      std::vector<double> ms;
      for (int r = 0; r < kRuns; ++r)
      {
        auto filter = makeFilter();
        filter->SetInput(volume);
        ms.push_back(Milliseconds([&] { filter->Update(); }));
      }
      return Median(ms);
    };
    const double fused = time(
      [] { return itk::CentralDifferenceGradientImageFilter<obscura::VolumeType, obscura::GradientImageType>::New(); });
    const double itkMs = time(
      [] { return itk::GradientImageFilter<obscura::VolumeType, float, float, obscura::GradientImageType>::New(); });
    out["gradient"] = { { "voxels", volume->GetLargestPossibleRegion().GetNumberOfPixels() },
                        { "fused_ms", fused },
                        { "itk_gradient_image_filter_ms", itkMs },
                        { "itk_over_fused", itkMs / fused } };
  }

  // (c) every module: the share of its whole process spent outside its computation
  const std::vector<std::pair<std::string, std::vector<std::string>>> modules = {
    { "ObscuraVolumeInfo", { ct } },
    { "ObscuraSpatialImportance", { ct, dir + "/m-dd.nrrd", "--radius", "10" } },
    { "ObscuraVolumetricAO", { ct, dir + "/m-vao.nrrd", "--radius", "10" } },
    { "ObscuraObscurances", { ct, dir + "/m-o.nrrd", "--directions", "12", "--dmax", "16" } },
    { "ObscuraVisibilityChannel",
      { ct, "--preset", "CT-Angio", "--viewpoints", "12", "--ambientOcclusion", dir + "/m-ao.nrrd" } },
    { "ObscuraRender", { ct, dir + "/m-render.png", "--preset", "CT-Angio" } },
    { "ObscuraExplodedView", { ct, "--viewpoints", "12", "--slabTable", dir + "/m-slabs.csv" } },
    { "ObscuraTransferFunction", { ct, dir + "/m-tf.vp.json", "--viewpoints", "6", "--maxIterations", "5" } },
  };
  json rows = json::object();
  for (const auto & [name, args] : modules)
  {
    rows[name] = Measure(module(name, args), dir);
    rows[name]["arguments"] = args;
    std::cerr << "bench: " << name << " done" << std::endl;
  }
  // A scene of the CT (render and visibility volume), and the demo session on it: one run, it takes a minute.
  const std::string sceneFile = dir + "/scene.json";
  std::ofstream(sceneFile) << json{
    { "name", "whole-process bench" },
    { "volume", std::filesystem::absolute(ct).string() }, // a scene's relative paths are the scene file's
    { "transferFunction", "CT-Angio" },
    { "render", { { "size", { 512, 512 } } } },
    { "effects", { "shading" } },
    { "outputs", { { "image", "render.png" }, { "visibility", "visibility.nrrd" }, { "report", "report.json" } } }
  }.dump();
  const std::vector<std::string> sceneArgs{ sceneFile, "--outputDirectory", dir + "/scene" };
  rows["ObscuraScene"] = Measure(module("ObscuraScene", sceneArgs), dir);
  rows["ObscuraScene"]["arguments"] = sceneArgs;
  const std::vector<std::string> sessionArgs{
    obscura::ResourceDirectory("Scenes") + "/demo.json", "--volume", ct, "--outputDirectory", dir + "/session"
  };
  rows["ObscuraSession"] = Measure(module("ObscuraSession", sessionArgs), dir, 1);
  rows["ObscuraSession"]["arguments"] = sessionArgs;
  std::cerr << "bench: ObscuraScene and ObscuraSession done" << std::endl;
  out["modules"] = rows;
  std::filesystem::remove_all(dir);
  std::cout << out.dump(2) << std::endl;
  return 0;
}
