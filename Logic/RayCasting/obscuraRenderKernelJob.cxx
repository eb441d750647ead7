// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraRenderKernelJob.h"
#include "obscuraError.h"
#include <algorithm>
#include <cmath>
#include <string>

namespace obscura
{
namespace
{
/** RenderSettings as the kernel's sample loop reads them. */
kernels::RenderParameters
ParametersOf(const RenderSettings & s, const VolumeGeometry & g, double step, bool composite, bool shade,
             kernels::AmbientMode ambientMode)
{
  kernels::RenderParameters p;
  p.width = s.width;
  p.height = s.height;
  p.step = step;
  p.composite = composite;
  p.shade = shade;
  p.ambientMode = ambientMode;
  p.remapAmbient = s.ambientLow > 0.0 || s.ambientHigh < 1.0;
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
  p.effects.depthCue = composite ? s.depthCue : 0.0;
  const bool givenDepths = s.depthRadius > 0.0;
  for (int a = 0; a < 3; ++a)
    p.effects.depthCentre[a] = givenDepths ? s.depthCentre[a] : g.centre[a];
  p.effects.depthRadius = givenDepths ? s.depthRadius : g.radius;
  return p;
}

/** The specular term k_s nl^p as a table over nl in [0, 1] (linear interpolation, error at most k_s p (p - 1) /
 * (8 1024^2)): std::pow per sample would cost as much as the interpolation. */
std::vector<double>
SpecularTable(const RenderSettings & s)
{
  std::vector<double> table(kernels::kSpecularEntries + 2);
  for (int i = 0; i <= kernels::kSpecularEntries + 1; ++i)
    table[i] = s.specular * std::pow(std::min(1.0, double(i) / kernels::kSpecularEntries), s.specularPower);
  return table;
}

/** The renderer's grid as the kernel holds it, with EmptySpaceMap's block grid. */
kernels::RenderGrid
GridOf(const VolumeGeometry & g)
{
  kernels::RenderGrid grid;
  for (int a = 0; a < 3; ++a)
  {
    grid.size[a] = g.size[a];
    grid.origin[a] = g.origin[a];
    grid.blocks[a] = (g.size[a] + EmptySpaceMap::kBlock - 1) / EmptySpaceMap::kBlock;
    for (int r = 0; r < 3; ++r)
      grid.physicalToIndex[3 * a + r] = g.physicalToIndex[a][r];
  }
  return grid;
}
} // namespace

void
VolumeRenderer::CheckRenderInputs(const RenderSettings & s) const
{
  if (!m_Volume)
    throw Error("renderer", "no volume set");
  if (m_Slots && m_Slots->size() != m_Geometry.VoxelCount())
    throw Error("slots", "the slot map no longer matches the volume (set it again after SetVolume)");
  if (!m_Slots && m_Classification.Size() < 2)
    throw Error("renderer", "no transfer function set");
  if (s.width <= 0 || s.height <= 0)
    throw Error("renderer", "image size must be positive");
  const bool cutaway =
    s.blend == BlendMode::Composite && s.focusContext == RenderSettings::FocusContext::Cutaway && m_FocusMask;
  if (cutaway && m_FocusMask->size() != m_Geometry.VoxelCount())
    throw Error("focus map",
                std::to_string(m_FocusMask->size()) + " voxels for a volume of " +
                  std::to_string(m_Geometry.VoxelCount()));
  if (cutaway && !(s.cutawayMargin >= 0.0 && std::isfinite(s.cutawayMargin)))
    throw Error("cutawayMargin", "must be a finite fraction of the image >= 0, not " + std::to_string(s.cutawayMargin));
  if (!(s.depthCue >= 0.0 && s.depthCue <= 1.0))
    throw Error("depthCue", "must lie in [0, 1], not " + std::to_string(s.depthCue));
  if (!(s.depthRadius >= 0.0 && std::isfinite(s.depthRadius) && std::isfinite(glm::length(s.depthCentre))))
    throw Error("depthRadius", "the cued depths must be a finite centre and a radius >= 0 (0: the volume's sphere)");
}

void
VolumeRenderer::AddKernelTables(double step, bool composite, KernelJob & job) const
{
  std::vector<const Classification *> classifications;
  if (m_Slots)
    for (const Classification & c : m_SlotClassifications)
      classifications.push_back(&c);
  else
    classifications.push_back(&m_Classification);
  // One table per slot (the plain classification alone without slots): what a sample of that slot looks up.
  std::vector<std::vector<double>> stepAlpha;
  for (const Classification * c : classifications)
  {
    stepAlpha.push_back(c->OpacityTableForStep(step));
    const Classification::ScalarIndexer index = c->Indexer();
    kernels::RenderTable                k;
    k.minimum = index.minimum;
    k.scale = index.scale;
    k.last = int(index.last);
    k.scalarMin = c->scalarMin;
    k.scalarMax = c->scalarMax;
    k.first = int(job.alpha.size());
    k.unitDistance = c->unitDistance;
    k.gradientFirst = int(job.gradientOpacity.size());
    k.gradientCount = int(c->gradientOpacity.size());
    k.gradientMax = c->gradientMax;
    job.alpha.insert(job.alpha.end(), stepAlpha.back().begin(), stepAlpha.back().end());
    job.opacity.insert(job.opacity.end(), c->opacity.begin(), c->opacity.end());
    job.rgb.insert(job.rgb.end(), c->rgb.begin(), c->rgb.end());
    job.gradientOpacity.insert(job.gradientOpacity.end(), c->gradientOpacity.begin(), c->gradientOpacity.end());
    job.tables.push_back(k);
    job.parameters.gradientOpacity = job.parameters.gradientOpacity || (composite && c->UsesGradient());
  }
  // Compositing skips the blocks, then the cells, the transfer functions leave transparent; MIP must see every
  // sample.
  if (composite)
  {
    std::vector<TableLookup> lookups;
    for (std::size_t k = 0; k < classifications.size(); ++k)
      lookups.push_back({ classifications[k], &stepAlpha[k], classifications[k]->Indexer() });
    job.transparent = Transparent(lookups);
  }
}

void
VolumeRenderer::PrepareKernelJob(const RenderSettings & s, bool measures, KernelJob & job) const
{
  CheckRenderInputs(s);
  const bool   composite = s.blend == BlendMode::Composite;
  const bool   cutaway = composite && s.focusContext == RenderSettings::FocusContext::Cutaway && m_FocusMask;
  const bool   shade = composite && s.shade && s.ambientMode != RenderSettings::AmbientMode::Only;
  const double step = s.sampleDistance > 0.0 ? s.sampleDistance : 0.5 * m_Geometry.MinSpacing();
  const kernels::AmbientMode ambientMode = m_Ambient ? s.ambientMode : kernels::AmbientMode::Scale;
  job.parameters = ParametersOf(s, m_Geometry, step, composite, shade, ambientMode);
  AddKernelTables(step, composite, job);
  kernels::RenderParameters & p = job.parameters;
  if (s.ambientLow > s.ambientHigh)
    throw Error("renderer", "ambient low must not exceed high");
  if ((shade || p.gradientOpacity) && !m_Gradient)
    throw Error("renderer", "shading or gradient opacity needs a gradient volume");
  if (measures && !composite)
    throw Error("renderer",
                "focus measures need composite blending (maximum-intensity projection has no front-to-back share)");
  p.measures = measures;
  p.cutaway = cutaway;
  job.specular = SpecularTable(s);

  kernels::RenderVolume & v = job.volume;
  v.grid = GridOf(m_Geometry);
  if (!m_ExplosionPlanes.empty())
  {
    v.explosion.slabs = int(m_ExplosionTranslations.size());
    for (int a = 0; a < 3; ++a)
    {
      v.explosion.axis[a] = m_ExplosionAxis[a];
      v.explosion.centre[a] = m_Geometry.centre[a];
    }
    v.explosion.planes = m_ExplosionPlanes.data();
    v.explosion.translations = m_ExplosionTranslations.data();
  }
  v.values = m_Volume->GetBufferPointer();
  v.gradient = m_Gradient && (shade || p.gradientOpacity) ? &m_Gradient->GetBufferPointer()[0][0] : nullptr;
  v.ambient = m_Ambient ? m_Ambient->GetBufferPointer() : nullptr;
  v.opacity = m_OpacityModulation ? m_OpacityModulation->GetBufferPointer() : nullptr;
  v.colour = m_ColorModulation ? &m_ColorModulation->GetBufferPointer()[0][0] : nullptr;
  v.offset = m_ColorOffset && s.colorOffsetScale != 0.0 ? m_ColorOffset->GetBufferPointer() : nullptr;
  v.stipple = m_Stipple ? m_Stipple->GetBufferPointer() : nullptr;
  v.slots = m_Slots ? m_Slots->data() : nullptr;
  v.focus = (measures || cutaway) && m_FocusMask ? m_FocusMask->data() : nullptr;
  if (cutaway)
    FocusBox(v.focusBox);
  v.blockDistance = composite ? job.transparent->blocks.data() : nullptr;
  v.cells = composite ? job.transparent->cells.data() : nullptr;
  v.tables = job.tables.data();
  v.tableCount = int(job.tables.size());
  v.alpha = job.alpha.data();
  v.opacityTable = job.opacity.data();
  v.rgb = job.rgb.data();
  v.gradientOpacity = job.gradientOpacity.empty() ? nullptr : job.gradientOpacity.data();
  v.entries = int(job.alpha.size());
  v.gradientEntries = int(job.gradientOpacity.size());
  v.specular = job.specular.data();
}
} // namespace obscura
