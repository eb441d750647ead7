// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraAtomicFile.h"
#include "obscuraError.h"
#include <atomic>
#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <unistd.h>

namespace obscura
{
namespace
{
/** The extension a writer recognises: ".nii.gz" is one. */
std::string
ExtensionOf(const std::string & name)
{
  const std::string gz = ".nii.gz";
  if (name.size() > gz.size() && name.compare(name.size() - gz.size(), gz.size(), gz) == 0)
    return gz;
  return std::filesystem::path(name).extension().string();
}
} // namespace

AtomicFile::AtomicFile(const std::string & path)
  : m_Path(path)
{
  static std::atomic<unsigned> counter{ 0 };
  const std::filesystem::path  target(path);
  const std::string            name = target.filename().string();
  const std::string            ext = ExtensionOf(name);
  m_Temporary = (target.parent_path() / ("." + name.substr(0, name.size() - ext.size()) + ".tmp" +
                                         std::to_string(::getpid()) + "-" + std::to_string(counter++) + ext))
                  .string();
  // 0666: the umask decides, as for any new file.
  const int fd = ::open(m_Temporary.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd < 0)
    m_CreationError = errno;
  else
    ::close(fd);
}

AtomicFile::~AtomicFile()
{
  if (!m_Committed && m_CreationError == 0)
    ::unlink(m_Temporary.c_str());
}

int
AtomicFile::Write(const std::string & text)
{
  const int fd = ::open(m_Temporary.c_str(), O_WRONLY | O_TRUNC | O_CLOEXEC);
  if (fd < 0)
    return errno;
  for (std::size_t done = 0; done < text.size();)
  {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR)
      continue;
    if (n <= 0)
    {
      const int e = n < 0 ? errno : EIO; // a short write sets no errno
      ::close(fd);
      return e;
    }
    done += static_cast<std::size_t>(n);
  }
  return ::close(fd) == 0 ? 0 : errno;
}

int
AtomicFile::Commit()
{
  // The rename is what makes a write all-or-nothing: a failed or killed run leaves only its temporary, never a
  // half-written output. No fsync before it: that made durability against power loss cost 0.4 to 0.7 s for a
  // 38 MB volume (most of a fast module's run); ITK's and VTK's writers, and so the hosts, do not pay it either,
  // and ext4 flushes a file replaced by rename before the rename commits (auto_da_alloc).
  if (std::rename(m_Temporary.c_str(), m_Path.c_str()) != 0)
    return errno;
  m_Committed = true;
  return 0;
}

void
WriteTextFileAtomically(const std::string & path, const std::string & text)
{
  AtomicFile file(path);
  if (file.CreationError() != 0)
    throw Error(path, std::string("cannot be written: ") + std::strerror(file.CreationError()));
  if (const int e = file.Write(text))
    throw Error(path, std::string("cannot be written: ") + std::strerror(e));
  if (const int e = file.Commit())
    throw Error(path, std::string("cannot be renamed into place: ") + std::strerror(e));
}
} // namespace obscura
