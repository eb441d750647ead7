// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraAnimatedImage.h"
#include "obscuraError.h"
#include "obscuraVolumeIO.h"
#include <gif_lib.h>
#include <algorithm>
#include <cmath>
#include <cstdio>

namespace obscura
{
std::vector<unsigned char>
RenderedImageRgb(const std::vector<float> & rgba, int width, int height, const std::string & what)
{
  if (width <= 0 || height <= 0 || rgba.size() != std::size_t(width) * height * 4)
    throw Error(what, "image buffer does not match " + std::to_string(width) + "x" + std::to_string(height));
  std::vector<unsigned char> rgb(std::size_t(width) * height * 3);
  for (std::size_t p = 0; p < std::size_t(width) * height; ++p)
    for (int c = 0; c < 3; ++c)
      rgb[3 * p + c] = static_cast<unsigned char>(std::lround(std::clamp(rgba[4 * p + c], 0.0f, 1.0f) * 255.0f));
  return rgb;
}

void
WriteAnimatedGif(const std::vector<std::vector<unsigned char>> & frames, int width, int height, int framesPerSecond,
                 const std::string & path)
{
  if (frames.empty())
    throw Error(path, "an animation needs at least one frame");
  if (framesPerSecond < 1 || framesPerSecond > 100)
    throw Error(path, "frames per second must be 1..100, not " + std::to_string(framesPerSecond));
  for (const auto & f : frames)
    if (width <= 0 || height <= 0 || f.size() != std::size_t(width) * height * 3)
      throw Error(path, "a frame does not match " + std::to_string(width) + "x" + std::to_string(height) + " RGB");
  // One palette for the whole animation (giflib's median cut over every frame's pixels): a colour keeps its index
  // from frame to frame, so the turntable does not flicker as per-frame palettes would.
  const std::size_t         framePixels = std::size_t(width) * height, pixels = framePixels * frames.size();
  std::vector<GifByteType>  red(pixels), green(pixels), blue(pixels), indices(pixels);
  std::vector<GifColorType> palette(256);
  for (std::size_t k = 0; k < frames.size(); ++k)
    for (std::size_t p = 0; p < framePixels; ++p)
    {
      red[k * framePixels + p] = frames[k][3 * p];
      green[k * framePixels + p] = frames[k][3 * p + 1];
      blue[k * framePixels + p] = frames[k][3 * p + 2];
    }
  int colours = 256;
  if (GifQuantizeBuffer(unsigned(width),
                        unsigned(height * frames.size()),
                        &colours,
                        red.data(),
                        green.data(),
                        blue.data(),
                        indices.data(),
                        palette.data()) != GIF_OK)
    throw Error(path, "cannot build the animation's palette");
  WriteFileAtomically(path, [&](const std::string & tmp) {
    int           error = 0;
    GifFileType * gif = EGifOpenFileName(tmp.c_str(), false, &error);
    if (!gif)
      throw Error(path, std::string("cannot write the animation (") + GifErrorString(error) + ")");
    ColorMapObject * map = GifMakeMapObject(256, palette.data());
    EGifSetGifVersion(gif, true); // GIF89a: the loop and the frame delays are GIF89a extensions
    bool ok = map && EGifPutScreenDesc(gif, width, height, 8, 0, map) == GIF_OK;
    GifFreeMapObject(map);
    // The NETSCAPE2.0 application extension with loop count 0: play forever.
    const GifByteType loop[3] = { 1, 0, 0 };
    ok = ok && EGifPutExtensionLeader(gif, APPLICATION_EXT_FUNC_CODE) == GIF_OK &&
         EGifPutExtensionBlock(gif, 11, "NETSCAPE2.0") == GIF_OK && EGifPutExtensionBlock(gif, 3, loop) == GIF_OK &&
         EGifPutExtensionTrailer(gif) == GIF_OK;
    GraphicsControlBlock control{};
    control.DisposalMode = DISPOSE_DO_NOT;
    control.DelayTime = static_cast<int>(std::lround(100.0 / framesPerSecond)); // hundredths of a second
    control.TransparentColor = NO_TRANSPARENT_COLOR;
    GifByteType controlBytes[4];
    EGifGCBToExtension(&control, controlBytes);
    for (std::size_t k = 0; ok && k < frames.size(); ++k)
    {
      ok = EGifPutExtension(gif, GRAPHICS_EXT_FUNC_CODE, 4, controlBytes) == GIF_OK &&
           EGifPutImageDesc(gif, 0, 0, width, height, false, nullptr) == GIF_OK;
      for (int row = 0; ok && row < height; ++row)
        ok = EGifPutLine(gif, &indices[k * framePixels + std::size_t(row) * width], width) == GIF_OK;
    }
    const int  writeError = gif->Error;
    const bool closed = EGifCloseFile(gif, &error) == GIF_OK;
    if (!ok || !closed)
      throw Error(path, std::string("cannot write the animation (") + GifErrorString(ok ? error : writeError) + ")");
    return true;
  });
}

std::string
AnimationFramePath(const std::string & animation, int k)
{
  const std::size_t slash = animation.find_last_of('/'), dot = animation.find_last_of('.');
  const std::string stem =
    dot != std::string::npos && (slash == std::string::npos || dot > slash) ? animation.substr(0, dot) : animation;
  char number[16];
  std::snprintf(number, sizeof number, "-%03d.png", k);
  return stem + number;
}
} // namespace obscura
