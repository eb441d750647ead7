// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraObscuranceLogic_h
#define obscuraObscuranceLogic_h
#include "obscuraClassification.h"
#include "obscuraCudaDevice.h"
#include "obscuraImageTypes.h"
#include "obscuraResults.h"
#include "obscuraViewpointSaliency.h"
#include "itkVolumetricObscuranceImageFilter.h"
#include <array>
#include <string>
#include <vector>

namespace obscura
{
/** The in-memory computation of this chapter, shared by the command-line modules (which add file reading and
 * writing), the scenes and sessions, and the VTK-facing host logic (which adds conversions). It computes only the
 * outputs its settings ask for. */
/** Obscurances (thesis ch. 5): the distance function rho and the density the occlusion test compares. */
struct ObscuranceSettings
{
  int                           directions = 162;
  double                        dmax = 64.0;
  itk::ObscuranceEnums::Rho     rho = itk::ObscuranceEnums::Rho::SquareRoot;
  itk::ObscuranceEnums::Density density = itk::ObscuranceEnums::Density::Intensity;
  itk::ObscuranceEnums::Domain  domain = itk::ObscuranceEnums::Domain::Hemisphere; ///< eq. 5.1's, or the sphere
  bool                          colorBleeding = false;
  std::array<double, 3>         ambientColor{ 1.0, 1.0, 1.0 };
  bool                          saliency = false; ///< S(z) = |grad O| in [0, 1]
  int          saliencyViewpoints = 0; ///< > 0: viewpoint saliency S(v) over a sphere of that size (needs the saliency)
  DeviceChoice device; ///< the sweep's and the voxel saliency's device (default the CPU); S(v) stays on the CPU
};
struct ObscuranceOutputs
{
  VolumeType::Pointer    obscurance, saliency;
  RGBVolumeType::Pointer colorBleeding;
  ViewpointSaliency      viewpointSaliency; ///< filled when saliencyViewpoints > 0
  NamedResults           results; ///< obscuranceMinimum, obscuranceMean, directions, maximumObscuranceGradient, ...
};
/** ParseEnum<Rho>(text, origin, "rho") and NameOf(rho), for the session reader (the names are EnumNames<Rho>,
 * itkVolumetricObscuranceImageFilter.h). */
itk::ObscuranceEnums::Rho
ParseRho(const std::string & text, const std::string & origin);
std::string
RhoName(itk::ObscuranceEnums::Rho rho);

ObscuranceOutputs
ComputeObscurances(const VolumeType * volume, const Classification & classification,
                   const ObscuranceSettings & settings, const StageProgress & progress = {});

} // namespace obscura
#endif
