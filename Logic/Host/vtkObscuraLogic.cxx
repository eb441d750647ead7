// SPDX-License-Identifier: BSD-3-Clause
#include "vtkObscuraLogicInternals.h"
#include "obscuraHostFailure.h"
#include "obscuraError.h"
#include "obscuraExplodedViewLogic.h"
#include "obscuraImageTypes.h"
#include "obscuraInputs.h"
#include "obscuraObscuranceLogic.h"
#include "obscuraOpacityModulation.h"
#include "obscuraSpatialImportanceLogic.h"
#include "obscuraTransferFunctionDesignLogic.h"
#include "obscuraVTKConversions.h"
#include "obscuraVisibilityChannelLogic.h"
#include "obscuraVolumeRenderer.h"
#include "obscuraVolumetricAOLogic.h"
#include <vtkCommand.h>
#include <vtkImageData.h>
#include <vtkObjectFactory.h>
#include <vtkVolumeProperty.h>
#include <algorithm>
#include <new>

vtkStandardNewMacro(vtkObscuraLogic);

using obscura::host::AppendRow;
using obscura::host::ChannelSettings;
using obscura::host::NewTable;
using obscura::host::OptionOf;
using obscura::host::RequireSphere;

namespace
{
// VTK's wrapping reads plain int constants in the header; they are the values of the one definition of each option.
using Rho = itk::ObscuranceEnums::Rho;
using Density = itk::ObscuranceEnums::Density;
using AOMethod = itk::VolumetricAmbientOcclusionEnums::Method;
static_assert(vtkObscuraLogic::RhoAllOrNothing == static_cast<int>(Rho::AllOrNothing) &&
              vtkObscuraLogic::RhoLinear == static_cast<int>(Rho::Linear) &&
              vtkObscuraLogic::RhoExponential == static_cast<int>(Rho::Exponential) &&
              vtkObscuraLogic::RhoSquareRoot == static_cast<int>(Rho::SquareRoot));
static_assert(vtkObscuraLogic::DensityIntensity == static_cast<int>(Density::Intensity) &&
              vtkObscuraLogic::DensityOpacity == static_cast<int>(Density::Opacity));
static_assert(vtkObscuraLogic::MethodCDFReconstruction == static_cast<int>(AOMethod::CDFReconstruction) &&
              vtkObscuraLogic::MethodGaussianCDF == static_cast<int>(AOMethod::GaussianCDF) &&
              vtkObscuraLogic::MethodChebyshev == static_cast<int>(AOMethod::Chebyshev) &&
              vtkObscuraLogic::MethodExact == static_cast<int>(AOMethod::Exact));
static_assert(vtkObscuraLogic::DivergenceGlobal == static_cast<int>(obscura::DivergenceKind::Global) &&
              vtkObscuraLogic::DivergenceViewpoint == static_cast<int>(obscura::DivergenceKind::Viewpoint) &&
              vtkObscuraLogic::DivergenceEuclidean == static_cast<int>(obscura::DivergenceKind::Euclidean));
static_assert(vtkObscuraLogic::GradientThesis == static_cast<int>(obscura::GradientModel::Thesis) &&
              vtkObscuraLogic::GradientExact == static_cast<int>(obscura::GradientModel::Exact));
static_assert(vtkObscuraLogic::SlabsTopDown == static_cast<int>(obscura::SlabStrategy::TopDown) &&
              vtkObscuraLogic::SlabsBottomUp == static_cast<int>(obscura::SlabStrategy::BottomUp));

/** The volumetric AO options of \a logic's properties, as ComputeVolumetricAmbientOcclusion and
 * ComputeVolumetricAOGradient both read them. */
obscura::VolumetricAOSettings
VolumetricAOSettingsOf(vtkObscuraLogic & logic)
{
  obscura::VolumetricAOSettings settings;
  settings.method = OptionOf<AOMethod>(logic.GetVolumetricAOMethod(), "VolumetricAOMethod");
  settings.radius = static_cast<unsigned int>(logic.GetVolumetricAORadius());
  settings.radiusMm = logic.GetVolumetricAORadiusMm();
  settings.approximateErf = logic.GetApproximateErf();
  settings.tieCorrection = logic.GetTieCorrection();
  return settings;
}
} // namespace

