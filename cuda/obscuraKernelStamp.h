// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraKernelStamp_h
#define obscuraKernelStamp_h
/** \file
 * \brief The checksum of the kernel sources this build compiled (cuda/ObscuraKernelStamp.cmake): the test vectors
 * carry the checksum of the build that made them, and the kernel check refuses vectors whose checksum differs. */

namespace obscura
{
/** SHA-256 (64 hex digits) over the kernel sources and the vectors' makers, computed when this build ran. */
const char *
KernelSourceChecksum();
} // namespace obscura
#endif
