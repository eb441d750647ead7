// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraDicomStudy.h"
#include "obscuraDicomGeometry.h"

#include "obscuraError.h"
#include "obscuraFilterThreading.h"
#include "obscuraVolumeIO.h"

#include "gdcmDirectory.h"
#include "gdcmImageHelper.h"
#include "gdcmMediaStorage.h"
#include "gdcmReader.h"
#include "gdcmScanner.h"
#include "gdcmTrace.h"

#include "itkGDCMImageIO.h"
#include "itkImageFileReader.h"
#include "itkImageSeriesReader.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <iomanip>
#include <iostream>
#include <limits>
#include <map>
#include <sstream>
#include <sys/stat.h>
#include <sys/wait.h>
#include <fcntl.h>
#include <unistd.h>

namespace obscura
{
namespace
{
const gdcm::Tag kSeriesUID(0x0020, 0x000e);
const gdcm::Tag kModality(0x0008, 0x0060);
const gdcm::Tag kDescription(0x0008, 0x103e);
const gdcm::Tag kPosition(0x0020, 0x0032);
const gdcm::Tag kOrientation(0x0020, 0x0037);

/** Cosines written as DS carry about 6 digits; differences below this are the same orientation. */
constexpr double kOrientationTolerance = 1e-4;
/** Slices closer than this along the normal (mm) are at the same position: a grid finer than a micrometre is
 * refused as duplicates (the message says so). */
constexpr double kDuplicateTolerance = 1e-3;
/** Largest angle (degrees) between the slice stacking direction and the slice normal of a regular series. */
constexpr double kMaxTiltDegrees = 0.1;
/** Beyond these a series is refused rather than regularised: a steeper tilt is no gantry's (a sheared or
 * mislabelled stack), and a wider gap is missing slices or a second stack, not acquisition jitter. */
constexpr double kMaxRegularisedTiltDegrees = 30.0;
constexpr double kMaxGapOverMedian = 2.0;

using dicom::Cross;
using dicom::Dot;
using dicom::Normalized;
using dicom::Regularise;
using dicom::SeriesGeometry;
using dicom::Vec3;

/** What the reader needs to know about one file of the study. */
struct SliceTags
{
  bool                  hasPosition{ false };
  bool                  hasOrientation{ false };
  Vec3                  position{};
  std::array<double, 6> orientation{};
};

/** The listing and the per-file tags it was built from, so that reading a series scans the study once. */
struct StudyScan
{
  std::vector<DicomSeriesInfo>     series;
  std::map<std::string, SliceTags> slices;
};

std::string
Trim(const char * value)
{
  if (!value)
    return "";
  std::string s(value);
  const auto  last = s.find_last_not_of(std::string(" \t\r\n\0", 5));
  const auto  first = s.find_first_not_of(" \t\r\n");
  return last == std::string::npos ? "" : s.substr(first, last - first + 1);
}

/** Parses a backslash-separated DS value of exactly N numbers; false when it is missing or malformed. */
template <std::size_t N>
bool
ParseNumbers(const std::string & value, std::array<double, N> & out)
{
  std::istringstream in(value);
  std::string        item;
  std::size_t        n = 0;
  while (std::getline(in, item, '\\'))
  {
    if (n == N)
      return false;
    char * end = nullptr;
    out[n] = std::strtod(item.c_str(), &end);
    if (end == item.c_str() || !std::isfinite(out[n]))
      return false;
    ++n;
  }
  return n == N;
}

bool
SameOrientation(const std::array<double, 6> & a, const std::array<double, 6> & b)
{
  for (int i = 0; i < 6; ++i)
    if (std::abs(a[i] - b[i]) > kOrientationTolerance)
      return false;
  return true;
}

/** Reads only the file meta group (0002) of \a path: cheap, and safe on files that make gdcm's full parsers
 * abort (a DICOMDIR without offsets trips an assertion in gdcm::Scanner). False when it is no DICOM file. */
bool
ReadMediaStorage(const std::string & path, gdcm::MediaStorage & ms)
{
  gdcm::Reader reader;
  reader.SetFileName(path.c_str());
  if (!reader.ReadUpToTag(gdcm::Tag(0x0004, 0x0000)))
    return false;
  ms.SetFromFile(reader.GetFile());
  return true;
}

/** The folder to scan for \a path: the directory itself, or the one holding a DICOMDIR. */
std::string
StudyFolder(const std::string & path)
{
  struct stat st;
  if (::stat(path.c_str(), &st) != 0)
    throw Error(path, "no such file or directory");
  if (S_ISDIR(st.st_mode))
    return path;
  if (!IsDicomDir(path))
    throw Error(path, "is neither a directory nor a DICOMDIR");
  const auto slash = path.find_last_of('/');
  return slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr(0, slash));
}

/** Debian's GDCM is built with assertions on: some corrupt or truncated files make its parser abort() the whole
 * process instead of reporting an error. So every file of a study is first parsed completely (tags and pixel
 * data, and the image geometry as ITK's GDCM reader takes it) in a forked child; the child reports, file by file, that
 * it is about to read it and whether the read succeeded. A file the child died on, or could not read, is named in a
 * one-line error before the real reader, in this process, ever touches it. One fork per study; the files are then in
 * the page cache for the real read. GDCM reads truncated pixel data with only a warning ("Incomplete Pixel Data") and
 * pads it: the child catches that warning, so a truncated slice is refused too. The warnings then stay off in this
 * process. */
} // namespace

