// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraVisibilityChannelLogic.h"
#include "itkVisibilityChannelImageFilter.h"
#include "obscuraBackground.h"
#include "obscuraError.h"
#include "obscuraInputs.h"
#include "obscuraVTKConversions.h"
#include "obscuraViewpointSphere.h"
#include "obscuraVolumeIO.h"
#include <vtkPolyData.h>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <limits>
#include <map>
#include <sstream>

namespace obscura
{
VisibilityChannelOutputs
ComputeVisibilityChannel(const VolumeType * volume, const Classification & classification, const LabelMapType * labels,
                         const std::vector<unsigned short> & selection, const VisibilityChannelSettings & s)
{
  using Filter = itk::VisibilityChannelImageFilter<>;
  auto filter = Filter::New();
  filter->SetInput(volume);
  filter->SetClassification(classification);
  filter->SetViewpoints(s.directions);
  filter->SetRaySpacing(s.raySpacing);
  filter->SetSampleDistance(s.sampleDistance);
  filter->SetDevice(s.device);
  if (labels)
    filter->SetMaskImage(labels, selection);
  if (s.focusLabels)
    filter->SetFocusImage(s.focusLabels, s.focusSelection);
  filter->SetComputeAmbientOcclusion(s.ambientOcclusion);
  filter->SetComputeViewpointEntropy(s.measures);
  filter->SetComputeViewpointInformation(s.measures);
  if (!s.viewpointColors.empty())
  {
    filter->SetViewpointColors(s.viewpointColors);
    filter->ComputeColorAmbientOcclusionOn();
  }
  filter->Update();
  VisibilityChannelOutputs out;
  if (s.vomi)
    out.vomi = filter->GetOutput();
  if (s.ambientOcclusion)
    out.ambientOcclusion = filter->GetAmbientOcclusionOutput();
  if (!s.viewpointColors.empty())
    out.colorAmbientOcclusion = filter->GetColorAmbientOcclusionOutput();
  out.measures = filter->GetViewpointMeasures();
  out.focusMeasures = filter->GetFocusViewpointMeasures();
  out.mutualInformation = filter->GetMutualInformation();
  out.maximumVOMI = filter->GetMaximumVoxelInformation();
  return out;
}

namespace
{
bool
ParseTriple(const std::string & text, std::array<double, 3> & out)
{
  std::istringstream in(text);
  char               c1 = 0, c2 = 0;
  return static_cast<bool>(in >> out[0] >> c1 >> out[1] >> c2 >> out[2]) && c1 == ',' && c2 == ',' &&
         (in >> std::ws).eof();
}

} // namespace

VolumeType::Pointer
FocusContextOpacity(const VolumeType * volume, const VolumeType * ambientOcclusion, const LabelMapType * labels,
                    const std::vector<unsigned short> & selection, double tl, double th, double kl, double kh)
{
  // Normalised VOMI = 1 - AO; voxels outside the mask are not in Z: factor 1, their opacity as the transfer
  // function gives it.
  const float *          ao = ambientOcclusion->GetBufferPointer();
  const unsigned short * label = labels ? labels->GetBufferPointer() : nullptr;
  std::vector<bool>      selected(65536, false);
  for (unsigned short l : selection)
    selected[l] = true;
  auto              image = AllocateLike<VolumeType>(volume);
  float *           factor = image->GetBufferPointer();
  const std::size_t n = volume->GetLargestPossibleRegion().GetNumberOfPixels();
  for (std::size_t z = 0; z < n; ++z)
    factor[z] = label && !selected[label[z]] ? 1.0f : FocusContextFactor(1.0f - ao[z], tl, th, kl, kh);
  return image;
}

std::vector<ViewpointColor>
ParseViewpointColors(const std::string & text, const std::string & origin)
{
  std::vector<ViewpointColor> out;
  std::istringstream          list(text);
  std::string                 item;
  while (std::getline(list, item, ';'))
  {
    const std::size_t     eq = item.find('=');
    std::array<double, 3> d, c;
    if (eq == std::string::npos || !ParseTriple(item.substr(0, eq), d) || !ParseTriple(item.substr(eq + 1), c))
      throw Error(origin, "'" + item + "' is not x,y,z=r,g,b");
    for (double v : c)
      if (!(v >= 0.0 && v <= 1.0))
        throw Error(origin, "'" + item + "': colours must lie in [0, 1]");
    if (std::abs(d[0]) + std::abs(d[1]) + std::abs(d[2]) == 0.0)
      throw Error(origin, "'" + item + "': the direction is the zero vector");
    out.push_back({ glm::dvec3(d[0], d[1], d[2]), glm::dvec3(c[0], c[1], c[2]) });
  }
  if (out.empty())
    throw Error(origin, "no colours given");
  return out;
}

namespace
{
/** The sphere's viewpoints a job uses: all, or the subset viewpoint and its neighbours. */
std::vector<int>
UsedViewpoints(const ViewpointSphere & sphere, int subsetViewpoint)
{
  std::vector<int> used;
  if (subsetViewpoint >= 0)
  {
    used.push_back(subsetViewpoint);
    for (int n : sphere.Neighbours(subsetViewpoint))
      used.push_back(n);
  }
  else
    for (int v = 0; v < sphere.Size(); ++v)
      used.push_back(v);
  return used;
}

VisibilityChannelSettings
ChannelSettings(const VisibilityChannelJob & job, const std::vector<glm::dvec3> & directions)
{
  VisibilityChannelSettings settings;
  settings.directions = directions;
  settings.raySpacing = job.raySpacing;
  settings.sampleDistance = job.sampleDistance;
  settings.device = job.device;
  settings.vomi = !job.vomi.empty();
  settings.ambientOcclusion = !job.ambientOcclusion.empty() || !job.focusContext.empty();
  settings.measures = !job.viewpointTable.empty() || !job.viewpointSphere.empty();
  if (!job.colorAmbientOcclusion.empty())
  {
    if (job.viewpointColors.empty())
      throw Error("viewpointColors", "no colours given");
    std::vector<glm::dvec3> gd, gc;
    for (const ViewpointColor & vc : job.viewpointColors)
    {
      gd.push_back(vc.direction);
      gc.push_back(vc.color);
    }
    settings.viewpointColors = InterpolateViewpointColors(directions, gd, gc);
  }
  return settings;
}

/** The job's images: VOMI, AO, colour AO and the focus+context opacity factor, those asked for. */
void
WriteChannelImages(const VisibilityChannelJob & job, const VisibilityChannelOutputs & channel,
                   const VolumeType * volume, const LabelMapType * labels,
                   const std::vector<unsigned short> & selection)
{
  if (!job.vomi.empty())
    WriteImage(channel.vomi.GetPointer(), job.vomi);
  if (!job.ambientOcclusion.empty())
    WriteImage(channel.ambientOcclusion.GetPointer(), job.ambientOcclusion);
  if (!job.colorAmbientOcclusion.empty())
    WriteImage(channel.colorAmbientOcclusion.GetPointer(), job.colorAmbientOcclusion);
  if (!job.focusContext.empty())
  {
    const VolumeType::Pointer image =
      FocusContextOpacity(volume, channel.ambientOcclusion, labels, selection, job.tl, job.th, job.kl, job.kh);
    WriteImage(image.GetPointer(), job.focusContext);
  }
}

/** The best and worst viewpoints (sphere indices) by each measure. */
void
AddBestAndWorstViews(NamedResults & results, const ViewpointMeasures & m, const std::vector<int> & used)
{
  auto arg = [&](const std::vector<double> & values, bool largest) {
    std::size_t best = 0;
    for (std::size_t i = 1; i < values.size(); ++i)
      if (largest ? values[i] > values[best] : values[i] < values[best])
        best = i;
    return std::to_string(used[best]);
  };
  results.emplace_back("bestViewVE", arg(m.entropy, true));
  results.emplace_back("worstViewVE", arg(m.entropy, false));
  results.emplace_back("bestViewVMI", arg(m.mutualInformation, false));
  results.emplace_back("worstViewVMI", arg(m.mutualInformation, true));
  results.emplace_back("bestViewINF", arg(m.informativeness, true));
  results.emplace_back("worstViewINF", arg(m.informativeness, false));
}

/** The per-viewpoint measures as a table and as arrays on the viewpoint sphere, those asked for. */
void
WriteViewpointMeasures(const VisibilityChannelJob & job, const ViewpointMeasures & m, const ViewpointSphere & sphere,
                       const std::vector<int> & used, const std::vector<glm::dvec3> & directions,
                       const VolumeType * volume)
{
  if (!job.viewpointTable.empty())
    WriteTextAtomically(job.viewpointTable, [&](std::ostream & out) {
      out << "index,x,y,z,visibility,p_v,VE,VMI,INF\n";
      for (std::size_t i = 0; i < used.size(); ++i)
        out << used[i] << ',' << directions[i].x << ',' << directions[i].y << ',' << directions[i].z << ','
            << m.visibility[i] << ',' << m.probability[i] << ',' << m.entropy[i] << ',' << m.mutualInformation[i] << ','
            << m.informativeness[i] << '\n';
    });
  if (!job.viewpointSphere.empty())
  {
    // Viewpoints outside a subset have no measure: NaN, which VTK colours as "no value".
    const double                               none = std::numeric_limits<double>::quiet_NaN();
    std::map<std::string, std::vector<double>> arrays;
    for (const char * name : { "ViewpointEntropy", "ViewpointMutualInformation", "Informativeness", "Visibility" })
      arrays[name].assign(sphere.Size(), none);
    for (std::size_t i = 0; i < used.size(); ++i)
    {
      arrays["ViewpointEntropy"][used[i]] = m.entropy[i];
      arrays["ViewpointMutualInformation"][used[i]] = m.mutualInformation[i];
      arrays["Informativeness"][used[i]] = m.informativeness[i];
      arrays["Visibility"][used[i]] = m.visibility[i];
    }
    const VolumeGeometry g = VolumeGeometry::FromImage(volume);
    WritePolyDataAtomically(ViewpointSphereToPolyData(sphere, arrays, g.radius, g.centre), job.viewpointSphere);
  }
}
} // namespace

NamedResults
RunVisibilityChannel(const VisibilityChannelJob & job, const StageProgress & progress)
{
  if (!ViewpointSphere::IsValidCount(job.viewpoints))
    throw Error("viewpoints", std::to_string(job.viewpoints) + " is not one of 12, 42, 162, 642, 2562");
  if (job.subsetViewpoint >= job.viewpoints)
    throw Error("subsetViewpoint",
                std::to_string(job.subsetViewpoint) + " is outside the sphere of " + std::to_string(job.viewpoints));
  OutputGuard              guard;
  std::vector<std::string> inputs{ job.volume };
  if (!job.mask.empty())
    inputs.push_back(job.mask);
  if (!IsPresetName(job.transferFunction))
    inputs.push_back(job.transferFunction);
  GuardOutputs(guard,
               inputs,
               { &job.vomi,
                 &job.ambientOcclusion,
                 &job.colorAmbientOcclusion,
                 &job.focusContext,
                 &job.viewpointTable,
                 &job.viewpointSphere });
  auto stage = [&](const std::string & name, double f) {
    if (progress)
      progress(name, f);
  };

  stage("read volume", 0.0);
  VolumeType::Pointer         volume = ReadVolume(job.volume, job.series);
  const TransferFunction      tf = LoadTransferFunction(job.transferFunction);
  const Classification        cls = ClassifyVolume(tf, volume, job.transferFunction, job.volume);
  LabelMapType::Pointer       labels;
  std::vector<unsigned short> selection;
  if (!job.mask.empty())
  {
    stage("read mask", 0.05);
    labels = LoadMask(job.mask, job.segments, volume, selection);
    CheckMaskInObject(labels, selection, DetectBackground(volume).object, job.mask, job.volume);
  }

  const ViewpointSphere   sphere(job.viewpoints);
  const std::vector<int>  used = UsedViewpoints(sphere, job.subsetViewpoint);
  std::vector<glm::dvec3> directions;
  for (int v : used)
    directions.push_back(sphere.Direction(v));
  const VisibilityChannelSettings settings = ChannelSettings(job, directions);
  stage("visibility channel", 0.1);
  const VisibilityChannelOutputs channel = ComputeVisibilityChannel(volume, cls, labels, selection, settings);

  stage("write outputs", 0.95);
  WriteChannelImages(job, channel, volume, labels.GetPointer(), selection);
  NamedResults results{ { "mutualInformation", FormatNumber(channel.mutualInformation) },
                        { "maximumVOMI", FormatNumber(channel.maximumVOMI) },
                        { "viewpointsUsed", std::to_string(directions.size()) } };
  if (settings.measures)
    AddBestAndWorstViews(results, channel.measures, used);
  WriteViewpointMeasures(job, channel.measures, sphere, used, directions, volume);
  guard.Commit();
  return results;
}
} // namespace obscura
