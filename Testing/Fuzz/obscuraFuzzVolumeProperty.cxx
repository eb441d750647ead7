// SPDX-License-Identifier: BSD-3-Clause
/** \file
 * \brief Fuzz target of the Slicer volume property reader (.vp.json: TransferFunction::ReadVolumePropertyJson). A
 * transfer function read keeps the class's invariants (which every setter checks). */
#include "obscuraFuzzContract.h"
#include "obscuraTransferFunction.h"

namespace
{
void
ReadAndWalk(const std::string & path)
{
  auto tf = obscura::TransferFunction::ReadVolumePropertyJson(path);
  try
  {
    tf.SetScalarOpacityPoints(tf.GetScalarOpacityPoints()); // every setter checks the class's invariants again
  }
  catch (const std::exception & e)
  {
    obscura::fuzz::Violation(std::string("a transfer function read breaks its invariants: ") + e.what());
  }
}
} // namespace

extern "C" int
LLVMFuzzerTestOneInput(const std::uint8_t * data, std::size_t size)
{
  return obscura::fuzz::RunUnderContract(data, size, "input.vp.json", ReadAndWalk);
}