vtkObscuraLogic::vtkObscuraLogic()
  : Internal(new Internals)
{
  // Without the presets (a broken install) New() still succeeds: the grey ramp stands in, and
  // GetLastErrorMessage() says why.
  this->Internal->lastError =
    obscura::FailureOf([&] { this->Internal->transferFunction = obscura::TransferFunction::Preset("MR-Brain"); });
}

vtkObscuraLogic::~vtkObscuraLogic() = default;

void
vtkObscuraLogic::PrintSelf(ostream & os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  const Internals & in = *this->Internal;
  os << indent << "Volume: " << (in.volume ? "set" : "(none)") << "\n";
  os << indent << "LabelMap: " << (in.labels ? "set" : "(none)") << ", " << in.selection.size() << " labels selected\n";
  os << indent << "TransferFunction: " << in.transferFunctionName << "\n";
  os << indent << "Viewpoints: " << this->Viewpoints << "\n";
  os << indent << "RaySpacing: " << this->RaySpacing << "\n";
  os << indent << "SampleDistance: " << this->SampleDistance << "\n";
  os << indent << "ObscuranceDirections: " << this->ObscuranceDirections << "\n";
  os << indent << "ObscuranceMaximumDistance: " << this->ObscuranceMaximumDistance << "\n";
  os << indent << "ObscuranceRhoFunction: " << this->ObscuranceRhoFunction << "\n";
  os << indent << "ObscuranceDensityKind: " << this->ObscuranceDensityKind << "\n";
  os << indent << "AmbientColor: " << this->AmbientColor[0] << " " << this->AmbientColor[1] << " "
     << this->AmbientColor[2] << "\n";
  os << indent << "VolumetricAOMethod: " << this->VolumetricAOMethod << "\n";
  os << indent << "VolumetricAORadius: " << this->VolumetricAORadius << "\n";
  os << indent << "VolumetricAORadiusMm: " << this->VolumetricAORadiusMm << "\n";
  os << indent << "ApproximateErf: " << this->ApproximateErf << "\n";
  os << indent << "TieCorrection: " << this->TieCorrection << "\n";
  os << indent << "DesignDivergenceKind: " << this->DesignDivergenceKind << "\n";
  os << indent << "DesignGradientModel: " << this->DesignGradientModel << "\n";
  os << indent << "DesignViewpoint: " << this->DesignViewpoint << "\n";
  os << indent << "DesignViewpoints: " << this->DesignViewpoints << "\n";
  os << indent << "DesignBeta: " << this->DesignBeta << "\n";
  os << indent << "DesignMaxIterations: " << this->DesignMaxIterations << "\n";
  os << indent << "DesignThreshold: " << this->DesignThreshold << "\n";
  os << indent << "SegmentImportances: " << in.segmentImportance.size() << "\n";
  os << indent << "ExplodedSlabStrategy: " << this->ExplodedSlabStrategy << "\n";
  os << indent << "Slabs: " << this->Slabs << "\n";
  os << indent << "SlabThreshold: " << this->SlabThreshold << "\n";
  os << indent << "ExplodedViewpoints: " << this->ExplodedViewpoints << "\n";
  os << indent << "SlabGap: " << this->SlabGap << "\n";
  os << indent << "LastErrorMessage: " << in.lastError << "\n";
}

std::string
vtkObscuraLogic::GetLastErrorMessage() const
{
  return this->Internal->lastError;
}

void
vtkObscuraLogic::Fail(const std::string & message)
{
  this->Internal->lastError = message;
  this->InvokeEvent(vtkCommand::ErrorEvent, const_cast<char *>(this->Internal->lastError.c_str()));
}

bool
vtkObscuraLogic::Guard(const std::function<void()> & body)
{
  this->Internal->lastError.clear();
  const std::string message = obscura::FailureOf(body);
  if (message.empty())
    return true;
  this->Fail(message);
  return false;
}

bool
vtkObscuraLogic::SetVolume(vtkImageData * volume)
{
  Internals & in = *this->Internal;
  const bool  ok = this->Guard([&] {
    if (!volume)
      throw obscura::Error("volume", "no vtkImageData given");
    in.volume = obscura::FromVTKImage(volume, "volume");
  });
  if (!ok)
    return false;
  in.labels = nullptr;
  in.selection.clear();
  in.classesValid = false;
  this->Modified();
  return true;
}

