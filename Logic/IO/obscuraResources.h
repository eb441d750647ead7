// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraResources_h
#define obscuraResources_h

#include <string>

namespace obscura
{
/** \brief The folder of one kind of Obscura resource ("Presets", "ColorMaps", "Scenes", ...): under the install
 * prefix found from the running program's own path (a module sits in <prefix>/lib/Obscura/cli-modules, any other
 * program in <prefix>/bin), so that a moved install or a package unpacked anywhere finds its files; else the
 * source tree's Resources/<kind> (a build tree). */
std::string
ResourceDirectory(const std::string & kind);
} // namespace obscura

#endif
