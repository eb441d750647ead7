// SPDX-License-Identifier: BSD-3-Clause
// Preparing a design (thesis sec. 8.4.1): the volume's bins and slots, the importance and target, the caster and
// the objective; the background and focus bins and the focus-share solve.
#include "obscuraTransferFunctionDesignLogic.h"
#include "obscuraError.h"
#include "obscuraInputs.h"
#include "obscuraSegmentation.h"
#include "obscuraViewpointSphere.h"
#include "obscuraVolumeIO.h"
#include "itkGradientMagnitudeImageFilter.h"
#include "itkMinimumMaximumImageCalculator.h"
#include <glm/geometric.hpp>
#include <algorithm>
#include <cmath>
#include <limits>

namespace obscura
{
namespace
{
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

/** Reads the volume (unless given), its intensity range and its background. */
void
LoadVolume(TransferFunctionDesign & d, const TransferFunctionDesignJob & job, VolumeType::Pointer volume)
{
  d.volume = volume ? volume : ReadVolume(job.volume, job.series);
  auto mm = itk::MinimumMaximumImageCalculator<VolumeType>::New();
  mm->SetImage(d.volume);
  mm->Compute();
  d.minimum = mm->GetMinimum();
  d.maximum = mm->GetMaximum();
  if (!(d.maximum > d.minimum))
    throw Error(job.volume, "has one intensity only (" + FormatNumber(d.minimum) + "): nothing to tell apart");
  d.background = job.background ? BackgroundFromRange(d.volume, *job.background) : DetectBackground(d.volume);
}

/** Each listed segment of the mask its own slot, the rest (slot 0) the context '*'. */
void
AssignSlots(TransferFunctionDesign & d, const TransferFunctionDesignJob & job, const Segmentation * segmentation)
{
  const std::size_t           voxels = d.volume->GetLargestPossibleRegion().GetNumberOfPixels();
  const Segmentation          seg = segmentation ? *segmentation : ReadSegmentation(job.mask);
  LabelMapType::Pointer       labels = ResampleLabelMapToVolume(seg.labelMap, d.volume);
  std::vector<std::uint8_t>   slotOf(65536, 0);
  std::vector<unsigned short> all;
  for (const SegmentImportance & item : job.segments)
  {
    const std::string & name = item.segment;
    const double        w = item.weight;
    if (name == "*")
    {
      d.slotImportance[0] = w;
      continue;
    }
    for (unsigned short label : SelectSegments(seg.table, name))
    {
      if (slotOf[label])
        throw Error("segments", "'" + name + "' is listed twice");
      if (d.slotNames.size() >= 255)
        throw Error("segments", "more than 254 segments");
      slotOf[label] = static_cast<std::uint8_t>(d.slotNames.size());
      std::string shown = name;
      for (const Segment & s : seg.table.segments)
        if (s.label == label)
          shown = s.name;
      d.slotNames.push_back(shown);
      d.slotImportance.push_back(w);
      all.push_back(label);
    }
  }
  if (all.empty())
    throw Error("segments", "no segment listed for the mask " + job.mask + " (e.g. --segments Name=1,*=0.2)");
  CheckMaskOverlap(labels, all, job.mask);
  CheckMaskInObject(labels, all, d.background.object, job.mask, job.volume);
  d.selection = all;
  d.table = seg.table;
  d.slots.resize(voxels);
  const unsigned short * l = labels->GetBufferPointer();
  for (std::size_t z = 0; z < voxels; ++z)
    d.slots[z] = slotOf[l[z]];
}

/** The bins: the data's own intensity levels when they are few enough, else equal bins; gradient bins on request. */
void
LayOutBins(TransferFunctionDesign & d, const TransferFunctionDesignJob & job)
{
  BinLayout & L = d.layout;
  double      step = 0.0;
  int         levels = 0;
  if (job.bins == 0 && job.gradientBins < 2 && OwnLevels(d.volume, d.minimum, d.maximum, step, levels))
  {
    d.ownLevels = true;
    L.intensityBins = levels;
    L.intensityLow = d.minimum - 0.5 * step;
    L.intensityWidth = step;
  }
  else
  {
    L.intensityBins = job.bins ? job.bins : 256;
    L.intensityLow = d.minimum;
    L.intensityWidth = (d.maximum - d.minimum) / L.intensityBins;
  }
  L.slotCount = static_cast<int>(d.slotNames.size());
  if (job.gradientBins > 1)
  {
    auto filter = itk::GradientMagnitudeImageFilter<VolumeType, VolumeType>::New();
    filter->SetInput(d.volume);
    filter->Update();
    d.gradient = filter->GetOutput();
    auto gm = itk::MinimumMaximumImageCalculator<VolumeType>::New();
    gm->SetImage(d.gradient);
    gm->Compute();
    L.gradientBins = job.gradientBins;
    L.gradientWidth = gm->GetMaximum() > 0.0 ? gm->GetMaximum() / job.gradientBins : 1.0;
  }
  if (L.BinCount() > (1 << 22))
    throw Error("bins", std::to_string(L.BinCount()) + " bins (intensity x gradient x segments) are too many");
}

/** Per bin: its slot's importance times that of the first intensity range holding its centre (else `rest`). */
void
AssignImportance(TransferFunctionDesign & d, const IntensityImportance & intensity)
{
  const BinLayout & L = d.layout;
  d.importance.assign(L.BinCount(), 1.0);
  for (int b = 0; b < L.BinCount(); ++b)
    d.importance[b] = d.slotImportance[L.Slot(b)];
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
      d.importance[b] *= w;
    }
}

/** The caster on the volume, its bins and slots; the viewpoints, whose samples' bins it caches. */
void
SetUpCaster(TransferFunctionDesign & d, const TransferFunctionDesignJob & job)
{
  const BinLayout & L = d.layout;
  d.caster.SetVolume(d.volume);
  d.caster.SetLayout(L);
  if (d.gradient)
    d.caster.SetGradientMagnitude(d.gradient);
  if (!d.slots.empty())
    d.caster.SetSlots(&d.slots);
  d.caster.SetRaySpacing(job.raySpacing);
  d.caster.SetSampleDistance(job.sampleDistance);
  // Every iteration casts every viewpoint: the volume and its arrays are uploaded once for them all.
  const DeviceChoice device = WithDeviceContext(job.device);
  d.keptVolume.Keep(device, d.volume.GetPointer());
  d.keptGradient.Keep(device, d.gradient.GetPointer());
  d.keptSlots.Keep(device, d.slots.data(), d.slots.size());
  d.caster.SetDevice(device);
  d.directions = DesignViewpoints(job.viewpoints);
  // Every iteration casts these viewpoints again: their samples' bins are walked once.
  if (job.divergence == DivergenceKind::Viewpoint && job.viewpoint >= 0 && job.viewpoint < int(d.directions.size()))
    d.caster.CacheBins({ d.directions[job.viewpoint] });
  else
    d.caster.CacheBins(d.directions);
}

/** A bin no sample of the design's viewpoints falls in can never be seen at this sampling, as an empty bin: it
 * gets no target (else its mass is out of reach and the divergence cannot fall below it). */
void
MarkSampledBins(TransferFunctionDesign & d, const TransferFunctionDesignJob & job)
{
  const BinLayout &              L = d.layout;
  const std::vector<double>      transparent(L.BinCount(), 0.0);
  BinVisibilityRayCaster::Result cast;
  d.sampled.assign(L.BinCount(), 0);
  for (std::size_t v = 0; v < d.directions.size(); ++v)
    if (job.divergence != DivergenceKind::Viewpoint || int(v) == job.viewpoint)
    {
      d.caster.Cast(d.directions[v], transparent, cast);
      for (int b = 0; b < L.BinCount(); ++b)
        d.sampled[b] |= cast.coverage[b] > 0.0;
    }
}

/** The focus weight solved for job.focusShare (FocusWeight), applied to the importance and the target. */
void
SolveFocusShare(TransferFunctionDesign & d, const TransferFunctionDesignJob & job)
{
  const BinLayout & L = d.layout;
  if (d.focus.empty())
    throw Error("focusShare",
                "needs a focus: a --mask with --segments, or an --intensityImportance range weighted above *");
  const double focusVoxels = MassOn(d.focus, d.stats.occurrence, true);
  if (focusVoxels < kMinimumFocusVoxels)
    throw Error("focusShare",
                "the focus holds " + FormatNumber(focusVoxels) + " voxel(s), fewer than " +
                  FormatNumber(kMinimumFocusVoxels) +
                  " (3x3x3): rays sample it only mixed with its context; give importances (--segments) instead");
  d.focusWeight = FocusWeight(MassOn(d.focus, d.target, true), MassOn(d.focus, d.target, false), *job.focusShare);
  for (int b = 0; b < L.BinCount(); ++b)
    if (d.focus[b])
      d.importance[b] *= d.focusWeight;
  for (std::size_t s = 1; L.slotCount > 1 && s < d.slotImportance.size(); ++s)
    if (d.slotImportance[s] > 0.0)
      d.slotImportance[s] *= d.focusWeight;
  d.target = BuildTarget(job.target, d.stats, L, d.importance);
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


std::unique_ptr<TransferFunctionDesign>
PrepareDesign(const TransferFunctionDesignJob & job, VolumeType::Pointer volume, const Segmentation * segmentation)
{
  CheckDesignJob(job);
  auto d = std::make_unique<TransferFunctionDesign>();
  LoadVolume(*d, job, volume);
  if (!job.mask.empty())
    AssignSlots(*d, job, segmentation);
  LayOutBins(*d, job);
  const BinLayout & L = d->layout;
  d->stats = ComputeBinStatistics(d->volume, d->gradient, d->slots.empty() ? nullptr : &d->slots, L);
  AssignImportance(*d, job.intensityImportance);
  SetUpCaster(*d, job);
  MarkSampledBins(*d, job);
  d->pinned = BackgroundBins(L, d->background.range);
  for (int b = 0; b < L.BinCount(); ++b)
    if (d->pinned[b] || !d->sampled[b])
      d->importance[b] = 0.0;
  d->focus = FocusBins(L, d->slotImportance, job.intensityImportance);
  d->target = BuildTarget(job.target, d->stats, L, d->importance);
  if (job.focusShare)
    SolveFocusShare(*d, job);
  d->objective.SetCaster(&d->caster);
  d->objective.SetViewpoints(d->directions);
  d->objective.SetTarget(d->target);
  d->objective.SetBeta(job.beta);
  d->objective.SetGradientModel(job.gradient);
  d->objective.SetDivergence(job.divergence, job.viewpoint);
  return d;
}
} // namespace obscura