bool
vtkObscuraLogic::SetLabelMap(vtkImageData * labels, const std::vector<unsigned short> & selected)
{
  Internals &                    in = *this->Internal;
  obscura::LabelMapType::Pointer map;
  const bool                     ok = this->Guard([&] {
    in.RequireVolume("a label map");
    if (labels)
    {
      map = obscura::LabelMapFromVTKImage(labels, "label map");
      if (map->GetLargestPossibleRegion() != in.volume->GetLargestPossibleRegion())
        throw obscura::Error("label map", "is not on the volume's voxel grid");
    }
  });
  if (!ok)
    return false;
  in.selection = !map ? std::vector<unsigned short>() : selected.empty() ? obscura::LabelsPresent(map) : selected;
  in.labels = map;
  this->Modified();
  return true;
}

bool
vtkObscuraLogic::SetVolumeProperty(vtkVolumeProperty * property)
{
  Internals & in = *this->Internal;
  const bool  ok = this->Guard([&] {
    if (!property)
      throw obscura::Error("volume property", "no vtkVolumeProperty given");
    in.transferFunction = obscura::TransferFunction::FromVolumeProperty(property);
  });
  if (!ok)
    return false;
  in.transferFunctionName = "vtkVolumeProperty";
  in.classesValid = false;
  this->Modified();
  return true;
}

bool
vtkObscuraLogic::SetTransferFunctionPreset(const std::string & name)
{
  Internals & in = *this->Internal;
  const bool  ok = this->Guard([&] {
    if (!obscura::IsPresetName(name))
      throw obscura::Error(name, "is not a transfer-function preset");
    in.transferFunction = obscura::TransferFunction::Preset(name);
  });
  if (!ok)
    return false;
  in.transferFunctionName = name;
  in.classesValid = false;
  this->Modified();
  return true;
}

vtkVolumeProperty *
vtkObscuraLogic::GetVolumeProperty() const
{
  this->Internal->volumeProperty = this->Internal->transferFunction.ToVolumeProperty();
  return this->Internal->volumeProperty;
}

vtkImageData *
vtkObscuraLogic::ComputeAmbientOcclusion()
{
  Internals &                     in = *this->Internal;
  vtkSmartPointer<vtkImageData> & image = in.ambientOcclusion;
  image = nullptr;
  this->Guard([&] {
    obscura::VisibilityChannelSettings s = ChannelSettings(this->Viewpoints, this->RaySpacing, this->SampleDistance);
    s.ambientOcclusion = true;
    in.RequireVolume("ambient occlusion");
    image = obscura::ToVTKImage(
      obscura::ComputeVisibilityChannel(in.volume, in.Classification(), in.labels, in.selection, s).ambientOcclusion);
  });
  return image;
}

vtkImageData *
vtkObscuraLogic::ComputeFocusContextOpacity(double tl, double th, double kl, double kh)
{
  Internals &                     in = *this->Internal;
  vtkSmartPointer<vtkImageData> & image = in.focusContextOpacity;
  image = nullptr;
  this->Guard([&] {
    obscura::VisibilityChannelSettings s = ChannelSettings(this->Viewpoints, this->RaySpacing, this->SampleDistance);
    s.ambientOcclusion = true;
    in.RequireVolume("focus+context opacity");
    const auto channel = obscura::ComputeVisibilityChannel(in.volume, in.Classification(), in.labels, in.selection, s);
    image = obscura::ToVTKImage(
      obscura::FocusContextOpacity(in.volume, channel.ambientOcclusion, in.labels, in.selection, tl, th, kl, kh));
  });
  return image;
}

