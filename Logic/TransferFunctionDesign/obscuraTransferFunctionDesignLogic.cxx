// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraTransferFunctionDesignLogic.h"
#include "obscuraError.h"
#include "obscuraFocusContextColors.h"
#include "obscuraFraming.h"
#include "obscuraInputs.h"
#include "obscuraSegmentation.h"
#include "obscuraViewpointSphere.h"
#include "obscuraVolumeIO.h"
#include "itkGradientImageFilter.h"
#include "itkGradientMagnitudeImageFilter.h"
#include "itkMinimumMaximumImageCalculator.h"
#include <glm/geometric.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <optional>
#include <sstream>

namespace obscura
{
namespace
{

std::string
Trim(std::string s)
{
  s.erase(0, s.find_first_not_of(" \t"));
  s.erase(s.find_last_not_of(" \t") + 1);
  return s;
}

std::vector<std::string>
Split(const std::string & text, char c)
{
  std::vector<std::string> out;
  std::istringstream       in(text);
  std::string              item;
  while (std::getline(in, item, c))
    if (!Trim(item).empty())
      out.push_back(Trim(item));
  return out;
}

double
ParseWeight(const std::string & text, const std::string & what, const std::string & item)
{
  std::size_t used = 0;
  double      w = 0.0;
  try
  {
    w = std::stod(text, &used);
  }
  catch (const std::exception &)
  {
    used = 0;
  }
  if (used != text.size() || !std::isfinite(w) || w < 0.0)
    throw Error(what, "'" + item + "': the importance must be a number >= 0");
  return w;
}

} // namespace

std::vector<SegmentImportance>
ParseSegmentImportance(const std::string & text, const std::string & origin)
{
  std::vector<SegmentImportance> out;
  for (const std::string & item : Split(text, ','))
  {
    const std::size_t eq = item.find('=');
    out.push_back({ Trim(item.substr(0, eq)),
                    eq == std::string::npos ? 1.0 : ParseWeight(Trim(item.substr(eq + 1)), origin, item) });
  }
  return out;
}

IntensityImportance
ParseIntensityImportance(const std::string & text, const std::string & origin)
{
  IntensityImportance out;
  for (const std::string & item : Split(text, ','))
  {
    const std::size_t eq = item.find('=');
    if (eq == std::string::npos)
      throw Error(origin, "'" + item + "' is not lo:hi=w or *=w");
    const double      w = ParseWeight(Trim(item.substr(eq + 1)), origin, item);
    const std::string range = Trim(item.substr(0, eq));
    if (range == "*")
    {
      out.rest = w;
      continue;
    }
    const std::size_t          colon = range.find(':');
    IntensityImportance::Range r{ 0, 0, w };
    try
    {
      if (colon == std::string::npos)
        throw std::invalid_argument("no colon");
      std::size_t       u1 = 0, u2 = 0;
      const std::string a = Trim(range.substr(0, colon)), b = Trim(range.substr(colon + 1));
      r.low = std::stod(a, &u1);
      r.high = std::stod(b, &u2);
      if (u1 != a.size() || u2 != b.size() || !(r.low <= r.high))
        throw std::invalid_argument("bad");
    }
    catch (const std::exception &)
    {
      throw Error(origin, "'" + item + "' is not lo:hi=w with lo <= hi");
    }
    out.ranges.push_back(r);
  }
  return out;
}

namespace
{
/** The data's own levels: at most 4096 distinct values on a lattice min + k * step. */
bool
OwnLevels(const VolumeType * volume, double lo, double hi, double & step, int & count)
{
  std::vector<float> distinct;
  const float *      v = volume->GetBufferPointer();
  const std::size_t  n = volume->GetLargestPossibleRegion().GetNumberOfPixels();
  float              last = std::numeric_limits<float>::quiet_NaN();
  for (std::size_t i = 0; i < n; ++i)
  {
    if (v[i] == last)
      continue;
    last = v[i];
    auto it = std::lower_bound(distinct.begin(), distinct.end(), last);
    if (it == distinct.end() || *it != last)
    {
      if (distinct.size() >= 4096)
        return false;
      distinct.insert(it, last);
    }
  }
  if (distinct.size() < 2)
    return false;
  step = std::numeric_limits<double>::infinity();
  for (std::size_t i = 1; i < distinct.size(); ++i)
    step = std::min(step, double(distinct[i]) - double(distinct[i - 1]));
  const double k = std::round((hi - lo) / step);
  if (k + 1.0 > 4096.0)
    return false;
  for (float d : distinct) // every value on the lattice (float storage: a relative tolerance)
  {
    const double t = (double(d) - lo) / step;
    if (std::abs(t - std::round(t)) > 1e-3)
      return false;
  }
  count = static_cast<int>(k) + 1;
  return true;
}

void
CheckJob(const TransferFunctionDesignJob & job)
{
  if (!(job.beta >= 0.0 && job.beta <= 1.0))
    throw Error("beta", "must lie in [0, 1]");
  if (!(job.threshold > 0.0))
    throw Error("threshold", "must be > 0");
  if (job.maxIterations < 0)
    throw Error("maxIterations", "must be >= 0");
  if (job.bins != 0 && (job.bins < 2 || job.bins > 4096))
    throw Error("bins", std::to_string(job.bins) + " is not 0 (automatic) or 2..4096");
  if (job.gradientBins < 0 || job.gradientBins > 256)
    throw Error("gradientBins", std::to_string(job.gradientBins) + " is not 0 (1D) or 1..256");
  if (job.viewpoint < 0 || job.viewpoint >= job.viewpoints)
    throw Error("viewpoint",
                std::to_string(job.viewpoint) + " is outside the " + std::to_string(job.viewpoints) + " viewpoints");
  if (!job.segments.empty() && job.mask.empty())
    throw Error("segments", "segment importance needs a --mask");
  if (job.raySpacing < 0.0 || job.sampleDistance < 0.0)
    throw Error("raySpacing", "ray spacing and sample distance must be >= 0");
  if (job.focusShare)
    FocusWeight(1.0, 1.0, *job.focusShare); // the share's own checks, before any volume work
  if (!(job.opacityScale == 0.0 || (job.opacityScale >= 1.0 && job.opacityScale <= kMaximumOpacityScale)))
    throw Error("opacityScale",
                FormatNumber(job.opacityScale) + " is not 0 (automatic) or in [1, " +
                  FormatNumber(kMaximumOpacityScale) + "]");
}

/** Sum of `v` over the bins whose flag in `bins` (0 where `bins` is shorter) equals `inside`. */
double
MassOn(const std::vector<std::uint8_t> & bins, const std::vector<double> & v, bool inside)
{
  double sum = 0.0;
  for (std::size_t b = 0; b < v.size(); ++b)
    if ((b < bins.size() && bins[b]) == inside)
      sum += v[b];
  return sum;
}

} // namespace

std::vector<glm::dvec3>
DesignViewpoints(int count)
{
  if (count == 6)
    return { { 1, 0, 0 }, { -1, 0, 0 }, { 0, 1, 0 }, { 0, -1, 0 }, { 0, 0, 1 }, { 0, 0, -1 } };
  if (count == 20)
  {
    const ViewpointSphere   ico(12);
    std::vector<glm::dvec3> out;
    for (const auto & t : ico.Triangles())
      out.push_back(glm::normalize(ico.Direction(t[0]) + ico.Direction(t[1]) + ico.Direction(t[2])));
    return out;
  }
  if (count == 2562 || !ViewpointSphere::IsValidCount(count))
    throw Error("viewpoints", std::to_string(count) + " is not one of 6, 12, 20, 42, 162, 642");
  return ViewpointSphere(count).Directions();
}

std::vector<std::uint8_t>
BackgroundBins(const BinLayout & layout, const IntensityRange & background)
{
  std::vector<std::uint8_t> out(layout.BinCount(), 0);
  if (background.Empty())
    return out;
  for (int b = 0; b < layout.BinCount(); ++b)
  {
    const double centre = layout.IntensityCentre(b), low = centre - 0.5 * layout.intensityWidth;
    const bool   holdsRange = low <= background.lo && background.hi <= low + layout.intensityWidth;
    out[b] = layout.Slot(b) == 0 && (background.Contains(centre) || holdsRange);
  }
  return out;
}

std::vector<std::uint8_t>
FocusBins(const BinLayout & layout, const std::vector<double> & slotImportance, const IntensityImportance & intensity)
{
  std::vector<std::uint8_t> out(layout.BinCount(), 0);
  bool                      any = false;
  for (int b = 0; b < layout.BinCount(); ++b)
  {
    const int slot = layout.Slot(b);
    if (layout.slotCount > 1)
      out[b] = slot > 0 && slot < int(slotImportance.size()) && slotImportance[slot] > 0.0;
    else
    {
      const double c = layout.IntensityCentre(b);
      for (const IntensityImportance::Range & r : intensity.ranges)
        if (c >= r.low && c <= r.high)
        {
          out[b] = r.weight > intensity.rest; // the first range holding the bin decides, as for its importance
          break;
        }
    }
    any |= out[b] != 0;
  }
  if (!any && layout.slotCount == 1)
    out.clear();
  return out;
}

double
FocusWeight(double focusMass, double contextMass, double share)
{
  if (!(share > 0.0 && share < 1.0))
    throw Error("focusShare",
                FormatNumber(share) +
                  " is outside (0, 1): a share of 1 leaves the context no target mass, so the context vanishes; "
                  "0 makes the focus vanish");
  if (!(focusMass > 0.0))
    throw Error("focusShare", "the focus has no target mass (its bins are empty or weighted 0)");
  if (!(contextMass > 0.0))
    throw Error("focusShare", "the context has no target mass (*=0, or every non-background voxel is focus)");
  return share * contextMass / ((1.0 - share) * focusMass);
}

double
BinShare(const std::vector<std::uint8_t> & bins, const std::vector<double> & p)
{
  return MassOn(bins, p, true);
}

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

std::unique_ptr<TransferFunctionDesign>
PrepareDesign(const TransferFunctionDesignJob & job, VolumeType::Pointer volume, const Segmentation * segmentation)
{
  CheckJob(job);
  auto d = std::make_unique<TransferFunctionDesign>();
  d->volume = volume ? volume : ReadVolume(job.volume, job.series);
  const std::size_t voxels = d->volume->GetLargestPossibleRegion().GetNumberOfPixels();
  auto              mm = itk::MinimumMaximumImageCalculator<VolumeType>::New();
  mm->SetImage(d->volume);
  mm->Compute();
  d->minimum = mm->GetMinimum();
  d->maximum = mm->GetMaximum();
  if (!(d->maximum > d->minimum))
    throw Error(job.volume, "has one intensity only (" + FormatNumber(d->minimum) + "): nothing to tell apart");
  d->background = job.background ? BackgroundFromRange(d->volume, *job.background) : DetectBackground(d->volume);

  // Segments: each listed segment its own slot, the rest (slot 0) the context '*'.
  if (!job.mask.empty())
  {
    const Segmentation          seg = segmentation ? *segmentation : ReadSegmentation(job.mask);
    LabelMapType::Pointer       labels = ResampleLabelMapToVolume(seg.labelMap, d->volume);
    std::vector<std::uint8_t>   slotOf(65536, 0);
    std::vector<unsigned short> all;
    for (const SegmentImportance & item : job.segments)
    {
      const std::string & name = item.segment;
      const double        w = item.weight;
      if (name == "*")
      {
        d->slotImportance[0] = w;
        continue;
      }
      for (unsigned short label : SelectSegments(seg.table, name))
      {
        if (slotOf[label])
          throw Error("segments", "'" + name + "' is listed twice");
        if (d->slotNames.size() >= 255)
          throw Error("segments", "more than 254 segments");
        slotOf[label] = static_cast<std::uint8_t>(d->slotNames.size());
        std::string shown = name;
        for (const Segment & s : seg.table.segments)
          if (s.label == label)
            shown = s.name;
        d->slotNames.push_back(shown);
        d->slotImportance.push_back(w);
        all.push_back(label);
      }
    }
    if (all.empty())
      throw Error("segments", "no segment listed for the mask " + job.mask + " (e.g. --segments Name=1,*=0.2)");
    CheckMaskOverlap(labels, all, job.mask);
    CheckMaskInObject(labels, all, d->background.object, job.mask, job.volume);
    d->selection = all;
    d->table = seg.table;
    d->slots.resize(voxels);
    const unsigned short * l = labels->GetBufferPointer();
    for (std::size_t z = 0; z < voxels; ++z)
      d->slots[z] = slotOf[l[z]];
  }

  BinLayout & L = d->layout;
  double      step = 0.0;
  int         levels = 0;
  if (job.bins == 0 && job.gradientBins < 2 && OwnLevels(d->volume, d->minimum, d->maximum, step, levels))
  {
    d->ownLevels = true;
    L.intensityBins = levels;
    L.intensityLow = d->minimum - 0.5 * step;
    L.intensityWidth = step;
  }
  else
  {
    L.intensityBins = job.bins ? job.bins : 256;
    L.intensityLow = d->minimum;
    L.intensityWidth = (d->maximum - d->minimum) / L.intensityBins;
  }
  L.slotCount = static_cast<int>(d->slotNames.size());
  if (job.gradientBins > 1)
  {
    auto filter = itk::GradientMagnitudeImageFilter<VolumeType, VolumeType>::New();
    filter->SetInput(d->volume);
    filter->Update();
    d->gradient = filter->GetOutput();
    auto gm = itk::MinimumMaximumImageCalculator<VolumeType>::New();
    gm->SetImage(d->gradient);
    gm->Compute();
    L.gradientBins = job.gradientBins;
    L.gradientWidth = gm->GetMaximum() > 0.0 ? gm->GetMaximum() / job.gradientBins : 1.0;
  }
  if (L.BinCount() > (1 << 22))
    throw Error("bins", std::to_string(L.BinCount()) + " bins (intensity x gradient x segments) are too many");

  d->stats = ComputeBinStatistics(d->volume, d->gradient, d->slots.empty() ? nullptr : &d->slots, L);
  d->importance.assign(L.BinCount(), 1.0);
  for (int b = 0; b < L.BinCount(); ++b)
    d->importance[b] = d->slotImportance[L.Slot(b)];
  const IntensityImportance & intensity = job.intensityImportance;
  if (!intensity.ranges.empty() || intensity.rest != 1.0)
    for (int b = 0; b < L.BinCount(); ++b)
    {
      const double c = L.IntensityCentre(b);
      double       w = intensity.rest;
      for (const IntensityImportance::Range & r : intensity.ranges)
        if (c >= r.low && c <= r.high)
        {
          w = r.weight;
          break;
        }
      d->importance[b] *= w;
    }
  d->caster.SetVolume(d->volume);
  d->caster.SetLayout(L);
  if (d->gradient)
    d->caster.SetGradientMagnitude(d->gradient);
  if (!d->slots.empty())
    d->caster.SetSlots(&d->slots);
  d->caster.SetRaySpacing(job.raySpacing);
  d->caster.SetSampleDistance(job.sampleDistance);
  d->caster.SetDevice(job.device);
  d->directions = DesignViewpoints(job.viewpoints);
  // Every iteration casts these viewpoints again: their samples' bins are walked once.
  if (job.divergence == DivergenceKind::Viewpoint && job.viewpoint >= 0 && job.viewpoint < int(d->directions.size()))
    d->caster.CacheBins({ d->directions[job.viewpoint] });
  else
    d->caster.CacheBins(d->directions);
  // A bin no sample of the design's viewpoints falls in can never be seen at this sampling, as an empty bin: it
  // gets no target (else its mass is out of reach and the divergence cannot fall below it).
  {
    const std::vector<double>      transparent(L.BinCount(), 0.0);
    BinVisibilityRayCaster::Result cast;
    d->sampled.assign(L.BinCount(), 0);
    for (std::size_t v = 0; v < d->directions.size(); ++v)
      if (job.divergence != DivergenceKind::Viewpoint || int(v) == job.viewpoint)
      {
        d->caster.Cast(d->directions[v], transparent, cast);
        for (int b = 0; b < L.BinCount(); ++b)
          d->sampled[b] |= cast.coverage[b] > 0.0;
      }
  }
  d->pinned = BackgroundBins(L, d->background.range);
  for (int b = 0; b < L.BinCount(); ++b)
    if (d->pinned[b] || !d->sampled[b])
      d->importance[b] = 0.0;
  d->focus = FocusBins(L, d->slotImportance, intensity);
  d->target = BuildTarget(job.target, d->stats, L, d->importance);
  if (job.focusShare)
  {
    if (d->focus.empty())
      throw Error("focusShare",
                  "needs a focus: a --mask with --segments, or an --intensityImportance range weighted above *");
    const double focusVoxels = MassOn(d->focus, d->stats.occurrence, true);
    if (focusVoxels < kMinimumFocusVoxels)
      throw Error("focusShare",
                  "the focus holds " + FormatNumber(focusVoxels) + " voxel(s), fewer than " +
                    FormatNumber(kMinimumFocusVoxels) +
                    " (3x3x3): rays sample it only mixed with its context; give importances (--segments) instead");
    d->focusWeight =
      FocusWeight(MassOn(d->focus, d->target, true), MassOn(d->focus, d->target, false), *job.focusShare);
    for (int b = 0; b < L.BinCount(); ++b)
      if (d->focus[b])
        d->importance[b] *= d->focusWeight;
    for (std::size_t s = 1; L.slotCount > 1 && s < d->slotImportance.size(); ++s)
      if (d->slotImportance[s] > 0.0)
        d->slotImportance[s] *= d->focusWeight;
    d->target = BuildTarget(job.target, d->stats, L, d->importance);
  }

  d->objective.SetCaster(&d->caster);
  d->objective.SetViewpoints(d->directions);
  d->objective.SetTarget(d->target);
  d->objective.SetBeta(job.beta);
  d->objective.SetGradientModel(job.gradient);
  d->objective.SetDivergence(job.divergence, job.viewpoint);
  return d;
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

TransferFunctionDesignOutcome
RunTransferFunctionDesign(const TransferFunctionDesignJob & job, const StageProgress & progress)
{
  CheckJob(job);
  OutputGuard              guard;
  std::vector<std::string> inputs{ job.volume };
  for (const std::string * s : { &job.mask, &job.initialTransferFunction, &job.color, &job.appearance })
    if (!s->empty() && !IsPresetName(*s))
      inputs.push_back(*s);
  std::vector<std::string> reportFiles;
  if (!job.report.empty())
  {
    for (const char * f : { "objective.csv", "distributions.csv", "segments.csv", "opacities.csv" })
      reportFiles.push_back((std::filesystem::path(job.report) / f).string());
  }
  std::vector<std::string> outputs = reportFiles;
  outputs.push_back(job.output);
  if (!job.augmentedVolume.empty())
    outputs.push_back(job.augmentedVolume);
  if (!job.slotMap.empty())
    outputs.push_back(job.slotMap);
  for (const std::string & o : outputs)
  {
    EnsureNotAnInput(o, inputs);
    guard.Add(o);
  }
  if (!job.augmentedVolume.empty() && job.mask.empty())
    throw Error("augmentedVolume", "needs a --mask (without one the volume itself is what the transfer function maps)");
  if (!job.slotMap.empty() && job.mask.empty())
    throw Error("slotMap", "needs a --mask (without one every voxel is context, slot 0)");
  auto stage = [&](const std::string & name, double f) {
    if (progress)
      progress(name, f);
  };
  const auto t0 = std::chrono::steady_clock::now();
  stage("prepare bins and target", 0.0);
  // Read the transfer functions before the volume work, so that a bad file fails fast.
  std::optional<TransferFunction> initial, colourFrom, appearanceFrom;
  if (!job.initialTransferFunction.empty())
    initial = LoadTransferFunction(job.initialTransferFunction);
  if (!job.color.empty())
    colourFrom = LoadTransferFunction(job.color);
  if (!job.appearance.empty())
    appearanceFrom = LoadTransferFunction(job.appearance);
  std::unique_ptr<TransferFunctionDesign> d = PrepareDesign(job);
  // Only the opacity is designed: shading, lighting, interpolation and gradient opacity come from the function
  // the design starts from (initial, else color, else appearance); the colours from color, else (with a mask)
  // the focus+context colours, else from that same function.
  const std::optional<TransferFunction> & reference = initial ? initial : colourFrom ? colourFrom : appearanceFrom;
  TransferFunction appearance = reference ? *reference : TransferFunction::Ramp(d->minimum, d->maximum);
  if (colourFrom)
    appearance.SetColorPoints(colourFrom->GetColorPoints());
  const bool focusColours = !colourFrom && d->layout.slotCount > 1;
  stage("optimise", 0.0);
  const DesignResult          run = OptimiseDesign(*d, job, initial ? &*initial : nullptr, appearance, progress);
  const std::vector<double> & alpha0 = run.alpha0;
  const TransferFunctionOptimizer::Result & r = run.result;
  stage("opacity scale", 0.0);
  OpacityScale scale;
  if (job.opacityScale > 0.0)
    scale.scale = job.opacityScale;
  else if (reference)
    scale = LegibleOpacityScale(*d, r.alpha, *reference, focusColours, d->directions.front());
  const std::vector<double>              written = ScaleOpacities(r.alpha, scale.scale);
  const TransferFunctionObjective::Value scaled = scale.scale == 1.0 ? r.best : d->objective.Evaluate(written, false);
  stage("write outputs", 0.0);
  const TransferFunction tf = WrittenTransferFunction(*d, written, appearance, focusColours);
  tf.WriteVolumePropertyJson(job.output);
  if (!job.augmentedVolume.empty())
    WriteImage(AugmentedVolume(*d).GetPointer(), job.augmentedVolume);
  if (!job.slotMap.empty())
    WriteImage(SlotMap(*d).GetPointer(), job.slotMap);
  const std::vector<double> shareInitial = SlotShares(*d, r.initial.p), shareFinal = SlotShares(*d, r.best.p);
  const std::vector<double> shareTarget = SlotShares(*d, d->target), shareVoxels = SlotShares(*d, d->stats.occurrence);
  double                    voxels = 0.0;
  for (double o : d->stats.occurrence)
    voxels += o;
  auto segmentShare = [&](const std::vector<double> & s, double norm) {
    double sum = 0.0;
    for (std::size_t k = 1; k < s.size(); ++k)
      sum += s[k];
    return sum / norm;
  };
  if (!job.report.empty())
  {
    std::error_code ec; // made only now, so that a run failing earlier leaves no folder behind
    std::filesystem::create_directories(job.report, ec);
    if (ec || !std::filesystem::is_directory(job.report))
      throw Error(job.report, "cannot create the report folder");
    const BinLayout & L = d->layout;
    WriteTextAtomically(reportFiles[0], [&](std::ostream & out) {
      out << "iteration,seconds,objective,divergence,energy,energyFraction\n";
      for (const auto & h : r.history)
        out << h.iteration << ',' << h.seconds << ',' << h.objective << ',' << h.divergence << ',' << h.energy << ','
            << h.energy / std::max(1.0, r.best.maximumEnergy) << '\n';
    });
    WriteTextAtomically(reportFiles[1], [&](std::ostream & out) {
      out << "bin,slot,intensity,gradient,occurrence,target,initial,final\n";
      for (int b = 0; b < L.BinCount(); ++b)
        out << b << ',' << L.Slot(b) << ',' << L.IntensityCentre(b) << ','
            << (L.gradientBins > 1 ? L.GradientCentre(b) : 0.0) << ',' << d->stats.occurrence[b] << ',' << d->target[b]
            << ',' << r.initial.p[b] << ',' << r.best.p[b] << '\n';
    });
    WriteTextAtomically(reportFiles[2], [&](std::ostream & out) {
      out << "slot,name,importance,voxelShare,targetShare,initialShare,finalShare\n";
      for (int s = 0; s < L.slotCount; ++s)
        out << s << ',' << d->slotNames[s] << ',' << d->slotImportance[s] << ',' << shareVoxels[s] / voxels << ','
            << shareTarget[s] << ',' << shareInitial[s] << ',' << shareFinal[s] << '\n';
    });
    WriteTextAtomically(reportFiles[3], [&](std::ostream & out) {
      out << "bin,initialOpacity,finalOpacity,finalGradient,writtenOpacity\n";
      for (int b = 0; b < L.BinCount(); ++b)
        out << b << ',' << alpha0[b] << ',' << r.alpha[b] << ',' << r.best.gradient[b] << ',' << written[b] << '\n';
    });
  }
  guard.Commit();
  const double                  seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  TransferFunctionDesignOutcome outcome;
  outcome.history = r.history;
  outcome.target = d->target;
  outcome.initial = r.initial.p;
  outcome.final = r.best.p;
  NamedResults & out = outcome.results;
  out = { { "divergence", FormatNumber(r.best.divergence) },
          { "initialDivergence", FormatNumber(r.initial.divergence) },
          { "objective", FormatNumber(r.best.objective) },
          { "iterations", std::to_string(r.iterations) },
          { "converged", r.converged ? "true" : "false" },
          { "stopReason", r.stopReason },
          { "bins", std::to_string(d->layout.BinCount()) },
          { "visibleEnergyFraction", FormatNumber(r.best.energy / std::max(1.0, r.best.maximumEnergy)) },
          { "seconds", FormatNumber(seconds) } };
  if (d->layout.slotCount > 1)
  {
    out.emplace_back("segmentVisibilityShare", FormatNumber(segmentShare(shareFinal, 1.0)));
    out.emplace_back("initialSegmentVisibilityShare", FormatNumber(segmentShare(shareInitial, 1.0)));
    out.emplace_back("segmentVoxelShare", FormatNumber(segmentShare(shareVoxels, voxels)));
  }
  const IntensityRange & bg = d->background.range;
  out.emplace_back("backgroundRange", bg.Empty() ? "none" : FormatNumber(bg.lo) + ":" + FormatNumber(bg.hi));
  out.emplace_back("backgroundVoxelShare", FormatNumber(MassOn(d->pinned, d->stats.occurrence, true) / voxels));
  if (!d->focus.empty())
  {
    if (job.focusShare)
      out.emplace_back("focusShareAsked", FormatNumber(*job.focusShare));
    out.emplace_back("focusShareTarget", FormatNumber(BinShare(d->focus, d->target)));
    out.emplace_back("initialFocusShare", FormatNumber(BinShare(d->focus, r.initial.p)));
    out.emplace_back("focusShareReached", FormatNumber(BinShare(d->focus, r.best.p)));
    out.emplace_back("focusShareScaled", FormatNumber(BinShare(d->focus, scaled.p)));
  }
  out.emplace_back("opacityScale", FormatNumber(scale.scale));
  if (reference && scale.renders > 0)
  {
    out.emplace_back("luminance", FormatNumber(scale.luminance));
    out.emplace_back("presetLuminance", FormatNumber(scale.presetLuminance));
  }
  out.emplace_back("finalDivergenceScaled", FormatNumber(scaled.divergence));
  return outcome;
}
} // namespace obscura
