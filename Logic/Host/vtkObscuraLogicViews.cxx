// SPDX-License-Identifier: BSD-3-Clause
// vtkObscuraLogic's view computations: the viewpoint measures and the best view (thesis ch. 3) and the exploded view
// (ch. 4), which answer with tables, a camera and the slabs' planes and transforms.
#include "vtkObscuraLogicInternals.h"
#include "obscuraExplodedViewLogic.h"
#include "obscuraRayGeometry.h"
#include "obscuraVTKConversions.h"
#include "obscuraVolumeRenderer.h"
#include <vtkCamera.h>

using obscura::host::AppendRow;
using obscura::host::ChannelSettings;
using obscura::host::ItemAt;
using obscura::host::NewTable;
using obscura::host::OptionOf;
using obscura::host::RequireSphere;

namespace
{
const char * const kMeasureColumns[] = { "visibility", "p_v", "VE", "VMI", "INF" };
} // namespace

vtkTable *
vtkObscuraLogic::ComputeViewpointMeasures()
{
  Internals &                 in = *this->Internal;
  vtkSmartPointer<vtkTable> & table = in.viewpointMeasures;
  table = nullptr;
  const bool ok = this->Guard([&] {
    obscura::VisibilityChannelSettings s = ChannelSettings(this->Viewpoints, this->RaySpacing, this->SampleDistance);
    s.measures = true;
    in.RequireVolume("viewpoint measures");
    const auto out = obscura::ComputeVisibilityChannel(in.volume, in.Classification(), in.labels, in.selection, s);
    const obscura::ViewpointMeasures & m = out.measures;
    const std::vector<double> *        columns[] = {
             &m.visibility, &m.probability, &m.entropy, &m.mutualInformation, &m.informativeness
    };
    table = NewTable({ "index", "x", "y", "z", "visibility", "p_v", "VE", "VMI", "INF" });
    for (std::size_t v = 0; v < s.directions.size(); ++v)
      AppendRow(table,
                { double(v),
                  s.directions[v].x,
                  s.directions[v].y,
                  s.directions[v].z,
                  (*columns[0])[v],
                  (*columns[1])[v],
                  (*columns[2])[v],
                  (*columns[3])[v],
                  (*columns[4])[v] });
  });
  if (!ok)
    table = nullptr; // not a half-filled table
  return table;
}

vtkIdType
vtkObscuraLogic::GetBestViewRow(vtkTable * measures, int measure)
{
  vtkIdType  best = 0;
  const bool ok = this->Guard([&] {
    static const char * const names[] = { "VE", "VMI", "INF" };
    if (measure < ViewpointEntropy || measure > Informativeness)
      throw obscura::Error("best view", std::to_string(measure) + " is not a ViewMeasure (VE, VMI or INF)");
    const std::string name = names[measure];
    vtkDataArray *    column = measures ? vtkDataArray::SafeDownCast(measures->GetColumnByName(name.c_str())) : nullptr;
    if (!column || column->GetNumberOfTuples() == 0)
      throw obscura::Error("best view", "the table has no " + name + " column");
    const bool largest = measure != ViewpointMutualInformation;
    for (vtkIdType r = 1; r < column->GetNumberOfTuples(); ++r) // lowest index on ties, as the modules report
      if (largest ? column->GetTuple1(r) > column->GetTuple1(best) : column->GetTuple1(r) < column->GetTuple1(best))
        best = r;
  });
  if (!ok)
    return -1;
  return best;
}

bool
vtkObscuraLogic::GetBestViewCamera(vtkTable * measures, int measure, vtkCamera * camera)
{
  Internals &     in = *this->Internal;
  const vtkIdType row = this->GetBestViewRow(measures, measure);
  if (row < 0)
    return false;
  const bool ok = this->Guard([&] {
    in.RequireVolume("choosing a view");
    if (!camera)
      throw obscura::Error("best view", "no vtkCamera given");
    for (const char * axis : { "x", "y", "z" })
      if (!measures->GetColumnByName(axis))
        throw obscura::Error("best view", std::string("the table has no ") + axis + " column");
    const glm::dvec3              direction(measures->GetValueByName(row, "x").ToDouble(),
                               measures->GetValueByName(row, "y").ToDouble(),
                               measures->GetValueByName(row, "z").ToDouble());
    const obscura::VolumeGeometry g = obscura::VolumeGeometry::FromImage(in.volume.GetPointer());
    obscura::ToVTKCamera(obscura::Camera::LookingAt(g, direction, true), camera);
  });
  if (!ok)
    return false;
  return true;
}