bool
vtkObscuraLogic::ComputeObscurances(bool colorBleeding, bool saliency)
{
  Internals & in = *this->Internal;
  in.obscurance = in.colorBleeding = in.saliency = nullptr;
  const bool ok = this->Guard([&] {
    in.RequireVolume("obscurances");
    RequireSphere(this->ObscuranceDirections, "ObscuranceDirections");
    if (!(this->ObscuranceMaximumDistance > 0.0))
      throw obscura::Error("ObscuranceMaximumDistance", "must be above 0 mm");
    for (double c : this->AmbientColor)
      if (!(c >= 0.0 && c <= 1.0))
        throw obscura::Error("AmbientColor", "components must lie in [0,1]");
    obscura::ObscuranceSettings settings;
    settings.directions = this->ObscuranceDirections;
    settings.dmax = this->ObscuranceMaximumDistance;
    settings.rho = OptionOf<Rho>(this->ObscuranceRhoFunction, "ObscuranceRhoFunction");
    settings.density = OptionOf<Density>(this->ObscuranceDensityKind, "ObscuranceDensityKind");
    settings.colorBleeding = colorBleeding;
    settings.ambientColor = { this->AmbientColor[0], this->AmbientColor[1], this->AmbientColor[2] };
    settings.saliency = saliency;
    const bool needsClasses = settings.density == itk::ObscuranceEnums::Density::Opacity || colorBleeding;
    const obscura::Classification none;
    const auto out = obscura::ComputeObscurances(in.volume, needsClasses ? in.Classification() : none, settings);
    in.obscurance = obscura::ToVTKImage(out.obscurance);
    if (out.saliency)
      in.saliency = obscura::ToVTKImage(out.saliency);
    if (out.colorBleeding)
      in.colorBleeding = obscura::ToVTKImage(out.colorBleeding);
  });
  if (!ok)
    in.obscurance = in.colorBleeding = in.saliency = nullptr;
  return ok;
}

vtkImageData *
vtkObscuraLogic::GetObscurance()
{
  return this->Internal->obscurance;
}

vtkImageData *
vtkObscuraLogic::GetColorBleeding()
{
  return this->Internal->colorBleeding;
}

vtkImageData *
vtkObscuraLogic::GetSaliency()
{
  return this->Internal->saliency;
}

vtkImageData *
vtkObscuraLogic::ComputeVolumetricAmbientOcclusion()
{
  Internals &                     in = *this->Internal;
  vtkSmartPointer<vtkImageData> & image = in.volumetricAO;
  image = nullptr;
  this->Guard([&] {
    in.RequireVolume("volumetric ambient occlusion");
    image =
      obscura::ToVTKImage(obscura::ComputeVolumetricAO(in.volume, VolumetricAOSettingsOf(*this)).ambientOcclusion);
  });
  return image;
}

vtkImageData *
vtkObscuraLogic::ComputeVolumetricAOGradient()
{
  Internals &                     in = *this->Internal;
  vtkSmartPointer<vtkImageData> & image = in.aoGradient;
  image = nullptr;
  this->Guard([&] {
    in.RequireVolume("the AO gradient");
    obscura::VolumetricAOSettings settings = VolumetricAOSettingsOf(*this);
    settings.aoGradient = true;
    image = obscura::ToVTKImage(obscura::ComputeVolumetricAO(in.volume, settings).aoGradient);
  });
  return image;
}

vtkImageData *
vtkObscuraLogic::ComputeSaliencyOpacity(vtkImageData * measure, double threshold, double gain)
{
  vtkSmartPointer<vtkImageData> & image = this->Internal->saliencyOpacity;
  image = nullptr;
  this->Guard([&] {
    if (!measure)
      throw obscura::Error("saliency opacity", "no measure volume given");
    image = obscura::ToVTKImage(obscura::MapVolume(obscura::FromVTKImage(measure, "saliency measure"), [=](float x) {
      return obscura::SaliencyOpacityFactor(x, threshold, gain);
    }));
  });
  return image;
}

vtkImageData *
vtkObscuraLogic::ComputeImportanceOpacity(vtkImageData * importance, double tl, double th, double kl, double kh)
{
  vtkSmartPointer<vtkImageData> & image = this->Internal->importanceOpacity;
  image = nullptr;
  this->Guard([&] {
    if (!importance)
      throw obscura::Error("importance opacity", "no spatial importance volume given");
    const auto normalized = obscura::NormalizedAbsolute(obscura::FromVTKImage(importance, "spatial importance"));
    image = obscura::ToVTKImage(
      obscura::MapVolume(normalized, [=](float x) { return obscura::ThresholdedOpacityFactor(x, tl, th, kl, kh); }));
  });
  return image;
}

