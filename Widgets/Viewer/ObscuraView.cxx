// SPDX-License-Identifier: BSD-3-Clause
/** \file
 * \brief ObscuraView: an interactive viewer of a study (a volume file or DICOM folder) with Obscura's illumination
 * effects on VTK's GPU ray caster (vtkObscuraVolumeIllumination), Qt-free.
 *
 * The study opens with its data-chosen transfer function (ChooseStudyDefaults) from its best view (the lowest
 * viewpoint mutual information, thesis sec. 3.3), framed on the voxels it shows. Each effect's volume is computed by
 * vtkObscuraLogic the first time its key switches it on, then kept: switching it off and on again is a uniform.
 * The keys are listed on screen with their state; --keys types keys after the first render (a test's script).
 *
 * Keys: 1 VOMI ambient occlusion, 2 volumetric AO, 3 obscurance (eq. 5.5), 4 colour bleeding (one of 1-4 at a
 * time; its key again switches it off), the opacity factors 5 VOMI focus+context (eq. 3.9), 7 saliency (sec.
 * 5.5.2), 8 AO gradient (sec. 6.4.2), 9 importance (eq. 7.5) (one at a time), 0 importance colour (eq. 7.4), 6
 * segment focus+context (with --mask), t turntable about the patient's vertical (T: a screenshot a frame), s screenshot
 * (view-NNN.png, the next free number), r back to the best view, h hide the text, q quit. The mouse turns the view
 * (VTK's trackball). */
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
#include "obscuraVolumeIO.h"
#include "vtkObscuraLogic.h"
#include "vtkObscuraVolumeIllumination.h"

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
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <iostream>
#include <sstream>

VTK_MODULE_INIT(vtkRenderingOpenGL2);
VTK_MODULE_INIT(vtkRenderingVolumeOpenGL2);
VTK_MODULE_INIT(vtkInteractionStyle);
VTK_MODULE_INIT(vtkRenderingFreeType);

namespace
{
const char * const kProgram = "ObscuraView";

struct Options
{
  std::string              study, mask, segments, screenshots = ".";
  int                      width = 800, height = 800;
  std::vector<std::string> keys;
  bool                     offscreen = false;
  int                      shrink = 1;
  int                      frames = 36;
  int                      viewpoints = 42;
};

/** The ambient effects, one at a time (keys 1-4). */
enum Ambient
{
  NoAmbient = 0,
  VomiAO = 1,
  VolumetricAO = 2,
  Obscurance = 3,
  ColorBleeding = 4
};
const char * const kAmbientNames[] = { "",
                                       "VOMI ambient occlusion",
                                       "volumetric AO",
                                       "obscurance (eq. 5.5)",
                                       "colour bleeding" };
/** The opacity factors, one at a time (keys 5, 7, 8, 9). */
enum Opacity
{
  NoOpacity = -1,
  FocusContextOpacity = 0,
  SaliencyOpacity = 1,
  AOGradientOpacity = 2,
  ImportanceOpacity = 3
};
const char * const kOpacityKeys[] = { "5", "7", "8", "9" };
const char * const kOpacityNames[] = { "VOMI focus+context",
                                       "saliency opacity",
                                       "AO gradient opacity",
                                       "importance opacity" };

/** Trackball camera; every key goes to the viewer (VTK's own keys, '3' stereo, 'e' exit, 'w' wireframe..., are
 * not the viewer's). */
class ViewerStyle : public vtkInteractorStyleTrackballCamera
{
public:
  static ViewerStyle *
  New();
  vtkTypeMacro(ViewerStyle, vtkInteractorStyleTrackballCamera);
  void
  OnChar() override;

  std::function<void(const std::string &)> onKey;
};
vtkStandardNewMacro(ViewerStyle);

void
ViewerStyle::OnChar()
{
  const char code = this->Interactor->GetKeyCode();
  if (code > ' ' && code < 127 && this->onKey)
    this->onKey(std::string(1, code));
}

class Viewer
{
public:
  explicit Viewer(const Options & o)
    : m_Options(o)
  {}
  /** Reads the study (and mask), chooses its transfer function; throws obscura::Error. */
  void
  Load();
  /** The window, the first render, the best view. */
  void
  Open();
  /** One key, typed or scripted; false once the viewer should quit. */
  bool
  Key(const std::string & key);
  void
  Interact();
  /** The keys the viewer knows. */
  static bool
  IsKey(const std::string & key)
  {
    return key.size() == 1 && std::string("1234567890tTsrhq").find(key[0]) != std::string::npos;
  }

private:
  bool
  HandleKey(const std::string & key);
  void
  UpdateLegend();
  void
  Status(const std::string & text);
  /** Runs a computation with a progress line on screen and on stdout ("computing X... 1.2 s"); false when it
   * failed (the logic's message shown and printed). */
  bool
  Compute(const std::string & what, const std::function<bool()> & body);
  bool
  EnsureAmbient(int effect);
  void
  SetAmbient(int effect);
  bool
  EnsureOpacity(int effect);
  void
  SetOpacity(int effect);
  void
  ToggleImportanceColour();
  void
  ToggleSegments();
  void
  Turntable(bool save);
  void
  Screenshot();
  void
  SetCamera(const obscura::Camera & camera);
  void
  Render();

