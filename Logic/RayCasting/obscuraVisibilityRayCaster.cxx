// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraVisibilityRayCaster.h"
#include "obscuraError.h"
#include "obscuraThreaderExecutor.h"
#include "obscuraVisibility.h"
#include <cmath>

namespace obscura
{
void
VisibilityRayCaster::SetVolume(const VolumeType * volume, const itk::ProcessObject * filter)
{
  m_Volume = volume;
  m_Geometry = VolumeGeometry::FromImage(volume);
  m_EmptySpace.Build(volume, filter);
}

double
VisibilityRayCaster::GetRaySpacing() const
{
  return m_RaySpacing > 0.0 ? m_RaySpacing : m_Geometry.MinSpacing();
}

double
VisibilityRayCaster::GetSampleDistance() const
{
  return m_SampleDistance > 0.0 ? m_SampleDistance : 0.5 * m_Geometry.MinSpacing();
}

VisibilityResult
VisibilityRayCaster::Cast(const glm::dvec3 & viewDirection, const VisibilityRequest & request,
                          itk::ProcessObject * filter) const
{
  VisibilityResult result;
  Cast(viewDirection, request, result, filter);
  return result;
}

void
VisibilityRayCaster::Cast(const glm::dvec3 & viewDirection, const VisibilityRequest & request,
                          VisibilityResult & result, itk::ProcessObject * filter) const
{
  if (!m_Volume)
    throw Error("visibility ray caster", "no volume set");
  if (m_Classification.Size() < 2)
    throw Error("visibility ray caster", "no transfer function set");
  const bool needGradient = m_Classification.UsesGradient() || (request.binVisibility && m_Layout.gradientBins > 1);
  if (needGradient && !m_GradientMagnitude)
    throw Error("visibility ray caster", "the transfer function or binning needs a gradient magnitude volume");
  if (request.binVisibility && m_Layout.slotCount > 1 && (!m_Slots || m_Slots->size() != m_Geometry.VoxelCount()))
    throw Error("visibility ray caster", "slots need a slot map on the volume's grid");
  CastOnKernel(viewDirection, request, result, filter);
}

VisibilityRayCaster::KernelCast
VisibilityRayCaster::PrepareKernelCast(const glm::dvec3 & viewDirection, const VisibilityRequest & request) const
{
  const VolumeGeometry &              g = m_Geometry;
  const ViewFrame                     frame(viewDirection);
  const double                        spacing = GetRaySpacing();
  const double                        step = GetSampleDistance();
  const int                           n = std::max(1, static_cast<int>(std::ceil(2.0 * g.radius / spacing)));
  const Classification::ScalarIndexer indexer = m_Classification.Indexer();
  KernelCast                          cast;
  cast.alphaTable = m_Classification.OpacityTableForStep(step);
  cast.blockDistances = m_EmptySpace.Classify(m_Classification, cast.alphaTable);

  kernels::VisibilityCastParameters & p = cast.parameters;
  SetKernelRays(p, g, frame, spacing, n, step, m_EarlyTermination);
  const double cell[3] = { g.spacing.x, g.spacing.y, g.spacing.z };
  p.voxelScale = kernels::VisibilityFixedScale(kernels::RaysPerVoxelBound(cell, spacing));
  p.binScale = kernels::VisibilityFixedScale(double(n) * n); // every ray's contributions sum to at most 1
  p.tableLast = static_cast<int>(indexer.last);
  p.scalarMinimum = indexer.minimum;
  p.scalarScale = indexer.scale;
  p.gradientOpacityLast =
    m_Classification.UsesGradient() ? static_cast<int>(m_Classification.gradientOpacity.size()) - 1 : -1;
  p.gradientMaximum = m_Classification.gradientMax;
  const int b = EmptySpaceMap::kBlock;
  p.blocks = { (g.size[0] + b - 1) / b, (g.size[1] + b - 1) / b, (g.size[2] + b - 1) / b };
  if (p.blocks.Count() != cast.blockDistances.size())
    throw Error("visibility ray caster", "the empty-space map does not match the volume's block grid");
  if (request.binVisibility)
  {
    p.intensityBins = m_Layout.intensityBins;
    p.gradientBins = m_Layout.gradientBins;
    p.slotCount = m_Layout.slotCount;
    p.intensityLow = m_Layout.intensityLow;
    p.intensityWidth = m_Layout.intensityWidth;
    p.gradientWidth = m_Layout.gradientWidth;
  }
  return cast;
}

void
VisibilityRayCaster::CastOnKernel(const glm::dvec3 & viewDirection, const VisibilityRequest & request,
                                  VisibilityResult & result, itk::ProcessObject * filter) const
{
  const KernelCast                          cast = PrepareKernelCast(viewDirection, request);
  const kernels::VisibilityCastParameters & p = cast.parameters;
  const bool needGradient = m_Classification.UsesGradient() || (request.binVisibility && m_Layout.gradientBins > 1);
  const std::size_t rays = std::size_t(p.rays) * p.rays;
  result.raysU = p.rays;
  result.raysW = p.rays;
  result.rayEnergy.resize(rays);
  result.rayTransparency.resize(rays);
  std::vector<unsigned int> raySamples(rays);
  if (request.voxelVisibility)
    result.voxelVisibility.assign(m_Geometry.VoxelCount(), 0.0); // the CPU's strips add into it
  else
    result.voxelVisibility.clear();
  if (request.binVisibility)
    result.binVisibility.resize(m_Layout.BinCount());
  else
    result.binVisibility.clear();

  kernels::VisibilityCastArrays a;
  a.volume = m_Volume->GetBufferPointer();
  a.gradientMagnitude = needGradient ? m_GradientMagnitude->GetBufferPointer() : nullptr;
  a.alphaTable = cast.alphaTable.data();
  a.gradientOpacity = m_Classification.UsesGradient() ? m_Classification.gradientOpacity.data() : nullptr;
  a.blockDistances = cast.blockDistances.data();
  a.slots = request.binVisibility && m_Layout.slotCount > 1 ? m_Slots->data() : nullptr;
  a.voxelVisibility = request.voxelVisibility ? result.voxelVisibility.data() : nullptr;
  a.binVisibility = request.binVisibility ? result.binVisibility.data() : nullptr;
  a.rayEnergy = result.rayEnergy.data();
  a.rayTransparency = result.rayTransparency.data();
  a.raySamples = raySamples.data();
  auto onCpu = [&] {
    if (request.voxelVisibility) // the strips add into it; a failed kernel may have written it
      std::fill(result.voxelVisibility.begin(), result.voxelVisibility.end(), 0.0);
    const double     cell[3] = { m_Geometry.spacing.x, m_Geometry.spacing.y, m_Geometry.spacing.z };
    ThreaderExecutor executor(filter);
    kernels::RunVisibilityStrips(executor, p, a, kernels::VisibilityStripWidth(cell, p.raySpacing));
  };
  m_DeviceUsed = RunKernelsOrCpu(
    m_Device, "visibility cast", [&] { kernels::VisibilityCast(KernelBackendOf(m_Device), p, a); }, onCpu);

  // Reduced in ray order on the host: the same total for either launch.
  result.totalEnergy = 0.0;
  for (double e : result.rayEnergy)
    result.totalEnergy += e;
  result.samples = 0;
  for (unsigned int s : raySamples)
    result.samples += s;
}
} // namespace obscura
