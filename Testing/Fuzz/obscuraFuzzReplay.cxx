// SPDX-License-Identifier: BSD-3-Clause
/** \file
 * \brief The main() a fuzz target gets in the normal build (no clang, no libFuzzer): each file, or each file of each
 * directory, named on the command line goes once through the target's LLVMFuzzerTestOneInput, as libFuzzer replays
 * an input. ctest runs it on the seed corpus and on the regression files (Testing/Data/fuzz/<target>/), so a
 * contract violation is an abort, a hang is ctest's timeout. */
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

extern "C" int
LLVMFuzzerTestOneInput(const std::uint8_t * data, std::size_t size);

namespace
{
void
Replay(const std::filesystem::path & file)
{
  std::ifstream                   in(file, std::ios::binary);
  const std::vector<std::uint8_t> bytes{ std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>() };
  std::printf("%s: %zu bytes\n", file.string().c_str(), bytes.size());
  std::fflush(stdout);
  LLVMFuzzerTestOneInput(bytes.data(), bytes.size());
}
} // namespace

int
main(int argc, char ** argv)
{
  std::size_t inputs = 0;
  for (int i = 1; i < argc; ++i)
  {
    std::vector<std::filesystem::path> files;
    if (!std::filesystem::exists(argv[i])) // a target without regression files yet
      continue;
    if (std::filesystem::is_directory(argv[i]))
    {
      for (const auto & entry : std::filesystem::directory_iterator(argv[i]))
        if (entry.is_regular_file())
          files.push_back(entry.path());
      std::sort(files.begin(), files.end());
    }
    else
      files.emplace_back(argv[i]);
    for (const auto & file : files)
      Replay(file);
    inputs += files.size();
  }
  std::printf("%zu inputs, each a correct read or a one-line error naming its file\n", inputs);
  return inputs > 0 ? 0 : 1;
}