vtkImageData *
vtkObscuraLogic::ComputeSpatialImportance(unsigned int radius, double radiusMm)
{
  Internals &                     in = *this->Internal;
  vtkSmartPointer<vtkImageData> & image = in.spatialImportance;
  image = nullptr;
  this->Guard([&] {
    in.RequireVolume("spatial importance");
    image = obscura::ToVTKImage(obscura::ComputeSpatialImportance(in.volume, radius, radiusMm).delta);
  });
  return image;
}

void
vtkObscuraLogic::SetSegmentImportance(unsigned short label, double importance)
{
  this->Internal->segmentImportance[label] = importance;
  this->Modified();
}

void
vtkObscuraLogic::SetContextImportance(double importance)
{
  this->Internal->contextImportance = importance;
  this->Modified();
}

void
vtkObscuraLogic::RemoveAllSegmentImportances()
{
  this->Internal->segmentImportance.clear();
  this->Internal->contextImportance.reset();
  this->Modified();
}

vtkVolumeProperty *
vtkObscuraLogic::DesignTransferFunction()
{
  Internals & in = *this->Internal;
  in.designedProperty = nullptr;
  in.augmentedVolume = nullptr;
  in.designHistory = nullptr;
  this->DesignDivergence = 0.0;
  this->DesignConverged = false;
  const bool ok = this->Guard([&] {
    in.RequireVolume("designing a transfer function");
    static const int viewpointCounts[] = { 6, 12, 20, 42, 162, 642 };
    if (std::find(std::begin(viewpointCounts), std::end(viewpointCounts), this->DesignViewpoints) ==
        std::end(viewpointCounts))
      throw obscura::Error("DesignViewpoints",
                           std::to_string(this->DesignViewpoints) + " is not one of 6, 12, 20, 42, 162, 642");
    if (!(this->DesignThreshold > 0.0))
      throw obscura::Error("DesignThreshold", "must be above 0");
    obscura::TransferFunctionDesignJob job;
    job.volume = "volume";
    job.divergence = OptionOf<obscura::DivergenceKind>(this->DesignDivergenceKind, "DesignDivergenceKind");
    job.gradient = OptionOf<obscura::GradientModel>(this->DesignGradientModel, "DesignGradientModel");
    job.viewpoint = this->DesignViewpoint;
    job.viewpoints = this->DesignViewpoints;
    job.beta = this->DesignBeta;
    job.maxIterations = this->DesignMaxIterations;
    job.threshold = this->DesignThreshold;
    job.raySpacing = this->RaySpacing;
    job.sampleDistance = this->SampleDistance;
    // Segments are the label map's labels by value, as the module's --segments "37=1,*=0.2" names them.
    for (const auto & [label, weight] : in.segmentImportance)
      job.segments.push_back({ std::to_string(label), weight });
    if (in.contextImportance)
      job.segments.push_back({ "*", *in.contextImportance });
    obscura::Segmentation segmentation;
    const bool            segments = !job.segments.empty();
    if (segments)
    {
      if (!in.labels)
        throw obscura::Error("segments", "need a label map (SetLabelMap)");
      segmentation.labelMap = in.labels;
      job.mask = "label map";
    }
    auto                          design = obscura::PrepareDesign(job, in.volume, segments ? &segmentation : nullptr);
    const obscura::DesignResult   run = obscura::OptimiseDesign(*design, job, nullptr, in.transferFunction);
    vtkSmartPointer<vtkImageData> augmented;
    if (segments)
      augmented = obscura::ToVTKImage(obscura::AugmentedVolume(*design));
    vtkSmartPointer<vtkTable> history = NewTable({ "iteration", "objective", "divergence", "energy", "seconds" });
    for (const auto & it : run.result.history)
      AppendRow(history, { double(it.iteration), it.objective, it.divergence, it.energy, it.seconds });
    // Kept only once everything succeeded: a failed design leaves no part of itself behind.
    in.designedProperty = run.transferFunction.ToVolumeProperty();
    in.augmentedVolume = augmented;
    in.designHistory = history;
    this->DesignDivergence = run.result.best.divergence;
    this->DesignConverged = run.result.converged;
  });
  if (!ok)
    return nullptr;
  return in.designedProperty;
}

vtkImageData *
vtkObscuraLogic::GetDesignAugmentedVolume()
{
  return this->Internal->augmentedVolume;
}

vtkTable *
vtkObscuraLogic::GetDesignHistory()
{
  return this->Internal->designHistory;
}
