// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraNiftiFile_h
#define obscuraNiftiFile_h
/** \file
 * \brief What the volume reader does about NIfTI-1 files (.nii, .nii.gz) beyond ITK's reader: the voxels read in one
 * pass, and two traps ITK does not report.
 * \sa ReadVolume */
#include "obscuraImageTypes.h"
#include "itkImageIOBase.h"

#include <string>

namespace obscura
{
/** The voxels of a single-file NIfTI-1 volume in the machine's byte order, inflated once into the file's own type
 * and converted once into the volume (with the scl_slope/scl_inter rescale); the geometry is ITK's reader's. Null for
 * anything else (NIfTI-2, byte-swapped, a .hdr/.img pair, types other than 8- and 16-bit integers and float): those
 * take ITK's path. \a io: the file's ImageIO, its header read. */
VolumeType::Pointer
ReadNifti1Voxels(itk::ImageIOBase * io, const std::string & path);

/** obscura::Error for a NIfTI-1 header (either byte order) whose numbers ITK's reader cannot take, checked before ITK
 * reads it: dim[0] outside 1..7 or an axis of length below 1 (niftilib prints its own lines on stderr), and a
 * non-finite or huge (beyond +-1e20) spacing (pixdim[1..3]), a negative, non-finite or huge vox_offset, or qform /
 * sform entry when that transform's code is set (niftilib makes a non-finite spacing 1 without a word) (VNL aborts the
 * process on a non-finite matrix, and its SVD of an sform near float's limit never ends). Anything that is not a
 * NIfTI-1 header is left to ITK. */
void
CheckNiftiHeader(const std::string & path);

/** obscura::Error for two traps ITK does not report: "x.nii.gz" next to an "x.nii" (niftilib takes the header from
 * one and the voxels from the other) and a truncated file (read without an error, the missing voxels garbage). */
void
CheckNiftiFile(const std::string & path, const itk::ImageIOBase * io);
} // namespace obscura
#endif
