// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraViewpointSaliency.h"
#include "obscuraError.h"
#include "obscuraVisibilityRayCaster.h"

namespace obscura
{
ViewpointSaliency
ComputeViewpointSaliency(const VolumeType * volume, const Classification & classification, const VolumeType * saliency,
                         const ViewpointSphere & sphere, const VolumeType * gradientMagnitude,
                         const std::function<void(int, int)> & progress)
{
  if (!volume || !saliency)
    throw Error("ViewpointSaliency", "needs a volume and its saliency");
  if (saliency->GetLargestPossibleRegion().GetSize() != volume->GetLargestPossibleRegion().GetSize())
    throw Error("ViewpointSaliency", "the saliency volume is not on the volume's grid");
  VisibilityRayCaster caster;
  caster.SetVolume(volume);
  caster.SetGradientMagnitude(gradientMagnitude);
  caster.SetClassification(classification);
  const double      raySpacing = caster.GetRaySpacing();
  VisibilityRequest request;
  request.voxelVisibility = true;
  VisibilityResult  result;
  ViewpointSaliency out;
  const int         n = sphere.Size();
  out.saliency.resize(n);
  out.projectedArea.resize(n);
  out.saliencyPerArea.resize(n);
  const float * s = saliency->GetBufferPointer();
  for (int v = 0; v < n; ++v)
  {
    caster.Cast(sphere.Direction(v), request, result);
    double sv = 0.0; // in voxel order: the same sum on every run
    for (std::size_t z = 0; z < result.voxelVisibility.size(); ++z)
      sv += double(s[z]) * result.voxelVisibility[z];
    double area = 0.0;
    for (double t : result.rayTransparency)
      area += 1.0 - t;
    area *= raySpacing * raySpacing;
    out.saliency[v] = sv;
    out.projectedArea[v] = area;
    out.saliencyPerArea[v] = area > 0.0 ? sv / area : 0.0;
    if (progress)
      progress(v + 1, n);
  }
  for (int v = 1; v < n; ++v)
  {
    if (out.saliency[v] > out.saliency[out.mostSalient])
      out.mostSalient = v;
    if (out.saliency[v] < out.saliency[out.leastSalient])
      out.leastSalient = v;
    if (out.saliencyPerArea[v] > out.saliencyPerArea[out.mostSalientPerArea])
      out.mostSalientPerArea = v;
  }
  return out;
}
} // namespace obscura
