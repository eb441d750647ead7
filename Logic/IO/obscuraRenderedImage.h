// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraRenderedImage_h
#define obscuraRenderedImage_h
#include <string>
#include <vector>

namespace obscura
{
/** \brief Writes a renderer's RGBA float image (row 0 at the top, composited over the background) as an 8-bit
 * RGBA PNG through libpng. The colour already holds the background, so the PNG is written opaque (alpha 255):
 * it looks the same in every viewer, as VTK's render window does. The file is written under a temporary name and
 * renamed, so a failure never leaves a partial image. Throws obscura::Error naming the path for a name
 * that does not end in .png, a buffer of the wrong size or a failed write. */
void
WriteRenderedImage(const std::vector<float> & rgba, int width, int height, const std::string & path);
} // namespace obscura
#endif
