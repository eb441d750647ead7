// SPDX-License-Identifier: BSD-3-Clause
/** \file
 * \brief The viewer's study, window, camera, legend and keys (obscuraViewer.h); its effects are in
 * obscuraViewerEffects.cxx. */
#include "obscuraBackground.h"
#include "obscuraClassification.h"
#include "obscuraDicomStudy.h"
#include "obscuraError.h"
#include "obscuraExposure.h"
#include "obscuraFraming.h"
#include "obscuraInputs.h"
#include "obscuraStudyDefaults.h"
#include "obscuraTurntable.h"
#include "obscuraVTKConversions.h"
#include "obscuraViewer.h"
#include "obscuraVolumeIO.h"

#include "itkBinShrinkImageFilter.h"
#include "itkCastImageFilter.h"

#include <CLI/CLI.hpp>
#include <vtkAutoInit.h>
#include <vtkCallbackCommand.h>
#include <vtkCamera.h>
#include <vtkDataArray.h>
#include <vtkImageData.h>
#include <vtkInteractorStyleTrackballCamera.h>
#include <vtkNew.h>
#include <vtkObjectFactory.h>
#include <vtkOpenGLGPUVolumeRayCastMapper.h>
#include <vtkPointData.h>
#include <vtkPNGWriter.h>
#include <vtkRenderWindow.h>
#include <vtkRenderWindowInteractor.h>
#include <vtkRenderer.h>
#include <vtkSmartPointer.h>
#include <vtkTable.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>
#include <vtkVolume.h>
#include <vtkVolumeProperty.h>
#include <vtkWindowToImageFilter.h>

#include <algorithm>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <iostream>
#include <sstream>

