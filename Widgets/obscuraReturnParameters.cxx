// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraReturnParameters.h"

#include "obscuraAtomicFile.h"
#include "obscuraError.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sys/stat.h>
#include <unistd.h>

namespace obscura
{
std::string
ReturnParameters::ToText(double value)
{
  char text[32];
  std::snprintf(text, sizeof(text), "%.17g", value);
  return text;
}

std::string
ReturnParameters::ToText(long long value)
{
  return std::to_string(value);
}

std::string
ReturnParameters::ToText(unsigned long long value)
{
  return std::to_string(value);
}

void
ReturnParameters::SetText(const std::string & name, const std::string & value)
{
  const bool identifier = !name.empty() && !std::isdigit(static_cast<unsigned char>(name[0])) &&
                          std::all_of(name.begin(), name.end(), [](char c) {
                            return std::isalnum(static_cast<unsigned char>(c)) || c == '_';
                          });
  if (!identifier)
  {
    throw Error("return parameter '" + name + "'", "the name is not an identifier");
  }
  if (value.find_first_of("\r\n") != std::string::npos)
  {
    throw Error("return parameter '" + name + "'", "the value holds a line break");
  }
  const auto found =
    std::find_if(m_Lines.begin(), m_Lines.end(), [&name](const auto & line) { return line.first == name; });
  if (found != m_Lines.end())
  {
    found->second = value;
  }
  else
  {
    m_Lines.emplace_back(name, value);
  }
}

std::string
ReturnParameters::Format() const
{
  return this->Lines(" = ");
}

std::string
ReturnParameters::Summary() const
{
  return this->Lines(": ");
}

std::string
ReturnParameters::Lines(const char * separator) const
{
  std::string text;
  for (const auto & [name, value] : m_Lines)
  {
    text += name + separator + value + "\n";
  }
  return text;
}

void
ReturnParameters::Write(const std::string & path) const
{
  AtomicFile file(path);
  if (file.CreationError() != 0)
  {
    throw Error(path, std::string("cannot create the return parameter file: ") + std::strerror(file.CreationError()));
  }
  int error = file.Write(this->Format());
  if (error == 0)
  {
    error = file.Commit();
  }
  if (error != 0)
  {
    throw Error(path, std::string("cannot write the return parameter file: ") + std::strerror(error));
  }
}
} // namespace obscura
