// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraFuzzContract_h
#define obscuraFuzzContract_h
/** \file
 * \brief What every fuzz target checks of one reader on one input (README, "Fuzzing"): the read succeeds and its
 * result can be walked, or it throws one line "<file>: <problem>" naming the input; the reader writes no file. A
 * signal, an abort, a hang or too much memory are caught by libFuzzer (-timeout, -rss_limit_mb, -malloc_limit_mb),
 * or, in the replay of the regression files (obscuraFuzzReplay.cxx), by ctest.
 *
 * A target defines OBSCURA_FUZZ_READ(path), the read and its checks of the result, and includes this file; the
 * input bytes go to a file of the reader's extension (the readers take paths) in a private directory. */
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

namespace obscura::fuzz
{
/** A violation of the contract: printed, then abort(), which libFuzzer reports as a crash with its input. */
[[noreturn]] inline void
Violation(const std::string & what)
{
  std::fprintf(stderr, "obscura fuzz contract violated: %s\n", what.c_str());
  std::abort();
}

/** The private directory the inputs are written to, made once per process and removed at exit. */
inline const std::filesystem::path &
InputDirectory()
{
  static const std::filesystem::path directory = [] {
    std::string pattern = (std::filesystem::temp_directory_path() / "obscura-fuzz-XXXXXX").string();
    if (!mkdtemp(pattern.data()))
      Violation("cannot make a temporary directory");
    std::atexit([] { std::filesystem::remove_all(InputDirectory()); });
    return std::filesystem::path(pattern);
  }();
  return directory;
}

/** Nothing but the input in its directory: a reader that wrote beside it (or left a temporary) broke the contract. */
inline void
CheckNothingWritten(const std::filesystem::path & input)
{
  for (const auto & entry : std::filesystem::directory_iterator(InputDirectory()))
    if (entry.path() != input)
      Violation("the reader wrote " + entry.path().string());
}

/** An error of the project's form: one line that starts with the input's path, "<path>: <problem>" or, for a text
 * file, "<path>:<line>: <problem>". */
inline void
CheckErrorLine(const std::string & message, const std::string & path)
{
  const bool  named = message.compare(0, path.size(), path) == 0;
  std::size_t at = path.size(); // where ": <problem>" starts, after a line number if there is one
  std::size_t digits = at + 1;
  while (named && digits < message.size() && message[at] == ':' && message[digits] >= '0' && message[digits] <= '9')
    ++digits;
  if (digits > at + 1)
    at = digits;
  if (!named || message.compare(at, 2, ": ") != 0 || message.size() <= at + 2)
    Violation("error does not name the file: \"" + message + "\"");
  if (message.find_first_of("\r\n") != std::string::npos)
    Violation("error is not one line: \"" + message + "\"");
}

/** Writes \a data to the input file named \a fileName and runs \a read on its path under the contract. */
template <class Read>
int
RunUnderContract(const std::uint8_t * data, std::size_t size, const char * fileName, Read read)
{
  const std::filesystem::path input = InputDirectory() / fileName;
  {
    std::ofstream out(input, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char *>(data), static_cast<std::streamsize>(size));
  }
  try
  {
    read(input.string());
  }
  catch (const std::exception & e)
  {
    CheckErrorLine(e.what(), input.string());
  }
  CheckNothingWritten(input);
  std::filesystem::remove(input);
  return 0;
}
} // namespace obscura::fuzz
#endif
