// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraFuzzImageHeader_h
#define obscuraFuzzImageHeader_h
/** \file
 * \brief What the image-file targets share: the size a header may declare before its voxels are skipped, and ITK's
 * warnings off. */
#include "obscuraVolumeIO.h"
#include "itkObject.h"

#include <string>

namespace obscura::fuzz
{
/** The voxels a header may declare before a target skips their read (16 Mi: 64 MiB as float): a header is free to
 * declare any size, and the memory limits (README, "Fuzzing the readers") state what a read may take for it. */
constexpr double kMaximumDeclaredVoxels = 16.0 * 1024 * 1024;

/** ITK's warnings on stderr (a reader's complaints about a header it still reads) are no finding, and slow a run. */
[[maybe_unused]] inline const bool kQuietItk = (itk::Object::GlobalWarningDisplayOff(), true);

/** Reads the header of \a path (its errors are the reader's, under the contract) and says whether it declares more
 * voxels than a target reads. */
inline bool
DeclaresTooManyVoxels(const std::string & path)
{
  const auto io = ReadImageHeader(path);
  double     voxels = io->GetNumberOfComponents();
  for (unsigned int d = 0; d < io->GetNumberOfDimensions(); ++d)
    voxels *= static_cast<double>(io->GetDimensions(d));
  return voxels > kMaximumDeclaredVoxels;
}
} // namespace obscura::fuzz
#endif
