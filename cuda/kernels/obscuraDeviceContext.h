// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraDeviceContext_h
#define obscuraDeviceContext_h
/** \file
 * \brief One device context per scene or session: the read-only inputs it keeps stay on the device across the
 * executors (stages, viewpoints) that use it, uploaded once. Plain C++: the executors hand it their device copies
 * with the function that frees them. */
#include <cstddef>
#include <vector>

namespace obscura::kernels
{
/** \brief The inputs a scene or session keeps on the device (kernels::Backend::context).
 *
 * Keep(host, bytes) names a host range whose contents stay unchanged until Forget(host) or the context's end; an
 * executor with this context whose Input() is exactly that range uploads it the first time and hands the same
 * device copy to every later executor. Other inputs are the executor's own, as without a context. The device copies
 * are freed by Forget(), Release() or the context's destructor. */
class DeviceContext
{
public:
  /** A kept range and, once an executor uploaded it, its device copy and the function that frees it. */
  struct Resident
  {
    const void * host = nullptr;
    std::size_t  bytes = 0;
    void *       device = nullptr;
    void (*free)(void *, std::size_t) = nullptr;
  };

  DeviceContext() = default;
  DeviceContext(const DeviceContext &) = delete;
  DeviceContext &
  operator=(const DeviceContext &) = delete;
  ~DeviceContext() { Release(); }

  void
  Keep(const void * host, std::size_t bytes)
  {
    if (!Find(host, bytes))
      m_Kept.push_back({ host, bytes });
  }
  /** Frees the device copy of the range at `host` and stops keeping it (a later stage changes it, or none needs
   * it). */
  void
  Forget(const void * host)
  {
    for (std::size_t i = 0; i < m_Kept.size(); ++i)
      if (m_Kept[i].host == host)
      {
        Free(m_Kept[i]);
        m_Kept.erase(m_Kept.begin() + static_cast<std::ptrdiff_t>(i));
        return;
      }
  }
  /** Frees every device copy (the ranges stay kept: a later executor uploads them again). */
  void
  Release()
  {
    for (Resident & r : m_Kept)
      Free(r);
  }
  /** The kept range that is exactly [host, host + bytes), or null. */
  Resident *
  Find(const void * host, std::size_t bytes)
  {
    for (Resident & r : m_Kept)
      if (r.host == host && r.bytes == bytes)
        return &r;
    return nullptr;
  }
  /** Records an executor's upload of a kept range (its device copy and how to free it). */
  void
  Uploaded(Resident & r, void * device, void (*free)(void *, std::size_t))
  {
    r.device = device;
    r.free = free;
    m_Uploads += 1;
    m_UploadedBytes += r.bytes;
  }
  /** Host-to-device copies of kept ranges so far, and their bytes. */
  std::size_t
  Uploads() const
  {
    return m_Uploads;
  }
  std::size_t
  UploadedBytes() const
  {
    return m_UploadedBytes;
  }

private:
  static void
  Free(Resident & r)
  {
    if (r.device && r.free)
      r.free(r.device, r.bytes);
    r.device = nullptr;
  }

  std::vector<Resident> m_Kept;
  std::size_t           m_Uploads = 0, m_UploadedBytes = 0;
};
} // namespace obscura::kernels
#endif
