// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraError_h
#define obscuraError_h
#include <stdexcept>
#include <string>

namespace obscura
{
/** The one error type the toolkit throws for bad input. what() is a single line that names the file (or the
 * parameter) and the problem, ready to print as is; command-line modules print it and exit non-zero. */
class Error : public std::runtime_error
{
public:
  explicit Error(const std::string & oneLine)
    : std::runtime_error(oneLine)
  {}
  /** "<subject>: <problem>", the format every message follows. */
  Error(const std::string & subject, const std::string & problem)
    : std::runtime_error(subject + ": " + problem)
  {}
};
} // namespace obscura
#endif
