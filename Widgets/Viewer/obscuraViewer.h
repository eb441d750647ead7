// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraViewer_h
#define obscuraViewer_h
/** \file
 * \brief The viewer of ObscuraView (Widgets/Viewer/ObscuraView.cxx): a study on VTK's GPU ray caster with Obscura's
 * illumination effects (vtkObscuraVolumeIllumination), computed by vtkObscuraLogic the first time a key asks. */
#include "obscuraFraming.h"
#include "obscuraSegmentation.h"
#include "vtkObscuraLogic.h"
#include "vtkObscuraVolumeIllumination.h"

#include <vtkImageData.h>
#include <vtkInteractorStyleTrackballCamera.h>
#include <vtkNew.h>
#include <vtkOpenGLGPUVolumeRayCastMapper.h>
#include <vtkRenderWindow.h>
#include <vtkRenderWindowInteractor.h>
#include <vtkRenderer.h>
#include <vtkSmartPointer.h>
#include <vtkTextActor.h>
#include <vtkVolume.h>
#include <vtkVolumeProperty.h>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace obscura::viewer
{
inline const char * const kProgram = "ObscuraView";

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
inline const char * const kAmbientNames[] = { "",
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
inline const char * const kOpacityKeys[] = { "5", "7", "8", "9" };
inline const char * const kOpacityNames[] = { "VOMI focus+context",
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

/** \class Viewer
 * \brief The study, its window and its effects: what each key of ObscuraView does (the keys are listed on screen
 * with their state). An effect's volume is computed once; switching it afterwards is a uniform. */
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
    return key.size() == 1 && std::string(kKeys).find(key[0]) != std::string::npos;
  }
  /** "1, 2, ..., q": the keys, for a message. */
  static std::string
  KeyList()
  {
    std::string list;
    for (const char * k = kKeys; *k; ++k)
      list += std::string(k == kKeys ? "" : ", ") + *k;
    return list;
  }

private:
  static constexpr const char * kKeys = "1234567890tTsrhq";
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
} // namespace obscura::viewer
#endif
