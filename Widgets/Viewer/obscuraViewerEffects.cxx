// SPDX-License-Identifier: BSD-3-Clause
/** \file
 * \brief The viewer's effects (keys 1-9 and 0): each effect's volume computed on first use by vtkObscuraLogic,
 * then switched by a uniform of vtkObscuraVolumeIllumination. */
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
} // namespace obscura::viewer
