// SPDX-License-Identifier: BSD-3-Clause
// Helpers for tests of one-line errors: what an obscura::Error says, and scratch folders for bad files.
#pragma once
#include "obscuraError.h"
#include "obscuraTestData.h"
#include <gtest/gtest.h>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace obscura_test
{
/** The one-line message of the obscura::Error \a f throws, or "<no error>". */
inline std::string
ErrorOf(const std::function<void()> & f)
{
  try
  {
    f();
  }
  catch (const obscura::Error & e)
  {
    return e.what();
  }
  return "<no error>";
}

/** The message is one line and contains every one of \a parts (the file and the problem). */
inline void
ExpectMessage(const std::string & message, const std::vector<std::string> & parts)
{
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  for (const std::string & part : parts)
    EXPECT_NE(message.find(part), std::string::npos) << "'" << part << "' not in: " << message;
}

/** An empty scratch folder <TempDir>/<suite>/<name>. */
inline std::string
ScratchDir(const std::string & suite, const std::string & name)
{
  const std::filesystem::path dir = std::filesystem::path(TempDir()) / suite / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}
} // namespace obscura_test

namespace obscura_test
{
/** \a f throws an obscura::Error whose message is one line in the toolkit's "<subject>: <problem>" form, both
 * parts non-empty (what a module prints). \a statement names the call in a failure. */
inline void
ExpectOneLineError(const std::function<void()> & f, const char * statement)
{
  const std::string message = ErrorOf(f);
  ASSERT_NE(message, "<no error>") << statement << " threw no obscura::Error";
  EXPECT_EQ(message.find('\n'), std::string::npos) << statement << ": " << message;
  const std::size_t colon = message.find(": ");
  EXPECT_TRUE(colon != std::string::npos && colon > 0 && colon + 2 < message.size())
    << statement << ": not '<subject>: <problem>': " << message;
}
} // namespace obscura_test

/** EXPECT_THROW(statement, obscura::Error) that also checks the one-line "<subject>: <problem>" message. */
#define EXPECT_ONE_LINE_ERROR(statement) obscura_test::ExpectOneLineError([&] { statement; }, #statement)
