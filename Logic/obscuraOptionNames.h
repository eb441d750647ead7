// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraOptionNames_h
#define obscuraOptionNames_h
/** \file
 * \brief The value names (EnumNames, obscuraEnumNames.h) of options whose enums live in lower folders: the names a
 * scene, a session or a module's command line uses for them.
 * \sa ParseEnum, NameOf */
#include "obscuraEnumNames.h"
#include "obscuraVolumeRenderer.h"

namespace obscura
{
template <>
struct EnumNames<BlendMode>
{
  static constexpr EnumName<BlendMode> entries[] = { { BlendMode::Composite, "composite" },
                                                     { BlendMode::MaximumIntensity, "mip" } };
};
template <>
struct EnumNames<kernels::AmbientMode>
{
  static constexpr EnumName<kernels::AmbientMode> entries[] = { { kernels::AmbientMode::Scale, "scale" },
                                                                { kernels::AmbientMode::Additive, "additive" },
                                                                { kernels::AmbientMode::Only, "only" },
                                                                { kernels::AmbientMode::Obscurance, "obscurance" } };
};
} // namespace obscura
#endif
