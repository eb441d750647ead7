// SPDX-License-Identifier: BSD-3-Clause
/** \file
 * \brief ObscuraMakeDeviceVectors OUTDIR [FAMILY...]: the kernel check's test vectors, made by the production CPU
 * path on real data (CT_AVM at half resolution, ch2better slices). Without the data it writes OUTDIR/MISSING-DATA
 * (the check then skips) and exits 77. The folder stays under 60 MiB, so it travels to the GPU machine. A complete
 * run ends with OUTDIR/STAMP: the kernel sources' checksum of this build (obscuraKernelStamp.h) and the commit that
 * made them (OBSCURA_SOURCE_COMMIT, else `git describe` of the source tree), which the check compares with its
 * own; a run of some families keeps a matching STAMP and removes any other. */
#include "obscuraDeviceVectors.h"
#include "obscuraKernelStamp.h"
#include "obscuraTestData.h"
#include "obscuraVolumeIO.h"

#include "itkMultiThreaderBase.h"
#include "itkShrinkImageFilter.h"
#include "itkRegionOfInterestImageFilter.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <numeric>
#include <stdexcept>

namespace obscura::device
{
constexpr std::size_t kTravelBudget = 60u << 20;

VectorSources::VectorSources(std::string shared, std::string mricron)
  : sharedData(std::move(shared))
  , mricronData(std::move(mricron))
{}

VolumeType::Pointer
VectorSources::CtHalf()
{
  if (!m_CtHalf)
  {
    auto shrink = itk::ShrinkImageFilter<VolumeType, VolumeType>::New();
    shrink->SetInput(ReadVolume(sharedData + "/CT_AVM.nii.gz"));
    shrink->SetShrinkFactors(2);
    shrink->Update();
    m_CtHalf = shrink->GetOutput();
    m_CtHalf->DisconnectPipeline();
  }
  return m_CtHalf;
}

VolumeType::Pointer
VectorSources::Ch2Slab()
{
  if (!m_Ch2Slab)
  {
    const VolumeType::Pointer ch2 = ReadVolume(mricronData + "/ch2better.nii.gz");
    auto                      region = ch2->GetLargestPossibleRegion();
    const auto                depth = region.GetSize(2);
    region.SetIndex(2, region.GetIndex(2) + static_cast<itk::IndexValueType>(depth / 2 - 6));
    region.SetSize(2, 12);
    m_Ch2Slab = Crop(ch2, region);
  }
  return m_Ch2Slab;
}

VolumeType::Pointer
Crop(const VolumeType * volume, const VolumeType::RegionType & region)
{
  auto roi = itk::RegionOfInterestImageFilter<VolumeType, VolumeType>::New();
  roi->SetInput(volume);
  roi->SetRegionOfInterest(region);
  roi->Update();
  VolumeType::Pointer crop = roi->GetOutput();
  crop->DisconnectPipeline();
  return crop;
}

VectorWriter::VectorWriter(std::string folder)
  : m_Folder(std::move(folder))
{
  std::filesystem::create_directories(m_Folder);
}

void
VectorWriter::Raw(const std::string & file, const void * data, std::size_t bytes)
{
  m_Bytes += bytes;
  if (m_Bytes > kTravelBudget)
    throw std::runtime_error(file + ": the vectors would exceed the 60 MiB the GPU machine takes");
  std::ofstream out(m_Folder + "/" + file, std::ios::binary);
  out.write(static_cast<const char *>(data), static_cast<std::streamsize>(bytes));
  if (!out)
    throw std::runtime_error(m_Folder + "/" + file + ": cannot write");
}

void
VectorWriter::Volume(const std::string & name, const VolumeType * v)
{
  Floats(name, v->GetBufferPointer(), v->GetLargestPossibleRegion().GetNumberOfPixels());
  std::ofstream g(m_Folder + "/" + name + ".grid");
  const auto    size = v->GetLargestPossibleRegion().GetSize();
  g.precision(17);
  g << "extent " << size[0] << " " << size[1] << " " << size[2] << "\nspacing " << v->GetSpacing()[0] << " "
    << v->GetSpacing()[1] << " " << v->GetSpacing()[2] << "\norigin " << v->GetOrigin()[0] << " " << v->GetOrigin()[1]
    << " " << v->GetOrigin()[2] << "\ndirection";
  for (unsigned i = 0; i < 3; ++i)
    for (unsigned j = 0; j < 3; ++j)
      g << " " << v->GetDirection()[i][j];
  g << "\n";
}

std::string
VectorWriter::SharedVolume(const std::string & name, const VolumeType * volume)
{
  if (m_Shared.insert(name).second)
    Volume(name, volume);
  return name;
}

void
VectorWriter::Floats(const std::string & name, const float * data, std::size_t count)
{
  Raw(name + ".f32", data, count * sizeof(float));
}
void
VectorWriter::Bytes(const std::string & name, const std::uint8_t * data, std::size_t count)
{
  Raw(name + ".u8", data, count);
}
void
VectorWriter::Words(const std::string & name, const std::uint32_t * data, std::size_t count)
{
  Raw(name + ".u32", data, count * sizeof(std::uint32_t));
}
void
VectorWriter::Doubles(const std::string & name, const double * data, std::size_t count)
{
  Raw(name + ".f64", data, count * sizeof(double));
}

void
VectorWriter::Case(const std::string & name, const std::map<std::string, std::string> & values)
{
  std::ofstream out(m_Folder + "/" + name + ".case");
  for (const auto & [k, v] : values)
    out << k << "=" << v << "\n";
  if (!out)
    throw std::runtime_error(m_Folder + "/" + name + ".case: cannot write");
}

double
MedianMilliseconds(const std::function<void()> & work, int runs)
{
  std::vector<double> ms;
  for (int r = 0; r < runs; ++r)
  {
    const auto start = std::chrono::steady_clock::now();
    work();
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
  }
  std::sort(ms.begin(), ms.end());
  return ms[ms.size() / 2];
}

std::string
Exact(double value)
{
  char text[40];
  std::snprintf(text, sizeof text, "%.17g", value);
  return text;
}

static std::map<std::string, VectorMaker> &
Makers()
{
  static std::map<std::string, VectorMaker> makers;
  return makers;
}

bool
RegisterVectorMaker(const char * family, VectorMaker maker)
{
  Makers()[family] = maker;
  return true;
}

const std::map<std::string, VectorMaker> &
VectorMakers()
{
  return Makers();
}
/** What made these vectors: OBSCURA_SOURCE_COMMIT (./obscura sets it), else `git describe` of the source tree. */
std::string
SourceCommit()
{
  if (const char * commit = std::getenv("OBSCURA_SOURCE_COMMIT"); commit && *commit)
    return commit;
  const std::string command = "git -C '" + std::string(obscura_test::kConfiguredSourceDir) +
                              "' describe --always --dirty --abbrev=12 2>/dev/null";
  std::string text;
  if (FILE * pipe = popen(command.c_str(), "r"))
  {
    char buffer[128];
    while (std::fgets(buffer, sizeof buffer, pipe))
      text += buffer;
    pclose(pipe);
  }
  text.erase(text.find_last_not_of(" \n") + 1);
  return text.empty() ? "unknown" : text;
}

/** After a complete run, STAMP names this build's kernels; a partial run keeps a STAMP only when it names them
 * too (the other families were made by the same kernels), else removes it so that the check refuses the folder. */
void
Stamp(const std::string & folder, bool complete)
{
  const std::string path = folder + "/STAMP", checksum = obscura::KernelSourceChecksum();
  if (!complete)
  {
    std::ifstream old(path);
    std::string   line;
    bool          same = false;
    while (std::getline(old, line))
      same = same || line == "kernels=" + checksum;
    if (!same)
      std::filesystem::remove(path);
    return;
  }
  {
    std::ofstream out(path + ".partial");
    out << "kernels=" << checksum << "\ncommit=" << SourceCommit() << "\n";
    if (!out)
      throw std::runtime_error(path + ": cannot write");
  }
  std::filesystem::rename(path + ".partial", path);
}
} // namespace obscura::device

