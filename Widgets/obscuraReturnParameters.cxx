#include "obscuraReturnParameters.h"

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
  std::string text;
  for (const auto & [name, value] : m_Lines)
  {
    text += name + " = " + value + "\n";
  }
  return text;
}

void
ReturnParameters::Write(const std::string & path) const
{
  // The temporary lives next to the target so that rename() stays within one file system and is atomic.
  std::string temporary = path + ".XXXXXX";
  const int fd = ::mkstemp(temporary.data());
  if (fd < 0)
  {
    throw Error(path, std::string("cannot create the return parameter file: ") + std::strerror(errno));
  }
  const std::string text = this->Format();
  // mkstemp creates the file 0600; a return parameter file is as readable as any other output.
  const mode_t mask = ::umask(0);
  ::umask(mask);
  int error = 0;
  errno = 0;
  if (::write(fd, text.data(), text.size()) != static_cast<ssize_t>(text.size()) || ::fchmod(fd, 0666 & ~mask) != 0)
  {
    error = errno != 0 ? errno : EIO; // a short write sets no errno
  }
  if (::close(fd) != 0 && error == 0)
  {
    error = errno;
  }
  if (error == 0 && std::rename(temporary.c_str(), path.c_str()) != 0)
  {
    error = errno;
  }
  if (error != 0)
  {
    std::remove(temporary.c_str());
    throw Error(path, std::string("cannot write the return parameter file: ") + std::strerror(error));
  }
}
} // namespace obscura
