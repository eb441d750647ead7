// SPDX-License-Identifier: BSD-3-Clause
/** \file
 * \brief `./obscura bench`: the foundation's speed and memory goals, measured side by side with VTK in one run.
 *
 * Prints JSON: the machine, the thread count, and for each dataset present
 *  - one visibility pass per viewpoint (ray spacing = smallest voxel spacing, step = half of it): median ms over
 *    several viewpoints, samples, and the peak resident memory of the pass beyond the float volume;
 *  - a 512x512 shaded render: Obscura's renderer and VTK's vtkFixedPointVolumeRayCastMapper at the same image size,
 *    sample distance and transfer function, medians over several frames after a warm-up frame (both cache their
 *    gradients on the first frame). The VTK side needs an X display (./obscura bench provides Xvfb).
 * Machines are shared and noisy: read the medians and the ratio, not single runs. */
#include "obscuraBenchUtilities.h"
#include "obscuraRenderedImage.h"
#include "obscuraTransferFunction.h"
#include "obscuraVTKConversions.h"
#include "obscuraViewpointSphere.h"
#include "obscuraVisibilityRayCaster.h"
#include "obscuraVolumeIO.h"
#include "obscuraVolumeRenderer.h"
#include "itkGradientImageFilter.h"
#include "itkMinimumMaximumImageCalculator.h"
#include "itkMultiThreaderBase.h"
#include <nlohmann/json.hpp>
#include <vtkCamera.h>
#include <vtkFixedPointVolumeRayCastMapper.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkVolume.h>
#include <vtkVolumeProperty.h>
#include <vtkUnsignedCharArray.h>
#include <vtkWindowToImageFilter.h>
#include <vtkPointData.h>
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sys/stat.h>

// The OpenGL render window and volume mappers behind VTK's object factories, registered here rather than by CMake's
// vtk_module_autoinit, whose generated header would put the build folder's path into this file's compile flags.
#include <vtkAutoInit.h>
VTK_MODULE_INIT(vtkRenderingOpenGL2);
VTK_MODULE_INIT(vtkRenderingVolumeOpenGL2);

using namespace obscura;
using json = nlohmann::json;

