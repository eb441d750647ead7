#include "obscuraBinVisibilityRayCaster.h"
#include "obscuraError.h"
#include "itkMultiThreaderBase.h"
#include <cmath>

namespace obscura
{
void
BinVisibilityRayCaster::SetVolume(const VolumeType * volume)
{
  m_Volume = volume;
  m_Geometry = VolumeGeometry::FromImage(volume);
}

void
BinVisibilityRayCaster::Cast(const glm::dvec3 & viewDirection, const std::vector<double> & alpha, Result & result,
                             const std::vector<double> * weights) const
{
  if (!m_Volume)
    throw Error("bin visibility ray caster", "no volume set");
  const BinLayout L = m_Layout;
  const int       binCount = L.BinCount();
  if (static_cast<int>(alpha.size()) != binCount)
    throw Error("bin visibility ray caster",
                "the opacity vector has " + std::to_string(alpha.size()) + " entries for " + std::to_string(binCount) +
                  " bins");
  if (L.gradientBins > 1 && !m_Gradient)
    throw Error("bin visibility ray caster", "gradient bins need a gradient magnitude volume");
  if (L.slotCount > 1 && (!m_Slots || m_Slots->size() != m_Geometry.VoxelCount()))
    throw Error("bin visibility ray caster", "slots need a slot map on the volume's grid");

  const VolumeGeometry & g = m_Geometry;
  const ViewFrame        frame(viewDirection);
  const double           spacing = GetRaySpacing(), step = GetSampleDistance();
  const int              n = std::max(1, static_cast<int>(std::ceil(2.0 * g.radius / spacing)));
  // Fixed blocks of rows, whatever the thread count: the reduction order never changes.
  const int                        rowsPerBlock = 4;
  const int                        blocks = (n + rowsPerBlock - 1) / rowsPerBlock;
  std::vector<std::vector<double>> partial(blocks), partialOcclusion(weights ? blocks : 0);
  if (weights && static_cast<int>(weights->size()) != binCount)
    throw Error("bin visibility ray caster", "the weight vector does not match the bins");
  const double *           w = weights ? weights->data() : nullptr;
  std::vector<double>      blockEnergy(blocks, 0.0), blockRays(blocks, 0.0);
  std::vector<std::size_t> blockSamples(blocks, 0);

  const float *        values = m_Volume->GetBufferPointer();
  const float *        gradient = L.gradientBins > 1 ? m_Gradient->GetBufferPointer() : nullptr;
  const std::uint8_t * slots = L.slotCount > 1 ? m_Slots->data() : nullptr;
  const glm::dvec3     dIndex = g.physicalToIndex * (-frame.view);
  const glm::dvec3     front = g.centre + g.radius * frame.view;
  const double         half = 0.5 * n * spacing, threshold = m_EarlyTermination;
  const double *       a = alpha.data();
  const std::size_t    sy = std::size_t(g.size[0]), sz = sy * g.size[1];
  const double         invWidth = 1.0 / L.intensityWidth, invGradientWidth = 1.0 / L.gradientWidth;
  const double         lastX = g.size[0] - 1, lastY = g.size[1] - 1, lastZ = g.size[2] - 1;

  auto castBlock = [&](int block) {
    std::vector<double> & e = partial[block];
    e.assign(binCount, 0.0);
    double * occ = nullptr;
    if (w)
    {
      partialOcclusion[block].assign(binCount, 0.0);
      occ = partialOcclusion[block].data();
    }
    std::vector<std::pair<int, double>> ray; // the adjoint's samples: bin, w_b alpha_b T
    double                              energy = 0.0, rays = 0.0;
    std::size_t                         samples = 0;
    TrilinearStencil                    st;
    const int                           j0 = block * rowsPerBlock, j1 = std::min(n, j0 + rowsPerBlock);
    for (int j = j0; j < j1; ++j)
      for (int i = 0; i < n; ++i)
      {
        const glm::dvec3 p = front + ((i + 0.5) * spacing - half) * frame.u + ((j + 0.5) * spacing - half) * frame.w;
        const glm::dvec3 o = g.PhysicalToIndex(p);
        double           tEnter, tExit;
        if (!g.ClipRay(o, dIndex, tEnter, tExit))
          continue;
        const long k0 = static_cast<long>(std::ceil(tEnter / step));
        if (k0 * step > tExit)
          continue; // grazes the box between two sample planes
        rays += 1.0;
        double T = 1.0;
        ray.clear();
        for (long k = k0; k * step <= tExit; ++k)
        {
          const glm::dvec3 ci = o + (k * step) * dIndex;
          ++samples;
          double v, gm = 0.0;
          int    slot = 0;
          if (ci.x >= 0.0 && ci.y >= 0.0 && ci.z >= 0.0 && ci.x < lastX && ci.y < lastY && ci.z < lastZ)
          {
            // Inside the voxel-centre lattice (nearly every sample): the 8 corners without clamping.
            const int         ix = static_cast<int>(ci.x), iy = static_cast<int>(ci.y), iz = static_cast<int>(ci.z);
            const double      fx = ci.x - ix, fy = ci.y - iy, fz = ci.z - iz;
            const std::size_t base = ix + iy * sy + iz * sz;
            auto              trilinear = [&](const float * f) {
              const float * c = f + base;
              const double  x00 = c[0] + fx * (c[1] - c[0]), x10 = c[sy] + fx * (c[sy + 1] - c[sy]);
              const double  x01 = c[sz] + fx * (c[sz + 1] - c[sz]),
                           x11 = c[sz + sy] + fx * (c[sz + sy + 1] - c[sz + sy]);
              const double y0 = x00 + fy * (x10 - x00), y1 = x01 + fy * (x11 - x01);
              return y0 + fz * (y1 - y0);
            };
            v = trilinear(values);
            if (gradient)
              gm = trilinear(gradient);
            if (slots) // nearest voxel (ties to the lower corner)
              slot = slots[base + (fx > 0.5 ? 1 : 0) + (fy > 0.5 ? sy : 0) + (fz > 0.5 ? sz : 0)];
          }
          else
          {
            st.Set(ci, g.size);
            v = st.Interpolate(values);
            if (gradient)
              gm = st.Interpolate(gradient);
            if (slots)
            {
              int nearest = 0; // the largest trilinear weight, ties to the lowest corner
              for (int q = 1; q < 8; ++q)
                if (st.weight[q] > st.weight[nearest])
                  nearest = q;
              slot = slots[st.offset[nearest]];
            }
          }
          // L.Bin() with the divisions hoisted out of the loop.
          int b = (slot * L.intensityBins + BinLayout::Clamp((v - L.intensityLow) * invWidth, L.intensityBins)) *
                  L.gradientBins;
          if (gradient)
            b += BinLayout::Clamp(gm * invGradientWidth, L.gradientBins);
          e[b] += T;
          if (occ)
            ray.emplace_back(b, w[b] * a[b] * T);
          T *= 1.0 - a[b];
          if (T < threshold)
            break;
        }
        energy += 1.0 - T;
        // sum over the samples m behind sample l of w_b(m) alpha T_m, accumulated per bin of l: summed from the
        // back, so no suffix is a difference of two large prefixes.
        double behind = 0.0;
        for (std::size_t m = ray.size(); m-- > 0;)
        {
          occ[ray[m].first] += behind;
          behind += ray[m].second;
        }
      }
    blockEnergy[block] = energy;
    blockRays[block] = rays;
    blockSamples[block] = samples;
  };
  auto threader = itk::MultiThreaderBase::New();
  threader->ParallelizeArray(
    0, blocks, [&](itk::SizeValueType b) { castBlock(static_cast<int>(b)); }, nullptr);

  result.coverage.assign(binCount, 0.0);
  result.occlusion.assign(w ? binCount : 0, 0.0);
  result.energy = result.maximumEnergy = 0.0;
  result.samples = 0;
  for (int b = 0; b < blocks; ++b)
  {
    for (int i = 0; i < binCount; ++i)
      result.coverage[i] += partial[b][i];
    if (w)
      for (int i = 0; i < binCount; ++i)
        result.occlusion[i] += partialOcclusion[b][i];
    result.energy += blockEnergy[b];
    result.maximumEnergy += blockRays[b];
    result.samples += blockSamples[b];
  }
}
} // namespace obscura
