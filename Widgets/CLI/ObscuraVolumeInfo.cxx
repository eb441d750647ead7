// SPDX-License-Identifier: BSD-3-Clause
/** \file
 * \brief ObscuraVolumeInfo: reads a volume as every Obscura module reads it and reports its geometry and
 * intensity range as return parameters and as a table on stdout, optionally writing the volume as read (a DICOM
 * study to NRRD, say).
 *
 * It is also the smallest complete example of the module host contract (obscura::Module). */
#include "ObscuraVolumeInfoDescription.h"
#include "obscuraModule.h"
#include "obscuraVolumeIO.h"

#include "itkImageRegionConstIterator.h"

#include <algorithm>
#include <cstdio>
#include <limits>
#include <string>

namespace
{
struct IntensityStatistics
{
  double minimum = std::numeric_limits<double>::infinity();
  double maximum = -std::numeric_limits<double>::infinity();
  double mean = 0.0;
};

/** One pass in a fixed order, so the mean is the same bit for bit for every thread count. Each x line is summed
 * on its own before it joins the total, which keeps the rounding error of a 10^7-voxel sum near that of a 10^5
 * one; no cancellation arises beyond that of the data itself. */
IntensityStatistics
ComputeStatistics(const obscura::VolumeType * image, obscura::ProgressReporter & progress)
{
  const auto                                         region = image->GetBufferedRegion();
  const auto                                         size = region.GetSize();
  IntensityStatistics                                statistics;
  double                                             total = 0.0;
  itk::ImageRegionConstIterator<obscura::VolumeType> it(image, region);
  const itk::SizeValueType                           lines = size[1] * size[2];
  for (itk::SizeValueType line = 0; line < lines; ++line)
  {
    double lineSum = 0.0;
    for (itk::SizeValueType x = 0; x < size[0]; ++x, ++it)
    {
      const double value = it.Get();
      statistics.minimum = std::min(statistics.minimum, value);
      statistics.maximum = std::max(statistics.maximum, value);
      lineSum += value;
    }
    total += lineSum;
    progress.Update(static_cast<double>(line + 1) / static_cast<double>(lines));
  }
  statistics.mean = total / static_cast<double>(region.GetNumberOfPixels());
  return statistics;
}

/** A vector's components joined by " x " (sizes, spacings) or ", " (a point), in %g: for reading, where the return
 * parameters keep every digit. */
template <typename V>
std::string
Joined(const V & values, const char * separator)
{
  std::string text;
  for (unsigned int i = 0; i < V::Dimension; ++i)
  {
    char value[32];
    std::snprintf(value, sizeof(value), "%g", static_cast<double>(values[i]));
    text += (i ? separator : "") + std::string(value);
  }
  return text;
}

/** The geometry and statistics table a person reads on the terminal: the voxel range to a float's 7 digits (563.2,
 * not 563.200012), the mean, which is a double, to 9. */
std::string
Table(const std::string & input, const obscura::VolumeType * image, const IntensityStatistics & statistics)
{
  const auto &           size = image->GetLargestPossibleRegion().GetSize();
  const auto &           spacing = image->GetSpacing();
  itk::Vector<double, 3> extent;
  for (unsigned int i = 0; i < 3; ++i)
    extent[i] = static_cast<double>(size[i]) * spacing[i];
  char        numbers[96];
  std::string text = "Volume      " + input + "\n";
  text += "Dimensions  " + Joined(size, " x ") + " (" +
          std::to_string(image->GetLargestPossibleRegion().GetNumberOfPixels()) + " voxels)\n";
  text += "Spacing     " + Joined(spacing, " x ") + " mm\n";
  text += "Extent      " + Joined(extent, " x ") + " mm\n";
  text += "Origin      " + Joined(image->GetOrigin(), ", ") + " mm (LPS)\n";
  std::snprintf(numbers,
                sizeof(numbers),
                "Minimum     %.7g\nMaximum     %.7g\nMean        %.9g\n",
                statistics.minimum,
                statistics.maximum,
                statistics.mean);
  return text + numbers;
}
} // namespace

int
main(int argc, char ** argv)
{
  obscura::Module module("ObscuraVolumeInfo", kModuleDescription);
  std::string     input;
  std::string     output;
  std::string     seriesUID;
  module.Bind("inputVolume", input);
  // Positional as the description must have it (an image is indexed in the Execution Model), and optional;
  // --outputVolume is the same option by name, for people typing it.
  module.Bind("outputVolume", output, obscura::Module::Alias::LongFlagByName)->required(false);
  module.Bind("seriesUID", seriesUID);

  return module.Run(argc, argv, [&](obscura::Module & m) {
    if (!output.empty())
    {
      obscura::EnsureNotAnInput(output, { input });
      m.RegisterOutput(output);
    }
    m.Progress().Start("Reading", input);
    const obscura::VolumeType::Pointer image = obscura::ReadVolume(input, seriesUID);

    m.Progress().Start("Statistics", "Intensity range and mean");
    const IntensityStatistics statistics = ComputeStatistics(image, m.Progress());

    if (!output.empty())
    {
      m.Progress().Start("Writing", output);
      obscura::WriteImage(image.GetPointer(), output);
    }
    m.Results().Set("dimensions", image->GetLargestPossibleRegion().GetSize());
    m.Results().Set("spacing", image->GetSpacing());
    m.Results().Set("origin", image->GetOrigin());
    m.Results().Set("minimum", statistics.minimum);
    m.Results().Set("maximum", statistics.maximum);
    m.Results().Set("mean", statistics.mean);
    m.SetSummary(Table(input, image, statistics));
  });
}
