// SPDX-License-Identifier: BSD-3-Clause
// What a design writes (thesis sec. 8.4): the starting and scaled opacities, the volume property for an opacity
// vector, the augmented volume and slot map a mask's design is rendered on, and the legible opacity scale.
#include "obscuraTransferFunctionDesignLogic.h"
#include "obscuraError.h"
#include "obscuraFocusContextColors.h"
#include "obscuraFraming.h"
#include "itkGradientImageFilter.h"
#include <algorithm>
#include <cmath>

namespace obscura
{
std::vector<double>
ScaleOpacities(const std::vector<double> & alpha, double k)
{
  std::vector<double> out(alpha.size());
  if (k == 1.0)
    return alpha; // bit-exact: the unscaled design is written as optimised
  for (std::size_t b = 0; b < alpha.size(); ++b)
    out[b] = alpha[b] > 0.0 ? std::min(1.0 - std::pow(1.0 - std::min(alpha[b], 1.0), k), kMaximumOpacity) : 0.0;
  return out;
}

std::vector<double>
InitialOpacities(const TransferFunctionDesign & d, const TransferFunction * tf)
{
  const BinLayout &   L = d.layout;
  std::vector<double> alpha(L.BinCount(), 0.0);
  const double        c0 = L.intensityLow + 0.5 * L.intensityWidth;
  const double        c1 = L.intensityLow + (L.intensityBins - 0.5) * L.intensityWidth;
  std::vector<double> scalar(L.intensityBins), grad(L.gradientBins, 1.0);
  const double        step = d.caster.GetSampleDistance();
  if (tf)
  {
    const Classification c = tf->BuildClassification(c0, c1 > c0 ? c1 : c0 + 1.0, std::max(2, L.intensityBins));
    for (int i = 0; i < L.intensityBins; ++i)
      scalar[i] = Classification::OpacityForStep(c.opacity[i], step, c.unitDistance);
    if (c.UsesGradient() && L.gradientBins > 1)
      for (int gb = 0; gb < L.gradientBins; ++gb)
        grad[gb] = c.gradientOpacity[c.GradientIndex(L.GradientCentre(gb))];
  }
  else
    for (int i = 0; i < L.intensityBins; ++i) // the linear ramp of the thesis
      scalar[i] =
        kRampMaximumOpacity * std::clamp((c0 + i * L.intensityWidth - d.minimum) / (d.maximum - d.minimum), 0.0, 1.0);
  for (int b = 0; b < L.BinCount(); ++b)
    alpha[b] = scalar[(b / L.gradientBins) % L.intensityBins] * grad[b % L.gradientBins];
  return alpha;
}

TransferFunction
DesignedTransferFunction(const TransferFunctionDesign & d, const std::vector<double> & alpha,
                         const TransferFunction & colour)
{
  const BinLayout &   L = d.layout;
  const double        span = L.intensityBins * L.intensityWidth; // slot offset on the augmented axis
  TransferFunction    tf = colour;
  std::vector<double> scalar(L.intensityBins * L.slotCount, 0.0), grad(L.gradientBins, 1.0);
  if (L.gradientBins > 1)
  {
    // Best separable alpha(i, g) ~ s(i) h(g) (Slicer's 2D opacity is a product), weighted by occurrence:
    // alternating least squares from h = 1.
    const int nS = L.intensityBins * L.slotCount;
    for (int round = 0; round < 20; ++round)
    {
      for (int s = 0; s < nS; ++s)
      {
        double num = 0.0, den = 0.0;
        for (int gb = 0; gb < L.gradientBins; ++gb)
        {
          const int    b = s * L.gradientBins + gb;
          const double w = d.stats.occurrence[b] + 1e-9;
          num += w * alpha[b] * grad[gb];
          den += w * grad[gb] * grad[gb];
        }
        scalar[s] = den > 0.0 ? std::clamp(num / den, 0.0, 1.0) : 0.0;
      }
      double top = 0.0;
      for (int gb = 0; gb < L.gradientBins; ++gb)
      {
        double num = 0.0, den = 0.0;
        for (int s = 0; s < nS; ++s)
        {
          const int    b = s * L.gradientBins + gb;
          const double w = d.stats.occurrence[b] + 1e-9;
          num += w * alpha[b] * scalar[s];
          den += w * scalar[s] * scalar[s];
        }
        grad[gb] = den > 0.0 ? std::max(0.0, num / den) : 0.0;
        top = std::max(top, grad[gb]);
      }
      if (top > 0.0)
        for (double & h : grad)
          h /= top; // gradient opacity in [0, 1]; the scale goes to s on the next round
    }
    std::vector<TransferFunction::OpacityPoint> gpoints;
    for (int gb = 0; gb < L.gradientBins; ++gb)
      gpoints.push_back({ L.GradientCentre(gb), grad[gb], 0.5, 0.0 });
    tf.SetGradientOpacityPoints(gpoints);
    tf.SetDisableGradientOpacity(false);
  }
  else
    scalar = alpha; // the appearance's gradient opacity, if any, is kept: it shapes the render, not the design
  std::vector<TransferFunction::OpacityPoint> points;
  for (std::size_t s = 0; s < scalar.size(); ++s)
    points.push_back(
      { L.intensityLow + (double(s) + 0.5) * L.intensityWidth, std::clamp(scalar[s], 0.0, 1.0), 0.5, 0.0 });
  tf.SetScalarOpacityPoints(points);
  if (L.slotCount > 1) // the same colours on every slot's copy of the intensity axis
  {
    std::vector<TransferFunction::ColorPoint> colours;
    for (int s = 0; s < L.slotCount; ++s)
      for (TransferFunction::ColorPoint c : colour.GetColorPoints())
      {
        c.x = std::clamp(c.x, L.intensityLow, L.intensityLow + span - 1e-9 * span) + s * span;
        if (colours.empty() || c.x > colours.back().x)
          colours.push_back(c);
      }
    tf.SetColorPoints(colours);
  }
  tf.SetScalarOpacityUnitDistance(d.caster.GetSampleDistance());
  tf.SetEffectiveRange(L.intensityLow, L.intensityLow + L.slotCount * span);
  return tf;
}

std::vector<double>
SlotShares(const TransferFunctionDesign & d, const std::vector<double> & p)
{
  std::vector<double> share(d.layout.slotCount, 0.0);
  for (std::size_t b = 0; b < p.size(); ++b)
    share[d.layout.Slot(static_cast<int>(b))] += p[b];
  return share;
}

DesignResult
OptimiseDesign(TransferFunctionDesign & d, const TransferFunctionDesignJob & job, const TransferFunction * initial,
               const TransferFunction & colour, const StageProgress & progress)
{
  DesignResult out;
  out.alpha0 = InitialOpacities(d, initial);
  for (std::size_t b = 0; b < d.pinned.size(); ++b)
    if (d.pinned[b])
      out.alpha0[b] = 0.0; // the background starts transparent and stays so
  TransferFunctionOptimizer          optimizer;
  TransferFunctionOptimizer::Options options;
  options.threshold = job.threshold;
  options.maxIterations = job.maxIterations;
  options.pinned = d.pinned;
  optimizer.SetOptions(options);
  out.result = optimizer.Run(d.objective, out.alpha0, [&](const TransferFunctionOptimizer::Iteration & it) {
    if (progress)
      progress("optimise", job.maxIterations ? double(it.iteration) / job.maxIterations : 1.0);
  });
  out.transferFunction = DesignedTransferFunction(d, out.result.alpha, colour);
  return out;
}

TransferFunction
WrittenTransferFunction(const TransferFunctionDesign & d, const std::vector<double> & alpha,
                        const TransferFunction & appearance, bool focusColours)
{
  const TransferFunction tf = DesignedTransferFunction(d, alpha, appearance);
  if (!focusColours || d.layout.slotCount < 2)
    return tf;
  std::vector<std::array<double, 3>> colours;
  for (const Segment & s : FocusSegmentColors(d.table, d.selection, true))
    colours.push_back(*s.color);
  IntensityAxis axis;
  axis.intensityLow = d.layout.intensityLow;
  axis.intensityWidth = d.layout.intensityWidth;
  axis.intensityBins = d.layout.intensityBins;
  return FocusContextColors(tf, axis, colours);
}

LabelMapType::Pointer
SlotMap(const TransferFunctionDesign & d)
{
  if (d.slots.empty())
    return nullptr;
  auto             image = AllocateLike<LabelMapType>(d.volume.GetPointer());
  unsigned short * out = image->GetBufferPointer();
  std::copy(d.slots.begin(), d.slots.end(), out);
  return image;
}

OpacityScale
LegibleOpacityScale(const TransferFunctionDesign & d, const std::vector<double> & alpha,
                    const TransferFunction & appearance, bool focusColours, const glm::dvec3 & direction)
{
  const VolumeGeometry geometry = VolumeGeometry::FromImage(d.volume.GetPointer());
  auto                 gradientFilter = itk::GradientImageFilter<VolumeType, float, float, GradientImageType>::New();
  gradientFilter->SetInput(d.volume);
  gradientFilter->Update();
  const GradientImageType::Pointer  gradient = gradientFilter->GetOutput();
  const std::vector<std::uint8_t> * object = d.background.Found() ? &d.background.object : nullptr;
  const PhysicalBox                 box = object ? MaskBounds(geometry, *object) : VolumeBounds(geometry);
  const Camera                      camera = FramingCamera(geometry, box, direction, true);
  auto                              settingsOf = [](const TransferFunction & tf) {
    RenderSettings rs;
    rs.width = rs.height = 128;
    rs.shade = tf.GetShade();
    rs.ambient = tf.GetLighting().ambient;
    rs.diffuse = tf.GetLighting().diffuse;
    rs.specular = tf.GetLighting().specular;
    rs.specularPower = tf.GetLighting().specularPower;
    return rs;
  };
  OpacityScale out;
  // The appearance on the plain volume; its measures give the object's silhouette.
  std::vector<std::uint8_t> silhouette;
  {
    VolumeRenderer renderer;
    renderer.SetVolume(d.volume);
    renderer.SetGradient(gradient);
    renderer.SetClassification(appearance.BuildClassification(d.minimum, d.maximum));
    renderer.SetObjectMask(object);
    FocusMeasures            measures;
    const std::vector<float> image = renderer.Render(camera, settingsOf(appearance), &measures);
    silhouette = ObjectSilhouette(measures);
    out.presetLuminance = MeanLuminance(image, silhouette);
    ++out.renders;
  }
  const VolumeType::Pointer augmented = d.slots.empty() ? d.volume : AugmentedVolume(d);
  VolumeRenderer            renderer;
  renderer.SetVolume(augmented);
  renderer.SetGradient(gradient); // the plain volume's: the slot offsets are no edges
  const double top = d.layout.intensityLow + d.layout.slotCount * d.layout.intensityBins * d.layout.intensityWidth;
  auto         luminance = [&](double k) {
    const TransferFunction tf = WrittenTransferFunction(d, ScaleOpacities(alpha, k), appearance, focusColours);
    renderer.SetClassification(tf.BuildClassification(
      d.layout.intensityLow, top, std::max<std::size_t>(4096, 4 * std::size_t(d.layout.BinCount()))));
    ++out.renders;
    return MeanLuminance(renderer.Render(camera, settingsOf(tf)), silhouette);
  };
  const double goal = kLegibleLuminanceRatio * out.presetLuminance;
  out.luminance = luminance(1.0);
  if (out.luminance >= goal)
    return out;
  double lo = 1.0, hi = 2.0, atHi = luminance(hi);
  while (atHi < goal && hi < kMaximumOpacityScale)
  {
    lo = hi;
    hi *= 2.0;
    atHi = luminance(hi);
  }
  while (atHi >= goal && hi / lo > 1.05)
  {
    const double mid = std::sqrt(lo * hi), atMid = luminance(mid);
    if (atMid >= goal)
    {
      hi = mid;
      atHi = atMid;
    }
    else
      lo = mid;
  }
  out.scale = hi;
  out.luminance = atHi;
  return out;
}

VolumeType::Pointer
AugmentedVolume(const TransferFunctionDesign & d)
{
  auto          image = AllocateLike<VolumeType>(d.volume.GetPointer());
  const float * v = d.volume->GetBufferPointer();
  float *       out = image->GetBufferPointer();
  const double  span = d.layout.intensityBins * d.layout.intensityWidth;
  for (std::size_t z = 0; z < d.slots.size(); ++z)
    out[z] = static_cast<float>(v[z] + d.slots[z] * span);
  return image;
}
} // namespace obscura