void
CheckDicomFilesParse(const std::vector<std::string> & files)
{
  int fds[2];
  if (files.empty() || ::pipe(fds) != 0)
    return;
  const pid_t child = ::fork();
  if (child < 0)
  {
    ::close(fds[0]);
    ::close(fds[1]);
    return; // no isolation possible: the readers below still run
  }
  if (child == 0)
  {
    ::close(fds[0]);
    const int devnull = ::open("/dev/null", O_WRONLY);
    if (devnull >= 0)
      ::dup2(devnull, 2); // GDCM's own diagnostics must not reach the user's terminal
    std::ostringstream warnings;
    gdcm::Trace::SetWarningStream(warnings);
    gdcm::Trace::WarningOn();
    for (std::uint32_t i = 0; i < files.size(); ++i)
    {
      unsigned char record[5];
      std::memcpy(record, &i, 4);
      if (::write(fds[1], record, 4) != 4)
        ::_exit(2);
      warnings.str("");
      gdcm::Reader reader;
      reader.SetFileName(files[i].c_str());
      const bool read = reader.Read();
      if (read && reader.GetFile().GetDataSet().FindDataElement(gdcm::Tag(0x7fe0, 0x0010)))
      {
        // The geometry as ITK's GDCM image IO reads it: these helpers assert on some missing elements (an RT Dose
        // without Number of Frames), which a parse alone does not touch.
        const gdcm::File & file = reader.GetFile();
        gdcm::ImageHelper::GetDimensionsValue(file);
        gdcm::ImageHelper::GetSpacingValue(file);
        gdcm::ImageHelper::GetOriginValue(file);
        gdcm::ImageHelper::GetDirectionCosinesValue(file);
        gdcm::ImageHelper::GetRescaleInterceptSlopeValue(file);
      }
      record[4] = !read ? 0 : (warnings.str().find("Incomplete Pixel Data") != std::string::npos ? 2 : 1);
      if (::write(fds[1], record + 4, 1) != 1)
        ::_exit(2);
    }
    ::_exit(0);
  }
  ::close(fds[1]);
  std::int64_t  current = -1;
  int           failure = 0; // 0: none, 1: unreadable, 2: truncated pixel data
  unsigned char buffer[5];
  std::size_t   have = 0;
  for (ssize_t n; (n = ::read(fds[0], buffer + have, (have < 4 ? 4 : 5) - have)) > 0;)
  {
    have += static_cast<std::size_t>(n);
    if (have == 4)
    {
      std::uint32_t i;
      std::memcpy(&i, buffer, 4);
      current = i;
    }
    else if (have == 5)
    {
      if (buffer[4] != 1)
      {
        failure = buffer[4] == 0 ? 1 : 2;
        break;
      }
      have = 0;
      current = -1;
    }
  }
  ::close(fds[0]);
  int status = 0;
  ::waitpid(child, &status, 0);
  gdcm::Trace::WarningOff();
  if (current >= 0 && (failure != 0 || !WIFEXITED(status) || WEXITSTATUS(status) != 0))
    throw Error(files[static_cast<std::size_t>(current)],
                failure == 2   ? "is truncated: its pixel data is incomplete"
                : failure == 1 ? "is corrupt or truncated: the DICOM parser cannot read it"
                               : "is corrupt or truncated: the DICOM parser aborts on it");
}

