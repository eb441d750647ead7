// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraVolumeRenderer.h"
#include "obscuraError.h"
#include "obscuraFocusCutaway.h"
#include "obscuraFilterDevice.h"
#include "obscuraRender.h"
#include "itkMultiThreaderBase.h"
#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <algorithm>
#include <atomic>
#include <memory>
#include <mutex>
#include <type_traits>
#include <limits>
#include <cmath>

// Inlining as the compiler chose it before the focus measures' instantiation of the ray march existed: the sample
// classification inside the march, the march out of line. Two instantiations of the march made GCC outline the
// classification instead, a call per sample that cost the plain path about 5%.
#if defined(__GNUC__)
#  define OBSCURA_ALWAYS_INLINE __attribute__((always_inline))
#  define OBSCURA_NOINLINE __attribute__((noinline))
#else
#  define OBSCURA_ALWAYS_INLINE
#  define OBSCURA_NOINLINE
#endif

namespace obscura
{
/** The rays of an image's pixels: the camera's frame, computed once per render. */
struct VolumeRenderer::PixelRays
{
  const Camera &         camera;
  const VolumeGeometry & g;
  int                    width, height;
  glm::dvec3             forward, right, up;
  double                 halfH, halfW;

  PixelRays(const Camera & c, const VolumeGeometry & geometry, int w, int h)
    : camera(c)
    , g(geometry)
    , width(w)
    , height(h)
    , forward(glm::normalize(c.focalPoint - c.position))
    , right(glm::normalize(glm::cross(forward, c.viewUp)))
    , up(glm::cross(right, forward))
    , halfH(c.parallel ? c.parallelScale : std::tan(0.5 * c.viewAngle * M_PI / 180.0))
    , halfW(halfH * w / h)
  {}
  /** Pixel (row, col)'s ray: physical origin and direction, and the same ray in index space (o, d). */
  void
  Get(int row, int col, glm::dvec3 & origin, glm::dvec3 & dir, glm::dvec3 & o, glm::dvec3 & d) const
  {
    const double py = halfH * (1.0 - 2.0 * (row + 0.5) / height);
    const double px = halfW * (2.0 * (col + 0.5) / width - 1.0);
    if (camera.parallel)
    {
      origin = camera.position + px * right + py * up;
      dir = forward;
    }
    else
    {
      origin = camera.position;
      dir = glm::normalize(forward + px * right + py * up);
    }
    o = g.PhysicalToIndex(origin);
    d = g.physicalToIndex * dir;
  }
};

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
VolumeRenderer::ExplodedSegments(const glm::dvec3 & origin, const glm::dvec3 & dir, const glm::dvec3 & o,
                                 const glm::dvec3 & d, double step, std::vector<RaySegment> & out) const
{
  // Slab k shows the volume point q = p - t_k a where the displaced point p = origin + t dir; q is in the slab when
  // its offset (origin - c).a - t_k + t (dir.a) lies in [plane_{k-1}, plane_k).
  const VolumeGeometry & g = m_Geometry;
  const glm::dvec3 &     a = m_ExplosionAxis;
  const double           base = glm::dot(origin - g.centre, a), slope = glm::dot(dir, a);
  const double           inf = std::numeric_limits<double>::infinity();
  out.clear();
  for (std::size_t k = 0; k < m_ExplosionTranslations.size(); ++k)
  {
    const double tk = m_ExplosionTranslations[k];
    const double lo = k == 0 ? -inf : m_ExplosionPlanes[k - 1];
    const double hi = k == m_ExplosionPlanes.size() ? inf : m_ExplosionPlanes[k];
    double       ta = -inf, tb = inf;
    if (std::abs(slope) < 1e-12)
    {
      const double offset = base - tk;
      if (!(offset >= lo && offset < hi))
        continue;
    }
    else
    {
      // Half-open slabs: a sample exactly on a plane belongs to the slab above it only.
      ta = (lo - base + tk) / slope;
      tb = (hi - base + tk) / slope;
      if (ta > tb)
        std::swap(ta, tb);
      tb -= 1e-9 * step;
    }
    RaySegment s;
    s.origin = o - g.physicalToIndex * (tk * a);
    if (!g.ClipRay(s.origin, d, s.t0, s.t1))
      continue;
    s.t0 = std::max(s.t0, ta);
    s.t1 = std::min(s.t1, tb);
    if (s.t0 <= s.t1)
      out.push_back(s);
  }
  std::sort(out.begin(), out.end(), [](const RaySegment & x, const RaySegment & y) { return x.t0 < y.t0; });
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

std::vector<double>
VolumeRenderer::FocusEntryDepths(const PixelRays & rays, double step) const
{
  const VolumeGeometry & g = m_Geometry;
  const std::uint8_t *   focusV = m_FocusMask->data();
  double                 box[6];
  FocusBox(box);
  std::vector<double> entry(std::size_t(rays.width) * rays.height, std::numeric_limits<double>::infinity());
  auto                entryOf = [&](const glm::dvec3 & o, const glm::dvec3 & d, double tA, double tB) {
    for (int a = 0; a < 3; ++a)
    {
      if (d[a] == 0.0)
      {
        if (o[a] < box[a] || o[a] > box[3 + a])
          return std::numeric_limits<double>::infinity();
        continue;
      }
      double t0 = (box[a] - o[a]) / d[a], t1 = (box[3 + a] - o[a]) / d[a];
      if (t0 > t1)
        std::swap(t0, t1);
      tA = std::max(tA, t0);
      tB = std::min(tB, t1);
    }
    TrilinearStencil st;
    for (long k = static_cast<long>(std::ceil(std::max(tA, 0.0) / step)); k * step <= tB; ++k)
    {
      st.Set(o + (k * step) * d, g.size);
      if (focusV[NearestVoxel(st)])
        return k * step;
    }
    return std::numeric_limits<double>::infinity();
  };
  if (box[3] >= box[0])
    itk::MultiThreaderBase::New()->ParallelizeArray(
      0,
      rays.height,
      [&](itk::SizeValueType row) {
        std::vector<RaySegment> segments;
        for (int col = 0; col < rays.width; ++col)
        {
          glm::dvec3 origin, dir, o, d;
          rays.Get(int(row), col, origin, dir, o, d);
          double & e = entry[std::size_t(row) * rays.width + col];
          double   tEnter, tExit;
          if (m_ExplosionPlanes.empty())
          {
            if (g.ClipRay(o, d, tEnter, tExit))
              e = entryOf(o, d, tEnter, tExit);
            continue;
          }
          // Displaced slabs are visited in increasing t: the first slab whose piece reaches the focus.
          ExplodedSegments(origin, dir, o, d, step, segments);
          for (const RaySegment & segment : segments)
            if ((e = entryOf(segment.origin, d, segment.t0, segment.t1)) < std::numeric_limits<double>::infinity())
              break;
        }
      },
      nullptr);
  return entry;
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

void
VolumeRenderer::RenderFrames(const std::vector<Camera> & cameras, const RenderSettings & s, FocusMeasures * measures,
                             const std::function<void(int, std::vector<float> &&)> & frame,
                             const KernelInspector *                                 inspect) const
{
  if (!m_Volume)
    throw Error("renderer", "no volume set");
  const bool slotted = m_Slots != nullptr;
  if (slotted && m_Slots->size() != m_Geometry.VoxelCount())
    throw Error("slots", "the slot map no longer matches the volume (set it again after SetVolume)");
  if (!slotted && m_Classification.Size() < 2)
    throw Error("renderer", "no transfer function set");
  if (s.width <= 0 || s.height <= 0)
    throw Error("renderer", "image size must be positive");
  const bool composite = s.blend == BlendMode::Composite;
  const bool cutaway = composite && s.focusContext == RenderSettings::FocusContext::Cutaway && m_FocusMask;
  if (cutaway && m_FocusMask->size() != m_Geometry.VoxelCount())
    throw Error("focus map",
                std::to_string(m_FocusMask->size()) + " voxels for a volume of " +
                  std::to_string(m_Geometry.VoxelCount()));
  if (cutaway && !(s.cutawayMargin >= 0.0 && std::isfinite(s.cutawayMargin)))
    throw Error("cutawayMargin", "must be a finite fraction of the image >= 0, not " + std::to_string(s.cutawayMargin));
  const bool             shade = composite && s.shade;
  const VolumeGeometry & g = m_Geometry;
  const double           step = s.sampleDistance > 0.0 ? s.sampleDistance : 0.5 * g.MinSpacing();
  // One table per slot (the plain classification alone without slots): what a sample of that slot looks up.
  struct SlotTable
  {
    const Classification *        cls;
    std::vector<double>           alpha;
    Classification::ScalarIndexer index;
  };
  std::vector<SlotTable> tables;
  auto addTable = [&](const Classification & c) { tables.push_back({ &c, c.OpacityTableForStep(step), c.Indexer() }); };
  if (slotted)
    std::for_each(m_SlotClassifications.begin(), m_SlotClassifications.end(), addTable);
  else
    addTable(m_Classification);
  bool gradientOpacity = false;
  for (const SlotTable & t : tables)
    gradientOpacity = gradientOpacity || (composite && t.cls->UsesGradient());
  const bool additiveAmbient = m_Ambient && s.ambientMode == RenderSettings::AmbientMode::Additive;
  const bool multiplyAmbient = m_Ambient && s.ambientMode == RenderSettings::AmbientMode::Multiply;
  const bool remapAmbient = s.ambientLow > 0.0 || s.ambientHigh < 1.0;
  if (s.ambientLow > s.ambientHigh)
    throw Error("renderer", "ambient low must not exceed high");
  if ((shade || gradientOpacity) && !m_Gradient)
    throw Error("renderer", "shading or gradient opacity needs a gradient volume");
  if (measures && !composite)
    throw Error("renderer",
                "focus measures need composite blending (maximum-intensity projection has no front-to-back share)");

  // Compositing skips the blocks, then the cells, the transfer function leaves transparent; MIP must see every
  // sample.
  std::shared_ptr<const TransparentSpace> transparent;
  if (composite)
  {
    std::vector<TableLookup> lookups;
    for (const SlotTable & t : tables)
      lookups.push_back({ t.cls, &t.alpha, t.index });
    transparent = Transparent(lookups);
  }
  const EmptySpaceMap::BlockDistances allVisible =
    composite ? EmptySpaceMap::BlockDistances{} : m_EmptySpace.AllVisible();
  const EmptySpaceMap::BlockDistances & emptyDistance = composite ? transparent->blocks : allVisible;
  const std::uint8_t *                  cellsV = composite ? transparent->cells.data() : nullptr;

  // Specular term k_s nl^p from a table (linear interpolation, error at most k_s p (p - 1) / (8 1024^2): 2.1e-6 at
  // Slicer's k_s = 0.2, p = 10; ObscuraShadingTest): std::pow per sample would cost as much as the interpolation.
  constexpr int       kSpecularEntries = 1024;
  std::vector<double> specularTable(kSpecularEntries + 2);
  for (int i = 0; i <= kSpecularEntries + 1; ++i)
    specularTable[i] = s.specular * std::pow(std::min(1.0, double(i) / kSpecularEntries), s.specularPower);

  const float * values = m_Volume->GetBufferPointer();
  const float * grad = m_Gradient ? &m_Gradient->GetBufferPointer()[0][0] : nullptr;
  const float * ambientV = m_Ambient ? m_Ambient->GetBufferPointer() : nullptr;
  const float * opacityV = m_OpacityModulation ? m_OpacityModulation->GetBufferPointer() : nullptr;
  const float * colourV = m_ColorModulation ? &m_ColorModulation->GetBufferPointer()[0][0] : nullptr;
  const float * offsetV = m_ColorOffset && s.colorOffsetScale != 0.0 ? m_ColorOffset->GetBufferPointer() : nullptr;
  const float * stippleV = m_Stipple ? m_Stipple->GetBufferPointer() : nullptr;
  const std::uint8_t * slotsV = slotted ? m_Slots->data() : nullptr;
  auto                 ambientAt = [&](const TrilinearStencil & st) {
    const double a = st.Interpolate(ambientV);
    if (!remapAmbient)
      return a;
    return a < s.ambientLow ? 0.0 : a > s.ambientHigh ? 1.0 : a;
  };
  const std::uint8_t * focusMapV = (measures || cutaway) && m_FocusMask ? m_FocusMask->data() : nullptr;
  // The kernels (obscuraRenderKernel.h) render every frame with the volume and its hooks uploaded once; exploded
  // views stay on the CPU threads.
  if (inspect || (m_Device.kernels && m_ExplosionPlanes.empty()))
  {
    std::vector<kernels::RenderTable> kernelTables;
    std::vector<double>               alphaAll;
    std::vector<float>                opacityAll, rgbAll, gradientAll;
    for (const SlotTable & t : tables)
    {
      kernels::RenderTable k;
      k.minimum = t.index.minimum;
      k.scale = t.index.scale;
      k.last = int(t.index.last);
      k.scalarMin = t.cls->scalarMin;
      k.scalarMax = t.cls->scalarMax;
      k.first = int(alphaAll.size());
      k.unitDistance = t.cls->unitDistance;
      k.gradientFirst = int(gradientAll.size());
      k.gradientCount = int(t.cls->gradientOpacity.size());
      k.gradientMax = t.cls->gradientMax;
      alphaAll.insert(alphaAll.end(), t.alpha.begin(), t.alpha.end());
      opacityAll.insert(opacityAll.end(), t.cls->opacity.begin(), t.cls->opacity.end());
      rgbAll.insert(rgbAll.end(), t.cls->rgb.begin(), t.cls->rgb.end());
      gradientAll.insert(gradientAll.end(), t.cls->gradientOpacity.begin(), t.cls->gradientOpacity.end());
      kernelTables.push_back(k);
    }
    kernels::RenderVolume v;
    for (int a = 0; a < 3; ++a)
    {
      v.grid.size[a] = g.size[a];
      v.grid.origin[a] = g.origin[a];
      v.grid.blocks[a] = (g.size[a] + EmptySpaceMap::kBlock - 1) / EmptySpaceMap::kBlock;
      for (int r = 0; r < 3; ++r)
        v.grid.physicalToIndex[3 * a + r] = g.physicalToIndex[a][r];
    }
    v.values = values;
    v.gradient = shade || gradientOpacity ? grad : nullptr;
    v.ambient = ambientV;
    v.opacity = opacityV;
    v.colour = colourV;
    v.offset = offsetV;
    v.stipple = stippleV;
    v.slots = slotsV;
    v.focus = focusMapV;
    v.blockDistance = composite ? emptyDistance.data() : nullptr;
    v.cells = cellsV;
    v.tables = kernelTables.data();
    v.tableCount = int(kernelTables.size());
    v.alpha = alphaAll.data();
    v.opacityTable = opacityAll.data();
    v.rgb = rgbAll.data();
    v.gradientOpacity = gradientAll.empty() ? nullptr : gradientAll.data();
    v.entries = int(alphaAll.size());
    v.gradientEntries = int(gradientAll.size());
    v.specular = specularTable.data();
    kernels::RenderParameters p;
    p.width = s.width;
    p.height = s.height;
    p.step = step;
    p.composite = composite;
    p.shade = shade;
    p.gradientOpacity = gradientOpacity;
    p.ambientMode = additiveAmbient ? 1 : multiplyAmbient ? 2 : 0;
    p.remapAmbient = remapAmbient;
    p.ambientLow = s.ambientLow;
    p.ambientHigh = s.ambientHigh;
    p.ambient = s.ambient;
    p.diffuse = s.diffuse;
    p.ambientWeight = s.ambientWeight;
    p.ambientIntensity = s.ambientIntensity;
    for (int ch = 0; ch < 3; ++ch)
      p.background[ch] = s.background[ch];
    p.earlyTermination = s.earlyTermination;
    p.colorOffsetScale = s.colorOffsetScale;
    p.stippleThreshold = s.stippleThreshold;
    p.stippleDensity = s.stippleDensity;
    p.stippleSeed = s.stippleSeed;
    p.measures = measures != nullptr;
    p.cutaway = cutaway;
    if (cutaway)
      FocusBox(v.focusBox);
    auto kernelCamera = [&](const PixelRays & rays) {
      kernels::RenderCamera c;
      for (int a = 0; a < 3; ++a)
      {
        c.position[a] = rays.camera.position[a];
        c.forward[a] = rays.forward[a];
        c.right[a] = rays.right[a];
        c.up[a] = rays.up[a];
      }
      c.halfW = rays.halfW;
      c.halfH = rays.halfH;
      c.parallel = rays.camera.parallel;
      return c;
    };
    if (inspect)
    {
      const PixelRays           rays(cameras.front(), g, s.width, s.height);
      FocusCutaway              cut;
      const std::vector<double> entries = cutaway ? FocusEntryDepths(rays, step) : std::vector<double>();
      if (cutaway)
        cut = FocusCutaway::Build(
          entries, s.width, s.height, s.contextOpacity, s.cutawayMargin * std::min(s.width, s.height));
      (*inspect)(v,
                 p,
                 kernelCamera(rays),
                 cutaway ? cut.limit.data() : nullptr,
                 cutaway ? cut.depth.data() : nullptr,
                 cutaway ? entries.data() : nullptr);
      return;
    }
    MaskSilhouette silhouette;
    if (measures)
      silhouette.Build(g, m_FocusMask, m_ObjectMask);
    const std::size_t   pixels = std::size_t(s.width) * s.height;
    std::vector<float>  image;
    std::vector<double> focusSum(measures ? pixels : 0), transparency(measures ? pixels : 0);
    FocusCutaway        cut;
    kernels::RenderFrames(
      KernelBackendOf(m_Device),
      v,
      p,
      int(cameras.size()),
      [&](int k, kernels::RenderFrame & f) {
        f.camera = kernelCamera(PixelRays(cameras[k], g, s.width, s.height));
        image.assign(pixels * 4, 0.0f);
        f.rgba = image.data();
        f.focusSum = measures ? focusSum.data() : nullptr;
        f.transparency = measures ? transparency.data() : nullptr;
      },
      [&](int, const double * entryDepths, kernels::RenderFrame & f) {
        // The funnel from the kernel's entry depths: a sequential distance transform, on the CPU.
        cut = FocusCutaway::Build(std::vector<double>(entryDepths, entryDepths + pixels),
                                  s.width,
                                  s.height,
                                  s.contextOpacity,
                                  s.cutawayMargin * std::min(s.width, s.height));
        f.cutLimit = cut.limit.data();
        f.cutDepth = cut.depth.data();
      },
      [&](int k, const kernels::RenderFrame & f) {
        m_LastSamples = f.samples;
        if (measures)
        {
          // The silhouettes on the CPU (geometry only); a pixel's focus share counts where its ray crosses the
          // focus' silhouette, as the CPU path tests only those rays' samples.
          const PixelRays         rays(cameras[k], g, s.width, s.height);
          std::vector<FocusPixel> focusPixels(pixels);
          itk::MultiThreaderBase::New()->ParallelizeArray(
            0,
            s.height,
            [&](itk::SizeValueType row) {
              for (int col = 0; col < s.width; ++col)
              {
                glm::dvec3 origin, dir, o, d;
                rays.Get(int(row), col, origin, dir, o, d);
                const std::size_t pixel = std::size_t(row) * s.width + col;
                double            tEnter, tExit;
                std::uint8_t      bits = 0;
                if (g.ClipRay(o, d, tEnter, tExit))
                  bits = silhouette.Trace(o, d, std::max(tEnter, 0.0), tExit, 0);
                FocusPixel & fp = focusPixels[pixel];
                fp.focus = (bits & FocusPixel::kFocus) ? focusSum[pixel] : 0.0;
                fp.total = 1.0 - transparency[pixel];
                fp.silhouette = bits;
              }
            },
            nullptr);
          *measures = ReduceFocusMeasures(focusPixels, s.width, s.height);
        }
        frame(k, std::move(image));
      });
    return;
  }
  for (std::size_t frameIndex = 0; frameIndex < cameras.size(); ++frameIndex)
  {
    const Camera &           camera = cameras[frameIndex];
    const PixelRays          rays(camera, g, s.width, s.height);
    std::vector<float>       image(std::size_t(s.width) * s.height * 4);
    std::atomic<std::size_t> totalSamples{ 0 };
    // The focus measures' state, only when asked for: per-pixel records (reduced in pixel order afterwards) and the
    // maps' geometric silhouettes.
    std::vector<FocusPixel> focusPixels;
    MaskSilhouette          silhouette;
    const std::uint8_t *    focusV = (measures || cutaway) && m_FocusMask ? m_FocusMask->data() : nullptr;
    if (measures)
    {
      silhouette.Build(g, m_FocusMask, m_ObjectMask);
      focusPixels.resize(std::size_t(s.width) * s.height);
    }

    // The cutaway's cut: where each ray first samples the focus, then the funnel around the silhouette those depths
    // draw.
    FocusCutaway cut;
    if (cutaway)
      cut = FocusCutaway::Build(FocusEntryDepths(rays, step),
                                s.width,
                                s.height,
                                s.contextOpacity,
                                s.cutawayMargin * std::min(s.width, s.height));

    // One sample's premultiplication inputs: opacity for this step and shaded colour, from the classification `t`
    // (the sample's slot's). Returns false for a sample that contributes nothing.
    auto classifySample = [&](const SlotTable &        t,
                              const TrilinearStencil & st,
                              double                   value,
                              const glm::dvec3 &       dir,
                              std::uint64_t            sampleKey,
                              double &                 alpha,
                              glm::dvec3 &             c) OBSCURA_ALWAYS_INLINE -> bool {
      const Classification & sc = *t.cls;
      const std::size_t      e = t.index(value);
      alpha = t.alpha[e];
      if (alpha <= 0.0)
        return false;
      glm::dvec3 n(0.0);
      double     gradientFactor = 1.0;
      if (shade || gradientOpacity)
      {
        for (int q = 0; q < 8; ++q)
        {
          const float * gq = grad + 3 * st.offset[q];
          n += st.weight[q] * glm::dvec3(gq[0], gq[1], gq[2]);
        }
        if (gradientOpacity && sc.UsesGradient())
          gradientFactor = sc.gradientOpacity[sc.GradientIndex(glm::length(n))];
      }
      // The opacity factors (thesis eqs. 3.9 and 7.5, saliency) modulate the transfer function's opacity A(z), per
      // unit distance, before the step correction, as the thesis writes them: 1 - (1 - m A)^(step / unit), not
      // m (1 - (1 - A)^(step / unit)), which at CT_AVM's step (0.36 of the unit) is 12% larger for A = m = 0.5 and
      // up to 2.3 times for a nearly opaque A under a small factor.
      // Gradient opacity scales the corrected opacity, as VTK's mappers do, so a factor of 1 changes nothing.
      if (opacityV)
        alpha = Classification::OpacityForStep(
          std::min(1.0, double(sc.opacity[e]) * st.Interpolate(opacityV)), step, sc.unitDistance);
      alpha *= gradientFactor;
      if (alpha <= 0.0)
        return false;
      c = glm::dvec3(sc.rgb[3 * e], sc.rgb[3 * e + 1], sc.rgb[3 * e + 2]);
      if (colourV)
        for (int ch = 0; ch < 3; ++ch)
        {
          double m = 0.0;
          for (int q = 0; q < 8; ++q)
            m += st.weight[q] * colourV[3 * st.offset[q] + ch];
          c[ch] *= m;
        }
      if (stippleV)
      {
        // Eq. 7.6 replaces the sample's colour by white or black; opacity stays the transfer function's. The random
        // number is the kernel's counter-based generator (SplitMix64's finaliser of the sample's key): it depends on
        // what the sample is, not on the order threads reach it.
        const double n = st.Interpolate(stippleV);
        const bool   white = n >= s.stippleThreshold ||
                           s.stippleDensity * n >= kernels::RenderKernel::UniformFromKey(sampleKey, s.stippleSeed);
        c = glm::dvec3(white ? 1.0 : 0.0);
        return true;
      }
      if (shade)
      {
        const double ambientTerm = ambientV ? ambientAt(st) : 1.0;
        const double len = glm::length(n);
        // Flat regions have no normal: they get the ambient term only.
        const double nl = len > 1e-12 ? std::abs(glm::dot(n, dir)) / len : 0.0;
        const double x = nl * kSpecularEntries;
        const int    xi = static_cast<int>(x);
        const double spec = specularTable[xi] + (x - xi) * (specularTable[xi + 1] - specularTable[xi]);
        if (additiveAmbient)
          c = (1.0 - s.ambientWeight) * (s.diffuse * nl * c + glm::dvec3(spec)) +
              (s.ambientWeight * s.ambientIntensity * ambientTerm) * c;
        else if (multiplyAmbient)
          c = (s.diffuse * nl * c + glm::dvec3(spec)) * ambientTerm;
        else
          c = (s.ambient * ambientTerm + s.diffuse * nl) * c + glm::dvec3(spec);
      }
      else if (ambientV)
        c *= s.ambientIntensity * ambientAt(st);
      if (offsetV)
        c = glm::max(c + glm::dvec3(s.colorOffsetScale * st.Interpolate(offsetV)), glm::dvec3(0.0));
      return true;
    };

    // Marches the ray o + t d (index space) over [tEnter, tExit], compositing into colour and T (or tracking the
    // maximum for MIP). Returns false once the ray is opaque enough to stop.
    struct RayState
    {
      glm::dvec3  colour{ 0.0 };
      double      T = 1.0;
      double      maxValue = -std::numeric_limits<double>::infinity();
      std::size_t maxSlot = 0; ///< the slot of the maximum's sample (MIP with slots)
      std::size_t samples = 0;
      double      focus = 0.0;        ///< F of the focus measures: sum of T alpha over focus samples
      bool        focusHit = false;   ///< a focus sample was composited
      bool        checkFocus = false; ///< the ray crosses the focus silhouette, so its samples may be focus samples
      double      cutFloor = 0.0;     ///< the cutaway: the least T context samples in front of cutDepth may leave
      double      cutDepth = 0.0;
    };
    // kExtended (a std::integral_constant) compiles the per-sample work of the focus measures, slots and the cutaway
    // in or out: the plain path is the same code as without them.
    auto marchSegment = [&](auto               kExtended,
                            const glm::dvec3 & o,
                            const glm::dvec3 & d,
                            const glm::dvec3 & dir,
                            double             tEnter,
                            double             tExit,
                            std::uint64_t      pixel,
                            RayState &         ray) OBSCURA_NOINLINE -> bool {
      constexpr bool extended = decltype(kExtended)::value;
      // The running state in locals (registers) for the sample loop, written back once.
      TrilinearStencil st;
      glm::dvec3       colour = ray.colour;
      double           T = ray.T, maxValue = ray.maxValue;
      std::size_t      maxSlot = ray.maxSlot;
      double           focus = ray.focus;
      bool             focusHit = ray.focusHit;
      const bool       checkFocus = ray.checkFocus;
      const bool       cutting = ray.cutFloor > 0.0;
      // Per sample, the nearest voxel is looked up only when something needs it (a slot, the focus map).
      const bool  nearestNeeded = slotsV || checkFocus || cutting;
      std::size_t samples = 0;
      bool        open = true;
      m_EmptySpace.MarchSamples(
        emptyDistance, o, d, std::max(tEnter, 0.0), tExit, step, [&](const glm::dvec3 & ci, long k) {
          ++samples;
          if (cellsV && !cellsV[m_EmptySpace.CellOf(ci)])
            return true; // transparent whatever the weights
          st.Set(ci, g.size);
          const double value = st.Interpolate(values);
          if constexpr (!extended)
          {
            if (!composite)
            {
              maxValue = std::max(maxValue, value);
              return true;
            }
            double     alpha;
            glm::dvec3 c;
            if (!classifySample(tables[0], st, value, dir, (pixel << 24) ^ static_cast<std::uint64_t>(k), alpha, c))
              return true;
            colour += (T * alpha) * c;
            T *= 1.0 - alpha;
          }
          else
          {
            std::size_t slot = 0;
            bool        inFocus = false;
            if (nearestNeeded)
            {
              const std::size_t nearest = NearestVoxel(st);
              slot = slotsV ? slotsV[nearest] : 0;
              inFocus = focusV && focusV[nearest];
            }
            if (!composite)
            {
              if (value > maxValue)
              {
                maxValue = value;
                maxSlot = slot;
              }
              return true;
            }
            double     alpha;
            glm::dvec3 c;
            if (!classifySample(tables[slot], st, value, dir, (pixel << 24) ^ static_cast<std::uint64_t>(k), alpha, c))
              return true;
            // The cut: context in front of the focus accumulates at most the pixel's limit (1 - cutFloor); the sample
            // that crosses it is thinned to reach it exactly, the ones after it vanish. A sample on the focus' border
            // is thinned by its context share 1 - w (FocusShare of the focus map interpolated), so the cut's border
            // is the map's smooth half-way surface, not the nearest voxels' steps.
            if (cutting && k * step < ray.cutDepth && T * (1.0 - alpha) < ray.cutFloor)
            {
              const double w = focusV ? kernels::FocusShare(st.Interpolate(focusV)) : 0.0;
              if (w < 1.0)
              {
                const double thinned = T > ray.cutFloor ? 1.0 - ray.cutFloor / T : 0.0;
                alpha = w * alpha + (1.0 - w) * thinned;
                if (!(alpha > 0.0))
                  return true;
              }
            }
            if (checkFocus && inFocus)
            {
              focus += T * alpha;
              focusHit = true;
            }
            colour += (T * alpha) * c;
            T *= 1.0 - alpha;
          }
          if (T < s.earlyTermination)
          {
            open = false;
            return false;
          }
          return true;
        });
      ray.colour = colour;
      ray.T = T;
      ray.maxValue = maxValue;
      ray.samples += samples;
      if constexpr (extended)
      {
        ray.maxSlot = maxSlot;
        ray.focus = focus;
        ray.focusHit = focusHit;
      }
      return open;
    };

    auto renderRow = [&](auto kExtended, itk::SizeValueType row) {
      constexpr bool          extended = decltype(kExtended)::value;
      RayState                ray;
      std::size_t             samples = 0;
      std::vector<RaySegment> segments;
      for (int col = 0; col < s.width; ++col)
      {
        glm::dvec3 origin, dir, o, d;
        rays.Get(int(row), col, origin, dir, o, d);
        const std::size_t pixel = std::size_t(row) * s.width + col;
        ray.colour = glm::dvec3(0.0);
        ray.T = 1.0;
        ray.maxValue = -std::numeric_limits<double>::infinity();
        ray.maxSlot = 0;
        ray.samples = 0;
        ray.focus = 0.0;
        ray.focusHit = false;
        if constexpr (extended)
          if (cutaway)
          {
            ray.cutFloor = 1.0 - cut.limit[pixel];
            ray.cutDepth = cut.depth[pixel];
          }
        std::uint8_t silhouetteBits = 0;
        double       tEnter, tExit;
        if (m_ExplosionPlanes.empty())
        {
          if (g.ClipRay(o, d, tEnter, tExit))
          {
            // The silhouettes see the maps' cells whatever opacity, skipping or early termination do; only a ray
            // that crosses the focus needs its samples tested (most rays of a small focus do not).
            if constexpr (extended)
              if (measures)
              {
                silhouetteBits = silhouette.Trace(o, d, std::max(tEnter, 0.0), tExit, 0);
                ray.checkFocus = (silhouetteBits & FocusPixel::kFocus) != 0;
              }
            marchSegment(kExtended, o, d, dir, tEnter, tExit, pixel, ray);
          }
        }
        else
        {
          // An exploded view: the ray's pieces in the displaced slabs, front to back.
          ExplodedSegments(origin, dir, o, d, step, segments);
          if constexpr (extended)
            if (measures)
            {
              for (const RaySegment & segment : segments)
                silhouetteBits =
                  silhouette.Trace(segment.origin, d, std::max(segment.t0, 0.0), segment.t1, silhouetteBits);
              ray.checkFocus = (silhouetteBits & FocusPixel::kFocus) != 0;
            }
          for (const RaySegment & segment : segments)
            if (!marchSegment(kExtended, segment.origin, d, dir, segment.t0, segment.t1, pixel, ray))
              break;
        }
        samples += ray.samples;
        glm::dvec3 colour = ray.colour;
        double     T = ray.T;
        if (!composite && ray.maxValue > -std::numeric_limits<double>::infinity())
        {
          const Classification & mc = *tables[ray.maxSlot].cls;
          const std::size_t      e = mc.ScalarIndex(ray.maxValue);
          const double           alpha = mc.opacity[e];
          colour = alpha * glm::dvec3(mc.rgb[3 * e], mc.rgb[3 * e + 1], mc.rgb[3 * e + 2]);
          T = 1.0 - alpha;
        }
        colour += T * s.background;
        float * px4 = &image[pixel * 4];
        for (int ch = 0; ch < 3; ++ch)
          px4[ch] = static_cast<float>(std::min(1.0, colour[ch]));
        px4[3] = static_cast<float>(1.0 - T);
        if constexpr (extended)
          if (measures)
          {
            FocusPixel & fp = focusPixels[pixel];
            fp.focus = ray.focus;
            fp.total = 1.0 - T;
            fp.silhouette = silhouetteBits;
          }
      }
      totalSamples += samples;
    };
    // Measures, slots and the cutaway take the extended march; everything else the plain one.
    if (measures || slotted || cutaway)
      itk::MultiThreaderBase::New()->ParallelizeArray(
        0, s.height, [&](itk::SizeValueType row) { renderRow(std::true_type{}, row); }, nullptr);
    else
      itk::MultiThreaderBase::New()->ParallelizeArray(
        0, s.height, [&](itk::SizeValueType row) { renderRow(std::false_type{}, row); }, nullptr);
    m_LastSamples = totalSamples;
    if (measures)
      *measures = ReduceFocusMeasures(focusPixels, s.width, s.height);
    frame(int(frameIndex), std::move(image));
  }
}
} // namespace obscura
