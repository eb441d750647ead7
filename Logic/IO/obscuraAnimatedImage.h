// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraAnimatedImage_h
#define obscuraAnimatedImage_h
#include <string>
#include <vector>

namespace obscura
{
/** The 8-bit RGB bytes of a renderer's RGBA float image (row 0 at the top), rounded as WriteRenderedImage rounds
 * them, alpha dropped (the colour already holds the background). Throws obscura::Error naming `what` when the size
 * is not width * height * 4. */
std::vector<unsigned char>
RenderedImageRgb(const std::vector<float> & rgba, int width, int height, const std::string & what);

/** \brief Writes 8-bit RGB frames (each width * height * 3 bytes) as an animated GIF that loops forever at
 * `framesPerSecond` (giflib; one palette of 256 colours for every frame, by median cut over all their pixels). GIF,
 * because every browser and every slide program (PowerPoint, Keynote, Google Slides, LibreOffice Impress) plays
 * it with no codec; the report's frame slider shows the lossless PNG frames. Deterministic: the same frames give
 * the same bytes. Written atomically; throws obscura::Error naming the path for no frames, a frame of the wrong
 * size, a rate outside 1..100 or a failed write. */
void
WriteAnimatedGif(const std::vector<std::vector<unsigned char>> & frames, int width, int height, int framesPerSecond,
                 const std::string & path);

/** The path of frame k of an animation written beside it as PNG: "<path without extension>-<k, 3 digits>.png". */
std::string
AnimationFramePath(const std::string & animation, int k);
} // namespace obscura
#endif
