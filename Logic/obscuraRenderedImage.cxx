#include "obscuraRenderedImage.h"
#include "obscuraError.h"
#include <OpenImageIO/imageio.h>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <unistd.h>

namespace obscura
{
void WriteRenderedImage(const std::vector<float> & rgba, int width, int height, const std::string & path)
{
  if (rgba.size() != std::size_t(width) * height * 4)
    throw Error(path, "image buffer does not match " + std::to_string(width) + "x" + std::to_string(height));
  std::vector<unsigned char> bytes(rgba.size());
  for (std::size_t i = 0; i < rgba.size(); ++i)
    bytes[i] = i % 4 == 3 ? 255 : static_cast<unsigned char>(std::lround(std::clamp(rgba[i], 0.0f, 1.0f) * 255.0f));
  const std::size_t slash = path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "" : path.substr(0, slash + 1);
  const std::string name = slash == std::string::npos ? path : path.substr(slash + 1);
  const std::size_t dot = name.find_last_of('.');
  const std::string ext = dot == std::string::npos ? ".png" : name.substr(dot);
  const std::string tmp = dir + "." + name + ".tmp" + std::to_string(::getpid()) + ext;

  auto out = OIIO::ImageOutput::create(tmp);
  if (!out)
    throw Error(path, "unsupported image format '" + ext + "'");
  const OIIO::ImageSpec spec(width, height, 4, OIIO::TypeDesc::UINT8);
  if (!out->open(tmp, spec) || !out->write_image(OIIO::TypeDesc::UINT8, bytes.data()) || !out->close())
  {
    std::string reason = out->geterror();
    std::replace(reason.begin(), reason.end(), '\n', ' ');
    std::remove(tmp.c_str());
    throw Error(path, "cannot write image" + (reason.empty() ? std::string() : " (" + reason + ")"));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
  {
    std::remove(tmp.c_str());
    throw Error(path, "cannot move the finished image into place");
  }
}
} // namespace obscura
