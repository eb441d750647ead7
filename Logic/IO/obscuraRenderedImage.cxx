#include "obscuraRenderedImage.h"
#include "obscuraError.h"
#include "obscuraVolumeIO.h"
#include <OpenImageIO/imageio.h>
#include <algorithm>
#include <cmath>

namespace obscura
{
void
WriteRenderedImage(const std::vector<float> & rgba, int width, int height, const std::string & path)
{
  if (rgba.size() != std::size_t(width) * height * 4)
    throw Error(path, "image buffer does not match " + std::to_string(width) + "x" + std::to_string(height));
  std::vector<unsigned char> bytes(rgba.size());
  for (std::size_t i = 0; i < rgba.size(); ++i)
    bytes[i] = i % 4 == 3 ? 255 : static_cast<unsigned char>(std::lround(std::clamp(rgba[i], 0.0f, 1.0f) * 255.0f));
  WriteFileAtomically(path, [&](const std::string & tmp) {
    auto out = OIIO::ImageOutput::create(tmp);
    if (!out)
      throw Error(path, "unsupported image format (use .png)");
    const OIIO::ImageSpec spec(width, height, 4, OIIO::TypeDesc::UINT8);
    if (!out->open(tmp, spec) || !out->write_image(OIIO::TypeDesc::UINT8, bytes.data()) || !out->close())
    {
      std::string reason = out->geterror();
      std::replace(reason.begin(), reason.end(), '\n', ' ');
      throw Error(path, "cannot write image" + (reason.empty() ? std::string() : " (" + reason + ")"));
    }
    return true;
  });
}
} // namespace obscura
