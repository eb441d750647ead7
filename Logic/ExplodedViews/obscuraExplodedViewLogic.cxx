// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraExplodedViewLogic.h"
#include "obscuraBackground.h"
#include "obscuraError.h"
#include "obscuraFocusContextColors.h"
#include "obscuraInputs.h"
#include "obscuraRenderedImage.h"
#include "obscuraVTKConversions.h"
#include "obscuraViewpointSphere.h"
#include "obscuraVolumeIO.h"
#include "obscuraVolumeRenderer.h"
#include "itkMultiThreaderBase.h"
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkDoubleArray.h>
#include <vtkPlane.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkTransform.h>
#include <glm/geometric.hpp>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <limits>
#include <map>

namespace obscura
{
SlabStrategy
ParseSlabStrategy(const std::string & text, const std::string & origin)
{
  return ParseEnum<SlabStrategy>(text, origin, "strategy");
}

std::string
SlabStrategyName(SlabStrategy strategy)
{
  return NameOf(strategy);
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
  estimator.SetDevice(settings.device);
  ExplodedView view;
  view.rates = estimator.Sphere(sphere);
  const glm::dvec3 axis = sphere.Direction(view.rates.best);
  const SlabGrid   grid = ResampleAlongAxis(volume, axis, settings.entropy.bins, 0.0, labels, selection);
  // With a focus every inner plane must cut through it; without one every boundary may be cut, as before.
  const bool           focus = labels != nullptr;
  const SlabPartition  partition = settings.strategy == SlabStrategy::TopDown
                                     ? TopDownPartition(SliceHistograms(grid),
                                                       grid.bins,
                                                       settings.slabs,
                                                       settings.threshold,
                                                       focus ? CrossingBoundaries(grid) : std::vector<bool>())
                                    : BottomUpGrouping(grid, settings.slabs, settings.threshold, focus);
  const VolumeGeometry g = VolumeGeometry::FromImage(volume);
  view.table = MakeSlabTable(grid, partition, settings.strategy, settings.gap > 0.0 ? settings.gap : 0.1 * g.radius);
  view.countedVoxels = partition.counted;
  return view;
}

std::vector<std::uint8_t>
SelectedVoxels(const LabelMapType * labels, const std::vector<unsigned short> & selection)
{
  std::vector<bool> selected(65536, false);
  for (unsigned short s : selection)
    selected[s] = true;
  const unsigned short *    p = labels->GetBufferPointer();
  std::vector<std::uint8_t> focus(labels->GetLargestPossibleRegion().GetNumberOfPixels());
  for (std::size_t i = 0; i < focus.size(); ++i)
    focus[i] = selected[p[i]] ? 1 : 0;
  return focus;
}

PhysicalBox
ExplodedBounds(const PhysicalBox & box, const SlabTable & table)
{
  if (box.Empty() || table.translation.empty())
    return box;
  const double lo = *std::min_element(table.translation.begin(), table.translation.end());
  const double hi = *std::max_element(table.translation.begin(), table.translation.end());
  PhysicalBox  out = box;
  for (int c = 0; c < 8; ++c)
  {
    out.Extend(box.Corner(c) + lo * table.axis);
    out.Extend(box.Corner(c) + hi * table.axis);
  }
  return out;
}

glm::dvec3
ExplodedViewDirection(const glm::dvec3 & axis, const glm::dvec3 & side, double elevation)
{
  const ViewFrame frame(axis);
  glm::dvec3      s = side - glm::dot(side, frame.view) * frame.view;
  s = glm::length(s) > 1e-9 * std::max(1.0, glm::length(side)) ? glm::normalize(s) : frame.u;
  const double e = elevation * M_PI / 180.0;
  return glm::normalize(std::cos(e) * s + std::sin(e) * frame.view);
}

std::vector<std::uint8_t>
ContextInFrontOfFocus(const VolumeGeometry & g, const std::vector<std::uint8_t> & focus, const SlabTable & slabs,
                      const Camera & camera, int width, int height)
{
  if (!camera.parallel)
    throw Error("context in front of the focus", "needs a parallel camera");
  if (width <= 0 || height <= 0)
    throw Error("context in front of the focus", "image size must be positive");
  const std::size_t n = g.VoxelCount();
  if (focus.size() != n)
    throw Error("context in front of the focus",
                "the focus map has " + std::to_string(focus.size()) + " voxels, not " + std::to_string(n));
  // The renderer's image plane: pixel (col, row) is the ray through position + px right + py up.
  const glm::dvec3          forward = glm::normalize(camera.focalPoint - camera.position);
  const glm::dvec3          right = glm::normalize(glm::cross(forward, camera.viewUp));
  const glm::dvec3          up = glm::cross(right, forward);
  const double              halfH = camera.parallelScale, halfW = halfH * width / height;
  const double              pixel = 2.0 * halfH / height;
  const std::vector<double> planes = slabs.start.size() > 1 ? slabs.Planes() : std::vector<double>();
  // A voxel's image coordinates (col, row, depth) are affine in its index, plus its slab's translation (an offset
  // along the axis, also affine): a row of voxels is walked with constant steps.
  struct Projected
  {
    double col, row, depth;
  };
  const glm::dvec3 toCol = (0.5 * width / halfW) * right, toRow = (-0.5 * height / halfH) * up;
  const Projected  moveBy{ glm::dot(slabs.axis, toCol), glm::dot(slabs.axis, toRow), glm::dot(slabs.axis, forward) };
  const glm::dvec3 step = g.indexToPhysical[0]; // one voxel along x, in mm
  const Projected  perVoxel{ glm::dot(step, toCol), glm::dot(step, toRow), glm::dot(step, forward) };
  const double     offsetPerVoxel = glm::dot(step, slabs.axis);
  // Visits voxel x of row (y, z) with its projection: f(i, projected).
  auto walkRow = [&](int y, int z, const auto & f) {
    const glm::dvec3 p0 = g.IndexToPhysical(glm::dvec3(0, y, z));
    const glm::dvec3 q0 = p0 - camera.position;
    const Projected  first{ glm::dot(q0, toCol) + 0.5 * width - 0.5,
                           glm::dot(q0, toRow) + 0.5 * height - 0.5,
                           glm::dot(q0, forward) };
    const double     offset0 = glm::dot(p0 - slabs.centre, slabs.axis);
    std::size_t      i = (std::size_t(z) * g.size[1] + y) * g.size[0];
    for (int x = 0; x < g.size[0]; ++x, ++i)
    {
      double t = 0.0;
      if (!planes.empty())
        t =
          slabs
            .translation[std::upper_bound(planes.begin(), planes.end(), offset0 + x * offsetPerVoxel) - planes.begin()];
      f(i,
        Projected{ first.col + x * perVoxel.col + t * moveBy.col,
                   first.row + x * perVoxel.row + t * moveBy.row,
                   first.depth + x * perVoxel.depth + t * moveBy.depth });
    }
  };
  // Farthest focus depth per pixel, each focus voxel over the pixels its cell can cover: context anywhere in front of
  // it hides some focus, also between two parts of the focus along the ray (its sections on two slabs).
  const double        reach = 0.5 * glm::length(g.spacing) / pixel;
  const int           r = static_cast<int>(std::ceil(reach));
  std::vector<double> depth(std::size_t(width) * height, -std::numeric_limits<double>::infinity());
  for (int z = 0; z < g.size[2]; ++z)
    for (int y = 0; y < g.size[1]; ++y)
      walkRow(y, z, [&](std::size_t i, const Projected & p) {
        if (!focus[i])
          return;
        const int c0 = static_cast<int>(std::lround(p.col)), r0 = static_cast<int>(std::lround(p.row));
        for (int row = std::max(0, r0 - r); row <= std::min(height - 1, r0 + r); ++row)
          for (int col = std::max(0, c0 - r); col <= std::min(width - 1, c0 + r); ++col)
          {
            double & d = depth[std::size_t(row) * width + col];
            d = std::max(d, p.depth);
          }
      });
  std::vector<std::uint8_t> front(n, 0);
  itk::MultiThreaderBase::New()->ParallelizeArray(
    0,
    g.size[2],
    [&](itk::SizeValueType z) {
      for (int y = 0; y < g.size[1]; ++y)
        walkRow(y, int(z), [&](std::size_t i, const Projected & p) {
          const long col = std::lround(p.col), row = std::lround(p.row);
          // Pixels without focus keep depth -infinity: nothing there is in front of it.
          if (!focus[i] && col >= 0 && col < width && row >= 0 && row < height)
            front[i] = p.depth < depth[std::size_t(row) * width + col] ? 1 : 0;
        });
    },
    nullptr);
  return front;
}

VolumeType::Pointer
ContextOpacityModulation(const VolumeType * volume, const std::vector<std::uint8_t> & thinned, double factor)
{
  if (!(factor > 0.0 && factor <= 1.0))
    throw Error("contextOpacity", "must lie in (0, 1], not " + FormatNumber(factor));
  const std::size_t n = volume->GetLargestPossibleRegion().GetNumberOfPixels();
  if (thinned.size() != n)
    throw Error("contextOpacity",
                "the map of voxels to thin has " + std::to_string(thinned.size()) + " voxels, not " +
                  std::to_string(n));
  auto out = VolumeType::New();
  out->CopyInformation(volume);
  out->SetRegions(volume->GetLargestPossibleRegion());
  out->Allocate();
  float * f = out->GetBufferPointer();
  for (std::size_t i = 0; i < n; ++i)
    f[i] = thinned[i] ? static_cast<float>(factor) : 1.0f;
  return out;
}

std::pair<int, int>
ExplodedSearchGrid(int width, int height)
{
  return { std::max(1, width / 2), std::max(1, height / 2) };
}

ExplodedFocusRender
RenderExplodedFocus(const VolumeType * volume, const LabelMapType * labels,
                    const std::vector<unsigned short> & selection, const LabelTable & table,
                    const TransferFunction & tf, const SlabTable & slabs, int width, int height, double contextOpacity,
                    const std::vector<std::uint8_t> * objectMap, const glm::dvec3 & background)
{
  if (!(contextOpacity >= 0.0 && contextOpacity <= 1.0))
    throw Error("contextOpacity", "must lie in (0, 1] (or 0: chosen), not " + FormatNumber(contextOpacity));
  const VolumeGeometry g = VolumeGeometry::FromImage(volume);
  const float *        v = volume->GetBufferPointer();
  const std::size_t    n = g.VoxelCount();
  const auto [vmin, vmax] = std::minmax_element(v, v + n);
  const RGBVolumeType::Pointer colours = FocusColorModulation(
    volume, labels, FocusSegmentColors(table, selection, true), IntensityAxis::Uniform(*vmin, *vmax, 256));
  const Classification            cls = ClassifyVolume(WhiteColors(tf), volume, "transferFunction", "the volume");
  const std::vector<std::uint8_t> focus = SelectedVoxels(labels, selection);
  const std::vector<std::uint8_t> object = objectMap ? *objectMap : DetectBackground(volume).object;

  // Framed on what can be seen of the object (the whole volume when nothing is), wherever the slabs move it.
  std::vector<std::uint8_t> shown = VisibleVoxels(volume, cls);
  for (std::size_t i = 0; i < n; ++i)
    shown[i] = shown[i] && object[i];
  PhysicalBox box = MaskBounds(g, shown);
  if (box.Empty())
    box = VolumeBounds(g);
  const PhysicalBox   focusBox = MaskBounds(g, focus);
  ExplodedFocusRender out;
  const glm::dvec3 direction = ExplodedViewDirection(slabs.axis, focusBox.Centre() - box.Centre(), kExplodedElevation);
  out.camera = FramingCamera(g, ExplodedBounds(box, slabs), direction, true, double(width) / height);

  VolumeRenderer renderer;
  renderer.SetVolume(volume);
  renderer.SetClassification(cls);
  renderer.SetColorModulation(colours);
  renderer.SetExplosion(slabs.axis, slabs.Planes(), slabs.translation);
  renderer.SetFocusMask(&focus);
  renderer.SetObjectMask(&object);
  RenderSettings settings;
  settings.shade = false;
  settings.background = background;
  // One render with the context in front of the focus scaled by f; what is in front depends on the pixel grid only,
  // so it is found once per grid.
  std::map<std::pair<int, int>, std::vector<std::uint8_t>> front;
  auto render = [&](double f, int w, int h, FocusMeasures & measures) {
    std::vector<std::uint8_t> & inFront = front[{ w, h }];
    if (f < 1.0 && inFront.empty())
      inFront = ContextInFrontOfFocus(g, focus, slabs, out.camera, w, h);
    const VolumeType::Pointer modulation = f < 1.0 ? ContextOpacityModulation(volume, inFront, f) : nullptr;
    renderer.SetOpacityModulation(modulation);
    settings.width = w;
    settings.height = h;
    ++out.renders;
    return renderer.Render(out.camera, settings, &measures);
  };
  if (contextOpacity > 0.0)
  {
    out.contextOpacity = contextOpacity;
    out.image = render(contextOpacity, width, height, out.measures);
    return out;
  }
  // The cut faces first (factor 1), then the context in front thinned by quarters until the focus shows (tens of mm
  // of brain in front need far less than 1/64): searched on ExplodedSearchGrid() (a quarter of the cost), then
  // confirmed at full size, going on down the factors there if the full image falls short.
  const auto [sw, sh] = ExplodedSearchGrid(width, height);
  int k = 0;
  for (FocusMeasures m; k + 1 < kExplodedContextSteps; ++k)
  {
    render(std::ldexp(1.0, -2 * k), sw, sh, m);
    if (m.focusCoverage >= kExplodedCoverageTarget)
      break;
  }
  for (;; ++k)
  {
    out.contextOpacity = std::ldexp(1.0, -2 * k);
    out.image = render(out.contextOpacity, width, height, out.measures);
    if (out.measures.focusCoverage >= kExplodedCoverageTarget || k + 1 == kExplodedContextSteps)
      break;
  }
  return out;
}

namespace
{
/** obscura::Error naming the parameter for a job that cannot run. */
void
CheckExplodedViewJob(const ExplodedViewJob & job)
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
  if (!(job.contextOpacity >= 0.0 && job.contextOpacity <= 1.0))
    throw Error("contextOpacity",
                "must lie in (0, 1] (or 0: chosen automatically), not " + FormatNumber(job.contextOpacity));
  if (!job.coverageMap.empty() && (job.mask.empty() || job.render.empty()))
    throw Error("coverageMap", "needs a mask and a render (it maps the focus render's measures)");
}

/** The slab table, the cutting planes and the viewpoints' entropy rates, each where the job asks for it. */
void
WriteExplodedViewTables(const ExplodedViewJob & job, const ExplodedView & view, const ViewpointSphere & sphere,
                        const glm::dvec3 & axis, const VolumeGeometry & g)
{
  const EntropyRateEstimator::SphereRates & rates = view.rates;
  const SlabTable &                         table = view.table;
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
}

/** The exploded view without a mask: the whole object, its slabs moved; the measures the session's other renders
 * report. */
NamedResults
RenderExplodedObject(const ExplodedViewJob & job, const VolumeType::Pointer & volume, const glm::dvec3 & axis,
                     const SlabTable & table, const VolumeGeometry & g)
{
  NamedResults                    measures;
  const TransferFunction          tf = LoadTransferFunction(job.transferFunction);
  const Classification            cls = ClassifyVolume(tf, volume, job.transferFunction, job.volume);
  const std::vector<std::uint8_t> object = DetectBackground(volume).object;
  VolumeRenderer                  renderer;
  renderer.SetVolume(volume);
  renderer.SetClassification(cls);
  renderer.SetExplosion(axis, table.Planes(), table.translation);
  renderer.SetObjectMask(&object);
  // Framed on what can be seen of the object wherever the slabs move it (the whole volume when nothing is), seen
  // from the side and a little above, as the focus render, so the gaps and the upper cut faces show.
  std::vector<std::uint8_t> shown = VisibleVoxels(volume, cls);
  for (std::size_t i = 0; i < shown.size(); ++i)
    shown[i] = shown[i] && object[i];
  PhysicalBox box = MaskBounds(g, shown);
  if (box.Empty())
    box = VolumeBounds(g);
  RenderSettings settings;
  settings.width = job.width;
  settings.height = job.height;
  settings.shade = false;
  settings.background = job.background;
  // The moved slabs' box, seen obliquely, is looser than what they draw: tightened on a preview, as scenes do.
  const Camera camera =
    TightenedOnDrawing(renderer,
                       FramingCamera(g,
                                     ExplodedBounds(box, table),
                                     ExplodedViewDirection(axis, glm::dvec3(0.0), kExplodedElevation),
                                     true,
                                     double(job.width) / job.height),
                       settings);
  FocusMeasures            m;
  const std::vector<float> image = renderer.Render(camera, settings, &m);
  WriteRenderedImage(image, job.width, job.height, job.render);
  // What the session's other renders report: fog outside the object, its span and its own luminance.
  if (m.HasOutside())
    measures.emplace_back("fogLevel", FormatNumber(m.fogLevel));
  const NamedResults picture = PictureMeasures(image, job.width, job.height, &m, job.background);
  measures.insert(measures.end(), picture.begin(), picture.end());
  return measures;
}
} // namespace

