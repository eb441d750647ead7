#include "vtkObscuraLogic.h"
#include "obscuraError.h"
#include "obscuraInputs.h"
#include "obscuraRayGeometry.h"
#include "obscuraVTKConversions.h"
#include "obscuraViewpointSphere.h"
#include "obscuraVolumeRenderer.h"
#include <vtkCamera.h>
#include <vtkDoubleArray.h>
#include <vtkImageData.h>
#include <vtkObjectFactory.h>
#include <vtkPlane.h>
#include <vtkTransform.h>
#include <vtkPolyData.h>
#include <vtkTable.h>
#include <vtkVolumeProperty.h>
#include <map>

vtkStandardNewMacro(vtkObscuraLogic);

vtkObscuraLogic::vtkObscuraLogic()
  : TransferFunction(obscura::TransferFunction::Preset("MR-Brain"))
{}

void
vtkObscuraLogic::PrintSelf(ostream & os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "Volume: " << (this->Volume ? "set" : "(none)") << "\n";
  os << indent << "LabelMap: " << (this->Labels ? "set" : "(none)") << ", " << this->Selection.size()
     << " labels selected\n";
  os << indent << "TransferFunction: " << this->TransferFunctionName << "\n";
  os << indent << "Viewpoints: " << this->Viewpoints << "\n";
  os << indent << "RaySpacing: " << this->RaySpacing << "\n";
  os << indent << "SampleDistance: " << this->SampleDistance << "\n";
}

void
vtkObscuraLogic::SetVolume(vtkImageData * volume)
{
  this->Volume = obscura::FromVTKImage(volume, "volume");
  this->Labels = nullptr;
  this->ClassesValid = false;
  this->Modified();
}

void
vtkObscuraLogic::SetLabelMap(vtkImageData * labels, const std::vector<unsigned short> & selected)
{
  this->RequireVolume("a label map");
  if (!labels)
  {
    this->Labels = nullptr;
    this->Selection.clear();
    this->Modified();
    return;
  }
  auto map = obscura::LabelMapFromVTKImage(labels, "label map");
  if (map->GetLargestPossibleRegion() != this->Volume->GetLargestPossibleRegion())
    throw obscura::Error("label map", "is not on the volume's voxel grid");
  this->Selection = selected.empty() ? obscura::LabelsPresent(map) : selected;
  this->Labels = map;
  this->Modified();
}

void
vtkObscuraLogic::SetVolumeProperty(vtkVolumeProperty * property)
{
  this->TransferFunction = obscura::TransferFunction::FromVolumeProperty(property);
  this->TransferFunctionName = "vtkVolumeProperty";
  this->ClassesValid = false;
  this->Modified();
}

void
vtkObscuraLogic::SetTransferFunctionPreset(const std::string & name)
{
  if (!obscura::IsPresetName(name))
    throw obscura::Error(name, "is not a transfer-function preset");
  this->TransferFunction = obscura::TransferFunction::Preset(name);
  this->TransferFunctionName = name;
  this->ClassesValid = false;
  this->Modified();
}

vtkSmartPointer<vtkVolumeProperty>
vtkObscuraLogic::GetVolumeProperty() const
{
  return this->TransferFunction.ToVolumeProperty();
}

void
vtkObscuraLogic::RequireVolume(const char * what) const
{
  if (!this->Volume)
    throw obscura::Error("vtkObscuraLogic", std::string("set a volume before ") + what);
}

const obscura::Classification &
vtkObscuraLogic::Classification()
{
  this->RequireVolume("classifying");
  if (!this->ClassesValid)
  {
    this->Classes = obscura::ClassifyVolume(this->TransferFunction, this->Volume, this->TransferFunctionName, "volume");
    this->ClassesValid = true;
  }
  return this->Classes;
}

namespace
{
obscura::VisibilityChannelSettings
ChannelSettings(int viewpoints, double raySpacing, double sampleDistance)
{
  if (!obscura::ViewpointSphere::IsValidCount(viewpoints))
    throw obscura::Error("viewpoints", std::to_string(viewpoints) + " is not one of 12, 42, 162, 642, 2562");
  const obscura::ViewpointSphere     sphere(viewpoints);
  obscura::VisibilityChannelSettings s;
  for (int v = 0; v < sphere.Size(); ++v)
    s.directions.push_back(sphere.Direction(v));
  s.raySpacing = raySpacing;
  s.sampleDistance = sampleDistance;
  return s;
}
const char * const kMeasureColumns[] = { "visibility", "p_v", "VE", "VMI", "INF" };

/** A table of double columns with these names. */
vtkSmartPointer<vtkTable>
NewTable(std::initializer_list<const char *> names)
{
  auto table = vtkSmartPointer<vtkTable>::New();
  for (const char * name : names)
  {
    vtkNew<vtkDoubleArray> a;
    a->SetName(name);
    table->AddColumn(a);
  }
  return table;
}
void
AppendRow(vtkTable * table, std::initializer_list<double> row)
{
  int c = 0;
  for (double v : row)
    vtkDoubleArray::SafeDownCast(table->GetColumn(c++))->InsertNextValue(v);
}
} // namespace

