#include "obscuraIlluminationLogic.h"
#include "obscuraError.h"
#include "obscuraAmbientOcclusionEstimators.h"
#include "obscuraInputs.h"
#include "itkBoxMeanVarianceImageFilter.h"
#include "itkObscuranceSaliencyImageFilter.h"
#include "itkSpatialImportanceImageFilter.h"
#include "itkVisibilityChannelImageFilter.h"
#include "itkVolumetricAmbientOcclusionImageFilter.h"
#include "itkVolumetricObscuranceImageFilter.h"
#include <algorithm>
#include <cmath>
#include <map>

namespace obscura
{
namespace
{
/** A radius per axis as a return parameter: "rx,ry,rz". */
template <typename TSize>
std::string FormatRadius(const TSize & r)
{
  return std::to_string(r[0]) + "," + std::to_string(r[1]) + "," + std::to_string(r[2]);
}
void Report(const StageProgress & progress, const std::string & stage, double f)
{
  if (progress)
    progress(stage, f);
}
/** Forwards an ITK filter's progress events to a stage. */
void Observe(itk::ProcessObject * filter, const StageProgress & progress, const std::string & stage)
{
  if (progress)
    filter->AddObserver(itk::ProgressEvent(), [filter, progress, stage](const itk::EventObject &) {
      progress(stage, filter->GetProgress());
    });
}
} // namespace

VisibilityChannelOutputs ComputeVisibilityChannel(const VolumeType * volume, const Classification & classification,
                                                  const LabelMapType * labels, const std::vector<unsigned short> & selection,
                                                  const VisibilityChannelSettings & s)
{
  using Filter = itk::VisibilityChannelImageFilter<>;
  auto filter = Filter::New();
  filter->SetInput(volume);
  filter->SetClassification(classification);
  filter->SetViewpoints(s.directions);
  filter->SetRaySpacing(s.raySpacing);
  filter->SetSampleDistance(s.sampleDistance);
  if (labels)
    filter->SetMaskImage(labels, selection);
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
  out.mutualInformation = filter->GetMutualInformation();
  out.maximumVOMI = filter->GetMaximumVoxelInformation();
  return out;
}

ObscuranceOutputs ComputeObscurances(const VolumeType * volume, const Classification & classification,
                                     const ObscuranceSettings & s, const StageProgress & progress)
{
  using Filter = itk::VolumetricObscuranceImageFilter<VolumeType>;
  const std::map<std::string, itk::ObscuranceEnums::Rho> rhos{ { "sqrt", itk::ObscuranceEnums::Rho::SquareRoot },
                                                               { "linear", itk::ObscuranceEnums::Rho::Linear },
                                                               { "exponential", itk::ObscuranceEnums::Rho::Exponential },
                                                               { "all-or-nothing", itk::ObscuranceEnums::Rho::AllOrNothing } };
  if (!rhos.count(s.rho))
    throw Error("rho", "'" + s.rho + "' is not sqrt, linear, exponential or all-or-nothing");
  if (s.density != "intensity" && s.density != "opacity")
    throw Error("density", "'" + s.density + "' is not intensity or opacity");
  if (s.saliencyViewpoints > 0 && !s.saliency)
    throw Error("viewpoint saliency", "needs the voxel saliency");
  auto filter = Filter::New();
  filter->SetInput(volume);
  filter->SetNumberOfDirections(s.directions);
  filter->SetMaximumDistance(s.dmax);
  filter->SetRho(rhos.at(s.rho));
  filter->SetDensity(s.density == "opacity" ? itk::ObscuranceEnums::Density::Opacity : itk::ObscuranceEnums::Density::Intensity);
  filter->SetClassification(classification);
  filter->SetColorBleeding(s.colorBleeding);
  Filter::ColorType ambient;
  for (int c = 0; c < 3; ++c)
    ambient[c] = static_cast<float>(s.ambientColor[c]);
  filter->SetAmbientColor(ambient);
  Observe(filter, progress, "obscurances");
  filter->Update();

  ObscuranceOutputs out;
  out.obscurance = filter->GetOutput();
  if (s.colorBleeding)
    out.colorBleeding = filter->GetColorOutput();
  const float * o = out.obscurance->GetBufferPointer();
  const std::size_t voxels = out.obscurance->GetBufferedRegion().GetNumberOfPixels();
  double minimum = 1.0, mean = 0.0;
  for (std::size_t i = 0; i < voxels; ++i)
  {
    minimum = std::min(minimum, double(o[i]));
    mean += o[i];
  }
  out.results = { { "obscuranceMinimum", FormatNumber(minimum) },
                  { "obscuranceMean", FormatNumber(mean / double(voxels)) },
                  { "directions", std::to_string(s.directions) } };
  if (s.saliency)
  {
    auto saliency = itk::ObscuranceSaliencyImageFilter<>::New();
    saliency->SetInput(out.obscurance);
    Observe(saliency, progress, "saliency");
    saliency->Update();
    out.saliency = saliency->GetOutput();
    out.results.emplace_back("maximumObscuranceGradient", FormatNumber(saliency->GetMaximumGradient()));
  }
  if (s.saliencyViewpoints > 0)
  {
    const ViewpointSphere sphere(s.saliencyViewpoints);
    out.viewpointSaliency = ComputeViewpointSaliency(volume, classification, out.saliency, sphere, nullptr, [&](int done, int total) {
      Report(progress, "viewpoint saliency", double(done) / total);
    });
    out.results.emplace_back("mostSalientViewpoint", std::to_string(out.viewpointSaliency.mostSalient));
    out.results.emplace_back("leastSalientViewpoint", std::to_string(out.viewpointSaliency.leastSalient));
    out.results.emplace_back("mostSalientPerAreaViewpoint", std::to_string(out.viewpointSaliency.mostSalientPerArea));
  }
  return out;
}

VolumetricAOOutputs ComputeVolumetricAO(const VolumeType * volume, const VolumetricAOSettings & s, const StageProgress & progress)
{
  using AO = itk::VolumetricAmbientOcclusionImageFilter<VolumeType>;
  const std::map<std::string, AO::Method> methods = { { "cdf", AO::Method::CDFReconstruction },
                                                      { "gaussian", AO::Method::GaussianCDF },
                                                      { "chebyshev", AO::Method::Chebyshev },
                                                      { "exact", AO::Method::Exact } };
  if (!methods.count(s.method))
    throw Error("method", "'" + s.method + "' is not cdf, gaussian, chebyshev or exact");
  Report(progress, "ambient occlusion", 0.0);
  auto ao = AO::New();
  ao->SetInput(volume);
  ao->SetRadius(s.radius);
  ao->SetRadiusInMillimetres(s.radiusMm);
  ao->SetMethod(methods.at(s.method));
  ao->SetApproximateErf(s.approximateErf);
  ao->SetTieCorrection(s.tieCorrection);
  ao->Update();
  VolumetricAOOutputs out;
  out.ambientOcclusion = ao->GetOutput();
  const std::size_t n = out.ambientOcclusion->GetBufferedRegion().GetNumberOfPixels();
  double sum = 0.0;
  for (std::size_t i = 0; i < n; ++i)
    sum += out.ambientOcclusion->GetBufferPointer()[i];
  const auto radius = ao->GetEffectiveRadius(volume);
  out.results = { { "radiusVoxels", FormatRadius(radius) },
                  { "meanOcclusion", FormatNumber(n ? sum / double(n) : 0.0) },
                  { "tieValue", std::isnan(ao->GetTieValueUsed()) ? std::string("none") : FormatNumber(ao->GetTieValueUsed()) } };
  if (s.variance)
  {
    Report(progress, "variance", 0.0);
    auto moments = itk::BoxMeanVarianceImageFilter<VolumeType>::New();
    moments->SetInput(volume);
    moments->SetRadius(radius);
    moments->Update();
    out.variance = moments->GetVarianceOutput();
    if (s.sigmaMax2 > 0)
    {
      float * v = out.variance->GetBufferPointer();
      for (std::size_t i = 0; i < n; ++i)
        v[i] = static_cast<float>(VarianceOpacityFactor(v[i], s.sigmaMax2));
    }
  }
  if (s.aoGradient)
  {
    // Sec. 6.4.2: the AO gradient marks salient regions; the same 4D regression as the obscurance saliency.
    Report(progress, "AO gradient", 0.0);
    auto gradient = itk::ObscuranceSaliencyImageFilter<>::New();
    gradient->SetInput(out.ambientOcclusion);
    gradient->Update();
    out.aoGradient = gradient->GetOutput();
  }
  return out;
}

SpatialImportanceOutputs ComputeSpatialImportance(const VolumeType * volume, unsigned int radius, double radiusMm)
{
  auto filter = itk::SpatialImportanceImageFilter<VolumeType>::New();
  filter->SetInput(volume);
  filter->SetRadius(radius);
  filter->SetRadiusInMillimetres(radiusMm);
  filter->Update();
  SpatialImportanceOutputs out;
  out.delta = filter->GetOutput();
  const std::size_t n = out.delta->GetBufferedRegion().GetNumberOfPixels();
  const auto [lo, hi] = std::minmax_element(out.delta->GetBufferPointer(), out.delta->GetBufferPointer() + n);
  out.results = { { "radiusVoxels", FormatRadius(filter->GetEffectiveRadius(volume)) },
                  { "minimum", FormatNumber(*lo) },
                  { "maximum", FormatNumber(*hi) } };
  return out;
}
} // namespace obscura