namespace
{
using namespace obscura_bench;

json
BenchVisibility(const VolumeType * volume, const Classification & cls, int viewpoints)
{
  const double volumeMiB = double(volume->GetLargestPossibleRegion().GetNumberOfPixels()) * sizeof(float) / (1 << 20);
  VisibilityRayCaster caster;
  caster.SetVolume(volume);
  caster.SetClassification(cls);
  const ViewpointSphere sphere(12);
  std::vector<double>   ms;
  std::size_t           samples = 0;
  const double          before = StatusMiB("VmRSS:");
  ResetPeak();
  // The first pass allocates the per-voxel buffer; the following ones reuse it, as a loop over the sphere does.
  VisibilityResult r;
  const double     firstMs = Milliseconds([&] { caster.Cast(sphere.Direction(0), VisibilityRequest{}, r); });
  for (int v = 1; v <= viewpoints; ++v)
  {
    ms.push_back(Milliseconds([&] { caster.Cast(sphere.Direction(v), VisibilityRequest{}, r); }));
    samples = std::max(samples, r.samples);
  }
  const double peak = StatusMiB("VmHWM:");
  return { { "viewpoints_timed", viewpoints },
           { "ray_spacing_mm", caster.GetRaySpacing() },
           { "sample_distance_mm", caster.GetSampleDistance() },
           { "first_pass_ms_with_allocation", firstMs },
           { "median_ms", Median(ms) },
           { "runs_ms", ms },
           { "samples_max", samples },
           { "float_volume_MiB", volumeMiB },
           { "rss_before_pass_MiB", before },
           { "peak_rss_during_pass_MiB", peak },
           { "peak_beyond_rss_before_MiB", peak - before } };
}

/** OBSCURA_BENCH_IMAGES=<dir> keeps each renderer's first frame there, to check both draw the same scene. */
void
KeepFrame(const std::string & name, const std::vector<float> & rgba, int size)
{
  if (const char * dir = std::getenv("OBSCURA_BENCH_IMAGES"))
    WriteRenderedImage(rgba, size, size, std::string(dir) + "/" + name + ".png");
}

json
BenchRender(const std::string & dataset, const VolumeType * volume, const TransferFunction & tf,
            const Classification & cls, int frames, bool withVtk)
{
  const int            size = 512;
  const VolumeGeometry geometry = VolumeGeometry::FromImage(volume);
  const double         sampleDistance = 0.5 * geometry.MinSpacing();
  auto                 gradientFilter = itk::GradientImageFilter<VolumeType, float, float, GradientImageType>::New();
  gradientFilter->SetInput(volume);
  VolumeRenderer renderer;
  renderer.SetVolume(volume);
  renderer.SetClassification(cls);
  RenderSettings settings;
  settings.width = settings.height = size;
  settings.sampleDistance = sampleDistance;
  settings.shade = true;
  const double        firstMs = Milliseconds([&] {
    gradientFilter->Update(); // first frame includes the gradient, as VTK's first frame does
    renderer.SetGradient(gradientFilter->GetOutput());
    renderer.Render(Camera::LookingAt(geometry, { 0, -1, 0 }, false), settings);
  });
  std::vector<double> ours;
  double              ourCoverage = 0.0;
  for (int f = 0; f < frames; ++f)
  {
    const double       a = 2.0 * M_PI * f / frames;
    const Camera       cam = Camera::LookingAt(geometry, { std::sin(a), -std::cos(a), 0.2 }, false);
    std::vector<float> rgba;
    ours.push_back(Milliseconds([&] { rgba = renderer.Render(cam, settings); }));
    if (f == 0) // share of pixels the volume covers: both renderers must draw the same thing to compare times
      KeepFrame(dataset + "-obscura", rgba, size);
    if (f == 0)
      for (std::size_t i = 0; i < rgba.size(); i += 4)
        ourCoverage += (rgba[i] + rgba[i + 1] + rgba[i + 2] > 3.0f / 255.0f) / double(size * size);
  }
  json j = { { "image", "512x512" },
             { "sample_distance_mm", sampleDistance },
             { "obscura_first_frame_ms", firstMs },
             { "obscura_median_ms", Median(ours) },
             { "obscura_covered_pixel_fraction", ourCoverage },
             { "obscura_runs_ms", ours } };
  if (!withVtk)
  {
    j["vtk"] = "skipped: no X display (run through ./obscura bench, which starts Xvfb)";
    return j;
  }
  vtkSmartPointer<vtkImageData>            image = ToVTKImage(volume);
  vtkNew<vtkFixedPointVolumeRayCastMapper> mapper;
  mapper->SetInputData(image);
  mapper->SetSampleDistance(sampleDistance);
  mapper->SetInteractiveSampleDistance(sampleDistance);
  mapper->SetImageSampleDistance(1.0);
  mapper->SetAutoAdjustSampleDistances(0);
  mapper->SetLockSampleDistanceToInputSpacing(0);
  mapper->SetNumberOfThreads(itk::MultiThreaderBase::GetGlobalDefaultNumberOfThreads());
  vtkSmartPointer<vtkVolumeProperty> property = tf.ToVolumeProperty();
  property->ShadeOn();
  vtkNew<vtkVolume> actor;
  actor->SetMapper(mapper);
  actor->SetProperty(property);
  vtkNew<vtkRenderer> ren;
  ren->AddVolume(actor);
  vtkNew<vtkRenderWindow> window;
  window->SetOffScreenRendering(1);
  window->SetSize(size, size);
  window->AddRenderer(ren);
  auto place = [&](const glm::dvec3 & d) {
    ToVTKCamera(Camera::LookingAt(geometry, d, false), ren->GetActiveCamera());
    ren->ResetCameraClippingRange();
  };
  place({ 0, -1, 0 });
  const double        vtkFirst = Milliseconds([&] { window->Render(); });
  std::vector<double> theirs;
  double              vtkCoverage = 0.0;
  for (int f = 0; f < frames; ++f)
  {
    const double a = 2.0 * M_PI * f / frames;
    place({ std::sin(a), -std::cos(a), 0.2 });
    theirs.push_back(Milliseconds([&] { window->Render(); }));
    if (f == 0)
    {
      vtkNew<vtkWindowToImageFilter> grab;
      grab->SetInput(window);
      grab->Update();
      vtkDataArray *     px = grab->GetOutput()->GetPointData()->GetScalars();
      std::vector<float> rgba(std::size_t(size) * size * 4, 1.0f);
      for (int y = 0; y < size; ++y) // VTK's rows start at the bottom
        for (int x = 0; x < size; ++x)
          for (int c = 0; c < 3; ++c)
            rgba[(std::size_t(size - 1 - y) * size + x) * 4 + c] = float(px->GetComponent(y * size + x, c) / 255.0);
      KeepFrame(dataset + "-vtk", rgba, size);
      for (vtkIdType i = 0; i < px->GetNumberOfTuples(); ++i)
      {
        double sum = 0.0;
        for (int c = 0; c < std::min(3, px->GetNumberOfComponents()); ++c)
          sum += px->GetComponent(i, c);
        vtkCoverage += (sum > 3.0) / double(px->GetNumberOfTuples());
      }
    }
  }
  j["vtk_fixed_point_covered_pixel_fraction"] = vtkCoverage;
  j["vtk_fixed_point_first_frame_ms"] = vtkFirst;
  j["vtk_fixed_point_median_ms"] = Median(theirs);
  j["vtk_fixed_point_runs_ms"] = theirs;
  j["obscura_over_vtk_ratio"] = Median(ours) / Median(theirs);
  return j;
}
} // namespace