vtkPolyData *
vtkObscuraLogic::GetViewpointSphere(vtkTable * measures)
{
  Internals &                    in = *this->Internal;
  vtkSmartPointer<vtkPolyData> & sphereData = in.viewpointSphere;
  sphereData = nullptr;
  this->Guard([&] {
    in.RequireVolume("placing the sphere");
    RequireSphere(this->Viewpoints, "Viewpoints");
    const obscura::ViewpointSphere             sphere(this->Viewpoints);
    std::map<std::string, std::vector<double>> arrays;
    if (measures)
    {
      if (measures->GetNumberOfRows() != sphere.Size())
        throw obscura::Error("viewpoint sphere",
                             "the table's rows do not match the sphere of " + std::to_string(sphere.Size()));
      for (const char * name : kMeasureColumns)
        if (vtkDataArray * a = vtkDataArray::SafeDownCast(measures->GetColumnByName(name)))
          for (vtkIdType r = 0; r < a->GetNumberOfTuples(); ++r)
            arrays[name].push_back(a->GetTuple1(r));
    }
    const obscura::VolumeGeometry g = obscura::VolumeGeometry::FromImage(in.volume.GetPointer());
    sphereData = obscura::ViewpointSphereToPolyData(sphere, arrays, g.radius, g.centre);
  });
  return sphereData;
}

vtkTable *
vtkObscuraLogic::ComputeExplodedView()
{
  Internals & in = *this->Internal;
  in.slabs = in.entropyRates = nullptr;
  in.planes.clear();
  in.transforms.clear();
  in.planesPolyData = nullptr;
  const bool ok = this->Guard([&] {
    in.RequireVolume("an exploded view");
    RequireSphere(this->ExplodedViewpoints, "ExplodedViewpoints");
    obscura::ExplodedViewJob job;
    job.strategy = OptionOf<obscura::SlabStrategy>(this->ExplodedSlabStrategy, "ExplodedSlabStrategy");
    job.slabs = this->Slabs;
    job.threshold = this->SlabThreshold;
    job.viewpoints = this->ExplodedViewpoints;
    job.gap = this->SlabGap;
    job.entropy.raySpacing = this->RaySpacing;
    job.entropy.sampleDistance = this->SampleDistance;
    const obscura::ExplodedView view = obscura::ComputeExplodedView(in.volume, in.labels, in.selection, job);
    const obscura::SlabTable &  t = view.table;
    vtkSmartPointer<vtkTable> slabs = NewTable({ "start", "end", "firstSlice", "sliceCount", "voxels", "translation" });
    for (int i = 0; i < t.Slabs(); ++i)
      AppendRow(slabs,
                { t.start[i],
                  t.end[i],
                  double(t.firstSlice[i]),
                  double(t.sliceCount[i]),
                  double(t.voxels[i]),
                  t.translation[i] });
    const obscura::VolumeGeometry  g = obscura::VolumeGeometry::FromImage(in.volume.GetPointer());
    const obscura::ViewpointSphere sphere(job.viewpoints);
    vtkSmartPointer<vtkTable>      rates = NewTable({ "index", "x", "y", "z", "entropyRate" });
    for (int v = 0; v < sphere.Size(); ++v)
    {
      const glm::dvec3 d = sphere.Direction(v);
      AppendRow(rates, { double(v), d.x, d.y, d.z, view.rates.rate[v] });
    }
    // Kept only once everything succeeded.
    for (int a = 0; a < 3; ++a)
    {
      this->ExplodedAxis[a] = t.axis[a];
      this->ExplodedCentre[a] = t.centre[a];
    }
    in.planes = obscura::CuttingPlanes(t);
    in.transforms = obscura::SlabTransforms(t);
    in.planesPolyData = obscura::CuttingPlanesToPolyData(t, 2.0 * g.radius);
    in.entropyRates = rates;
    in.slabs = slabs;
  });
  if (!ok)
    return nullptr;
  return in.slabs;
}

int
vtkObscuraLogic::GetNumberOfCuttingPlanes()
{
  return static_cast<int>(this->Internal->planes.size());
}

vtkPlane *
vtkObscuraLogic::GetCuttingPlane(int index)
{
  return ItemAt(this->Internal->planes, index);
}

int
vtkObscuraLogic::GetNumberOfSlabTransforms()
{
  return static_cast<int>(this->Internal->transforms.size());
}

vtkTransform *
vtkObscuraLogic::GetSlabTransform(int index)
{
  return ItemAt(this->Internal->transforms, index);
}

vtkPolyData *
vtkObscuraLogic::GetCuttingPlanesPolyData()
{
  return this->Internal->planesPolyData;
}

vtkTable *
vtkObscuraLogic::GetEntropyRates()
{
  return this->Internal->entropyRates;
}
