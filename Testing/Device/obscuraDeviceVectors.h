// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraDeviceVectors_h
#define obscuraDeviceVectors_h
/** \file
 * \brief Writing the kernel check's test vectors (the format is in cuda/check/obscuraCheckSupport.h): the inputs
 * on real data and the production CPU path's outputs, timed, for every kernel family. Each family's maker
 * (obscuraVectors<Family>.cxx) registers itself with OBSCURA_DEVICE_VECTORS and writes only its own files. */
#include "obscuraImageTypes.h"

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace obscura::device
{
/** The real volumes every family draws from, read once on first use. */
class VectorSources
{
public:
  explicit VectorSources(std::string sharedData, std::string mricronData);
  /** CT_AVM (../shared/data) subsampled by 2 on every axis: 128 x 121 x 77. */
  VolumeType::Pointer
  CtHalf();
  /** ch2better (mricron-data) at full resolution, the 12 axial slices around its centre (5.3 MiB). */
  VolumeType::Pointer
  Ch2Slab();
  /** The paths, for families that read more (e.g. the AAL atlas). */
  std::string sharedData, mricronData;

private:
  VolumeType::Pointer m_CtHalf, m_Ch2Slab;
};

/** The part of `volume` in `region` (its index and geometry kept), disconnected from the pipeline. */
VolumeType::Pointer
Crop(const VolumeType * volume, const VolumeType::RegionType & region);

/** Writes arrays, grids and case files into the vector folder; keeps the total under the travel budget. */
class VectorWriter
{
public:
  explicit VectorWriter(std::string folder);
  /** `<name>.f32` and `<name>.grid`. */
  void
  Volume(const std::string & name, const VolumeType * volume);
  /** The shared inputs, written once however many families use them: "ct-half" (VectorSources::CtHalf()) and
   * "ch2-slab" (VectorSources::Ch2Slab()). Returns the name to put in a case file. */
  std::string
  SharedVolume(const std::string & name, const VolumeType * volume);
  void
  Floats(const std::string & name, const float * data, std::size_t count);
  void
  Bytes(const std::string & name, const std::uint8_t * data, std::size_t count);
  void
  Words(const std::string & name, const std::uint32_t * data, std::size_t count);
  void
  Doubles(const std::string & name, const double * data, std::size_t count);
  /** `<name>.case` with the given key=value lines. */
  void
  Case(const std::string & name, const std::map<std::string, std::string> & values);
  std::size_t
  BytesWritten() const
  {
    return m_Bytes;
  }
  const std::string &
  Folder() const
  {
    return m_Folder;
  }

private:
  void
                        Raw(const std::string & file, const void * data, std::size_t bytes);
  std::string           m_Folder;
  std::size_t           m_Bytes = 0;
  std::set<std::string> m_Shared;
};

/** Milliseconds `work` takes (the median of `runs` runs), for a case's cpu_ms. */
double
MedianMilliseconds(const std::function<void()> & work, int runs = 3);
/** "%.17g" of a number, for case files (read back exactly). */
std::string
Exact(double value);

using VectorMaker = void (*)(VectorSources &, VectorWriter &);
bool
RegisterVectorMaker(const char * family, VectorMaker maker);
const std::map<std::string, VectorMaker> &
VectorMakers();
} // namespace obscura::device

#define OBSCURA_DEVICE_VECTORS(family, maker)                                                                          \
  static const bool obscuraVectorsRegistered_##maker = ::obscura::device::RegisterVectorMaker(family, maker)
#endif
