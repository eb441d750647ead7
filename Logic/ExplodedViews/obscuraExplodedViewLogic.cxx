#include "obscuraExplodedViewLogic.h"
#include "obscuraError.h"
#include "obscuraInputs.h"
#include "obscuraRenderedImage.h"
#include "obscuraVTKConversions.h"
#include "obscuraViewpointSphere.h"
#include "obscuraVolumeIO.h"
#include "obscuraVolumeRenderer.h"
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkDoubleArray.h>
#include <vtkPlane.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkTransform.h>
#include <glm/geometric.hpp>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <map>

namespace obscura
{
SlabStrategy
ParseSlabStrategy(const std::string & text, const std::string & origin)
{
  if (text != "top-down" && text != "bottom-up")
    throw Error(origin, "'" + text + "' is not top-down or bottom-up");
  return text == "top-down" ? SlabStrategy::TopDown : SlabStrategy::BottomUp;
}

std::string
SlabStrategyName(SlabStrategy strategy)
{
  return strategy == SlabStrategy::TopDown ? "top-down" : "bottom-up";
}

SlabTable
MakeSlabTable(const SlabGrid & grid, const SlabPartition & partition, SlabStrategy strategy, double gap)
{
  SlabTable t;
  t.axis = grid.axis;
  t.centre = grid.volumeCentre;
  t.strategy = strategy;
  const int K = partition.Slabs();
  for (int i = 0; i < K; ++i)
  {
    const int first = partition.starts[i], last = i + 1 < K ? partition.starts[i + 1] : grid.slices;
    t.firstSlice.push_back(first);
    t.sliceCount.push_back(last - first);
    t.start.push_back(grid.BoundaryOffset(first));
    t.end.push_back(grid.BoundaryOffset(last));
    std::uint64_t v = 0;
    for (int k = first; k < last; ++k)
    {
      const std::uint8_t * s = grid.Slice(k);
      v += grid.PixelsPerSlice() - std::count(s, s + grid.PixelsPerSlice(), grid.Excluded());
    }
    t.voxels.push_back(v);
    t.translation.push_back(gap * (i - 0.5 * (K - 1)));
  }
  t.boundaryScore = partition.score;
  return t;
}

std::vector<vtkSmartPointer<vtkPlane>>
CuttingPlanes(const SlabTable & table)
{
  std::vector<vtkSmartPointer<vtkPlane>> planes;
  for (double offset : table.Planes())
  {
    auto             p = vtkSmartPointer<vtkPlane>::New();
    const glm::dvec3 o = table.centre + offset * table.axis;
    p->SetOrigin(o.x, o.y, o.z);
    p->SetNormal(table.axis.x, table.axis.y, table.axis.z);
    planes.push_back(p);
  }
  return planes;
}

std::vector<vtkSmartPointer<vtkTransform>>
SlabTransforms(const SlabTable & table)
{
  std::vector<vtkSmartPointer<vtkTransform>> transforms;
  for (double t : table.translation)
  {
    auto x = vtkSmartPointer<vtkTransform>::New();
    x->Translate(t * table.axis.x, t * table.axis.y, t * table.axis.z);
    transforms.push_back(x);
  }
  return transforms;
}

vtkSmartPointer<vtkPolyData>
CuttingPlanesToPolyData(const SlabTable & table, double size)
{
  const ViewFrame   frame(table.axis);
  vtkNew<vtkPoints> points;
  points->SetDataTypeToDouble();
  vtkNew<vtkCellArray>   quads;
  vtkNew<vtkDoubleArray> boundary, offsetArray, score;
  boundary->SetName("Boundary");
  offsetArray->SetName("Offset");
  score->SetName("Score");
  const std::vector<double> planes = table.Planes();
  const double              h = 0.5 * size;
  for (std::size_t i = 0; i < planes.size(); ++i)
  {
    const glm::dvec3 o = table.centre + planes[i] * table.axis;
    vtkIdType        ids[4];
    const double     su[4] = { -h, h, h, -h }, sw[4] = { -h, -h, h, h };
    for (int c = 0; c < 4; ++c)
    {
      const glm::dvec3 p = o + su[c] * frame.u + sw[c] * frame.w;
      ids[c] = points->InsertNextPoint(p.x, p.y, p.z);
    }
    quads->InsertNextCell(4, ids);
    boundary->InsertNextValue(double(i));
    offsetArray->InsertNextValue(planes[i]);
    score->InsertNextValue(i < table.boundaryScore.size() ? table.boundaryScore[i] : 0.0);
  }
  auto poly = vtkSmartPointer<vtkPolyData>::New();
  poly->SetPoints(points);
  poly->SetPolys(quads);
  poly->GetCellData()->AddArray(boundary);
  poly->GetCellData()->AddArray(offsetArray);
  poly->GetCellData()->AddArray(score);
  poly->GetCellData()->SetActiveScalars("Score");
  return poly;
}

ExplodedView
ComputeExplodedView(const VolumeType * volume, const LabelMapType * labels,
                    const std::vector<unsigned short> & selection, const ExplodedViewJob & settings)
{
  const ViewpointSphere sphere(settings.viewpoints);
  EntropyRateEstimator  estimator;
  estimator.SetVolume(volume);
  if (labels)
    estimator.SetMask(labels, selection);
  estimator.SetParameters(settings.entropy);
  ExplodedView view;
  view.rates = estimator.Sphere(sphere);
  const glm::dvec3    axis = sphere.Direction(view.rates.best);
  const SlabGrid      grid = ResampleAlongAxis(volume, axis, settings.entropy.bins, 0.0, labels, selection);
  const SlabPartition partition =
    settings.strategy == SlabStrategy::TopDown
      ? TopDownPartition(SliceHistograms(grid), grid.bins, settings.slabs, settings.threshold)
      : BottomUpGrouping(grid, settings.slabs, settings.threshold);
  const VolumeGeometry g = VolumeGeometry::FromImage(volume);
  view.table = MakeSlabTable(grid, partition, settings.strategy, settings.gap > 0.0 ? settings.gap : 0.1 * g.radius);
  view.countedVoxels = partition.counted;
  return view;
}

NamedResults
RunExplodedView(const ExplodedViewJob & job, const StageProgress & progress)
{
  if (job.slabs < 1)
    throw Error("slabs", "must be at least 1, not " + std::to_string(job.slabs));
  if (!ViewpointSphere::IsValidCount(job.viewpoints))
    throw Error("viewpoints", std::to_string(job.viewpoints) + " is not one of 12, 42, 162, 642, 2562");
  if (job.entropy.bins < 2 || job.entropy.bins > 255)
    throw Error("bins", "must lie in [2, 255], not " + std::to_string(job.entropy.bins));
  if (job.entropy.blockLength < 1 || job.entropy.blockLength > 8)
    throw Error("blockLength", "must lie in [1, 8], not " + std::to_string(job.entropy.blockLength));
  if (!std::isfinite(job.threshold))
    throw Error("threshold", "must be a finite number");
  if (!(job.gap >= 0.0))
    throw Error("gap", "must be non-negative");
  OutputGuard              guard;
  std::vector<std::string> inputs{ job.volume };
  if (!job.mask.empty())
    inputs.push_back(job.mask);
  if (!job.render.empty() && !IsPresetName(job.transferFunction))
    inputs.push_back(job.transferFunction);
  GuardOutputs(guard, inputs, { &job.slabTable, &job.planes, &job.render, &job.viewpointTable, &job.viewpointSphere });
  auto stage = [&](const std::string & name, double f) {
    if (progress)
      progress(name, f);
  };

  stage("read volume", 0.0);
  VolumeType::Pointer         volume = ReadVolume(job.volume, job.series);
  LabelMapType::Pointer       labels;
  std::vector<unsigned short> selection;
  if (!job.mask.empty())
  {
    stage("read mask", 0.05);
    labels = LoadMask(job.mask, job.labels, volume, selection);
  }

  stage("most structured view", 0.1);
  const ExplodedView                        view = ComputeExplodedView(volume, labels, selection, job);
  const ViewpointSphere                     sphere(job.viewpoints);
  const EntropyRateEstimator::SphereRates & rates = view.rates;
  const glm::dvec3                          axis = sphere.Direction(rates.best);
  const SlabTable &                         table = view.table;
  const VolumeGeometry                      g = VolumeGeometry::FromImage(volume.GetPointer());

  stage("write outputs", 0.8);
  if (!job.slabTable.empty())
    WriteTextAtomically(job.slabTable, [&](std::ostream & out) {
      out << "slab,strategy,axis_x,axis_y,axis_z,start_mm,end_mm,thickness_mm,first_slice,slices,voxels,"
             "translation_mm,score_before\n";
      for (int i = 0; i < table.Slabs(); ++i)
      {
        out << i << ',' << SlabStrategyName(table.strategy) << ',' << axis.x << ',' << axis.y << ',' << axis.z << ','
            << table.start[i] << ',' << table.end[i] << ',' << table.end[i] - table.start[i] << ','
            << table.firstSlice[i] << ',' << table.sliceCount[i] << ',' << table.voxels[i] << ','
            << table.translation[i] << ',';
        if (i > 0)
          out << table.boundaryScore[i - 1];
        out << '\n';
      }
    });
  if (!job.planes.empty())
    WritePolyDataAtomically(CuttingPlanesToPolyData(table, 2.0 * g.radius), job.planes);
  if (!job.viewpointTable.empty())
    WriteTextAtomically(job.viewpointTable, [&](std::ostream & out) {
      // Antipodes sample the same points in reverse order and have the same rate: only one of each pair is cast.
      out << "index,x,y,z,entropy_rate,cast\n";
      for (int v = 0; v < sphere.Size(); ++v)
      {
        const glm::dvec3 & d = sphere.Direction(v);
        out << v << ',' << d.x << ',' << d.y << ',' << d.z << ',' << rates.rate[v] << ','
            << (sphere.Antipode(v) > v ? 1 : 0) << '\n';
      }
    });
  if (!job.viewpointSphere.empty())
    WritePolyDataAtomically(ViewpointSphereToPolyData(sphere, { { "EntropyRate", rates.rate } }, g.radius, g.centre),
                            job.viewpointSphere);
  if (!job.render.empty())
  {
    stage("render", 0.9);
    const TransferFunction tf = LoadTransferFunction(job.transferFunction);
    const Classification   cls = ClassifyVolume(tf, volume, job.transferFunction, job.volume);
    VolumeRenderer         renderer;
    renderer.SetVolume(volume);
    renderer.SetClassification(cls);
    renderer.SetExplosion(axis, table.Planes(), table.translation);
    // Seen from the side (perpendicular to the axis) so the gaps show; the view grows with the spread.
    Camera camera = Camera::LookingAt(g, ViewFrame(axis).u, true);
    camera.parallelScale += 0.5 * (table.translation.back() - table.translation.front());
    camera.position =
      camera.focalPoint + 2.0 * camera.parallelScale * glm::normalize(camera.position - camera.focalPoint);
    RenderSettings settings;
    settings.width = job.width;
    settings.height = job.height;
    settings.shade = false;
    WriteRenderedImage(renderer.Render(camera, settings), job.width, job.height, job.render);
  }
  guard.Commit();
  return { { "axis", FormatNumber(axis.x) + "," + FormatNumber(axis.y) + "," + FormatNumber(axis.z) },
           { "bestViewpoint", std::to_string(rates.best) },
           { "entropyRate", FormatNumber(rates.rate[rates.best]) },
           { "slabCount", std::to_string(table.Slabs()) },
           { "viewpointsEvaluated", std::to_string(rates.evaluated) },
           { "countedVoxels", std::to_string(view.countedVoxels) } };
}
} // namespace obscura