int
main(int argc, char ** argv)
{
  const std::string shared = argc > 1 ? argv[1] : "";
  const int         frames = argc > 2 ? std::atoi(argv[2]) : 7;
  const bool        display = std::getenv("DISPLAY") != nullptr;
  json              out = { { "machine", Machine() },
                            { "threads", itk::MultiThreaderBase::GetGlobalDefaultNumberOfThreads() },
                            { "goals",
                              { { "visibility_pass_ch2better_ms", 1500 },
                                { "render_vs_vtk_ratio", 1.0 },
                                { "visibility_peak_beyond_volume_MiB", 1024 } } } };
  struct Dataset
  {
    std::string name, path, preset;
  };
  std::vector<Dataset> datasets = { { "ch2better", "/usr/share/mricron/templates/ch2better.nii.gz", "MR-Brain" } };
  if (!shared.empty() && Exists(shared + "/data/CT_AVM.nii.gz"))
    datasets.insert(datasets.begin(), { "CT_AVM", shared + "/data/CT_AVM.nii.gz", "CT-Angio" });
  try
  {
    for (const Dataset & d : datasets)
    {
      if (!Exists(d.path))
        continue;
      VolumeType::Pointer volume = ReadVolume(d.path);
      // vtkFixedPointVolumeRayCastMapper ignores vtkImageData's direction matrix: give both renderers the same
      // axis-aligned grid so they draw the same view (checked by the covered-pixel fractions below).
      VolumeType::DirectionType identity;
      identity.SetIdentity();
      volume->SetDirection(identity);
      auto mm = itk::MinimumMaximumImageCalculator<VolumeType>::New();
      mm->SetImage(volume);
      mm->Compute();
      const TransferFunction tf = TransferFunction::Preset(d.preset);
      const Classification   cls = tf.BuildClassification(mm->GetMinimum(), mm->GetMaximum());
      const auto             sz = volume->GetLargestPossibleRegion().GetSize();
      json                   entry = { { "dataset", d.name },
                                       { "size", { sz[0], sz[1], sz[2] } },
                                       { "voxels", volume->GetLargestPossibleRegion().GetNumberOfPixels() },
                                       { "transfer_function", d.preset } };
      entry["visibility_pass"] = BenchVisibility(volume, cls, 5);
      entry["render_512_shaded"] = BenchRender(d.name, volume, tf, cls, frames, display);
      out["datasets"].push_back(entry);
      std::cerr << "bench: " << d.name << " done" << std::endl;
    }
  }
  catch (const std::exception & e)
  {
    std::cerr << "ObscuraBench: error: " << e.what() << std::endl;
    return 1;
  }
  std::cout << out.dump(2) << std::endl;
  return 0;
}