vtkSmartPointer<vtkImageData>
vtkObscuraLogic::ComputeAmbientOcclusion()
{
  obscura::VisibilityChannelSettings s = ChannelSettings(this->Viewpoints, this->RaySpacing, this->SampleDistance);
  s.ambientOcclusion = true;
  const auto out =
    obscura::ComputeVisibilityChannel(this->Volume, this->Classification(), this->Labels, this->Selection, s);
  return obscura::ToVTKImage(out.ambientOcclusion);
}

vtkSmartPointer<vtkTable>
vtkObscuraLogic::ComputeViewpointMeasures()
{
  obscura::VisibilityChannelSettings s = ChannelSettings(this->Viewpoints, this->RaySpacing, this->SampleDistance);
  s.measures = true;
  const auto out =
    obscura::ComputeVisibilityChannel(this->Volume, this->Classification(), this->Labels, this->Selection, s);
  const obscura::ViewpointMeasures & m = out.measures;
  const std::vector<double> *        columns[] = {
           &m.visibility, &m.probability, &m.entropy, &m.mutualInformation, &m.informativeness
  };
  auto table = vtkSmartPointer<vtkTable>::New();
  auto add = [&](const char * name, const std::vector<double> & values) {
    vtkNew<vtkDoubleArray> a;
    a->SetName(name);
    for (double v : values)
      a->InsertNextValue(v);
    table->AddColumn(a);
  };
  std::vector<double> index, x, y, z;
  for (std::size_t v = 0; v < s.directions.size(); ++v)
  {
    index.push_back(double(v));
    x.push_back(s.directions[v].x);
    y.push_back(s.directions[v].y);
    z.push_back(s.directions[v].z);
  }
  add("index", index);
  add("x", x);
  add("y", y);
  add("z", z);
  for (int c = 0; c < 5; ++c)
    add(kMeasureColumns[c], *columns[c]);
  return table;
}

vtkIdType
vtkObscuraLogic::BestViewRow(vtkTable * measures, const std::string & measure)
{
  const std::map<std::string, bool> largestIsBest{ { "VE", true }, { "INF", true }, { "VMI", false } };
  if (!largestIsBest.count(measure))
    throw obscura::Error("best view", "'" + measure + "' is not VE, VMI or INF");
  vtkDataArray * column = measures ? vtkDataArray::SafeDownCast(measures->GetColumnByName(measure.c_str())) : nullptr;
  if (!column || column->GetNumberOfTuples() == 0)
    throw obscura::Error("best view", "the table has no " + measure + " column");
  const bool largest = largestIsBest.at(measure);
  vtkIdType  best = 0;
  for (vtkIdType r = 1; r < column->GetNumberOfTuples(); ++r) // lowest index on ties, as the modules report
    if (largest ? column->GetTuple1(r) > column->GetTuple1(best) : column->GetTuple1(r) < column->GetTuple1(best))
      best = r;
  return best;
}

void
vtkObscuraLogic::GetBestViewCamera(vtkTable * measures, const std::string & measure, vtkCamera * camera) const
{
  this->RequireVolume("choosing a view");
  const vtkIdType               row = BestViewRow(measures, measure);
  const glm::dvec3              direction(measures->GetValueByName(row, "x").ToDouble(),
                             measures->GetValueByName(row, "y").ToDouble(),
                             measures->GetValueByName(row, "z").ToDouble());
  const obscura::VolumeGeometry g = obscura::VolumeGeometry::FromImage(this->Volume.GetPointer());
  obscura::ToVTKCamera(obscura::Camera::LookingAt(g, direction, true), camera);
}

vtkSmartPointer<vtkPolyData>
vtkObscuraLogic::GetViewpointSphere(vtkTable * measures) const
{
  this->RequireVolume("placing the sphere");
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
  const obscura::VolumeGeometry g = obscura::VolumeGeometry::FromImage(this->Volume.GetPointer());
  return obscura::ViewpointSphereToPolyData(sphere, arrays, g.radius, g.centre);
}