NamedResults
RunExplodedView(const ExplodedViewJob & job, const StageProgress & progress)
{
  CheckExplodedViewJob(job);
  OutputGuard              guard;
  std::vector<std::string> inputs{ job.volume };
  if (!job.mask.empty())
    inputs.push_back(job.mask);
  if (!job.render.empty() && !IsPresetName(job.transferFunction))
    inputs.push_back(job.transferFunction);
  GuardOutputs(
    guard,
    inputs,
    { &job.slabTable, &job.planes, &job.render, &job.viewpointTable, &job.viewpointSphere, &job.coverageMap });
  auto stage = [&](const std::string & name, double f) {
    if (progress)
      progress(name, f);
  };

  stage("read volume", 0.0);
  VolumeType::Pointer         volume = ReadVolume(job.volume, job.series);
  LabelMapType::Pointer       labels;
  std::vector<unsigned short> selection;
  Background                  background;
  if (!job.mask.empty())
  {
    stage("read mask", 0.05);
    labels = LoadMask(job.mask, job.labels, volume, selection);
    background = DetectBackground(volume);
    CheckMaskInObject(labels, selection, background.object, job.mask, job.volume);
  }

  stage("most structured view", 0.1);
  const ExplodedView                        view = ComputeExplodedView(volume, labels, selection, job);
  const ViewpointSphere                     sphere(job.viewpoints);
  const EntropyRateEstimator::SphereRates & rates = view.rates;
  const glm::dvec3                          axis = sphere.Direction(rates.best);
  const SlabTable &                         table = view.table;
  const VolumeGeometry                      g = VolumeGeometry::FromImage(volume.GetPointer());

  stage("write outputs", 0.8);
  WriteExplodedViewTables(job, view, sphere, axis, g);
  NamedResults measures;
  if (!job.render.empty() && labels)
  {
    stage("render", 0.9);
    const ExplodedFocusRender r = RenderExplodedFocus(volume,
                                                      labels,
                                                      selection,
                                                      ReadSegmentation(job.mask).table,
                                                      LoadTransferFunction(job.transferFunction),
                                                      table,
                                                      job.width,
                                                      job.height,
                                                      job.contextOpacity,
                                                      &background.object,
                                                      job.background);
    WriteRenderedImage(r.image, job.width, job.height, job.render);
    if (!job.coverageMap.empty())
      WriteRenderedImage(r.measures.coverageMap, job.width, job.height, job.coverageMap);
    measures = { { "focusCoverage", FormatNumber(r.measures.focusCoverage) },
                 { "focusImageShare", FormatNumber(r.measures.focusImageShare) },
                 { "contextCoverage", FormatNumber(r.measures.contextCoverage) },
                 { "fogLevel", FormatNumber(r.measures.fogLevel) },
                 { "contextOpacity", FormatNumber(r.contextOpacity) } };
  }
  else if (!job.render.empty())
  {
    stage("render", 0.9);
    measures = RenderExplodedObject(job, volume, axis, table, g);
  }
  guard.Commit();
  NamedResults results{ { "axis", FormatNumber(axis.x) + "," + FormatNumber(axis.y) + "," + FormatNumber(axis.z) },
                        { "bestViewpoint", std::to_string(rates.best) },
                        { "entropyRate", FormatNumber(rates.rate[rates.best]) },
                        { "slabCount", std::to_string(table.Slabs()) },
                        { "viewpointsEvaluated", std::to_string(rates.evaluated) },
                        { "countedVoxels", std::to_string(view.countedVoxels) } };
  results.insert(results.end(), measures.begin(), measures.end());
  return results;
}
} // namespace obscura
