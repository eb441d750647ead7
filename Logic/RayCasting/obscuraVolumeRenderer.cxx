// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraVolumeRenderer.h"
#include "obscuraError.h"
#include "obscuraFocusCutaway.h"
#include "obscuraFilterDevice.h"
#include "obscuraRender.h"
#include "obscuraRenderKernelJob.h"
#include "obscuraThreaderExecutor.h"
#include "itkMultiThreaderBase.h"
#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <algorithm>
#include <memory>
#include <mutex>
#include <limits>
#include <cmath>

namespace obscura
{
Camera
Camera::LookingAt(const VolumeGeometry & geometry, const glm::dvec3 & direction, bool parallel)
{
  Camera          c;
  const ViewFrame frame(direction);
  c.parallel = parallel;
  c.focalPoint = geometry.centre;
  const double halfAngle = 0.5 * c.viewAngle * M_PI / 180.0;
  const double distance = parallel ? 2.0 * geometry.radius : geometry.radius / std::sin(halfAngle);
  c.position = geometry.centre + distance * frame.view;
  c.parallelScale = geometry.radius;
  // Patient superior (+z in LPS) up, unless looking along it.
  const glm::dvec3 superior(0, 0, 1);
  c.viewUp = std::abs(glm::dot(superior, frame.view)) < 0.99 ? superior : frame.w;
  return c;
}

void
VolumeRenderer::SetVolume(const VolumeType * volume)
{
  m_Volume = volume;
  m_Geometry = VolumeGeometry::FromImage(volume);
  m_EmptySpace.Build(volume);
  m_TransparentCache = std::make_shared<TransparentCache>(); // the blocks and cells of another volume
}

/** The last TransparentSpace and what it was made from (each table's indexer and opacities, flattened). */
struct VolumeRenderer::TransparentCache
{
  std::mutex                              mutex;
  std::vector<double>                     key;
  std::shared_ptr<const TransparentSpace> space;
};

std::shared_ptr<const VolumeRenderer::TransparentSpace>
VolumeRenderer::Transparent(const std::vector<TableLookup> & tables) const
{
  std::vector<double> key;
  for (const TableLookup & t : tables)
  {
    key.insert(key.end(), { t.index.minimum, t.index.scale, double(t.index.last), double(t.alpha->size()) });
    key.insert(key.end(), t.alpha->begin(), t.alpha->end());
  }
  const std::lock_guard<std::mutex> lock(m_TransparentCache->mutex);
  if (m_TransparentCache->space && m_TransparentCache->key == key)
    return m_TransparentCache->space;
  // With slots a block or a cell is empty only when it is for every slot: the distance to the union of the slots'
  // non-empty blocks is the smallest of their distances, and a cell may have opacity when it may for any slot.
  auto space = std::make_shared<TransparentSpace>();
  for (std::size_t k = 0; k < tables.size(); ++k)
  {
    EmptySpaceMap::BlockDistances blocks = m_EmptySpace.Classify(*tables[k].cls, *tables[k].alpha);
    EmptySpaceMap::CellMask       cells = m_EmptySpace.VisibleCells(tables[k].index, *tables[k].alpha);
    if (k == 0)
    {
      space->blocks = std::move(blocks);
      space->cells = std::move(cells);
      continue;
    }
    for (std::size_t b = 0; b < blocks.size(); ++b)
      space->blocks[b] = std::min(space->blocks[b], blocks[b]);
    for (std::size_t c = 0; c < cells.size(); ++c)
      space->cells[c] |= cells[c];
  }
  m_TransparentCache->key = std::move(key);
  m_TransparentCache->space = space;
  return space;
}

void
VolumeRenderer::SetClassification(const Classification & c)
{
  m_Classification = c;
}

void
VolumeRenderer::SetSlots(const std::vector<std::uint8_t> * slots, std::vector<Classification> perSlot)
{
  if (!slots)
  {
    m_Slots = nullptr;
    m_SlotClassifications.clear();
    return;
  }
  if (!m_Volume)
    throw Error("slots", "set the volume before its slots");
  if (slots->size() != m_Geometry.VoxelCount())
    throw Error("slots",
                std::to_string(slots->size()) + " voxels for a volume of " + std::to_string(m_Geometry.VoxelCount()));
  const std::uint8_t largest = slots->empty() ? 0 : *std::max_element(slots->begin(), slots->end());
  if (perSlot.size() <= largest)
    throw Error("slots",
                "slot " + std::to_string(largest) + " has no classification (" + std::to_string(perSlot.size()) +
                  " given)");
  for (std::size_t k = 0; k < perSlot.size(); ++k)
    if (perSlot[k].Size() < 2 || perSlot[k].rgb.size() != 3 * perSlot[k].Size())
      throw Error("slots", "the classification of slot " + std::to_string(k) + " is empty or malformed");
  m_Slots = slots;
  m_SlotClassifications = std::move(perSlot);
}

void
VolumeRenderer::SetExplosion(const glm::dvec3 & axis, const std::vector<double> & planes,
                             const std::vector<double> & translations)
{
  if (planes.empty())
  {
    m_ExplosionPlanes.clear();
    m_ExplosionTranslations.clear();
    return;
  }
  if (!(glm::length(axis) > 0.0))
    throw Error("explosion", "the axis is the zero vector");
  if (translations.size() != planes.size() + 1)
    throw Error("explosion",
                std::to_string(planes.size()) + " planes need " + std::to_string(planes.size() + 1) +
                  " translations, not " + std::to_string(translations.size()));
  for (std::size_t i = 1; i < planes.size(); ++i)
    if (!(planes[i] > planes[i - 1]))
      throw Error("explosion", "plane offsets must increase");
  for (std::size_t i = 1; i < translations.size(); ++i)
    if (!(translations[i] >= translations[i - 1]))
      throw Error("explosion", "translations must not decrease (slabs would overlap)");
  m_ExplosionAxis = glm::normalize(axis);
  m_ExplosionPlanes = planes;
  m_ExplosionTranslations = translations;
}

void
VolumeRenderer::FocusBox(double box[6]) const
{
  const VolumeGeometry & g = m_Geometry;
  const std::uint8_t *   focusV = m_FocusMask->data();
  // The focus' voxel box as cells in continuous index space, a hair wider: samples outside it cannot be focus.
  const double inf = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a)
  {
    box[a] = inf;
    box[3 + a] = -inf;
  }
  std::size_t i = 0;
  for (int z = 0; z < g.size[2]; ++z)
    for (int y = 0; y < g.size[1]; ++y)
      for (int x = 0; x < g.size[0]; ++x, ++i)
        if (focusV[i])
        {
          const double p[3] = { double(x), double(y), double(z) };
          for (int a = 0; a < 3; ++a)
          {
            box[a] = std::min(box[a], p[a] - 0.5 - 1e-6);
            box[3 + a] = std::max(box[3 + a], p[a] + 0.5 + 1e-6);
          }
        }
}

