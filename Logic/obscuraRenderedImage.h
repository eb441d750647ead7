#ifndef obscuraRenderedImage_h
#define obscuraRenderedImage_h
#include <string>
#include <vector>

namespace obscura
{
/** \brief Writes a renderer's RGBA float image (row 0 at the top, premultiplied over the background) as an 8-bit
 * RGBA PNG through OpenImageIO. The file is written under a temporary name and renamed, so a failure never
 * leaves a partial image. Throws obscura::Error naming the path. */
void WriteRenderedImage(const std::vector<float> & rgba, int width, int height, const std::string & path);
} // namespace obscura
#endif
