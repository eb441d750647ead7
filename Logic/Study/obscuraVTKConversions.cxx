// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraVTKConversions.h"
#include "obscuraError.h"
#include "obscuraVolumeIO.h"
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkDoubleArray.h>
#include <vtkFloatArray.h>
#include <vtkImageData.h>
#include <vtkMatrix3x3.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkXMLPolyDataWriter.h>
#include <algorithm>
#include <cmath>

namespace obscura
{
namespace
{
template <class TImage>
void
CopyGeometryFromVTK(vtkImageData * image, TImage * out, const std::string & what)
{
  const int * dims = image->GetDimensions();
  if (image->GetNumberOfPoints() == 0)
    throw Error(what, "is empty");
  if (dims[2] < 2)
    throw Error(what, "is a 2D image; a 3D volume is needed");
  if (image->GetNumberOfScalarComponents() != 1)
    throw Error(what, "has " + std::to_string(image->GetNumberOfScalarComponents()) + " components; one is needed");
  typename TImage::SizeType      size;
  typename TImage::PointType     origin;
  typename TImage::SpacingType   spacing;
  typename TImage::DirectionType direction;
  for (int a = 0; a < 3; ++a)
  {
    size[a] = dims[a];
    origin[a] = image->GetOrigin()[a];
    spacing[a] = image->GetSpacing()[a];
    if (!(spacing[a] > 0.0))
      throw Error(what, "has zero or negative spacing");
    for (int b = 0; b < 3; ++b)
      direction[a][b] = image->GetDirectionMatrix()->GetElement(a, b);
  }
  // VTK's origin is the first voxel's centre, like ITK's, once the extent starts at 0.
  const int * extent = image->GetExtent();
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b)
      origin[a] += direction[a][b] * spacing[b] * extent[2 * b];
  out->SetRegions(size);
  out->SetOrigin(origin);
  out->SetSpacing(spacing);
  out->SetDirection(direction);
  out->Allocate();
}
} // namespace

namespace
{
/** An ITK image of float pixels with `components` floats each -> vtkImageData with its geometry. */
template <typename TImage>
vtkSmartPointer<vtkImageData>
ToVTKImageOf(const TImage * volume, int components, const float * values)
{
  auto       image = vtkSmartPointer<vtkImageData>::New();
  const auto size = volume->GetLargestPossibleRegion().GetSize();
  image->SetDimensions(int(size[0]), int(size[1]), int(size[2]));
  image->SetOrigin(volume->GetOrigin()[0], volume->GetOrigin()[1], volume->GetOrigin()[2]);
  image->SetSpacing(volume->GetSpacing()[0], volume->GetSpacing()[1], volume->GetSpacing()[2]);
  double m[9];
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b)
      m[3 * a + b] = volume->GetDirection()[a][b];
  image->SetDirectionMatrix(m);
  vtkNew<vtkFloatArray> scalars;
  scalars->SetName("ImageScalars");
  scalars->SetNumberOfComponents(components);
  scalars->SetNumberOfTuples(vtkIdType(volume->GetLargestPossibleRegion().GetNumberOfPixels()));
  std::copy_n(values, scalars->GetNumberOfValues(), scalars->GetPointer(0));
  image->GetPointData()->SetScalars(scalars);
  return image;
}
} // namespace

vtkSmartPointer<vtkImageData>
ToVTKImage(const VolumeType * volume)
{
  return ToVTKImageOf(volume, 1, volume->GetBufferPointer());
}

vtkSmartPointer<vtkImageData>
ToVTKImage(const RGBVolumeType * volume)
{
  return ToVTKImageOf(volume, 3, &volume->GetBufferPointer()[0][0]);
}

