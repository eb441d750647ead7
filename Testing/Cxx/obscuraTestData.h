// SPDX-License-Identifier: BSD-3-Clause
// Where the test data lives, and the source and module folders of this build.
#pragma once
#include <cstdlib>
#include <string>
#include <sys/stat.h>

namespace obscura_test
{
// Defined in the generated obscuraTestDataPaths.cxx; constant-initialised, so reading them in another file's
// static initialisation is safe.
extern const char * const kConfiguredItkData;
extern const char * const kConfiguredMricronData;
extern const char * const kConfiguredPydicomData;
extern const char * const kConfiguredSharedDir; // ../shared beside the clone
extern const char * const kConfiguredSourceDir;
extern const char * const kConfiguredModuleDir;

inline const std::string kItkData = kConfiguredItkData;
inline const std::string kMricronData = kConfiguredMricronData;
inline const std::string kPydicomData = kConfiguredPydicomData;
inline const std::string kSharedData = std::string(kConfiguredSharedDir) + "/data";
inline const std::string kSourceDir = kConfiguredSourceDir;
inline const std::string kResourcesDir = kSourceDir + "/Resources";
inline const std::string kBinDir = kConfiguredModuleDir; // the module folder

inline bool
FileExists(const std::string & p)
{
  struct stat st;
  return ::stat(p.c_str(), &st) == 0;
}
/** A scratch directory for this test executable (created on demand). */
inline std::string
TempDir()
{
  const char * env = std::getenv("OBSCURA_TEST_TMP");
  std::string  dir = env ? env : "/tmp/obscura-test";
  std::string  cmd = "mkdir -p '" + dir + "'";
  if (std::system(cmd.c_str()) != 0)
  {}
  return dir;
}
} // namespace obscura_test