  Options                                    m_Options;
  obscura::VolumeType::Pointer               m_Volume;
  obscura::VolumeGeometry                    m_Geometry;
  std::vector<std::uint8_t>                  m_Shown; // voxels the transfer function shows, in the object
  std::string                                m_TransferFunctionName;
  vtkSmartPointer<vtkImageData>              m_Image, m_Labels;
  std::vector<unsigned short>                m_Selection;
  obscura::LabelTable                        m_Table;
  vtkNew<vtkObscuraLogic>                    m_Logic;
  vtkSmartPointer<vtkVolumeProperty>         m_Property;
  vtkNew<vtkRenderWindow>                    m_Window;
  vtkNew<vtkRenderer>                        m_Renderer;
  vtkNew<vtkOpenGLGPUVolumeRayCastMapper>    m_Mapper;
  vtkNew<vtkVolume>                          m_Actor;
  vtkNew<vtkObscuraVolumeIllumination>       m_Illumination;
  vtkNew<vtkTextActor>                       m_Legend, m_StatusLine;
  vtkSmartPointer<vtkRenderWindowInteractor> m_Interactor;
  obscura::Camera                            m_BestView;
  // The computed volumes, kept once computed (index: Ambient).
  vtkSmartPointer<vtkImageData> m_AmbientVolumes[5];
  double                        m_AmbientHigh[5] = { 1.0, 1.0, 1.0, 1.0, 1.0 };
  int                           m_Ambient = NoAmbient;
  vtkSmartPointer<vtkImageData> m_OpacityVolumes[4]; // index: Opacity
  int                           m_Opacity = NoOpacity;
  vtkSmartPointer<vtkImageData> m_Importance; // Delta D (ch. 7): importance opacity and colour
  double                        m_ImportanceRadiusMm = 0.0;
  bool                          m_ImportanceColourReady = false, m_ImportanceColourOn = false;
  bool                          m_SegmentsReady = false, m_SegmentsOn = false;
  bool                          m_Overlay = true;
  int                           m_Screenshot = 0;
};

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

bool
Viewer::EnsureAmbient(int effect)
{
  vtkSmartPointer<vtkImageData> * volumes = m_AmbientVolumes;
  if (volumes[effect])
    return true;
  auto obscuranceHigh = [&](vtkImageData * obscurance) {
    // Eq. 5.5 has no ambient term: remapped to 1 above the exposed surface's lower quartile (as the session's
    // obscurance render), so an open surface keeps its Blinn-Phong light and only the creases darken.
    const obscura::VolumeType::Pointer o = obscura::FromVTKImage(obscurance, "obscurance");
    return obscura::ObscuranceHighFromSurface(o->GetBufferPointer(), obscura::ExposedSurface(m_Geometry, m_Shown));
  };
  switch (effect)
  {
    case VomiAO:
      return Compute("VOMI ambient occlusion", [&] {
        volumes[VomiAO] = m_Logic->ComputeAmbientOcclusion();
        return volumes[VomiAO] != nullptr;
      });
    case VolumetricAO:
      return Compute("volumetric AO", [&] {
        volumes[VolumetricAO] = m_Logic->ComputeVolumetricAmbientOcclusion();
        return volumes[VolumetricAO] != nullptr;
      });
    case Obscurance:
    case ColorBleeding:
      // Colour bleeding comes with its obscurance; the obscurance alone is faster.
      return Compute(effect == Obscurance ? "obscurance" : "colour bleeding", [&] {
        if (!m_Logic->ComputeObscurances(effect == ColorBleeding, false))
          return false;
        volumes[Obscurance] = m_Logic->GetObscurance();
        m_AmbientHigh[Obscurance] = m_AmbientHigh[ColorBleeding] = obscuranceHigh(volumes[Obscurance]);
        if (effect == ColorBleeding)
          volumes[ColorBleeding] = m_Logic->GetColorBleeding();
        return true;
      });
    default:
      return false;
  }
}

void
Viewer::SetAmbient(int effect)
{
  if (effect == m_Ambient) // the one that is on: off
    effect = NoAmbient;
  if (effect != NoAmbient && !EnsureAmbient(effect))
    return;
  if (effect == NoAmbient)
    m_Illumination->SetAmbientEnabled(false);
  else
  {
    // One ambient volume on the mapper at a time: another effect's volume is uploaded once per switch.
    if (!m_Illumination->SetAmbientVolume(m_AmbientVolumes[effect]))
    {
      Status(std::string(kAmbientNames[effect]) + ": " + m_Illumination->GetLastErrorMessage());
      return;
    }
    // VOMI and volumetric AO added to Blinn-Phong (eq. 3.7, weight 0.5); obscurance and colour bleeding scale the
    // local lighting (eq. 5.5), as the session renders them.
    const bool ao = effect == VomiAO || effect == VolumetricAO;
    m_Illumination->SetAmbientMode(ao ? vtkObscuraVolumeIllumination::AmbientAdditive
                                      : vtkObscuraVolumeIllumination::AmbientObscurance);
    m_Illumination->SetAmbientWeight(0.5);
    m_Illumination->SetAmbientLow(0.0);
    m_Illumination->SetAmbientHigh(m_AmbientHigh[effect]);
    m_Illumination->SetAmbientEnabled(true);
  }
  m_Ambient = effect;
}

bool
Viewer::EnsureOpacity(int effect)
{
  vtkSmartPointer<vtkImageData> & volume = m_OpacityVolumes[effect];
  if (volume)
    return true;
  return Compute(kOpacityNames[effect], [&] {
    switch (effect)
    {
      case FocusContextOpacity: // eq. 3.9: the least informative voxels thinned (x 0.2), the most strengthened
        volume = m_Logic->ComputeFocusContextOpacity(0.3, 0.7, 0.2, 1.5);
        break;
      case SaliencyOpacity: // sec. 5.5.2, as the session: below 0.1 transparent, the most salient doubled
        if (m_Logic->ComputeObscurances(false, true))
          volume = m_Logic->ComputeSaliencyOpacity(m_Logic->GetSaliency(), 0.1, 2.0);
        break;
      case AOGradientOpacity: // sec. 6.4.2, read as the saliency is
        if (vtkImageData * gradient = m_Logic->ComputeVolumetricAOGradient())
          volume = m_Logic->ComputeSaliencyOpacity(gradient, 0.1, 2.0);
        break;
      case ImportanceOpacity: // eq. 7.5 as the session: t_l = t_h = 1, k_l = 2, opacity by normalised |Delta D|
        if (!m_Importance)
          m_Importance = m_Logic->ComputeSpatialImportance(0, m_ImportanceRadiusMm);
        if (m_Importance)
          volume = m_Logic->ComputeImportanceOpacity(m_Importance, 1.0, 1.0, 2.0, 1.0);
        break;
    }
    return volume != nullptr;
  });
}

void
Viewer::SetOpacity(int effect)
{
  if (effect == m_Opacity) // the one that is on: off
    effect = NoOpacity;
  if (effect != NoOpacity && !EnsureOpacity(effect))
    return;
  if (effect == NoOpacity)
    m_Illumination->SetOpacityModulationEnabled(false);
  else if (!m_Illumination->SetOpacityModulationVolume(m_OpacityVolumes[effect])) // uploaded once per switch
  {
    Status(std::string(kOpacityNames[effect]) + ": " + m_Illumination->GetLastErrorMessage());
    return;
  }
  m_Opacity = effect;
}

void
Viewer::ToggleImportanceColour()
{
  if (!m_ImportanceColourReady)
  {
    // Eq. 7.4 as the demo session: every channel + lambda |Delta D|, in units of the intensity range, lambda 1.
    if (!Compute("importance colour", [&] {
          if (!m_Importance)
            m_Importance = m_Logic->ComputeSpatialImportance(0, m_ImportanceRadiusMm);
          if (!m_Importance)
            return false;
          vtkNew<vtkImageData> absolute;
          absolute->DeepCopy(m_Importance);
          vtkDataArray * d = absolute->GetPointData()->GetScalars();
          for (vtkIdType i = 0; i < d->GetNumberOfTuples(); ++i)
            d->SetComponent(i, 0, std::abs(d->GetComponent(i, 0)));
          return bool(m_Illumination->SetColorOffsetVolume(absolute));
        }))
      return;
    const double * range = m_Image->GetScalarRange();
    m_Illumination->SetColorOffsetScale(range[1] > range[0] ? 1.0 / (range[1] - range[0]) : 0.0);
    m_ImportanceColourReady = true;
    m_ImportanceColourOn = true;
  }
  else
    m_ImportanceColourOn = !m_ImportanceColourOn;
  m_Illumination->SetColorOffsetEnabled(m_ImportanceColourOn);
}

void
Viewer::ToggleSegments()
{
  if (!m_Labels)
    return;
  if (!m_SegmentsReady)
  {
    // The segments in their atlas colours (the palette for those without one).
    for (const obscura::Segment & s : m_Table.segments)
      if (s.color)
        m_Illumination->SetSegmentColor(s.label, (*s.color)[0], (*s.color)[1], (*s.color)[2]);
    std::vector<int> focus(m_Selection.begin(), m_Selection.end());
    m_SegmentsReady =
      Compute("segment focus+context", [&] { return m_Illumination->SetSegmentation(m_Labels, focus); });
    if (!m_SegmentsReady)
      return;
    m_SegmentsOn = false;
  }
  m_SegmentsOn = !m_SegmentsOn;
  m_Illumination->SetSegmentFocusEnabled(m_SegmentsOn);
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

std::vector<std::string>
SplitKeys(const std::string & list)
{
  std::vector<std::string> keys;
  std::stringstream        in(list);
  for (std::string key; std::getline(in, key, ',');)
    if (!key.empty())
      keys.push_back(key);
  return keys;
}
} // namespace

int
main(int argc, char ** argv)
{
  Options     o;
  CLI::App    app("ObscuraView: a study with Obscura's illumination effects on VTK's GPU ray caster; the keys are "
                  "listed in the window.",
               kProgram);
  std::string size, keys;
  app.add_option("study", o.study, "the volume: a file (NRRD, NIfTI, MetaImage, DICOM) or a DICOM folder")->required();
  app.add_option("--mask", o.mask, "a label map or .seg.nrrd, resampled onto the study (key 6: focus+context)");
  app.add_option("--segments", o.segments, "the mask's focus segments, names or values (default: all)");
  app.add_option("--size", size, "window size WxH (default 800x800)");
  app.add_option("--keys", keys, "keys typed after the first render, comma-separated (e.g. 2,s,q)");
  app.add_option("--screenshots", o.screenshots, "where 's' writes view-NNN.png (default: the current folder)");
  app.add_flag("--offscreen", o.offscreen, "no window on screen: render, type --keys, exit");
  app.add_option("--shrink", o.shrink, "average the study over N x N x N voxel bins first (default 1)")
    ->check(CLI::Range(1, 16));
  app.add_option("--frames", o.frames, "turntable frames per turn (default 36)")->check(CLI::Range(2, 360));
  app.add_option("--viewpoints", o.viewpoints, "viewpoints searched for the best view (default 42)")
    ->check(CLI::IsMember({ 12, 42, 162, 642, 2562 }));
  try
  {
    app.parse(argc, argv);
    if (!size.empty())
    {
      char               x = 0;
      std::istringstream in(size);
      if (!(in >> o.width >> x >> o.height) || x != 'x' || !in.eof() || o.width < 64 || o.height < 64 ||
          o.width > 8192 || o.height > 8192)
        throw obscura::Error("--size", "'" + size + "' is not WxH with sides of 64 to 8192 pixels");
    }
    if (!o.segments.empty() && o.mask.empty())
      throw obscura::Error("--segments", "needs --mask");
    o.keys = SplitKeys(keys);
    for (const std::string & key : o.keys)
      if (!Viewer::IsKey(key))
        throw obscura::Error("--keys", "'" + key + "' is not a key (1, 2, 3, 4, 5, 6, t, T, s, r, h, q)");
    std::error_code ec;
    if (!std::filesystem::is_directory(o.screenshots, ec))
      throw obscura::Error(o.screenshots, "is not a folder (--screenshots)");
  }
  catch (const CLI::CallForHelp &)
  {
    std::cout << app.help();
    return 0;
  }
  catch (const CLI::ParseError & e)
  {
    std::cerr << kProgram << ": error: " << e.what() << " (--help lists the options)" << std::endl;
    return 2;
  }
  catch (const obscura::Error & e)
  {
    std::cerr << kProgram << ": error: " << e.what() << std::endl;
    return 2;
  }

  Viewer viewer(o);
  try
  {
    viewer.Load();
    viewer.Open();
  }
  catch (const itk::ExceptionObject & e)
  {
    std::cerr << kProgram << ": error: " << obscura::ItkErrorLine(e) << std::endl;
    return 1;
  }
  catch (const std::exception & e)
  {
    const std::string what = e.what();
    std::cerr << kProgram << ": error: " << what.substr(0, what.find('\n')) << std::endl;
    return 1;
  }
  for (const std::string & key : o.keys)
    if (!viewer.Key(key))
      return 0;
  if (!o.offscreen)
    viewer.Interact();
  return 0;
}
