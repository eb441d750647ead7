// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraResources.h"
#include <filesystem>
#include <system_error>

namespace fs = std::filesystem;

namespace obscura
{
std::string
ResourceDirectory(const std::string & kind)
{
  std::error_code ec;
  const fs::path  exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec)
  {
    for (const fs::path & programDir : { fs::path(OBSCURA_MODULE_DIR), fs::path("bin") })
    {
      fs::path prefix = exe.parent_path();
      for (auto part = programDir.begin(); part != programDir.end(); ++part)
        prefix /= "..";
      const fs::path installed = (prefix / OBSCURA_SHARE_DIR / kind).lexically_normal();
      if (fs::is_directory(installed, ec))
        return installed.string();
    }
  }
  return std::string(OBSCURA_RESOURCES_DIR) + "/" + kind;
}
} // namespace obscura
