// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraAmbientMode_h
#define obscuraAmbientMode_h
/** \file
 * \brief How an ambient volume A (ambient occlusion, obscurance) enters the lit colour: the one definition of the
 * option, for the render kernel, obscura::RenderSettings, obscura::Scene and vtkObscuraVolumeIllumination (whose
 * int constants are these values). Its names are EnumNames<AmbientMode> (Logic/obscuraOptionNames.h).
 * \sa RenderParameters */

namespace obscura::kernels
{
/** C is the classified colour, k_a, k_d, k_s, n Blinn-Phong's, w the ambient weight, k_i the ambient intensity. */
enum class AmbientMode : int
{
  Scale = 0,     ///< A scales the ambient coefficient: (k_a A + k_d N.L) C + k_s (N.H)^n
  Additive = 1,  ///< thesis eq. 3.7: (1 - w)(k_d N.L C + k_s (N.H)^n) + w k_i A C
  Only = 2,      ///< thesis eq. 3.6, unshaded: k_i A C
  Obscurance = 3 ///< thesis eq. 5.5: (k_d N.L C + k_s (N.H)^n) A, the local lighting darkened by A
};
} // namespace obscura::kernels
#endif
