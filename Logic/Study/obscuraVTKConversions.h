// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraVTKConversions_h
#define obscuraVTKConversions_h
#include "obscuraImageTypes.h"
#include "obscuraViewpointSphere.h"
#include "obscuraVolumeRenderer.h"
#include <vtkSmartPointer.h>
#include <map>
#include <string>
#include <vector>

class vtkCamera;
class vtkImageData;
class vtkPolyData;

namespace obscura
{
/** \brief ITK volume -> vtkImageData with the same origin, spacing and direction matrix (VTK 9 keeps it), voxel
 * values copied as float. What a host receives. */
vtkSmartPointer<vtkImageData>
ToVTKImage(const VolumeType * volume);
/** \brief An RGB volume (colour bleeding, colour AO) as three float components per voxel. */
vtkSmartPointer<vtkImageData>
ToVTKImage(const RGBVolumeType * volume);
/** \brief vtkImageData (one scalar component, any numeric type) -> ITK float volume with the same geometry.
 * Throws obscura::Error for an empty, 2D or multi-component image. */
VolumeType::Pointer
FromVTKImage(vtkImageData * image, const std::string & what = "vtkImageData");
/** \brief vtkImageData label map (integer scalars 0..65535) -> ITK label map with the same geometry. */
LabelMapType::Pointer
LabelMapFromVTKImage(vtkImageData * image, const std::string & what = "label map");

/** \brief The viewpoint sphere as a vtkPolyData: one point per viewpoint (unit direction scaled by `radius` and
 * centred on `centre`), the icosahedral triangles, and one point-data array per named per-viewpoint measure, so a
 * host can show the sphere coloured by viewpoint entropy, VOMI-based measures and so on. */
vtkSmartPointer<vtkPolyData>
ViewpointSphereToPolyData(const ViewpointSphere & sphere, const std::map<std::string, std::vector<double>> & measures,
                          double radius = 1.0, const glm::dvec3 & centre = glm::dvec3(0.0));
/** \brief Writes a vtkPolyData as XML (.vtp) atomically (obscura::WriteFileAtomically). */
void
WritePolyDataAtomically(vtkPolyData * polyData, const std::string & path);
/** \brief Copies an Obscura camera (LPS, VTK conventions) into a vtkCamera. */
void
ToVTKCamera(const Camera & camera, vtkCamera * out);
} // namespace obscura
#endif
