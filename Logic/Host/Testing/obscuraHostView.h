// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraHostView_h
#define obscuraHostView_h
// A host's interactive view as a test drives it: VTK's vtkOpenGLGPUVolumeRayCastMapper in an off-screen window of
// a given size, black background, one headlight; images read back as RGB floats, row 0 at the top (as
// obscura::VolumeRenderer's). Needs an X display (Testing/Scripts/with-display.sh gives the tests one).
#include "obscuraImageTypes.h"
#include "obscuraVTKConversions.h"
#include "obscuraVolumeRenderer.h"
#include <vtkAutoInit.h>
#include <vtkCamera.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkOpenGLGPUVolumeRayCastMapper.h>
#include <vtkPointData.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkSmartPointer.h>
#include <vtkUnsignedCharArray.h>
#include <vtkVolume.h>
#include <vtkVolumeProperty.h>
#include <vtkWindowToImageFilter.h>
#include <vector>

VTK_MODULE_INIT(vtkRenderingOpenGL2);
VTK_MODULE_INIT(vtkRenderingVolumeOpenGL2);

namespace obscura_test
{
struct HostView
{
  vtkNew<vtkRenderWindow>                 window;
  vtkNew<vtkRenderer>                     renderer;
  vtkNew<vtkOpenGLGPUVolumeRayCastMapper> mapper;
  vtkNew<vtkVolume>                       volume;
  int                                     width, height;

  /** \a image on the mapper with \a property; sampleDistance in mm (0: the mapper's default, adjusted). */
  HostView(vtkImageData * image, vtkVolumeProperty * property, int w, int h, double sampleDistance)
    : width(w)
    , height(h)
  {
    window->SetOffScreenRendering(1);
    window->SetSize(w, h);
    window->AddRenderer(renderer);
    renderer->SetBackground(0, 0, 0);
    mapper->SetInputData(image);
    if (sampleDistance > 0.0)
    {
      mapper->SetAutoAdjustSampleDistances(0);
      mapper->SetSampleDistance(float(sampleDistance));
    }
    volume->SetMapper(mapper);
    volume->SetProperty(property);
    renderer->AddVolume(volume);
  }
  /** The image from \a camera (Obscura's camera, VTK's conventions): w * h * 3 floats in [0, 1]. */
  std::vector<float>
  Render(const obscura::Camera & camera)
  {
    obscura::ToVTKCamera(camera, renderer->GetActiveCamera());
    renderer->ResetCameraClippingRange();
    window->Render();
    vtkNew<vtkWindowToImageFilter> grab;
    grab->SetInput(window);
    grab->ReadFrontBufferOff();
    grab->ShouldRerenderOff(); // the picture of the Render() above, not of a second one
    grab->Update();
    vtkUnsignedCharArray * rgb = vtkUnsignedCharArray::SafeDownCast(grab->GetOutput()->GetPointData()->GetScalars());
    const int              comps = rgb->GetNumberOfComponents();
    std::vector<float>     out(std::size_t(width) * height * 3);
    for (int row = 0; row < height; ++row)
      for (int col = 0; col < width; ++col)
        for (int c = 0; c < 3; ++c) // VTK's rows start at the bottom
          out[(std::size_t(row) * width + col) * 3 + c] =
            rgb->GetValue((vtkIdType(height - 1 - row) * width + col) * comps + c) / 255.0f;
    return out;
  }
};
} // namespace obscura_test
#endif
