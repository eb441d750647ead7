// SPDX-License-Identifier: BSD-3-Clause
/** \file
 * \brief ObscuraBenchHostView: what Obscura's effects cost in a host's interactive view (issue 28, item 5). Frame
 * time of VTK's own vtkOpenGLGPUVolumeRayCastMapper on CT_AVM (the study's transfer function, shaded, parallel,
 * framed on the object) with vtkObscuraVolumeIllumination attached and each effect on, against the same mapper
 * without Obscura, side by side in one run; and the upload cost of the effect volumes (the first frame after a
 * volume is set, less a frame's median). Goal: each effect's frame at most 1.3x the plain frame. The renderer is
 * whatever OpenGL this process gets (Mesa's llvmpipe under Xvfb here; a GPU's driver elsewhere): the JSON names it.
 * A frame is Render() and the read-back of the image, medians of RUNS frames. Usage:
 * ObscuraBenchHostView SHARED_DIR [RUNS] [SIZE]. */
#include "obscuraBackground.h"
#include "obscuraBenchUtilities.h"
#include "obscuraFraming.h"
#include "obscuraHostView.h"
#include "obscuraStudyDefaults.h"
#include "obscuraVolumeIO.h"
#include "vtkObscuraLogic.h"
#include "vtkObscuraVolumeIllumination.h"
#include "itkMultiThreaderBase.h"
#include <vtkOpenGLRenderWindow.h>
#include <nlohmann/json.hpp>
#include <filesystem>
#include <iostream>

using json = nlohmann::json;

