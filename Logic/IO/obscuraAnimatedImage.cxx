#include "obscuraAnimatedImage.h"
#include "obscuraError.h"
#include "obscuraVolumeIO.h"
#include <OpenImageIO/imageio.h>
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
  WriteFileAtomically(path, [&](const std::string & tmp) {
    auto out = OIIO::ImageOutput::create("gif");
    if (!out || !out->supports("multiimage"))
      throw Error(path, "OpenImageIO has no GIF writer for animations");
    OIIO::ImageSpec spec(width, height, 3, OIIO::TypeDesc::UINT8);
    const int       rate[2] = { framesPerSecond, 1 };
    spec.attribute("FramesPerSecond", OIIO::TypeRational, rate);
    spec.attribute("oiio:Movie", 1);
    spec.attribute("oiio:LoopCount", 0);
    const std::vector<OIIO::ImageSpec> specs(frames.size(), spec);
    bool                               ok = out->open(tmp, int(specs.size()), specs.data());
    for (std::size_t k = 0; ok && k < frames.size(); ++k)
      ok = (k == 0 || out->open(tmp, spec, OIIO::ImageOutput::AppendSubimage)) &&
           out->write_image(OIIO::TypeDesc::UINT8, frames[k].data());
    ok = out->close() && ok;
    if (!ok)
    {
      std::string reason = out->geterror();
      std::replace(reason.begin(), reason.end(), '\n', ' ');
      throw Error(path, "cannot write the animation" + (reason.empty() ? std::string() : " (" + reason + ")"));
    }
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