vtkObscuraLogic::ObscuranceImages
vtkObscuraLogic::ComputeObscurances(const obscura::ObscuranceSettings & settings)
{
  this->RequireVolume("obscurances");
  const bool needsClasses = settings.density == itk::ObscuranceEnums::Density::Opacity || settings.colorBleeding ||
                            settings.saliencyViewpoints > 0;
  const obscura::Classification none;
  const auto out = obscura::ComputeObscurances(this->Volume, needsClasses ? this->Classification() : none, settings);
  ObscuranceImages images;
  images.obscurance = obscura::ToVTKImage(out.obscurance);
  if (out.saliency)
    images.saliency = obscura::ToVTKImage(out.saliency);
  if (out.colorBleeding)
    images.colorBleeding = obscura::ToVTKImage(out.colorBleeding);
  return images;
}

vtkSmartPointer<vtkImageData>
vtkObscuraLogic::ComputeVolumetricAmbientOcclusion(const obscura::VolumetricAOSettings & settings)
{
  this->RequireVolume("volumetric ambient occlusion");
  return obscura::ToVTKImage(obscura::ComputeVolumetricAO(this->Volume, settings).ambientOcclusion);
}

vtkSmartPointer<vtkImageData>
vtkObscuraLogic::ComputeSpatialImportance(unsigned int radius, double radiusMm)
{
  this->RequireVolume("spatial importance");
  return obscura::ToVTKImage(obscura::ComputeSpatialImportance(this->Volume, radius, radiusMm).delta);
}

vtkObscuraLogic::DesignedTransferFunction
vtkObscuraLogic::DesignTransferFunction(const obscura::TransferFunctionDesignJob & settings)
{
  this->RequireVolume("designing a transfer function");
  obscura::TransferFunctionDesignJob job = settings;
  job.volume = "volume";
  job.output = job.report = job.augmentedVolume = job.initialTransferFunction = job.color = "";
  obscura::Segmentation segmentation;
  const bool            segments = !job.segments.empty();
  if (segments)
  {
    if (!this->Labels)
      throw obscura::Error("segments", "need a label map (SetLabelMap)");
    segmentation.labelMap = this->Labels;
    job.mask = "label map";
  }
  auto                        design = obscura::PrepareDesign(job, this->Volume, segments ? &segmentation : nullptr);
  const obscura::DesignResult run = obscura::OptimiseDesign(*design, job, nullptr, this->TransferFunction);
  DesignedTransferFunction    out;
  out.property = run.transferFunction.ToVolumeProperty();
  if (segments)
    out.augmentedVolume = obscura::ToVTKImage(obscura::AugmentedVolume(*design));
  out.history = NewTable({ "iteration", "objective", "divergence", "energy", "seconds" });
  for (const auto & it : run.result.history)
    AppendRow(out.history, { double(it.iteration), it.objective, it.divergence, it.energy, it.seconds });
  out.divergence = run.result.best.divergence;
  out.converged = run.result.converged;
  return out;
}

vtkObscuraLogic::ExplodedViewParts
vtkObscuraLogic::ComputeExplodedView(const obscura::ExplodedViewJob & settings)
{
  this->RequireVolume("an exploded view");
  if (!obscura::ViewpointSphere::IsValidCount(settings.viewpoints))
    throw obscura::Error("viewpoints", std::to_string(settings.viewpoints) + " is not one of 12, 42, 162, 642, 2562");
  const obscura::ExplodedView view =
    obscura::ComputeExplodedView(this->Volume, this->Labels, this->Selection, settings);
  ExplodedViewParts out;
  out.table = view.table;
  out.planes = obscura::CuttingPlanes(view.table);
  out.transforms = obscura::SlabTransforms(view.table);
  const obscura::VolumeGeometry g = obscura::VolumeGeometry::FromImage(this->Volume.GetPointer());
  out.planesPolyData = obscura::CuttingPlanesToPolyData(view.table, 2.0 * g.radius);
  const obscura::ViewpointSphere sphere(settings.viewpoints);
  out.entropyRates = NewTable({ "index", "x", "y", "z", "entropyRate" });
  for (int v = 0; v < sphere.Size(); ++v)
  {
    const glm::dvec3 d = sphere.Direction(v);
    AppendRow(out.entropyRates, { double(v), d.x, d.y, d.z, view.rates.rate[v] });
  }
  return out;
}
