// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraItkReader_h
#define obscuraItkReader_h
/** \file
 * \brief ITK's image file reader run through an ImageIO whose header is already read, its exceptions turned into
 * one line (the volume reader's and the NIfTI reader's one way to call it).
 * \sa ReadVolume, ReadNifti1Voxels */
#include "obscuraError.h"
#include "obscuraVolumeIO.h"
#include "itkImageFileReader.h"

#include <string>

namespace obscura
{
/** ITK's reader of `path` through an ImageIO whose header is already read, run to the voxels or only to the output's
 * geometry, ITK's exceptions turned into one line. */
template <class TImage>
typename itk::ImageFileReader<TImage>::Pointer
RunItkReader(itk::ImageIOBase * io, const std::string & path, bool voxels)
{
  auto reader = itk::ImageFileReader<TImage>::New();
  reader->SetFileName(path);
  reader->SetImageIO(io);
  try
  {
    if (voxels)
      reader->Update();
    else
      reader->UpdateOutputInformation();
  }
  catch (const itk::ExceptionObject & e)
  {
    throw Error(path, std::string(voxels ? "cannot read voxels: " : "cannot read header: ") + ItkErrorLine(e));
  }
  return reader;
}
} // namespace obscura
#endif
