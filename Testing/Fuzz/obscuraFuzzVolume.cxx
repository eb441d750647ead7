// SPDX-License-Identifier: BSD-3-Clause
/** \file
 * \brief Fuzz target of the volume reader (ReadVolume: header checks, NIfTI's own voxel path, ITK's readers, the
 * DICOM file checks), one build per format: OBSCURA_FUZZ_FILE_NAME gives the input's name, whose extension picks the
 * reader. A read that succeeds has a 3D grid of finite voxels with positive spacing, which the target walks. */
#include "obscuraFuzzContract.h"
#include "obscuraFuzzImageHeader.h"
#include "obscuraVolumeIO.h"

#include <cmath>

namespace
{
void
ReadAndWalk(const std::string & path)
{
  if (obscura::fuzz::DeclaresTooManyVoxels(path))
    return;
  const auto    volume = obscura::ReadVolume(path);
  const auto    region = volume->GetBufferedRegion();
  const auto    count = region.GetNumberOfPixels();
  const float * voxels = volume->GetBufferPointer();
  if (count == 0 || region.GetSize(2) < 2)
    obscura::fuzz::Violation("ReadVolume returned an empty or one-slice volume");
  for (unsigned int d = 0; d < 3; ++d)
  {
    if (!(volume->GetSpacing()[d] > 0.0) || !std::isfinite(volume->GetOrigin()[d]))
      obscura::fuzz::Violation("ReadVolume returned a bad spacing or origin");
    for (unsigned int e = 0; e < 3; ++e)
      if (!std::isfinite(volume->GetDirection()[d][e]))
        obscura::fuzz::Violation("ReadVolume returned a non-finite direction");
  }
  for (const auto step : { std::size_t{ 0 }, count / 2, count - 1 })
    if (!std::isfinite(voxels[step]))
      obscura::fuzz::Violation("ReadVolume returned a non-finite voxel");
}
} // namespace

extern "C" int
LLVMFuzzerTestOneInput(const std::uint8_t * data, std::size_t size)
{
  return obscura::fuzz::RunUnderContract(data, size, OBSCURA_FUZZ_FILE_NAME, ReadAndWalk);
}