int
main(int argc, char ** argv)
{
  const std::string shared = argc > 1 ? argv[1] : "";
  const int         runs = argc > 2 ? std::max(1, std::atoi(argv[2])) : 5;
  const int         size = argc > 3 ? std::max(64, std::atoi(argv[3])) : 512;
  const std::string ct = shared + "/data/CT_AVM.nii.gz";
  json              out = { { "machine", obscura_bench::Machine() },
                            { "threads", itk::MultiThreaderBase::GetGlobalDefaultNumberOfThreads() },
                            { "goals", { { "effect_frame_vs_plain_frame", 1.3 } } } };
  if (shared.empty() || !std::filesystem::exists(ct))
  {
    out["skipped"] = "no " + ct;
    std::cout << out.dump(2) << std::endl;
    return 0;
  }
  try
  {
    using namespace obscura;
    const VolumeType::Pointer volume = ReadVolume(ct);
    const VolumeGeometry      g = VolumeGeometry::FromImage(volume.GetPointer());
    const StudyDefaults       defaults = ChooseStudyDefaults(volume, "", DetectBackground(volume));
    const auto                image = ToVTKImage(volume.GetPointer());
    const auto                property = defaults.transferFunction.ToVolumeProperty();
    const Camera              camera = FramingCamera(g, defaults.objectBox, { 0.0, -1.0, 0.0 }, true);
    const double              step = 0.5 * std::min({ g.spacing.x, g.spacing.y, g.spacing.z });

    // The effect volumes, as a host gets them from the logic.
    vtkNew<vtkObscuraLogic> logic;
    logic->SetVolume(image);
    logic->SetVolumeProperty(property);
    logic->SetViewpoints(42);
    logic->SetVolumetricAORadiusMm(defaults.volumetricAORadiusMm);
    logic->SetObscuranceMaximumDistance(defaults.obscuranceDmaxMm);
    vtkSmartPointer<vtkImageData> vomi = logic->ComputeAmbientOcclusion();
    vtkSmartPointer<vtkImageData> vao = logic->ComputeVolumetricAmbientOcclusion();
    if (!vomi || !vao || !logic->ComputeObscurances(true, false))
      throw std::runtime_error(logic->GetLastErrorMessage());
    vtkSmartPointer<vtkImageData> obscurance = logic->GetObscurance(), bleeding = logic->GetColorBleeding();

    // One view per configuration, each with its volumes uploaded once, timed round robin (frame r of every view,
    // then frame r + 1): a shared machine's drift falls on every row alike.
    struct Row
    {
      std::string                                   name;
      vtkImageData *                                ambient = nullptr;
      int                                           mode = 0;
      vtkImageData *                                opacity = nullptr;
      bool                                          attach = true;
      std::unique_ptr<obscura_test::HostView>       view;
      vtkSmartPointer<vtkObscuraVolumeIllumination> illumination;
      double                                        firstMs = 0.0;
      std::vector<double>                           ms;
    };
    std::vector<Row> rows;
    const auto add = [&rows](const char * name, vtkImageData * ambient, int mode, vtkImageData * opacity, bool attach) {
      rows.emplace_back();
      rows.back().name = name;
      rows.back().ambient = ambient;
      rows.back().mode = mode;
      rows.back().opacity = opacity;
      rows.back().attach = attach;
    };
    add("VTK's mapper, no Obscura", nullptr, 0, nullptr, false);
    add("Obscura attached, every effect off", nullptr, 0, nullptr, true);
    add("VOMI AO (additive, eq. 3.7)", vomi, vtkObscuraVolumeIllumination::AmbientAdditive, nullptr, true);
    add("volumetric AO (scale)", vao, vtkObscuraVolumeIllumination::AmbientScale, nullptr, true);
    add("obscurance (eq. 5.5)", obscurance, vtkObscuraVolumeIllumination::AmbientObscurance, nullptr, true);
    add("colour bleeding (RGB ambient)", bleeding, vtkObscuraVolumeIllumination::AmbientScale, nullptr, true);
    add("opacity modulation (a factor volume)", nullptr, 0, vao, true);
    for (Row & row : rows)
    {
      row.view = std::make_unique<obscura_test::HostView>(image, property, size, size, step);
      if (row.attach)
      {
        row.illumination = vtkSmartPointer<vtkObscuraVolumeIllumination>::New();
        row.illumination->Attach(row.view->renderer, row.view->volume);
        if (row.ambient)
        {
          row.illumination->SetAmbientVolume(row.ambient);
          row.illumination->SetAmbientMode(row.mode);
        }
        if (row.opacity)
          row.illumination->SetOpacityModulationVolume(row.opacity);
      }
      // The first frame compiles the shader and uploads the volume and the effect's texture.
      row.firstMs = obscura_bench::Milliseconds([&] { row.view->Render(camera); });
    }
    for (int r = 0; r < runs; ++r)
      for (Row & row : rows)
        row.ms.push_back(obscura_bench::Milliseconds([&] { row.view->Render(camera); }));
    const double plain = obscura_bench::Median(rows[1].ms), vtkMedian = obscura_bench::Median(rows[0].ms);
    json         table = json::array();
    double       worst = 0.0;
    for (std::size_t k = 0; k < rows.size(); ++k)
    {
      const Row &    row = rows[k];
      const double   median = obscura_bench::Median(row.ms);
      json           j = { { "effect", row.name },
                           { "frame_ms", median },
                           { "vs_plain", median / plain },
                           { "vs_vtk", median / vtkMedian },
                           { "first_frame_ms", row.firstMs },
                           { "all_frame_ms", row.ms } };
      vtkImageData * effect = row.ambient ? row.ambient : row.opacity;
      if (effect)
      {
        // What the class uploads: the ambient as RGBA bytes (colour bleeding too), a factor as one float.
        j["effect_texture_mb"] = effect->GetNumberOfPoints() * 4.0 / 1e6;
        worst = std::max(worst, median / plain);
      }
      table.push_back(j);
      std::cerr << "bench host view: " << row.name << " " << median << " ms" << std::endl;
    }
    auto * window = vtkOpenGLRenderWindow::SafeDownCast(rows[0].view->window.GetPointer());
    out["renderer"] = "unknown";
    if (window)
    {
      const std::string capabilities = window->ReportCapabilities();
      const auto        at = capabilities.find("OpenGL renderer string:");
      if (at != std::string::npos)
        out["renderer"] = capabilities.substr(at + 24, capabilities.find('\n', at) - at - 24);
    }
    // The upload of an ambient volume alone: set again on a warm view, its next frame less a frame's median.
    Row &        vao_row = rows[3];
    const double median = obscura_bench::Median(vao_row.ms);
    vao_row.illumination->SetAmbientVolume(vao);
    const double reupload = obscura_bench::Milliseconds([&] { vao_row.view->Render(camera); });
    // Switching: what a key press costs (no upload, no new shader).
    const int           uploads = vao_row.illumination->GetNumberOfUploads();
    std::vector<double> toggles;
    for (int r = 0; r < runs; ++r)
    {
      vao_row.illumination->SetAmbientEnabled(r % 2 == 0);
      toggles.push_back(obscura_bench::Milliseconds([&] { vao_row.view->Render(camera); }));
    }
    out["host_view_CT_AVM"] = { { "size", size },
                                { "runs", runs },
                                { "voxels", g.VoxelCount() },
                                { "rows", table },
                                { "ambient_upload_ms", reupload - median },
                                { "worst_effect_vs_plain", worst },
                                { "toggle_frame_ms", obscura_bench::Median(toggles) },
                                { "uploads_during_toggles", vao_row.illumination->GetNumberOfUploads() - uploads } };
  }
  catch (const std::exception & e)
  {
    std::cerr << "ObscuraBenchHostView: error: " << e.what() << std::endl;
    return 1;
  }
  std::cout << out.dump(2) << std::endl;
  return 0;
}