VolumeType::Pointer
FromVTKImage(vtkImageData * image, const std::string & what)
{
  if (!image)
    throw Error(what, "is missing");
  auto out = VolumeType::New();
  CopyGeometryFromVTK(image, out.GetPointer(), what);
  vtkDataArray * scalars = image->GetPointData()->GetScalars();
  float *        p = out->GetBufferPointer();
  for (vtkIdType i = 0; i < scalars->GetNumberOfTuples(); ++i)
  {
    const double v = scalars->GetComponent(i, 0);
    if (!std::isfinite(v))
      throw Error(what, "has NaN or infinite voxels");
    p[i] = static_cast<float>(v);
  }
  return out;
}

LabelMapType::Pointer
LabelMapFromVTKImage(vtkImageData * image, const std::string & what)
{
  if (!image)
    throw Error(what, "is missing");
  auto out = LabelMapType::New();
  CopyGeometryFromVTK(image, out.GetPointer(), what);
  vtkDataArray *   scalars = image->GetPointData()->GetScalars();
  unsigned short * p = out->GetBufferPointer();
  for (vtkIdType i = 0; i < scalars->GetNumberOfTuples(); ++i)
  {
    const double v = scalars->GetComponent(i, 0);
    if (!(v >= 0.0 && v <= 65535.0) || v != std::floor(v))
      throw Error(what, "is not a label map (value " + std::to_string(v) + " is not an integer in 0..65535)");
    p[i] = static_cast<unsigned short>(v);
  }
  return out;
}

vtkSmartPointer<vtkPolyData>
ViewpointSphereToPolyData(const ViewpointSphere & sphere, const std::map<std::string, std::vector<double>> & measures,
                          double radius, const glm::dvec3 & centre)
{
  vtkNew<vtkPoints> points;
  points->SetDataTypeToDouble();
  for (const glm::dvec3 & d : sphere.Directions())
    points->InsertNextPoint(centre.x + radius * d.x, centre.y + radius * d.y, centre.z + radius * d.z);
  vtkNew<vtkCellArray> triangles;
  for (const auto & t : sphere.Triangles())
  {
    const vtkIdType ids[3] = { t[0], t[1], t[2] };
    triangles->InsertNextCell(3, ids);
  }
  auto poly = vtkSmartPointer<vtkPolyData>::New();
  poly->SetPoints(points);
  poly->SetPolys(triangles);
  vtkNew<vtkDoubleArray> index;
  index->SetName("ViewpointIndex");
  for (int i = 0; i < sphere.Size(); ++i)
    index->InsertNextValue(i);
  poly->GetPointData()->AddArray(index);
  for (const auto & [name, values] : measures)
  {
    if (int(values.size()) != sphere.Size())
      throw Error("viewpoint measure " + name,
                  "has " + std::to_string(values.size()) + " values for " + std::to_string(sphere.Size()) +
                    " viewpoints");
    vtkNew<vtkDoubleArray> array;
    array->SetName(name.c_str());
    for (double v : values)
      array->InsertNextValue(v);
    poly->GetPointData()->AddArray(array);
  }
  if (!measures.empty())
    poly->GetPointData()->SetActiveScalars(measures.begin()->first.c_str());
  return poly;
}

void
WritePolyDataAtomically(vtkPolyData * polyData, const std::string & path)
{
  WriteFileAtomically(path, [&](const std::string & tmp) {
    vtkNew<vtkXMLPolyDataWriter> writer;
    writer->SetFileName(tmp.c_str());
    writer->SetInputData(polyData);
    return writer->Write() == 1;
  });
}

void
ToVTKCamera(const Camera & camera, vtkCamera * out)
{
  out->SetPosition(camera.position.x, camera.position.y, camera.position.z);
  out->SetFocalPoint(camera.focalPoint.x, camera.focalPoint.y, camera.focalPoint.z);
  out->SetViewUp(camera.viewUp.x, camera.viewUp.y, camera.viewUp.z);
  out->SetParallelProjection(camera.parallel);
  out->SetParallelScale(camera.parallelScale);
  out->SetViewAngle(camera.viewAngle);
  out->OrthogonalizeViewUp();
}
} // namespace obscura
