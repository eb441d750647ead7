#include "obscuraVisibilityRayCaster.h"
#include "obscuraError.h"
#include "itkMultiThreaderBase.h"
#include <glm/geometric.hpp>
#include <cmath>

namespace obscura
{
void VisibilityRayCaster::SetVolume(const VolumeType * volume)
{
  m_Volume = volume;
  m_Geometry = VolumeGeometry::FromImage(volume);
  m_EmptySpace.Build(volume);
}

double VisibilityRayCaster::GetRaySpacing() const
{
  return m_RaySpacing > 0.0 ? m_RaySpacing : m_Geometry.MinSpacing();
}

double VisibilityRayCaster::GetSampleDistance() const
{
  return m_SampleDistance > 0.0 ? m_SampleDistance : 0.5 * m_Geometry.MinSpacing();
}

VisibilityResult VisibilityRayCaster::Cast(const glm::dvec3 & viewDirection, const VisibilityRequest & request) const
{
  VisibilityResult result;
  Cast(viewDirection, request, result);
  return result;
}

void VisibilityRayCaster::Cast(const glm::dvec3 & viewDirection, const VisibilityRequest & request,
                               VisibilityResult & result) const
{
  if (!m_Volume)
    throw Error("visibility ray caster", "no volume set");
  if (m_Classification.Size() < 2)
    throw Error("visibility ray caster", "no transfer function set");
  const bool needGradient = m_Classification.UsesGradient() ||
                            (request.binVisibility && m_Binning.mode == Binning::Mode::IntensityGradient);
  if (needGradient && !m_GradientMagnitude)
    throw Error("visibility ray caster", "the transfer function or binning needs a gradient magnitude volume");
  if (request.binVisibility && m_Binning.mode == Binning::Mode::Label && !m_Binning.labels)
    throw Error("visibility ray caster", "label binning needs a label map on the volume's grid");

  const VolumeGeometry & g = m_Geometry;
  const ViewFrame frame(viewDirection);
  const double spacing = GetRaySpacing();
  const double step = GetSampleDistance();
  const int n = std::max(1, static_cast<int>(std::ceil(2.0 * g.radius / spacing)));
  const std::vector<double> alphaTable = m_Classification.OpacityTableForStep(step);
  const EmptySpaceMap::BlockDistances emptyDistance = m_EmptySpace.Classify(m_Classification, alphaTable);

  // Strips of columns: a sample touches voxels whose centres lie within one cell diagonal of it, so strips
  // wider than two diagonals never share a voxel with the strip after next.
  const double diagonal = std::sqrt(g.spacing.x * g.spacing.x + g.spacing.y * g.spacing.y + g.spacing.z * g.spacing.z);
  const int stripWidth = static_cast<int>(std::ceil(2.0 * diagonal / spacing)) + 1;
  const int stripCount = (n + stripWidth - 1) / stripWidth;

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
  const int binCount = request.binVisibility ? m_Binning.BinCount() : 0;
  std::vector<std::vector<double>> stripBins(request.binVisibility ? stripCount : 0);
  std::vector<std::size_t> stripSamples(stripCount, 0);

  const float * values = m_Volume->GetBufferPointer();
  const float * gradient = needGradient ? m_GradientMagnitude->GetBufferPointer() : nullptr;
  const unsigned short * labels =
    (request.binVisibility && m_Binning.mode == Binning::Mode::Label) ? m_Binning.labels->GetBufferPointer() : nullptr;
  const glm::dvec3 dIndex = g.physicalToIndex * (-frame.view); // index units per mm along the ray
  const glm::dvec3 front = g.centre + g.radius * frame.view;
  const double half = 0.5 * n * spacing;
  const double threshold = m_EarlyTermination;
  const Classification & cls = m_Classification;
  const Classification::ScalarIndexer scalarIndex = cls.Indexer();
  const Binning & binning = m_Binning;

  auto castStrip = [&](int strip) {
    std::vector<double> * bins = nullptr;
    if (request.binVisibility)
    {
      stripBins[strip].assign(binCount, 0.0);
      bins = &stripBins[strip];
    }
    std::size_t samples = 0;
    TrilinearStencil st;
    const int i0 = strip * stripWidth, i1 = std::min(n, i0 + stripWidth);
    // Rows outer, the strip's few columns inner: consecutive rays are neighbours, so the voxels one ray
    // splats into are still in cache when the next ray reaches them.
    for (int j = 0; j < n; ++j)
      for (int i = i0; i < i1; ++i)
      {
        const glm::dvec3 p = front + ((i + 0.5) * spacing - half) * frame.u + ((j + 0.5) * spacing - half) * frame.w;
        const glm::dvec3 o = g.PhysicalToIndex(p);
        double tEnter, tExit;
        if (!g.ClipRay(o, dIndex, tEnter, tExit))
          continue;
        double T = 1.0, energy = 0.0;
        // Samples sit on a global depth grid t = k * step so neighbouring rays sample the same planes.
        for (long k = static_cast<long>(std::ceil(tEnter / step)), next; k * step <= tExit; k = next)
        {
          next = k + 1;
          const glm::dvec3 ci = o + (k * step) * dIndex;
          if (const int empty = m_EmptySpace.Distance(emptyDistance, ci))
          {
            next = m_EmptySpace.NextSampleOutsideEmptyCube(o, dIndex, k, step, empty);
            continue;
          }
          st.Set(ci, g.size);
          ++samples;
          const double value = st.Interpolate(values);
          double alpha = alphaTable[scalarIndex(value)];
          double gm = 0.0;
          if (gradient)
          {
            gm = st.Interpolate(gradient);
            if (cls.UsesGradient())
              alpha *= cls.gradientOpacity[cls.GradientIndex(gm)];
          }
          if (alpha <= 0.0)
            continue;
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
            int b = Binning::Quantise(value, binning.intensityMin, binning.intensityMax, binning.intensityBins);
            if (binning.mode == Binning::Mode::IntensityGradient)
              b = b * binning.gradientBins + Binning::Quantise(gm, 0.0, binning.gradientMax, binning.gradientBins);
            else if (labels)
            {
              // Nearest voxel's label: the largest trilinear weight (ties to the lowest corner).
              int nearest = 0;
              for (int q = 1; q < 8; ++q)
                if (st.weight[q] > st.weight[nearest])
                  nearest = q;
              const unsigned short label = labels[st.offset[nearest]];
              const int slot = label < binning.labelSlot.size() ? binning.labelSlot[label] : 0;
              b += slot * binning.intensityBins;
            }
            (*bins)[b] += c;
          }
          T *= 1.0 - alpha;
          if (T < threshold)
            break;
        }
        const std::size_t r = std::size_t(j) * n + i;
        result.rayEnergy[r] = energy;
        result.rayTransparency[r] = T;
      }
    stripSamples[strip] = samples;
  };

  auto threader = itk::MultiThreaderBase::New();
  for (int phase = 0; phase < 2; ++phase)
  {
    const int count = (stripCount - phase + 1) / 2;
    if (count <= 0)
      continue;
    threader->ParallelizeArray(
      0, count, [&](itk::SizeValueType s) { castStrip(static_cast<int>(2 * s + phase)); }, nullptr);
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
} // namespace obscura