std::vector<float>
VolumeRenderer::Render(const Camera & camera, const RenderSettings & s) const
{
  return Render(camera, s, nullptr);
}

std::vector<float>
VolumeRenderer::Render(const Camera & camera, const RenderSettings & s, FocusMeasures * measures) const
{
  std::vector<float> image;
  RenderFrames(
    { camera }, s, measures, [&](int, std::vector<float> && rgba) { image = std::move(rgba); }, nullptr);
  return image;
}

void
VolumeRenderer::RenderSequence(const std::vector<Camera> & cameras, const RenderSettings & s,
                               const std::function<void(int k, const std::vector<float> & rgba)> & frame) const
{
  RenderFrames(
    cameras, s, nullptr, [&](int k, std::vector<float> && rgba) { frame(k, rgba); }, nullptr);
}

void
VolumeRenderer::KernelInputs(const Camera & camera, const RenderSettings & s, const KernelInspector & use) const
{
  RenderFrames(
    { camera }, s, nullptr, [](int, std::vector<float> &&) {}, &use);
}

namespace
{
/** A camera's frame as the kernel's PixelRay reads it: normalised forward, right and up, and the half extents of the
 * image plane (at unit distance for a perspective camera). */
kernels::RenderCamera
KernelCamera(const Camera & camera, int width, int height)
{
  const glm::dvec3 forward = glm::normalize(camera.focalPoint - camera.position);
  const glm::dvec3 right = glm::normalize(glm::cross(forward, camera.viewUp));
  const glm::dvec3 up = glm::cross(right, forward);
  const double     halfH = camera.parallel ? camera.parallelScale : std::tan(0.5 * camera.viewAngle * M_PI / 180.0);
  kernels::RenderCamera c;
  for (int a = 0; a < 3; ++a)
  {
    c.position[a] = camera.position[a];
    c.forward[a] = forward[a];
    c.right[a] = right[a];
    c.up[a] = up[a];
  }
  c.halfW = halfH * width / height;
  c.halfH = halfH;
  c.parallel = camera.parallel;
  return c;
}

glm::dvec3
Vec(const kernels::RenderKernel::V3 & a)
{
  return { a.x, a.y, a.z };
}

/** The focus measures of a rendered frame: its per-pixel focus sums and transparencies (the kernel's) with the
 * silhouettes the pixels' rays cross (the maps' cells, whatever opacity, skipping or early termination do). A
 * pixel's focus share counts where its ray crosses the focus' silhouette. */
FocusMeasures
MeasuresOf(const kernels::RenderVolume & v, const kernels::RenderParameters & p, const kernels::RenderCamera & camera,
           const MaskSilhouette & silhouette, const std::vector<double> & focusSum,
           const std::vector<double> & transparency)
{
  using K = kernels::RenderKernel;
  std::vector<FocusPixel> focusPixels(focusSum.size());
  itk::MultiThreaderBase::New()->ParallelizeArray(
    0,
    p.height,
    [&](itk::SizeValueType row) {
      for (int col = 0; col < p.width; ++col)
      {
        K::V3 origin, dir, o, d;
        K::PixelRay(camera, v.grid, p.width, p.height, int(row), col, origin, dir, o, d);
        std::uint8_t bits = 0;
        auto         trace = [&](const K::V3 & start, double t0, double t1) {
          bits = silhouette.Trace(Vec(start), Vec(d), std::max(t0, 0.0), t1, bits);
          return true;
        };
        double tEnter, tExit;
        if (v.explosion.slabs == 0)
        {
          if (K::ClipRay(v.grid, o, d, tEnter, tExit))
            trace(o, tEnter, tExit);
        }
        else
          K::ForEachSlabSegment(v.explosion, v.grid, origin, dir, o, d, p.step, trace);
        const std::size_t pixel = std::size_t(row) * p.width + col;
        FocusPixel &      fp = focusPixels[pixel];
        fp.focus = (bits & FocusPixel::kFocus) ? focusSum[pixel] : 0.0;
        fp.total = 1.0 - transparency[pixel];
        fp.silhouette = bits;
      }
    },
    nullptr);
  return ReduceFocusMeasures(focusPixels, p.width, p.height);
}

/** The cutaway's entry depths for one camera (FocusEntryKernel on the CPU threads). */
std::vector<double>
FocusEntryDepths(const kernels::RenderVolume & v, const kernels::RenderParameters & p,
                 const kernels::RenderCamera & camera)
{
  std::vector<double>       entries(std::size_t(p.width) * p.height);
  kernels::FocusEntryKernel k = kernels::FocusEntryKernelOf(v, p);
  k.camera = camera;
  k.entry = entries.data();
  ThreaderExecutor ex;
  ex.Launch(kernels::LaunchShape::Cover({ p.width, p.height, 1 }, { 16, 8, 1 }), k);
  return entries;
}
} // namespace