namespace obscura::viewer
{
vtkStandardNewMacro(ViewerStyle);

void
ViewerStyle::OnChar()
{
  const char code = this->Interactor->GetKeyCode();
  if (code > ' ' && code < 127 && this->onKey)
    this->onKey(std::string(1, code));
}

void
Viewer::Load()
{
  const Options & o = m_Options;
  m_Volume = obscura::ReadVolume(o.study);
  if (o.shrink > 1) // a quick look at a large study (and the tests' small volume)
  {
    auto shrink = itk::BinShrinkImageFilter<obscura::VolumeType, obscura::VolumeType>::New();
    shrink->SetInput(m_Volume);
    shrink->SetShrinkFactors(static_cast<unsigned int>(o.shrink));
    shrink->Update();
    m_Volume = shrink->GetOutput();
    m_Volume->DisconnectPipeline();
  }
  m_Geometry = obscura::VolumeGeometry::FromImage(m_Volume.GetPointer());
  // The study's transfer function and radii from its data, as a session's "auto" chooses them; DICOM's Modality
  // of the series ReadVolume reads (the largest).
  std::string     modality;
  std::error_code ec;
  if (std::filesystem::is_directory(o.study, ec))
  {
    int slices = -1;
    for (const obscura::DicomSeriesInfo & info : obscura::ListDicomSeries(o.study))
      if (info.sliceCount > slices)
      {
        modality = info.modality;
        slices = info.sliceCount;
      }
  }
  const obscura::Background    background = obscura::DetectBackground(m_Volume);
  const obscura::StudyDefaults defaults = obscura::ChooseStudyDefaults(m_Volume, modality, background);
  m_TransferFunctionName = defaults.preset.empty() ? std::string("grey ramp") : defaults.preset;
  m_Shown = obscura::VisibleVoxels(
    m_Volume, obscura::ClassifyVolume(defaults.transferFunction, m_Volume, m_TransferFunctionName, o.study));
  for (std::size_t i = 0; i < m_Shown.size(); ++i)
    m_Shown[i] &= background.object[i];
  if (std::none_of(m_Shown.begin(), m_Shown.end(), [](std::uint8_t v) { return v != 0; }))
    m_Shown.assign(m_Shown.size(), 1); // nothing of the object is visible: frame the volume

  if (!o.mask.empty())
  {
    obscura::LabelMapType::Pointer labels = obscura::LoadMask(o.mask, o.segments, m_Volume, m_Selection, &m_Table);
    obscura::CheckMaskInObject(labels, m_Selection, background.object, o.mask, o.study);
    auto cast = itk::CastImageFilter<obscura::LabelMapType, obscura::VolumeType>::New();
    cast->SetInput(labels);
    cast->Update();
    m_Labels = obscura::ToVTKImage(cast->GetOutput());
  }

  m_Image = obscura::ToVTKImage(m_Volume);
  m_Property = defaults.transferFunction.ToVolumeProperty();
  auto check = [](bool ok, vtkObscuraLogic * logic) {
    if (!ok)
      throw obscura::Error(logic->GetLastErrorMessage());
  };
  check(m_Logic->SetVolume(m_Image), m_Logic);
  check(m_Logic->SetVolumeProperty(m_Property), m_Logic);
  m_Logic->SetViewpoints(o.viewpoints);
  m_Logic->SetVolumetricAORadiusMm(defaults.volumetricAORadiusMm);
  m_Logic->SetObscuranceMaximumDistance(defaults.obscuranceDmaxMm);
  m_ImportanceRadiusMm = defaults.spatialImportanceRadiusMm;
  m_Logic->SetObscuranceDirections(42); // the demo session's; 162 takes four times as long for a similar image
}

void
Viewer::Open()
{
  const Options & o = m_Options;
  m_Window->SetSize(o.width, o.height);
  m_Window->SetOffScreenRendering(o.offscreen ? 1 : 0);
  m_Window->SetWindowName((std::string(kProgram) + ": " + o.study).c_str());
  m_Window->AddRenderer(m_Renderer);
  m_Renderer->SetBackground(0.08, 0.08, 0.1);
  m_Mapper->SetInputData(m_Image);
  // A fixed step (half the smallest spacing, as Obscura's renderer), so a picture does not depend on how fast the
  // last one was drawn: switching an effect off gives the same pixels back.
  m_Mapper->SetAutoAdjustSampleDistances(0);
  m_Mapper->SetSampleDistance(float(0.5 * m_Geometry.MinSpacing()));
  m_Actor->SetMapper(m_Mapper);
  m_Actor->SetProperty(m_Property);
  m_Renderer->AddVolume(m_Actor);
  if (!m_Illumination->Attach(m_Renderer, m_Actor))
    throw obscura::Error(m_Illumination->GetLastErrorMessage());

  // The legend (upper left) and the progress line (lower left), in a fixed-width font so the states line up.
  const int fontSize = std::max(10, std::min(o.width, o.height) / 48);
  for (vtkTextActor * text : { m_Legend.GetPointer(), m_StatusLine.GetPointer() })
  {
    vtkTextProperty * p = text->GetTextProperty();
    p->SetFontFamilyToCourier();
    p->SetFontSize(fontSize);
    p->SetColor(0.92, 0.92, 0.92);
    p->SetBackgroundColor(0.0, 0.0, 0.0);
    p->SetBackgroundOpacity(0.55);
    text->GetPositionCoordinate()->SetCoordinateSystemToNormalizedViewport();
    m_Renderer->AddActor2D(text);
  }
  m_Legend->GetTextProperty()->SetVerticalJustificationToTop();
  m_Legend->SetPosition(0.01, 0.99);
  m_StatusLine->SetPosition(0.01, 0.01);
  m_StatusLine->SetVisibility(0);
  UpdateLegend();

  if (!o.offscreen)
  {
    m_Interactor = vtkSmartPointer<vtkRenderWindowInteractor>::New();
    vtkNew<ViewerStyle> style;
    style->onKey = [this](const std::string & key) {
      if (!this->Key(key))
        m_Interactor->TerminateApp();
    };
    // Half the rays while the mouse turns the view: a fixed step would make dragging slow on a slow GPU.
    vtkNew<vtkCallbackCommand> coarse, fine;
    coarse->SetClientData(m_Mapper.GetPointer());
    coarse->SetCallback([](vtkObject *, unsigned long, void * mapper, void *) {
      static_cast<vtkOpenGLGPUVolumeRayCastMapper *>(mapper)->SetImageSampleDistance(2.0f);
    });
    fine->SetClientData(m_Mapper.GetPointer());
    fine->SetCallback([](vtkObject *, unsigned long, void * mapper, void *) {
      static_cast<vtkOpenGLGPUVolumeRayCastMapper *>(mapper)->SetImageSampleDistance(1.0f);
    });
    style->AddObserver(vtkCommand::StartInteractionEvent, coarse);
    style->AddObserver(vtkCommand::EndInteractionEvent, fine);
    m_Interactor->SetInteractorStyle(style);
    m_Interactor->SetRenderWindow(m_Window);
    m_Interactor->Initialize();
  }
  // A first picture from the default view while the best view is computed.
  SetCamera(obscura::Camera::LookingAt(m_Geometry, glm::dvec3(0.0, -1.0, 0.0), false));
  glm::dvec3 direction(0.0, -1.0, 0.0); // anterior, the usual first look, if the measures fail
  Compute("best view (VMI, " + std::to_string(o.viewpoints) + " viewpoints)", [&] {
    vtkTable *        table = m_Logic->ComputeViewpointMeasures();
    vtkNew<vtkCamera> best;
    if (!table || !m_Logic->GetBestViewCamera(table, vtkObscuraLogic::ViewpointMutualInformation, best))
      return false;
    const double * p = best->GetPosition();
    const double * f = best->GetFocalPoint();
    direction = glm::normalize(glm::dvec3(p[0] - f[0], p[1] - f[1], p[2] - f[2]));
    return true;
  });
  // Perspective, framed on the voxels the transfer function shows (a sample reaches one voxel from its centre).
  m_BestView =
    obscura::FramingCameraOnVoxels(m_Geometry, m_Shown, direction, false, double(o.width) / double(o.height), 1.0, 1.0);
  SetCamera(m_BestView);
  Render();
}

void
Viewer::SetCamera(const obscura::Camera & camera)
{
  obscura::ToVTKCamera(camera, m_Renderer->GetActiveCamera());
  m_Renderer->ResetCameraClippingRange();
}

void
Viewer::Render()
{
  m_Renderer->ResetCameraClippingRange();
  m_Window->Render();
}

void
Viewer::UpdateLegend()
{
  std::ostringstream text;
  auto               line = [&](const std::string & key, const std::string & name, bool on) {
    text << key << "  " << name << std::string(name.size() < 24 ? 24 - name.size() : 1, ' ') << (on ? "on" : "off")
         << "\n";
  };
  const std::filesystem::path study = std::filesystem::path(m_Options.study).lexically_normal();
  const std::string           name = study.has_filename() ? study.filename().string() // a DICOM folder's "CT5N/"
                                                          : study.parent_path().filename().string();
  text << name << ", " << m_TransferFunctionName << "\n";
  for (int e = VomiAO; e <= ColorBleeding; ++e)
    line(std::to_string(e), kAmbientNames[e], m_Ambient == e);
  for (int e = FocusContextOpacity; e <= ImportanceOpacity; ++e)
    line(kOpacityKeys[e], kOpacityNames[e], m_Opacity == e);
  line("0", "importance colour", m_ImportanceColourOn);
  if (m_Labels)
    line("6", "segment focus+context", m_SegmentsOn);
  text << "t  turntable (T: save frames)\n"
       << "s  screenshot  r  best view\n"
       << "h  hide text   q  quit";
  m_Legend->SetInput(text.str().c_str());
  m_Legend->SetVisibility(m_Overlay);
}

void
Viewer::Status(const std::string & text)
{
  m_StatusLine->SetInput(text.c_str());
  m_StatusLine->SetVisibility(m_Overlay && !text.empty());
}

bool
Viewer::Compute(const std::string & what, const std::function<bool()> & body)
{
  std::cout << "computing " << what << "... " << std::flush;
  if (!m_Options.offscreen) // shown while it computes, even with the text hidden
  {
    m_StatusLine->SetInput(("computing " + what + "...").c_str());
    m_StatusLine->SetVisibility(1);
    Render();
  }
  const auto   start = std::chrono::steady_clock::now();
  const bool   ok = body();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  char         time[32];
  std::snprintf(time, sizeof(time), seconds < 1.0 ? "%.2f s" : "%.1f s", seconds);
  if (ok)
  {
    std::cout << time << std::endl;
    Status(what + ": " + time);
  }
  else
  {
    std::string message = m_Logic->GetLastErrorMessage();
    if (message.empty())
      message = m_Illumination->GetLastErrorMessage();
    std::cout << "failed" << std::endl;
    std::cerr << kProgram << ": " << what << ": " << message << std::endl;
    Status(what + " failed: " + message);
  }
  return ok;
}

void
Viewer::Turntable(bool save)
{
  vtkCamera *       vtkCam = m_Renderer->GetActiveCamera();
  const double *    p = vtkCam->GetPosition();
  const double *    f = vtkCam->GetFocalPoint();
  const glm::dvec3  view = glm::normalize(glm::dvec3(p[0] - f[0], p[1] - f[1], p[2] - f[2]));
  vtkNew<vtkCamera> before;
  before->DeepCopy(vtkCam);
  // About the patient's vertical (LPS superior); seen from within 30 degrees of it that would only spin the
  // picture, so then about the picture's vertical.
  glm::dvec3 up(0.0, 0.0, 1.0);
  if (std::abs(glm::dot(view, up)) > std::cos(M_PI / 6.0))
  {
    const double * u = vtkCam->GetViewUp();
    up = glm::normalize(glm::dvec3(u[0], u[1], u[2]) - glm::dot(glm::dvec3(u[0], u[1], u[2]), view) * view);
  }
  // One camera holding the object at every angle (no zoom pumping), from the current direction.
  const auto &                     sp = m_Volume->GetSpacing();
  const obscura::TurntableCylinder cylinder =
    obscura::ObjectCylinder(m_Geometry, m_Shown, up, std::max({ sp[0], sp[1], sp[2] }));
  const obscura::Camera start =
    obscura::TurntableCamera(m_Geometry, cylinder, view, false, double(m_Options.width) / double(m_Options.height));
  const int frames = m_Options.frames;
  std::cout << "turntable: " << frames << " frames" << (save ? ", each saved" : "") << std::endl;
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < frames; ++k)
  {
    SetCamera(obscura::TurnedCamera(start, cylinder.centre, up, 2.0 * M_PI * k / frames));
    Render();
    if (save)
      Screenshot();
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  char         rate[64];
  std::snprintf(rate, sizeof(rate), "turntable: %d frames, %.1f frames/s", frames, frames / seconds);
  Status(rate);
  vtkCam->DeepCopy(before);
  m_Renderer->ResetCameraClippingRange();
}

void
Viewer::Screenshot()
{
  namespace fs = std::filesystem;
  std::string path;
  do // the next free number: a second session in the folder keeps the first one's pictures
  {
    char name[32];
    std::snprintf(name, sizeof(name), "view-%03d.png", m_Screenshot++);
    path = (fs::path(m_Options.screenshots) / name).string();
  } while (fs::exists(path));
  vtkNew<vtkWindowToImageFilter> grab;
  grab->SetInput(m_Window);
  grab->SetInputBufferTypeToRGB();
  grab->ShouldRerenderOff(); // the picture on screen: every key that changes it has drawn it
  grab->Update();
  vtkNew<vtkPNGWriter> writer;
  writer->SetInputConnection(grab->GetOutputPort());
  writer->SetFileName(path.c_str());
  writer->Write();
  if (writer->GetErrorCode() != 0)
    std::cerr << kProgram << ": " << path << ": cannot write the screenshot" << std::endl;
  else
    std::cout << "screenshot " << path << std::endl;
}

bool
Viewer::Key(const std::string & key)
{
  try
  {
    return this->HandleKey(key);
  }
  catch (const std::exception & e) // keep the session: the key's effect is left out
  {
    const std::string what = e.what();
    std::cerr << kProgram << ": key " << key << ": " << what.substr(0, what.find('\n')) << std::endl;
    Status("key " + key + " failed: " + what.substr(0, what.find('\n')));
    Render();
    return true;
  }
}

bool
Viewer::HandleKey(const std::string & key)
{
  if (key == "q")
    return false;
  if (key == "1" || key == "2" || key == "3" || key == "4")
    SetAmbient(key[0] - '0');
  else if (key == "5" || key == "7" || key == "8" || key == "9")
    SetOpacity(key == "5" ? FocusContextOpacity : key[0] - '7' + SaliencyOpacity);
  else if (key == "0")
    ToggleImportanceColour();
  else if (key == "6")
    ToggleSegments();
  else if (key == "t" || key == "T")
    Turntable(key == "T");
  else if (key == "r")
    SetCamera(m_BestView);
  else if (key == "h")
  {
    m_Overlay = !m_Overlay;
    m_StatusLine->SetVisibility(m_Overlay && m_StatusLine->GetInput() && *m_StatusLine->GetInput());
  }
  else if (key == "s")
  {
    Screenshot();
    return true; // the picture is the one on screen
  }
  else
    return true; // not a key of the viewer
  UpdateLegend();
  Render();
  return true;
}

void
Viewer::Interact()
{
  if (m_Interactor)
    m_Interactor->Start();
}
} // namespace obscura::viewer
