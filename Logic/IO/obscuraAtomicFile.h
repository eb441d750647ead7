// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraAtomicFile_h
#define obscuraAtomicFile_h
#include <string>

namespace obscura
{
/** \brief The one mechanism behind every atomic write in Obscura (images, tables, transfer functions, reports,
 * return parameter files): a hidden temporary beside the target, renamed over it.
 *
 * The temporary is created with O_EXCL, so it never clobbers another writer's file, under a name unique to the
 * process and the call (".<stem>.tmp<pid>-<n><extension>"): it keeps the target's extension (".nii.gz" as one),
 * since writers such as ITK's and OpenImageIO's pick the format from it. Commit() renames it over
 * the target (one file system, so the rename is atomic); until then the destructor removes it. The methods report
 * errno rather than throw, so that each caller words its errors as its users expect. */
class AtomicFile
{
public:
  explicit AtomicFile(const std::string & path);
  ~AtomicFile();
  AtomicFile(const AtomicFile &) = delete;
  AtomicFile &
  operator=(const AtomicFile &) = delete;

  /** errno of creating the temporary (0 when it exists); Temporary() is only usable when 0. */
  int
  CreationError() const
  {
    return m_CreationError;
  }
  const std::string &
  Temporary() const
  {
    return m_Temporary;
  }
  /** Writes `text` to the temporary (created empty); returns errno, 0 on success. */
  int
  Write(const std::string & text);
  /** Flushes the temporary to disk and renames it over the target; returns errno, 0 on success (on failure the
   * temporary is removed by the destructor and the target is untouched). */
  int
  Commit();

private:
  std::string m_Path, m_Temporary;
  int         m_CreationError = 0;
  bool        m_Committed = false;
};

/** \brief Writes \a path atomically from \a text; an obscura::Error "<path>: cannot be written: <reason>" (or
 * "cannot be renamed into place: <reason>") on failure, with nothing left behind. */
void
WriteTextFileAtomically(const std::string & path, const std::string & text);
} // namespace obscura
#endif
