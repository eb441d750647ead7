#include "obscuraVolumeRenderer.h"
#include "obscuraError.h"
#include "itkMultiThreaderBase.h"
#include <glm/geometric.hpp>
#include <algorithm>
#include <atomic>
#include <limits>
#include <cmath>

namespace obscura
{
Camera Camera::LookingAt(const VolumeGeometry & geometry, const glm::dvec3 & direction, bool parallel)
{
  Camera c;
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

void VolumeRenderer::SetVolume(const VolumeType * volume)
{
  m_Volume = volume;
  m_Geometry = VolumeGeometry::FromImage(volume);
  BuildEmptySpaceBlocks();
}

void VolumeRenderer::SetClassification(const Classification & c)
{
  m_Classification = c;
}

void VolumeRenderer::BuildEmptySpaceBlocks()
{
  const int * n = m_Geometry.size;
  for (int a = 0; a < 3; ++a)
    m_Blocks[a] = (n[a] + kBlock - 1) / kBlock;
  const std::size_t count = std::size_t(m_Blocks[0]) * m_Blocks[1] * m_Blocks[2];
  m_BlockMin.assign(count, std::numeric_limits<float>::infinity());
  m_BlockMax.assign(count, -std::numeric_limits<float>::infinity());
  const float * v = m_Volume->GetBufferPointer();
  auto threader = itk::MultiThreaderBase::New();
  // One block slab (z) per work item: the ranges of distinct slabs never overlap.
  threader->ParallelizeArray(
    0, m_Blocks[2],
    [&](itk::SizeValueType bz) {
      for (int by = 0; by < m_Blocks[1]; ++by)
        for (int bx = 0; bx < m_Blocks[0]; ++bx)
        {
          float lo = std::numeric_limits<float>::infinity(), hi = -lo;
          // A sample in a block interpolates voxels up to one beyond it: include a one-voxel border.
          const int z0 = std::max(0, int(bz) * kBlock - 1), z1 = std::min(n[2], int(bz + 1) * kBlock + 1);
          const int y0 = std::max(0, by * kBlock - 1), y1 = std::min(n[1], (by + 1) * kBlock + 1);
          const int x0 = std::max(0, bx * kBlock - 1), x1 = std::min(n[0], (bx + 1) * kBlock + 1);
          for (int z = z0; z < z1; ++z)
            for (int y = y0; y < y1; ++y)
            {
              const float * row = v + (std::size_t(z) * n[1] + y) * n[0];
              for (int x = x0; x < x1; ++x)
              {
                lo = std::min(lo, row[x]);
                hi = std::max(hi, row[x]);
              }
            }
          const std::size_t b = (std::size_t(bz) * m_Blocks[1] + by) * m_Blocks[0] + bx;
          m_BlockMin[b] = lo;
          m_BlockMax[b] = hi;
        }
    },
    nullptr);
}

std::vector<float> VolumeRenderer::Render(const Camera & camera, const RenderSettings & s) const
{
  if (!m_Volume)
    throw Error("renderer", "no volume set");
  if (m_Classification.Size() < 2)
    throw Error("renderer", "no transfer function set");
  if (s.width <= 0 || s.height <= 0)
    throw Error("renderer", "image size must be positive");
  const bool composite = s.blend == BlendMode::Composite;
  const bool shade = composite && s.shade;
  const bool gradientOpacity = composite && m_Classification.UsesGradient();
  if ((shade || gradientOpacity) && !m_Gradient)
    throw Error("renderer", "shading or gradient opacity needs a gradient volume");

  const VolumeGeometry & g = m_Geometry;
  const double step = s.sampleDistance > 0.0 ? s.sampleDistance : 0.5 * g.MinSpacing();
  const Classification & cls = m_Classification;
  const std::vector<double> alphaTable = cls.OpacityTableForStep(step);

  // Blocks whose value range maps to zero opacity everywhere are skipped: nonzeroFrom[i] is the first table
  // entry at or after i with any opacity.
  std::vector<int> nonzeroFrom(alphaTable.size() + 1, int(alphaTable.size()));
  for (int i = int(alphaTable.size()) - 1; i >= 0; --i)
    nonzeroFrom[i] = alphaTable[i] > 0.0f ? i : nonzeroFrom[i + 1];
  std::vector<unsigned char> blockVisible(m_BlockMin.size());
  for (std::size_t b = 0; b < blockVisible.size(); ++b)
    blockVisible[b] = !composite || nonzeroFrom[cls.ScalarIndex(m_BlockMin[b])] <= int(cls.ScalarIndex(m_BlockMax[b]));

  const glm::dvec3 forward = glm::normalize(camera.focalPoint - camera.position);
  const glm::dvec3 right = glm::normalize(glm::cross(forward, camera.viewUp));
  const glm::dvec3 up = glm::cross(right, forward);
  const double halfH = camera.parallel ? camera.parallelScale
                                       : std::tan(0.5 * camera.viewAngle * M_PI / 180.0);
  const double halfW = halfH * s.width / s.height;

  const float * values = m_Volume->GetBufferPointer();
  const float * grad = m_Gradient ? &m_Gradient->GetBufferPointer()[0][0] : nullptr;
  const float * ambientV = m_Ambient ? m_Ambient->GetBufferPointer() : nullptr;
  const float * opacityV = m_OpacityModulation ? m_OpacityModulation->GetBufferPointer() : nullptr;
  const float * colourV = m_ColorModulation ? &m_ColorModulation->GetBufferPointer()[0][0] : nullptr;
  std::vector<float> image(std::size_t(s.width) * s.height * 4);
  std::atomic<std::size_t> totalSamples{ 0 };

  auto renderRow = [&](itk::SizeValueType row) {
    TrilinearStencil st;
    std::size_t samples = 0;
    const double py = halfH * (1.0 - 2.0 * (row + 0.5) / s.height);
    for (int col = 0; col < s.width; ++col)
    {
      const double px = halfW * (2.0 * (col + 0.5) / s.width - 1.0);
      glm::dvec3 origin, dir;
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
      const glm::dvec3 o = g.PhysicalToIndex(origin);
      const glm::dvec3 d = g.physicalToIndex * dir;
      glm::dvec3 colour(0.0);
      double T = 1.0, maxValue = -std::numeric_limits<double>::infinity();
      double tEnter, tExit;
      if (g.ClipRay(o, d, tEnter, tExit))
      {
        for (long k = static_cast<long>(std::ceil(std::max(tEnter, 0.0) / step)); k * step <= tExit; ++k)
        {
          const glm::dvec3 ci = o + (k * step) * d;
          const int bx = std::clamp(int(std::floor(ci.x + 0.5)), 0, g.size[0] - 1) / kBlock;
          const int by = std::clamp(int(std::floor(ci.y + 0.5)), 0, g.size[1] - 1) / kBlock;
          const int bz = std::clamp(int(std::floor(ci.z + 0.5)), 0, g.size[2] - 1) / kBlock;
          if (!blockVisible[(std::size_t(bz) * m_Blocks[1] + by) * m_Blocks[0] + bx])
            continue;
          st.Set(ci, g.size);
          ++samples;
          const double value = st.Interpolate(values);
          if (!composite)
          {
            maxValue = std::max(maxValue, value);
            continue;
          }
          const std::size_t e = cls.ScalarIndex(value);
          double alpha = alphaTable[e];
          if (alpha <= 0.0)
            continue;
          glm::dvec3 n(0.0);
          if (grad)
          {
            for (int q = 0; q < 8; ++q)
            {
              const float * gq = grad + 3 * st.offset[q];
              n += st.weight[q] * glm::dvec3(gq[0], gq[1], gq[2]);
            }
            if (gradientOpacity)
              alpha *= cls.gradientOpacity[cls.GradientIndex(glm::length(n))];
          }
          if (opacityV)
            alpha = std::min(1.0, alpha * st.Interpolate(opacityV));
          if (alpha <= 0.0)
            continue;
          glm::dvec3 c(cls.rgb[3 * e], cls.rgb[3 * e + 1], cls.rgb[3 * e + 2]);
          if (colourV)
            for (int ch = 0; ch < 3; ++ch)
            {
              double m = 0.0;
              for (int q = 0; q < 8; ++q)
                m += st.weight[q] * colourV[3 * st.offset[q] + ch];
              c[ch] *= m;
            }
          if (shade)
          {
            const double ka = s.ambient * (ambientV ? st.Interpolate(ambientV) : 1.0);
            const double len = glm::length(n);
            // Flat regions have no normal: they get the ambient term only.
            const double nl = len > 1e-12 ? std::abs(glm::dot(n, dir)) / len : 0.0;
            const double spec = nl > 0.0 ? s.specular * std::pow(nl, s.specularPower) : 0.0;
            c = (ka + s.diffuse * nl) * c + glm::dvec3(spec);
          }
          else if (ambientV)
            c *= st.Interpolate(ambientV);
          colour += (T * alpha) * c;
          T *= 1.0 - alpha;
          if (T < s.earlyTermination)
            break;
        }
      }
      if (!composite && maxValue > -std::numeric_limits<double>::infinity())
      {
        const std::size_t e = cls.ScalarIndex(maxValue);
        const double alpha = cls.opacity[e];
        colour = alpha * glm::dvec3(cls.rgb[3 * e], cls.rgb[3 * e + 1], cls.rgb[3 * e + 2]);
        T = 1.0 - alpha;
      }
      colour += T * s.background;
      float * px4 = &image[(std::size_t(row) * s.width + col) * 4];
      for (int ch = 0; ch < 3; ++ch)
        px4[ch] = static_cast<float>(std::min(1.0, colour[ch]));
      px4[3] = static_cast<float>(1.0 - T);
    }
    totalSamples += samples;
  };
  itk::MultiThreaderBase::New()->ParallelizeArray(0, s.height, renderRow, nullptr);
  m_LastSamples = totalSamples;
  return image;
}
} // namespace obscura