namespace
{
StudyScan
ScanStudy(const std::string & path)
{
  gdcm::Directory directory;
  directory.Load(StudyFolder(path), /*recursive=*/true);
  std::vector<std::string> files;
  for (const std::string & file : directory.GetFilenames())
  {
    gdcm::MediaStorage ms;
    if (ReadMediaStorage(file, ms) && ms != gdcm::MediaStorage::MediaStorageDirectoryStorage)
      files.push_back(file);
  }
  std::sort(files.begin(), files.end());

  CheckDicomFilesParse(files);
  gdcm::Scanner scanner;
  for (const gdcm::Tag & tag : { kSeriesUID, kModality, kDescription, kPosition, kOrientation })
    scanner.AddTag(tag);
  scanner.Scan(files);

  StudyScan                              scan;
  std::map<std::string, DicomSeriesInfo> byUID;
  for (const std::string & file : files)
  {
    // Not a key: gdcm could not parse it as DICOM. No series UID: not an image of a series.
    if (!scanner.IsKey(file.c_str()))
      continue;
    const std::string uid = Trim(scanner.GetValue(file.c_str(), kSeriesUID));
    if (uid.empty())
      continue;
    DicomSeriesInfo & info = byUID[uid];
    if (info.files.empty())
    {
      info.uid = uid;
      info.modality = Trim(scanner.GetValue(file.c_str(), kModality));
      info.description = Trim(scanner.GetValue(file.c_str(), kDescription));
    }
    info.files.push_back(file);
    SliceTags & tags = scan.slices[file];
    tags.hasPosition = ParseNumbers(Trim(scanner.GetValue(file.c_str(), kPosition)), tags.position);
    tags.hasOrientation = ParseNumbers(Trim(scanner.GetValue(file.c_str(), kOrientation)), tags.orientation);
  }
  if (byUID.empty())
    throw Error(path, "no DICOM images found");

  for (auto & [uid, info] : byUID)
  {
    info.sliceCount = static_cast<int>(info.files.size());
    const SliceTags & first = scan.slices[info.files.front()];
    info.hasGeometry = true;
    info.singleOrientation = true;
    for (const std::string & file : info.files)
    {
      const SliceTags & tags = scan.slices[file];
      info.hasGeometry = info.hasGeometry && tags.hasPosition && tags.hasOrientation;
      info.singleOrientation = info.singleOrientation && SameOrientation(tags.orientation, first.orientation);
    }
    info.singleOrientation = info.singleOrientation && info.hasGeometry;
    scan.series.push_back(std::move(info));
  }
  return scan;
}

const DicomSeriesInfo &
ChooseSeries(const StudyScan & scan, const std::string & path, const std::string & uid)
{
  if (!uid.empty())
  {
    for (const DicomSeriesInfo & info : scan.series)
      if (info.uid == uid)
        return info;
    std::string available;
    for (const DicomSeriesInfo & info : scan.series)
      available += (available.empty() ? "" : ", ") + info.uid + " (" + info.modality + ", " +
                   std::to_string(info.sliceCount) + " slices)";
    throw Error(path, "no series with UID " + uid + "; available: " + available);
  }
  const DicomSeriesInfo * best = nullptr;
  // scan.series is sorted by UID, so '>' keeps the smallest UID among equally large series.
  for (const DicomSeriesInfo & info : scan.series)
    if (info.singleOrientation && (!best || info.sliceCount > best->sliceCount))
      best = &info;
  if (!best)
    throw Error(path,
                "none of its " + std::to_string(scan.series.size()) +
                  " series has image geometry with a single orientation (ImagePositionPatient and "
                  "ImageOrientationPatient); pass a series UID to see why");
  return *best;
}

SeriesGeometry
ValidateGeometry(const DicomSeriesInfo & info, const StudyScan & scan, const std::string & path)
{
  const std::string subject = path + ": series " + info.uid;
  if (info.sliceCount < 2)
    throw Error(subject, "has only one slice; a volume needs at least 2");
  if (!info.hasGeometry)
    throw Error(subject, "has no image geometry (ImagePositionPatient/ImageOrientationPatient missing)");
  if (!info.singleOrientation)
    throw Error(subject, "mixes slice orientations (a localizer or several stacks); not a single volume");

  SeriesGeometry                g;
  const std::array<double, 6> & o = scan.slices.at(info.files.front()).orientation;
  g.row = Normalized({ o[0], o[1], o[2] });
  g.column = Normalized({ o[3], o[4], o[5] });
  g.normal = Normalized(Cross(g.row, g.column));

  std::vector<std::pair<double, std::string>> along;
  for (const std::string & file : info.files)
    along.emplace_back(Dot(scan.slices.at(file).position, g.normal), file);
  std::sort(along.begin(), along.end());

  std::vector<double> gaps;
  for (std::size_t i = 1; i < along.size(); ++i)
    gaps.push_back(along[i].first - along[i - 1].first);
  const auto duplicates = std::count_if(gaps.begin(), gaps.end(), [](double gap) { return gap < kDuplicateTolerance; });
  if (duplicates > 0)
    throw Error(subject,
                "has " + std::to_string(duplicates) +
                  " duplicate slice positions (closer than 0.001 mm along the normal: several acquisitions in one "
                  "series?)");

  std::vector<double> sorted = gaps;
  std::sort(sorted.begin(), sorted.end());
  // Lower median for an even count: one of the gaps actually present in the series.
  g.sliceSpacing = sorted[(sorted.size() - 1) / 2];
  g.gapMin = sorted.front();
  g.gapMax = sorted.back();

  for (const auto & entry : along)
  {
    g.sortedFiles.push_back(entry.second);
    g.positions.push_back(scan.slices.at(entry.second).position);
  }
  const Vec3 & first = g.positions.front();
  g.tiltDegrees = 0.0;
  g.largestDisplacement = 0.0;
  for (std::size_t k = 0; k < g.positions.size(); ++k)
  {
    const Vec3 & p = g.positions[k];
    const Vec3   offset{ p[0] - first[0], p[1] - first[1], p[2] - first[2] };
    const double normalPart = Dot(offset, g.normal);
    const double inPlane = std::hypot(Dot(offset, g.row), Dot(offset, g.column)); // no cancellation
    g.tiltDegrees = std::max(g.tiltDegrees, std::atan2(inPlane, std::abs(normalPart)) * 180.0 / M_PI);
    // Where a reader that stacks the slices at the median gap would put this slice.
    const double stacked = static_cast<double>(k) * g.sliceSpacing;
    const Vec3   error{ offset[0] - stacked * g.normal[0],
                      offset[1] - stacked * g.normal[1],
                      offset[2] - stacked * g.normal[2] };
    g.largestDisplacement = std::max(g.largestDisplacement, std::sqrt(Dot(error, error)));
  }

  if (g.tiltDegrees > kMaxRegularisedTiltDegrees)
  {
    std::ostringstream msg;
    msg << "slice positions are " << g.tiltDegrees
        << " degrees off the slice normal (gantry tilt or sheared stack), beyond the " << kMaxRegularisedTiltDegrees
        << " degrees that are regularised";
    throw Error(subject, msg.str());
  }
  const double tolerance = std::max(0.01, 0.01 * g.sliceSpacing);
  if (g.gapMax > kMaxGapOverMedian * g.sliceSpacing + tolerance)
  {
    std::ostringstream msg;
    msg << "has irregular slice spacing (gaps min " << g.gapMin << ", median " << g.sliceSpacing << ", max " << g.gapMax
        << " mm): a gap over twice the median (missing slices or a second stack?) is not regularised; "
        << "choose another series or resample it explicitly";
    throw Error(subject, msg.str());
  }
  g.regular = g.tiltDegrees <= kMaxTiltDegrees && g.gapMax - g.sliceSpacing <= tolerance &&
              g.sliceSpacing - g.gapMin <= tolerance;
  return g;
}

} // namespace