int
main(int argc, char ** argv)
{
  using namespace obscura::device;
  if (argc < 2)
  {
    std::cerr << "usage: ObscuraMakeDeviceVectors OUTDIR [FAMILY...]\n";
    return 2;
  }
  const std::string folder = argv[1];
  std::filesystem::create_directories(folder);
  std::filesystem::remove(folder + "/MISSING-DATA");
  if (argc == 2)
    std::filesystem::remove(folder + "/STAMP"); // an interrupted run leaves none: the check refuses the folder
  const std::string ct = obscura_test::kSharedData + "/CT_AVM.nii.gz",
                    ch2 = obscura_test::kMricronData + "/ch2better.nii.gz";
  for (const std::string & needed : { ct, ch2 })
    if (!obscura_test::FileExists(needed))
    {
      std::ofstream(folder + "/MISSING-DATA") << needed << ": not on this machine; the kernel checks skip\n";
      std::cout << "SKIP: " << needed << " is absent\n";
      return 77;
    }
  // The references are made on 2 threads, as the benchmarks run; every CPU path is thread-count independent.
  itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(2);
  VectorSources sources(obscura_test::kSharedData, obscura_test::kMricronData);
  VectorWriter  writer(folder);
  try
  {
    for (const auto & [family, maker] : VectorMakers())
    {
      if (argc > 2 && std::find(argv + 2, argv + argc, family) == argv + argc)
        continue;
      const std::size_t before = writer.BytesWritten();
      maker(sources, writer);
      std::cout << family << ": " << (writer.BytesWritten() - before) / 1024 << " KiB\n";
    }
  }
  catch (const std::exception & e)
  {
    std::cerr << "ObscuraMakeDeviceVectors: " << e.what() << "\n";
    return 1;
  }
  try
  {
    Stamp(folder, argc == 2);
  }
  catch (const std::exception & e)
  {
    std::cerr << "ObscuraMakeDeviceVectors: " << e.what() << "\n";
    return 1;
  }
  std::cout << "total " << writer.BytesWritten() / 1024 << " KiB in " << folder << "\n";
  return 0;
}
