// SPDX-License-Identifier: BSD-3-Clause
/** \file
 * \brief Fuzz target of the scene and session JSON readers (ReadScene, ReadSession: the schema's keys, their types
 * and the settings' checks), one build each: OBSCURA_FUZZ_SESSION picks the session reader. The inputs a file names
 * (volume, mask, transfer function) are only resolved against its folder, not read; a read that succeeds holds the
 * settings its Validate() accepts. */
#include "obscuraFuzzContract.h"
#include "obscuraScene.h"
#include "obscuraSession.h"

namespace
{
void
ReadAndWalk(const std::string & path)
{
#ifdef OBSCURA_FUZZ_SESSION
  const obscura::Session session = obscura::ReadSession(path);
  if (session.viewpoints < 12 || session.obscurance.directions < 12)
    obscura::fuzz::Violation("ReadSession returned a session with too few viewpoints or directions");
#else
  const obscura::Scene scene = obscura::ReadScene(path);
  if (!(scene.zoom > 0.0 && scene.zoom <= 100.0))
    obscura::fuzz::Violation("ReadScene returned a scene whose zoom is out of (0, 100]");
#endif
}
} // namespace

extern "C" int
LLVMFuzzerTestOneInput(const std::uint8_t * data, std::size_t size)
{
#ifdef OBSCURA_FUZZ_SESSION
  return obscura::fuzz::RunUnderContract(data, size, "input.session.json", ReadAndWalk);
#else
  return obscura::fuzz::RunUnderContract(data, size, "input.scene.json", ReadAndWalk);
#endif
}
