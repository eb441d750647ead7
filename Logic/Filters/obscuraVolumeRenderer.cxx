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
  m_EmptySpace.Build(volume);
}

void VolumeRenderer::SetClassification(const Classification & c)
{
  m_Classification = c;
}

void VolumeRenderer::SetExplosion(const glm::dvec3 & axis, const std::vector<double> & planes,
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
    throw Error("explosion", std::to_string(planes.size()) + " planes need " + std::to_string(planes.size() + 1) +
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

void VolumeRenderer::ExplodedSegments(const glm::dvec3 & origin, const glm::dvec3 & dir, const glm::dvec3 & o,
                                      const glm::dvec3 & d, double step, std::vector<RaySegment> & out) const
{
  // Slab k shows the volume point q = p - t_k a where the displaced point p = origin + t dir; q is in the slab when
  // its offset (origin - c).a - t_k + t (dir.a) lies in [plane_{k-1}, plane_k).
  const VolumeGeometry & g = m_Geometry;
  const glm::dvec3 & a = m_ExplosionAxis;
  const double base = glm::dot(origin - g.centre, a), slope = glm::dot(dir, a);
  const double inf = std::numeric_limits<double>::infinity();
  out.clear();
  for (std::size_t k = 0; k < m_ExplosionTranslations.size(); ++k)
  {
    const double tk = m_ExplosionTranslations[k];
    const double lo = k == 0 ? -inf : m_ExplosionPlanes[k - 1];
    const double hi = k == m_ExplosionPlanes.size() ? inf : m_ExplosionPlanes[k];
    double ta = -inf, tb = inf;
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
  const bool additiveAmbient = m_Ambient && s.ambientMode == RenderSettings::AmbientMode::Additive;
  if ((shade || gradientOpacity) && !m_Gradient)
    throw Error("renderer", "shading or gradient opacity needs a gradient volume");

  const VolumeGeometry & g = m_Geometry;
  const double step = s.sampleDistance > 0.0 ? s.sampleDistance : 0.5 * g.MinSpacing();
  const Classification & cls = m_Classification;
  const std::vector<double> alphaTable = cls.OpacityTableForStep(step);
  const Classification::ScalarIndexer scalarIndex = cls.Indexer();

  // Compositing skips blocks the transfer function leaves transparent; MIP must see every sample.
  const EmptySpaceMap::BlockDistances emptyDistance =
    composite ? m_EmptySpace.Classify(cls, alphaTable) : m_EmptySpace.AllVisible();

  const glm::dvec3 forward = glm::normalize(camera.focalPoint - camera.position);
  const glm::dvec3 right = glm::normalize(glm::cross(forward, camera.viewUp));
  const glm::dvec3 up = glm::cross(right, forward);
  const double halfH = camera.parallel ? camera.parallelScale
                                       : std::tan(0.5 * camera.viewAngle * M_PI / 180.0);
  const double halfW = halfH * s.width / s.height;

  // Specular term nl^p from a table (linear interpolation, error below 1e-5 for p <= 10): std::pow per sample
  // would cost as much as the interpolation.
  constexpr int kSpecularEntries = 1024;
  std::vector<double> specularTable(kSpecularEntries + 2);
  for (int i = 0; i <= kSpecularEntries + 1; ++i)
    specularTable[i] = s.specular * std::pow(std::min(1.0, double(i) / kSpecularEntries), s.specularPower);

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
    std::vector<RaySegment> segments;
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
      // One segment, the box clip, unless an exploded view splits the ray into its displaced slabs.
      segments.clear();
      if (m_ExplosionPlanes.empty())
      {
        if (g.ClipRay(o, d, tEnter, tExit))
          segments.push_back({ o, tEnter, tExit });
      }
      else
        ExplodedSegments(origin, dir, o, d, step, segments);
      for (const RaySegment & segment : segments)
      {
        if (&segment != &segments.front() && T < s.earlyTermination)
          break;
        const glm::dvec3 & o = segment.origin;
        tEnter = segment.t0;
        tExit = segment.t1;
        for (long k = static_cast<long>(std::ceil(std::max(tEnter, 0.0) / step)), next; k * step <= tExit; k = next)
        {
          next = k + 1;
          const glm::dvec3 ci = o + (k * step) * d;
          if (const int empty = m_EmptySpace.Distance(emptyDistance, ci))
          {
            next = m_EmptySpace.NextSampleOutsideEmptyCube(o, d, k, step, empty);
            continue;
          }
          st.Set(ci, g.size);
          ++samples;
          const double value = st.Interpolate(values);
          if (!composite)
          {
            maxValue = std::max(maxValue, value);
            continue;
          }
          const std::size_t e = scalarIndex(value);
          double alpha = alphaTable[e];
          if (alpha <= 0.0)
            continue;
          glm::dvec3 n(0.0);
          if (shade || gradientOpacity)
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
            const double ambientTerm = ambientV ? st.Interpolate(ambientV) : 1.0;
            const double len = glm::length(n);
            // Flat regions have no normal: they get the ambient term only.
            const double nl = len > 1e-12 ? std::abs(glm::dot(n, dir)) / len : 0.0;
            const double x = nl * kSpecularEntries;
            const int xi = static_cast<int>(x);
            const double spec = specularTable[xi] + (x - xi) * (specularTable[xi + 1] - specularTable[xi]);
            if (additiveAmbient)
              c = (1.0 - s.ambientWeight) * (s.diffuse * nl * c + glm::dvec3(spec)) +
                  (s.ambientWeight * s.ambientIntensity * ambientTerm) * c;
            else
              c = (s.ambient * ambientTerm + s.diffuse * nl) * c + glm::dvec3(spec);
          }
          else if (ambientV)
            c *= s.ambientIntensity * st.Interpolate(ambientV);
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
