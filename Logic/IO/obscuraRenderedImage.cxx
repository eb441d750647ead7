// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraRenderedImage.h"
#include "obscuraError.h"
#include "obscuraVolumeIO.h"
#include <png.h>
#include <algorithm>
#include <cmath>

namespace obscura
{
void
WriteRenderedImage(const std::vector<float> & rgba, int width, int height, const std::string & path)
{
  if (path.size() < 4 || path.compare(path.size() - 4, 4, ".png") != 0)
    throw Error(path, "unsupported image format (use .png)");
  if (width <= 0 || height <= 0 || rgba.size() != std::size_t(width) * height * 4)
    throw Error(path, "image buffer does not match " + std::to_string(width) + "x" + std::to_string(height));
  std::vector<unsigned char> bytes(rgba.size());
  for (std::size_t i = 0; i < rgba.size(); ++i)
    bytes[i] = i % 4 == 3 ? 255 : static_cast<unsigned char>(std::lround(std::clamp(rgba[i], 0.0f, 1.0f) * 255.0f));
  WriteFileAtomically(path, [&](const std::string & tmp) {
    png_image image{};
    image.version = PNG_IMAGE_VERSION;
    image.width = static_cast<png_uint_32>(width);
    image.height = static_cast<png_uint_32>(height);
    image.format = PNG_FORMAT_RGBA;
    if (!png_image_write_to_file(&image, tmp.c_str(), 0, bytes.data(), 0, nullptr))
      throw Error(path, std::string("cannot write image (") + image.message + ")");
    return true;
  });
}
} // namespace obscura
