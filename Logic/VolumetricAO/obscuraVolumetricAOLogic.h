// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraVolumetricAOLogic_h
#define obscuraVolumetricAOLogic_h
#include "obscuraImageTypes.h"
#include "obscuraResults.h"
#include "itkVolumetricAmbientOcclusionImageFilter.h"
#include <array>
#include <string>
#include <vector>

namespace obscura
{
/** The in-memory computation of this chapter, shared by the command-line modules (which add file reading and
 * writing), the scenes and sessions, and the VTK-facing host logic (which adds conversions). It computes only the
 * outputs its settings ask for. */
/** Volumetric ambient occlusion (thesis ch. 6): how VAO(p) is estimated, and the sphere's radius. */
struct VolumetricAOSettings
{
  itk::VolumetricAmbientOcclusionEnums::Method method = itk::VolumetricAmbientOcclusionEnums::Method::CDFReconstruction;
  unsigned int                                 radius = 10;
  double                                       radiusMm = 0.0;
  bool                                         approximateErf = true, tieCorrection = true;
  itk::VolumetricAmbientOcclusionEnums::Neighbourhood neighbourhood =
    itk::VolumetricAmbientOcclusionEnums::Neighbourhood::Centred; ///< or the tangent sphere of eq. 6.4
  bool   variance = false; ///< the box variance, or the eq. 6.13 factor when sigmaMax2 > 0
  double sigmaMax2 = 0.0;
  bool   aoGradient = false; ///< |grad AO| in [0, 1] (sec. 6.4.2)
  /** Where the AO and variance filters run (default the CPU threads); the AO gradient stays on the CPU. */
  DeviceChoice device;
};
struct VolumetricAOOutputs
{
  VolumeType::Pointer ambientOcclusion, variance, aoGradient;
  NamedResults        results; ///< radiusVoxels, meanOcclusion, tieValue
};
/** ParseEnum<Method>(text, origin, "method") and NameOf(method), for the session reader (the names are
 * EnumNames<Method>, itkVolumetricAmbientOcclusionImageFilter.h). */
itk::VolumetricAmbientOcclusionEnums::Method
ParseVolumetricAOMethod(const std::string & text, const std::string & origin);
std::string
VolumetricAOMethodName(itk::VolumetricAmbientOcclusionEnums::Method method);

/** How the Gaussian CDF's erf is evaluated (ObscuraVolumetricAO --erf): VolumetricAOSettings::approximateErf. */
enum class ErfEvaluation
{
  Approximate, ///< Winitzki's approximation (eqs. 6.10-6.11), the thesis' choice
  Exact        ///< std::erf
};
/** The voxels at the input's minimum (--ties): VolumetricAOSettings::tieCorrection. */
enum class TieTreatment
{
  Background, ///< their exact share of the box is a point mass of the CDF
  None        ///< the estimators as published
};
template <>
struct EnumNames<ErfEvaluation>
{
  static constexpr EnumName<ErfEvaluation> entries[] = { { ErfEvaluation::Approximate, "approx" },
                                                         { ErfEvaluation::Exact, "exact" } };
};
template <>
struct EnumNames<TieTreatment>
{
  static constexpr EnumName<TieTreatment> entries[] = { { TieTreatment::Background, "background" },
                                                        { TieTreatment::None, "none" } };
};

VolumetricAOOutputs
ComputeVolumetricAO(const VolumeType * volume, const VolumetricAOSettings & settings,
                    const StageProgress & progress = {});

} // namespace obscura
#endif
