// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraVisibilityRayCaster.h"
#include "obscuraError.h"
#include "obscuraFilterThreading.h"
#include "obscuraVisibility.h"
#include <glm/geometric.hpp>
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
  if (m_Device.kernels)
  {
    CastOnKernel(viewDirection, request, result);
    return;
  }

  const VolumeGeometry &              g = m_Geometry;
  const ViewFrame                     frame(viewDirection);
  const double                        spacing = GetRaySpacing();
  const double                        step = GetSampleDistance();
  const int                           n = std::max(1, static_cast<int>(std::ceil(2.0 * g.radius / spacing)));
  const std::vector<double>           alphaTable = m_Classification.OpacityTableForStep(step);
  const EmptySpaceMap::BlockDistances emptyDistance = m_EmptySpace.Classify(m_Classification, alphaTable);

  // Strips of columns: a sample touches voxels whose centres lie within one cell diagonal of it, so strips
  // wider than two diagonals never share a voxel with the strip after next.
  const double diagonal = std::sqrt(g.spacing.x * g.spacing.x + g.spacing.y * g.spacing.y + g.spacing.z * g.spacing.z);
  const int    stripWidth = static_cast<int>(std::ceil(2.0 * diagonal / spacing)) + 1;
  const int    stripCount = (n + stripWidth - 1) / stripWidth;

  result.raysU = n;
  result.raysW = n;
  result.rayEnergy.assign(std::size_t(n) * n, 0.0);
  result.rayTransparency.assign(std::size_t(n) * n, 1.0);
  if (request.voxelVisibility)
    result.voxelVisibility.assign(g.VoxelCount(), 0.0);
  else
    result.voxelVisibility.clear();
  result.binVisibility.clear();
  result.totalEnergy = 0.0;
  result.samples = 0;
  const int                        binCount = request.binVisibility ? m_Layout.BinCount() : 0;
  std::vector<std::vector<double>> stripBins(request.binVisibility ? stripCount : 0);
  std::vector<std::size_t>         stripSamples(stripCount, 0);

  const float *          values = m_Volume->GetBufferPointer();
  const float *          gradient = needGradient ? m_GradientMagnitude->GetBufferPointer() : nullptr;
  const std::uint8_t *   slots = (request.binVisibility && m_Layout.slotCount > 1) ? m_Slots->data() : nullptr;
  const glm::dvec3       dIndex = g.physicalToIndex * (-frame.view); // index units per mm along the ray
  const glm::dvec3       front = g.centre + g.radius * frame.view;
  const double           half = 0.5 * n * spacing;
  const double           threshold = m_EarlyTermination;
  const Classification & cls = m_Classification;
  const Classification::ScalarIndexer scalarIndex = cls.Indexer();
  const BinLayout &                   layout = m_Layout;

  auto castStrip = [&](int strip) {
    std::vector<double> * bins = nullptr;
    if (request.binVisibility)
    {
      stripBins[strip].assign(binCount, 0.0);
      bins = &stripBins[strip];
    }
    std::size_t      samples = 0;
    TrilinearStencil st;
    const int        i0 = strip * stripWidth, i1 = std::min(n, i0 + stripWidth);
    // Rows outer, the strip's few columns inner: consecutive rays are neighbours, so the voxels one ray
    // splats into are still in cache when the next ray reaches them.
    for (int j = 0; j < n; ++j)
      for (int i = i0; i < i1; ++i)
      {
        const glm::dvec3 o = g.DiscRayOrigin(front, frame.u, frame.w, spacing, half, i, j);
        double           tEnter, tExit;
        if (!g.ClipRay(o, dIndex, tEnter, tExit))
          continue;
        double T = 1.0, energy = 0.0;
        m_EmptySpace.MarchSamples(emptyDistance, o, dIndex, tEnter, tExit, step, [&](const glm::dvec3 & ci, long) {
          st.Set(ci, g.size);
          ++samples;
          const double value = st.Interpolate(values);
          double       alpha = alphaTable[scalarIndex(value)];
          double       gm = 0.0;
          if (gradient)
          {
            gm = st.Interpolate(gradient);
            if (cls.UsesGradient())
              alpha *= cls.gradientOpacity[cls.GradientIndex(gm)];
          }
          if (alpha <= 0.0)
            return true;
          const double c = alpha * T;
          energy += c;
          if (request.voxelVisibility)
          {
            double * vis = result.voxelVisibility.data();
            for (int q = 0; q < 8; ++q)
              vis[st.offset[q]] += c * st.weight[q];
          }
          if (bins)
          {
            int slot = 0;
            if (slots)
            {
              // Nearest voxel's slot: the largest trilinear weight (ties to the lowest corner).
              int nearest = 0;
              for (int q = 1; q < 8; ++q)
                if (st.weight[q] > st.weight[nearest])
                  nearest = q;
              slot = slots[st.offset[nearest]];
            }
            (*bins)[layout.Bin(value, gm, slot)] += c;
          }
          T *= 1.0 - alpha;
          return T >= threshold;
        });
        const std::size_t r = std::size_t(j) * n + i;
        result.rayEnergy[r] = energy;
        result.rayTransparency[r] = T;
      }
    stripSamples[strip] = samples;
  };

  // Even strips, then odd strips: each phase is half of the filter's progress (all of it for a single strip).
  const float phaseShare = stripCount > 1 ? 0.5f : 1.0f;
  for (int phase = 0; phase < 2; ++phase)
  {
    const int count = (stripCount - phase + 1) / 2;
    if (count <= 0)
      continue;
    ParallelizeArray(ProgressShare::New(filter, phaseShare * phase, phaseShare * (phase + 1)),
                     0,
                     count,
                     [&](itk::SizeValueType s) { castStrip(static_cast<int>(2 * s + phase)); });
  }

  for (double e : result.rayEnergy)
    result.totalEnergy += e;
  for (std::size_t s : stripSamples)
    result.samples += s;
  if (request.binVisibility)
  {
    result.binVisibility.assign(binCount, 0.0);
    for (const auto & partial : stripBins)
      for (int b = 0; b < binCount; ++b)
        result.binVisibility[b] += partial[b];
  }
}

VisibilityRayCaster::KernelCast
VisibilityRayCaster::PrepareKernelCast(const glm::dvec3 & viewDirection, const VisibilityRequest & request) const
{
  // The host quantities of the CPU cast, computed the same way, so every ray starts from the same bits.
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
                                  VisibilityResult & result) const
{
  const KernelCast                          cast = PrepareKernelCast(viewDirection, request);
  const kernels::VisibilityCastParameters & p = cast.parameters;
  const bool needGradient = m_Classification.UsesGradient() || (request.binVisibility && m_Layout.gradientBins > 1);
  const std::size_t rays = std::size_t(p.rays) * p.rays;
  result.raysU = p.rays;
  result.raysW = p.rays;
  result.rayEnergy.assign(rays, 0.0);
  result.rayTransparency.assign(rays, 1.0);
  std::vector<unsigned int> raySamples(rays, 0);
  if (request.voxelVisibility)
    result.voxelVisibility.assign(m_Geometry.VoxelCount(), 0.0);
  else
    result.voxelVisibility.clear();
  if (request.binVisibility)
    result.binVisibility.assign(m_Layout.BinCount(), 0.0);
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
  kernels::VisibilityCast(KernelBackendOf(m_Device), p, a);

  // Reduced in ray order on the host, as the CPU cast does: the same total.
  result.totalEnergy = 0.0;
  for (double e : result.rayEnergy)
    result.totalEnergy += e;
  result.samples = 0;
  for (unsigned int s : raySamples)
    result.samples += s;
}
} // namespace obscura