bool
IsDicomFile(const std::string & path)
{
  gdcm::Reader reader;
  reader.SetFileName(path.c_str());
  return reader.CanRead();
}

bool
IsDicomDir(const std::string & path)
{
  gdcm::MediaStorage ms;
  return ReadMediaStorage(path, ms) && ms == gdcm::MediaStorage::MediaStorageDirectoryStorage;
}

std::vector<DicomSeriesInfo>
ListDicomSeries(const std::string & path)
{
  return ScanStudy(path).series;
}

VolumeType::Pointer
ReadDicomSeries(const std::string & path, const std::string & uid, VolumeReadNotes * notes)
{
  const StudyScan         scan = ScanStudy(path);
  const DicomSeriesInfo & info = ChooseSeries(scan, path, uid);
  const SeriesGeometry    g = ValidateGeometry(info, scan, path);
  const std::string       subject = path + ": series " + info.uid;

  auto reader = itk::ImageSeriesReader<VolumeType>::New();
  reader->SetImageIO(itk::GDCMImageIO::New());
  reader->SetFileNames(g.sortedFiles);
  // The spacing is checked above; ITK's own check would print a warning for every series regularised here.
  reader->SetSpacingWarningRelThreshold(std::numeric_limits<double>::max());
  try
  {
    reader->Update();
  }
  catch (const itk::ExceptionObject & e)
  {
    throw Error(subject, "cannot read voxels: " + ItkErrorLine(e));
  }
  VolumeType::Pointer volume = reader->GetOutput();

  if (notes)
  {
    notes->tiltDegrees = g.tiltDegrees;
    notes->gapMin = g.gapMin;
    notes->gapMedian = g.sliceSpacing;
    notes->gapMax = g.gapMax;
    notes->largestDisplacementMm = g.largestDisplacement;
  }
  if (!g.regular)
  {
    VolumeType::Pointer regular = Regularise(volume, g);
    const auto &        size = regular->GetLargestPossibleRegion().GetSize();
    std::ostringstream  notice;
    notice << std::fixed << std::setprecision(2) << subject << ": regularised (tilt " << g.tiltDegrees
           << " degrees, gaps min " << g.gapMin << ", median " << g.sliceSpacing << ", max " << g.gapMax
           << " mm; largest voxel displacement " << g.largestDisplacement << " mm): resampled linearly onto " << size[0]
           << "x" << size[1] << "x" << size[2] << " voxels, " << g.sliceSpacing << " mm apart along the slice normal";
    std::cerr << notice.str() << "\n";
    if (notes)
    {
      notes->regularised = true;
      notes->notice = notice.str();
    }
    return regular;
  }

  // The geometry validated above is the one the volume gets; ITK's series reader would derive it from the
  // first and last slices only.
  VolumeType::PointType     origin;
  VolumeType::SpacingType   spacing = volume->GetSpacing();
  VolumeType::DirectionType direction;
  for (unsigned int i = 0; i < 3; ++i)
  {
    origin[i] = g.positions.front()[i];
    direction[i][0] = g.row[i];
    direction[i][1] = g.column[i];
    direction[i][2] = g.normal[i];
  }
  spacing[2] = g.sliceSpacing;
  volume->SetOrigin(origin);
  volume->SetSpacing(spacing);
  volume->SetDirection(direction);
  return volume;
}

VolumeType::Pointer
ReadDicomFile(const std::string & path)
{
  struct stat st;
  if (::stat(path.c_str(), &st) != 0)
    throw Error(path, "no such file or directory");
  if (!IsDicomFile(path))
    throw Error(path, "is not a DICOM file");
  CheckDicomFilesParse({ path });
  auto reader = itk::ImageFileReader<VolumeType>::New();
  reader->SetImageIO(itk::GDCMImageIO::New());
  reader->SetFileName(path);
  try
  {
    reader->Update();
  }
  catch (const itk::ExceptionObject & e)
  {
    throw Error(path, "cannot read DICOM image: " + ItkErrorLine(e));
  }
  return reader->GetOutput();
}
} // namespace obscura
