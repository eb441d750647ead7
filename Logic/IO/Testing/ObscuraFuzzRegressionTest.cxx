// SPDX-License-Identifier: BSD-3-Clause
// The fuzzer's findings in the volume reader (Testing/Data/fuzz/<target>/, README "Fuzzing the readers"), each
// refused with the one line its fix gives: before the fixes they killed the process (VNL's abort() on a non-finite
// sform, GDCM's assertion on an RT Dose without Number of Frames), hung it (VNL's SVD of an sform near float's
// limit), or read made-up geometry (a NaN spacing read as 1, a negative axis length as 1).
#include "obscuraError.h"
#include "obscuraTestData.h"
#include "obscuraTestErrors.h"
#include "obscuraVolumeIO.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

using obscura_test::ErrorOf;

namespace
{
/** Every file of Testing/Data/fuzz/<target> is refused by ReadVolume with one line "<file>: <problem>" that
 * contains \a problem; returns how many files there are. */
std::size_t
ExpectEveryFileRefused(const std::string & target, const std::string & problem)
{
  std::size_t files = 0;
  for (const auto & entry :
       std::filesystem::directory_iterator(obscura_test::kSourceDir + "/Testing/Data/fuzz/" + target))
  {
    const std::string path = entry.path().string();
    const std::string message = ErrorOf([&] { obscura::ReadVolume(path); });
    EXPECT_EQ(message.rfind(path + ": ", 0), 0u) << message;
    EXPECT_NE(message.find(problem), std::string::npos) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    ++files;
  }
  return files;
}
} // namespace

TEST(FuzzRegression, NiftiHeadersAreRefused)
{
  EXPECT_GE(ExpectEveryFileRefused("nifti", " in its NIfTI header: "), 11u);
}

TEST(FuzzRegression, DicomFilesGdcmAssertsOnAreRefused)
{
  EXPECT_GE(ExpectEveryFileRefused("dicom", ": is corrupt or truncated: the DICOM parser aborts on it"), 1u);
}
