// SPDX-License-Identifier: BSD-3-Clause
// The fuzzer's findings in the volume reader (Testing/Data/fuzz/<target>/, README "Fuzzing the readers"), each
// read, or refused with the one line its fix gives: before the fixes they killed the process (VNL's abort() on a
// non-finite sform, GDCM's assertion on an RT Dose without Number of Frames), hung it (VNL's SVD of an sform near
// float's limit), read made-up geometry (a NaN spacing read as 1, a negative axis length as 1), or converted a NaN to
// an integer (a byte-swapped header's vox_offset read in the wrong order).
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
/** Every file of Testing/Data/fuzz/<target> is read by ReadVolume to a volume, or refused with one line
 * "<file>: <problem>"; returns how many refusals contain \a problem. */
std::size_t
RefusalsSaying(const std::string & target, const std::string & problem)
{
  std::size_t saying = 0;
  for (const auto & entry :
       std::filesystem::directory_iterator(obscura_test::kSourceDir + "/Testing/Data/fuzz/" + target))
  {
    const std::string path = entry.path().string();
    std::string       message = "<no error>";
    try
    {
      EXPECT_GT(obscura::ReadVolume(path)->GetBufferedRegion().GetNumberOfPixels(), 0u) << path;
    }
    catch (const obscura::Error & e)
    {
      message = e.what();
      EXPECT_EQ(message.rfind(path + ": ", 0), 0u) << message;
      EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    }
    saying += message.find(problem) != std::string::npos;
  }
  return saying;
}
} // namespace

TEST(FuzzRegression, NiftiHeadersAreRefused)
{
  EXPECT_GE(RefusalsSaying("nifti", " in its NIfTI header: "), 11u);
}

TEST(FuzzRegression, DicomFilesGdcmAssertsOnAreRefused)
{
  EXPECT_GE(RefusalsSaying("dicom", ": is corrupt or truncated: the DICOM parser aborts on it"), 1u);
}