void
VolumeRenderer::RenderFrames(const std::vector<Camera> & cameras, const RenderSettings & s, FocusMeasures * measures,
                             const std::function<void(int, std::vector<float> &&)> & frame,
                             const KernelInspector *                                 inspect) const
{
  KernelJob job;
  PrepareKernelJob(s, measures != nullptr, job);
  const kernels::RenderVolume &     v = job.volume;
  const kernels::RenderParameters & p = job.parameters;
  const std::size_t                 pixels = std::size_t(s.width) * s.height;
  // The funnel from a frame's entry depths: a sequential distance transform, on the CPU.
  FocusCutaway cut;
  auto         makeCut = [&](const double * entryDepths) {
    cut = FocusCutaway::Build(std::vector<double>(entryDepths, entryDepths + pixels),
                              s.width,
                              s.height,
                              s.contextOpacity,
                              s.cutawayMargin * std::min(s.width, s.height));
  };
  if (inspect)
  {
    const kernels::RenderCamera camera = KernelCamera(cameras.front(), s.width, s.height);
    std::vector<double>         entries;
    if (p.cutaway)
    {
      entries = FocusEntryDepths(v, p, camera);
      makeCut(entries.data());
    }
    (*inspect)(v,
               p,
               camera,
               p.cutaway ? cut.limit.data() : nullptr,
               p.cutaway ? cut.depth.data() : nullptr,
               p.cutaway ? entries.data() : nullptr);
    return;
  }
  MaskSilhouette silhouette;
  if (measures)
    silhouette.Build(m_Geometry, m_FocusMask, m_ObjectMask);
  std::vector<float>  image;
  std::vector<double> focusSum(measures ? pixels : 0), transparency(measures ? pixels : 0);
  auto                prepare = [&](int k, kernels::RenderFrame & f) {
    f.camera = KernelCamera(cameras[k], s.width, s.height);
    image.assign(pixels * 4, 0.0f);
    f.rgba = image.data();
    f.focusSum = measures ? focusSum.data() : nullptr;
    f.transparency = measures ? transparency.data() : nullptr;
  };
  auto cutFrame = [&](int, const double * entryDepths, kernels::RenderFrame & f) {
    makeCut(entryDepths);
    f.cutLimit = cut.limit.data();
    f.cutDepth = cut.depth.data();
  };
  int  delivered = 0;
  auto done = [&](int k, const kernels::RenderFrame & f) {
    m_LastSamples = f.samples;
    if (measures)
      *measures = MeasuresOf(v, p, f.camera, silhouette, focusSum, transparency);
    frame(k, std::move(image));
    delivered = k + 1;
  };
  // One kernel for every path: the volume and its hooks uploaded once, then every frame. After a failed kernel
  // the CPU renders the frames not yet delivered (each delivered frame was a whole, finished launch).
  auto onCpu = [&] {
    const int        first = delivered;
    ThreaderExecutor ex;
    kernels::RunRenderFrames(
      ex,
      v,
      p,
      int(cameras.size()) - first,
      [&](int k, kernels::RenderFrame & f) { prepare(first + k, f); },
      [&](int k, const double * entryDepths, kernels::RenderFrame & f) { cutFrame(first + k, entryDepths, f); },
      [&](int k, const kernels::RenderFrame & f) { done(first + k, f); });
  };
  m_DeviceUsed = RunKernelsOrCpu(
    m_Device,
    "render",
    [&] { kernels::RenderFrames(KernelBackendOf(m_Device), v, p, int(cameras.size()), prepare, cutFrame, done); },
    onCpu);
}
} // namespace obscura
