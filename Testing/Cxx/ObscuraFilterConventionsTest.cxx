// SPDX-License-Identifier: BSD-3-Clause
// obscura-test-links: ObscuraCh3VisibilityChannel ObscuraCh5Obscurances ObscuraCh6VolumetricAO ObscuraCh7SpatialImportance
// Every Obscura ITK filter behaves like an ITK filter, checked as ITK's own tests check
// theirs (itkTestingMacros.h): class names and PrintSelf, Set/Get round trips, every setter calls Modified(), the
// filter's number of work units is the one its loops (and the engines it calls) run with, and gives the same bytes for
// 1, 3 and 7 work units, progress is reported during the run and reaches 1, and AbortGenerateData stops a run with
// itk::ProcessAborted.
#include "itkBoxMeanVarianceImageFilter.h"
#include "itkBoxMinimumMaximumImageFilter.h"
#include "itkClampedGaussianImageFilter.h"
#include "itkCommand.h"
#include "itkObscuranceSaliencyImageFilter.h"
#include "itkPlatformMultiThreader.h"
#include "itkPoolMultiThreader.h"
#include "itkSpatialImportanceImageFilter.h"
#include "itkTestingMacros.h"
#include "itkVisibilityChannelImageFilter.h"
#include "itkVolumetricAmbientOcclusionImageFilter.h"
#include "itkVolumetricObscuranceImageFilter.h"
#include "itkVoxelVisibilityImageFilter.h"
#include "obscuraTestVolumes.h"
#include <gtest/gtest.h>
#include <cmath>
#include <cstring>
#include <functional>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <vector>

using obscura::VolumeType;
using obscura_test::MakeClassification;
using obscura_test::MakeVolume;

namespace
{
/** A threader that records, for every loop run on it, the number of work units it was split into: what the loop
 * actually ran with, whoever set it (the filter, ImageSource, or an engine given the filter). On ITK's pool threader
 * (a host's default, which reports progress per chunk) or its platform threader (threads created and joined per
 * loop), whose hand-over ThreadSanitizer follows: the pool's futures wait in uninstrumented libstdc++ code. */
template <typename TThreader>
class RecordingThreaderOn : public TThreader
{
public:
  using Self = RecordingThreaderOn;
  using Superclass = TThreader;
  using Pointer = itk::SmartPointer<Self>;
  using typename Superclass::ArrayThreadingFunctorType;
  using typename Superclass::ThreadingFunctorType;
  itkNewMacro(Self);
  itkTypeMacro(RecordingThreaderOn, TThreader);

  void
  ParallelizeArray(itk::SizeValueType first, itk::SizeValueType last, ArrayThreadingFunctorType f,
                   itk::ProcessObject * filter) override
  {
    m_WorkUnits.push_back(this->GetNumberOfWorkUnits());
    Superclass::ParallelizeArray(first, last, std::move(f), filter);
  }
  void
  ParallelizeImageRegion(unsigned int dimension, const itk::IndexValueType index[], const itk::SizeValueType size[],
                         ThreadingFunctorType f, itk::ProcessObject * filter) override
  {
    m_WorkUnits.push_back(this->GetNumberOfWorkUnits());
    Superclass::ParallelizeImageRegion(dimension, index, size, std::move(f), filter);
  }
  std::vector<itk::ThreadIdType> m_WorkUnits;

protected:
  RecordingThreaderOn() = default;
  ~RecordingThreaderOn() override = default;
};
using RecordingThreader = RecordingThreaderOn<itk::PoolMultiThreader>;
using JoiningRecordingThreader = RecordingThreaderOn<itk::PlatformMultiThreader>;

/** The bytes of every output image of \p filter that holds data. */
std::vector<std::vector<char>>
OutputBytes(itk::ProcessObject * filter)
{
  std::vector<std::vector<char>> bytes;
  auto                           add = [&](const auto * image) {
    if (!image)
      return false;
    const std::size_t n = image->GetBufferedRegion().GetNumberOfPixels() * sizeof(*image->GetBufferPointer());
    const char *      p = reinterpret_cast<const char *>(image->GetBufferPointer());
    bytes.emplace_back(p, p + n);
    return true;
  };
  for (unsigned i = 0; i < filter->GetNumberOfIndexedOutputs(); ++i)
  {
    itk::DataObject * o = filter->GetOutputs()[i];
    add(dynamic_cast<const VolumeType *>(o)) || add(dynamic_cast<const obscura::AccumulatorImageType *>(o)) ||
      add(dynamic_cast<const obscura::RGBVolumeType *>(o));
  }
  return bytes;
}

/** A filter under test: how to make it on its input, ready to Update. */
struct Case
{
  std::string                                  name;
  std::function<itk::ProcessObject::Pointer()> make;
};

VolumeType::Pointer
TestVolume()
{
  // 21 = 3 * 7 slices, rows and columns: 1, 3 and 7 work units all split the loops evenly.
  std::mt19937                          rng(7);
  std::uniform_real_distribution<float> noise(0.0f, 0.2f);
  return MakeVolume(21, 21, 21, 1.0, [&](int x, int y, int z) {
    const double r = std::sqrt((x - 10.0) * (x - 10.0) + (y - 9.0) * (y - 9.0) + (z - 11.0) * (z - 11.0));
    return (r < 6.0 ? 0.8f : 0.1f) + std::round(noise(rng) * 10.0f) / 10.0f;
  });
}
obscura::Classification
TestClassification()
{
  return MakeClassification(
    0.0, 1.0, 64, [](double s) { return float(s > 0.5 ? 0.6 : 0.02); }, 1.0f, 0.5f, 0.25f);
}

std::vector<Case>
Cases()
{
  static VolumeType::Pointer volume = TestVolume();
  const VolumeType *         v = volume;
  std::vector<Case>          cases;
  cases.push_back({ "ClampedGaussian", [v] {
                     auto f = itk::ClampedGaussianImageFilter<VolumeType>::New();
                     f->SetInput(v);
                     f->SetRadius(2);
                     return itk::ProcessObject::Pointer(f.GetPointer());
                   } });
  cases.push_back({ "SpatialImportance", [v] {
                     auto f = itk::SpatialImportanceImageFilter<VolumeType>::New();
                     f->SetInput(v);
                     f->SetRadius(3);
                     return itk::ProcessObject::Pointer(f.GetPointer());
                   } });
  cases.push_back({ "BoxMeanVariance", [v] {
                     auto f = itk::BoxMeanVarianceImageFilter<VolumeType>::New();
                     f->SetInput(v);
                     f->SetRadius(2);
                     return itk::ProcessObject::Pointer(f.GetPointer());
                   } });
  cases.push_back({ "BoxMinimumMaximum", [v] {
                     auto f = itk::BoxMinimumMaximumImageFilter<VolumeType>::New();
                     f->SetInput(v);
                     f->SetRadius(2);
                     return itk::ProcessObject::Pointer(f.GetPointer());
                   } });
  for (auto method : { itk::VolumetricAmbientOcclusionEnums::Method::CDFReconstruction,
                       itk::VolumetricAmbientOcclusionEnums::Method::GaussianCDF,
                       itk::VolumetricAmbientOcclusionEnums::Method::Exact })
  {
    std::ostringstream name;
    name << "VolumetricAmbientOcclusion" << method;
    cases.push_back({ name.str(), [v, method] {
                       auto f = itk::VolumetricAmbientOcclusionImageFilter<VolumeType>::New();
                       f->SetInput(v);
                       f->SetRadius(2);
                       f->SetMethod(method);
                       return itk::ProcessObject::Pointer(f.GetPointer());
                     } });
  }
  cases.push_back({ "VoxelVisibility", [v] {
                     auto f = itk::VoxelVisibilityImageFilter<>::New();
                     f->SetInput(v);
                     f->SetClassification(TestClassification());
                     itk::Vector<double, 3> d;
                     d[0] = 0.3;
                     d[1] = -0.2;
                     d[2] = 1.0;
                     f->SetViewDirection(d);
                     return itk::ProcessObject::Pointer(f.GetPointer());
                   } });
  cases.push_back({ "VisibilityChannel", [v] {
                     auto f = itk::VisibilityChannelImageFilter<>::New();
                     f->SetInput(v);
                     f->SetClassification(TestClassification());
                     f->SetNumberOfViewpoints(12);
                     f->ComputeAmbientOcclusionOn();
                     f->ComputeViewpointInformationOn();
                     return itk::ProcessObject::Pointer(f.GetPointer());
                   } });
  cases.push_back({ "VolumetricObscurance", [v] {
                     auto f = itk::VolumetricObscuranceImageFilter<>::New();
                     f->SetInput(v);
                     f->SetClassification(TestClassification());
                     f->SetNumberOfDirections(12);
                     f->SetMaximumDistance(6.0);
                     f->ColorBleedingOn();
                     return itk::ProcessObject::Pointer(f.GetPointer());
                   } });
  cases.push_back({ "ObscuranceSaliency", [v] {
                     auto f = itk::ObscuranceSaliencyImageFilter<>::New();
                     f->SetInput(v);
                     return itk::ProcessObject::Pointer(f.GetPointer());
                   } });
  return cases;
}

/** Runs \p call and tells whether it increased \p object's modification time. */
template <class TObject, class F>
bool
Modifies(TObject * object, F && call)
{
  const itk::ModifiedTimeType before = object->GetMTime();
  call();
  return object->GetMTime() > before;
}

// ITK's testing macros return EXIT_FAILURE from the enclosing function: each group runs in a function of its own.

int
ExerciseSeparable()
{
  using Gaussian = itk::ClampedGaussianImageFilter<VolumeType>;
  auto gaussian = Gaussian::New();
  ITK_EXERCISE_BASIC_OBJECT_METHODS(gaussian, ClampedGaussianImageFilter, SeparableNeighborhoodImageFilter);
  Gaussian::RadiusType radius;
  radius[0] = 1;
  radius[1] = 2;
  radius[2] = 3;
  gaussian->SetRadius(radius);
  ITK_TEST_SET_GET_VALUE(radius, gaussian->GetRadius());
  gaussian->SetRadius(4);
  radius.Fill(4);
  ITK_TEST_SET_GET_VALUE(radius, gaussian->GetRadius());
  gaussian->SetRadiusInMillimetres(2.5);
  ITK_TEST_SET_GET_VALUE(2.5, gaussian->GetRadiusInMillimetres());

  auto importance = itk::SpatialImportanceImageFilter<VolumeType>::New();
  ITK_EXERCISE_BASIC_OBJECT_METHODS(importance, SpatialImportanceImageFilter, ClampedGaussianImageFilter);

  auto moments = itk::BoxMeanVarianceImageFilter<VolumeType>::New();
  ITK_EXERCISE_BASIC_OBJECT_METHODS(moments, BoxMeanVarianceImageFilter, SeparableNeighborhoodImageFilter);
  ITK_TEST_SET_GET_BOOLEAN(moments, ComputeVariance, true);

  auto minmax = itk::BoxMinimumMaximumImageFilter<VolumeType>::New();
  ITK_EXERCISE_BASIC_OBJECT_METHODS(minmax, BoxMinimumMaximumImageFilter, SeparableNeighborhoodImageFilter);

  using AO = itk::VolumetricAmbientOcclusionImageFilter<VolumeType>;
  auto ao = AO::New();
  ITK_EXERCISE_BASIC_OBJECT_METHODS(ao, VolumetricAmbientOcclusionImageFilter, SeparableNeighborhoodImageFilter);
  for (auto m : { AO::Method::GaussianCDF, AO::Method::Chebyshev, AO::Method::Exact, AO::Method::CDFReconstruction })
  {
    ao->SetMethod(m);
    ITK_TEST_SET_GET_VALUE(m, ao->GetMethod());
  }
  ITK_TEST_SET_GET_BOOLEAN(ao, ApproximateErf, true);
  ITK_TEST_SET_GET_BOOLEAN(ao, TieCorrection, true);
  ao->SetTieValue(-1000.0);
  ITK_TEST_SET_GET_VALUE(-1000.0, ao->GetTieValue());
  return EXIT_SUCCESS;
}

int
ExerciseRayFilters()
{
  auto visibility = itk::VoxelVisibilityImageFilter<>::New();
  ITK_EXERCISE_BASIC_OBJECT_METHODS(visibility, VoxelVisibilityImageFilter, WholeImageFilter);
  itk::Vector<double, 3> d;
  d[0] = 1.0;
  d[1] = 2.0;
  d[2] = -3.0;
  visibility->SetViewDirection(d);
  ITK_TEST_SET_GET_VALUE(d, visibility->GetViewDirection());
  visibility->SetRaySpacing(0.75);
  ITK_TEST_SET_GET_VALUE(0.75, visibility->GetRaySpacing());
  visibility->SetSampleDistance(0.25);
  ITK_TEST_SET_GET_VALUE(0.25, visibility->GetSampleDistance());
  visibility->SetEarlyTerminationTransparency(0.01);
  ITK_TEST_SET_GET_VALUE(0.01, visibility->GetEarlyTerminationTransparency());
  const obscura::Classification c = TestClassification();
  visibility->SetClassification(c);
  ITK_TEST_EXPECT_TRUE(visibility->GetClassification().opacity == c.opacity);
  VolumeType::Pointer gm = MakeVolume(2, 2, 2, 1.0, [](int, int, int) { return 0.0f; });
  visibility->SetGradientMagnitudeImage(gm);
  ITK_TEST_SET_GET_VALUE(gm.GetPointer(), visibility->GetGradientMagnitudeImage());

  using Channel = itk::VisibilityChannelImageFilter<>;
  auto channel = Channel::New();
  ITK_EXERCISE_BASIC_OBJECT_METHODS(channel, VisibilityChannelImageFilter, WholeImageFilter);
  channel->SetNumberOfViewpoints(162);
  ITK_TEST_SET_GET_VALUE(162, channel->GetNumberOfViewpoints());
  channel->SetRaySpacing(0.5);
  ITK_TEST_SET_GET_VALUE(0.5, channel->GetRaySpacing());
  channel->SetSampleDistance(0.125);
  ITK_TEST_SET_GET_VALUE(0.125, channel->GetSampleDistance());
  ITK_TEST_SET_GET_BOOLEAN(channel, ComputeAmbientOcclusion, false);
  ITK_TEST_SET_GET_BOOLEAN(channel, ComputeColorAmbientOcclusion, false);
  ITK_TEST_SET_GET_BOOLEAN(channel, ComputeViewpointEntropy, false);
  ITK_TEST_SET_GET_BOOLEAN(channel, ComputeViewpointInformation, false);
  channel->SetClassification(c);
  ITK_TEST_EXPECT_TRUE(channel->GetClassification().opacity == c.opacity);
  const std::vector<glm::dvec3> views = { { 1, 0, 0 }, { 0, 1, 0 } }, colors = { { 1, 0, 0 }, { 0, 0, 1 } };
  channel->SetViewpoints(views);
  ITK_TEST_EXPECT_TRUE(channel->GetViewpoints() == views);
  ITK_TEST_EXPECT_TRUE(channel->GetViewpointDirections() == views);
  channel->SetViewpointColors(colors);
  ITK_TEST_EXPECT_TRUE(channel->GetViewpointColors() == colors);
  auto labels = obscura::LabelMapType::New();
  channel->SetMaskImage(labels, { 2, 5 });
  ITK_TEST_SET_GET_VALUE(labels.GetPointer(), channel->GetMaskImage());
  ITK_TEST_EXPECT_TRUE((channel->GetMaskSelection() == std::vector<unsigned short>{ 2, 5 }));

  using Obscurance = itk::VolumetricObscuranceImageFilter<>;
  auto obscurance = Obscurance::New();
  ITK_EXERCISE_BASIC_OBJECT_METHODS(obscurance, VolumetricObscuranceImageFilter, WholeImageFilter);
  obscurance->SetNumberOfDirections(642);
  ITK_TEST_SET_GET_VALUE(642u, obscurance->GetNumberOfDirections());
  obscurance->SetMaximumDistance(12.5);
  ITK_TEST_SET_GET_VALUE(12.5, obscurance->GetMaximumDistance());
  for (auto rho : { Obscurance::RhoEnum::AllOrNothing,
                    Obscurance::RhoEnum::Linear,
                    Obscurance::RhoEnum::Exponential,
                    Obscurance::RhoEnum::SquareRoot })
  {
    obscurance->SetRho(rho);
    ITK_TEST_SET_GET_VALUE(rho, obscurance->GetRho());
  }
  for (auto density : { Obscurance::DensityEnum::Opacity, Obscurance::DensityEnum::Intensity })
  {
    obscurance->SetDensity(density);
    ITK_TEST_SET_GET_VALUE(density, obscurance->GetDensity());
  }
  ITK_TEST_SET_GET_BOOLEAN(obscurance, ColorBleeding, false);
  Obscurance::ColorType ambient;
  ambient[0] = 0.25f;
  ambient[1] = 0.5f;
  ambient[2] = 1.0f;
  obscurance->SetAmbientColor(ambient);
  ITK_TEST_SET_GET_VALUE(ambient, obscurance->GetAmbientColor());
  obscurance->SetClassification(c);
  ITK_TEST_EXPECT_TRUE(obscurance->GetClassification().opacity == c.opacity);

  auto saliency = itk::ObscuranceSaliencyImageFilter<>::New();
  ITK_EXERCISE_BASIC_OBJECT_METHODS(saliency, ObscuranceSaliencyImageFilter, WholeImageFilter);
  saliency->SetRadius(3);
  ITK_TEST_SET_GET_VALUE(3u, saliency->GetRadius());
  return EXIT_SUCCESS;
}
} // namespace

TEST(FilterConventions, BasicObjectMethodsAndSetGetRoundTrips)
{
  EXPECT_EQ(ExerciseSeparable(), EXIT_SUCCESS);
  EXPECT_EQ(ExerciseRayFilters(), EXIT_SUCCESS);
}

TEST(FilterConventions, EnumerationsPrintTheirNames)
{
  auto name = [](auto value) {
    std::ostringstream s;
    s << value;
    return s.str();
  };
  using Method = itk::VolumetricAmbientOcclusionEnums::Method;
  EXPECT_EQ(name(Method::CDFReconstruction), "CDFReconstruction");
  EXPECT_EQ(name(Method::GaussianCDF), "GaussianCDF");
  EXPECT_EQ(name(Method::Chebyshev), "Chebyshev");
  EXPECT_EQ(name(Method::Exact), "Exact");
  EXPECT_EQ(name(itk::ObscuranceEnums::Rho::AllOrNothing), "AllOrNothing");
  EXPECT_EQ(name(itk::ObscuranceEnums::Rho::Linear), "Linear");
  EXPECT_EQ(name(itk::ObscuranceEnums::Rho::Exponential), "Exponential");
  EXPECT_EQ(name(itk::ObscuranceEnums::Rho::SquareRoot), "SquareRoot");
  EXPECT_EQ(name(itk::ObscuranceEnums::Density::Intensity), "Intensity");
  EXPECT_EQ(name(itk::ObscuranceEnums::Density::Opacity), "Opacity");
  // PrintSelf prints the enumerations by name.
  auto ao = itk::VolumetricAmbientOcclusionImageFilter<VolumeType>::New();
  ao->SetMethod(Method::Chebyshev);
  std::ostringstream printed;
  ao->Print(printed);
  EXPECT_NE(printed.str().find("Method: Chebyshev"), std::string::npos) << printed.str();
}

TEST(FilterConventions, EverySetterCallsModified)
{
  auto         gaussian = itk::ClampedGaussianImageFilter<VolumeType>::New();
  itk::Size<3> radius;
  radius.Fill(5);
  EXPECT_TRUE(Modifies(gaussian.GetPointer(), [&] { gaussian->SetRadius(radius); }));
  EXPECT_TRUE(Modifies(gaussian.GetPointer(), [&] { gaussian->SetRadius(2); }));
  EXPECT_TRUE(Modifies(gaussian.GetPointer(), [&] { gaussian->SetRadiusInMillimetres(3.0); }));
  auto moments = itk::BoxMeanVarianceImageFilter<VolumeType>::New();
  EXPECT_TRUE(Modifies(moments.GetPointer(), [&] { moments->ComputeVarianceOff(); }));
  using AO = itk::VolumetricAmbientOcclusionImageFilter<VolumeType>;
  auto ao = AO::New();
  EXPECT_TRUE(Modifies(ao.GetPointer(), [&] { ao->SetMethod(AO::Method::Exact); }));
  EXPECT_TRUE(Modifies(ao.GetPointer(), [&] { ao->ApproximateErfOff(); }));
  EXPECT_TRUE(Modifies(ao.GetPointer(), [&] { ao->TieCorrectionOff(); }));
  EXPECT_TRUE(Modifies(ao.GetPointer(), [&] { ao->SetTieValue(3.0); }));

  const obscura::Classification c = TestClassification();
  auto                          visibility = itk::VoxelVisibilityImageFilter<>::New();
  itk::Vector<double, 3>        d;
  d.Fill(1.0);
  EXPECT_TRUE(Modifies(visibility.GetPointer(), [&] { visibility->SetViewDirection(d); }));
  EXPECT_TRUE(Modifies(visibility.GetPointer(), [&] { visibility->SetRaySpacing(2.0); }));
  EXPECT_TRUE(Modifies(visibility.GetPointer(), [&] { visibility->SetSampleDistance(2.0); }));
  EXPECT_TRUE(Modifies(visibility.GetPointer(), [&] { visibility->SetEarlyTerminationTransparency(0.5); }));
  EXPECT_TRUE(Modifies(visibility.GetPointer(), [&] { visibility->SetClassification(c); }));
  VolumeType::Pointer gm = MakeVolume(2, 2, 2, 1.0, [](int, int, int) { return 0.0f; });
  EXPECT_TRUE(Modifies(visibility.GetPointer(), [&] { visibility->SetGradientMagnitudeImage(gm); }));

  auto channel = itk::VisibilityChannelImageFilter<>::New();
  EXPECT_TRUE(Modifies(channel.GetPointer(), [&] { channel->SetNumberOfViewpoints(12); }));
  EXPECT_TRUE(Modifies(channel.GetPointer(), [&] { channel->SetRaySpacing(2.0); }));
  EXPECT_TRUE(Modifies(channel.GetPointer(), [&] { channel->SetSampleDistance(2.0); }));
  EXPECT_TRUE(Modifies(channel.GetPointer(), [&] { channel->ComputeAmbientOcclusionOn(); }));
  EXPECT_TRUE(Modifies(channel.GetPointer(), [&] { channel->ComputeColorAmbientOcclusionOn(); }));
  EXPECT_TRUE(Modifies(channel.GetPointer(), [&] { channel->ComputeViewpointEntropyOn(); }));
  EXPECT_TRUE(Modifies(channel.GetPointer(), [&] { channel->ComputeViewpointInformationOn(); }));
  EXPECT_TRUE(Modifies(channel.GetPointer(), [&] { channel->SetClassification(c); }));
  EXPECT_TRUE(Modifies(channel.GetPointer(), [&] { channel->SetViewpoints({ { 0, 0, 1 } }); }));
  EXPECT_TRUE(Modifies(channel.GetPointer(), [&] { channel->SetViewpointColors({ { 1, 1, 1 } }); }));
  auto labels = obscura::LabelMapType::New();
  EXPECT_TRUE(Modifies(channel.GetPointer(), [&] { channel->SetMaskImage(labels, { 1 }); }));
  // The same label map with another selection changes what the filter computes: it must be modified too.
  EXPECT_TRUE(Modifies(channel.GetPointer(), [&] { channel->SetMaskImage(labels, { 1, 2 }); }));

  using Obscurance = itk::VolumetricObscuranceImageFilter<>;
  auto obscurance = Obscurance::New();
  EXPECT_TRUE(Modifies(obscurance.GetPointer(), [&] { obscurance->SetNumberOfDirections(42); }));
  EXPECT_TRUE(Modifies(obscurance.GetPointer(), [&] { obscurance->SetMaximumDistance(3.0); }));
  EXPECT_TRUE(Modifies(obscurance.GetPointer(), [&] { obscurance->SetRho(Obscurance::RhoEnum::Linear); }));
  EXPECT_TRUE(Modifies(obscurance.GetPointer(), [&] { obscurance->SetDensity(Obscurance::DensityEnum::Opacity); }));
  EXPECT_TRUE(Modifies(obscurance.GetPointer(), [&] { obscurance->ColorBleedingOn(); }));
  Obscurance::ColorType ambient;
  ambient.Fill(0.5f);
  EXPECT_TRUE(Modifies(obscurance.GetPointer(), [&] { obscurance->SetAmbientColor(ambient); }));
  EXPECT_TRUE(Modifies(obscurance.GetPointer(), [&] { obscurance->SetClassification(c); }));

  auto saliency = itk::ObscuranceSaliencyImageFilter<>::New();
  EXPECT_TRUE(Modifies(saliency.GetPointer(), [&] { saliency->SetRadius(4); }));
}

TEST(FilterConventions, NumberOfWorkUnitsIsHonouredAndResultsAreBitIdentical)
{
  for (const Case & c : Cases())
  {
    SCOPED_TRACE(c.name);
    itk::ProcessObject::Pointer reference = c.make();
    reference->Update();
    const auto expected = OutputBytes(reference);
    ASSERT_FALSE(expected.empty());
    for (itk::ThreadIdType units : { 1u, 3u, 7u })
    {
      SCOPED_TRACE("work units " + std::to_string(units));
      itk::ProcessObject::Pointer f = c.make();
      auto                        threader = JoiningRecordingThreader::New();
      f->SetMultiThreader(threader);
      f->SetNumberOfWorkUnits(units);
      f->Update();
      // Every loop of the filter, and of the engines it called, ran on its threader split into its work units.
      ASSERT_FALSE(threader->m_WorkUnits.empty()) << "no loop ran on the filter's threader";
      for (itk::ThreadIdType used : threader->m_WorkUnits)
        EXPECT_EQ(used, units);
      EXPECT_TRUE(OutputBytes(f) == expected) << "output differs from the default run";
    }
  }
}

TEST(FilterConventions, ProgressIsReportedDuringTheRunAndReachesOne)
{
  for (const Case & c : Cases())
  {
    SCOPED_TRACE(c.name);
    itk::ProcessObject::Pointer f = c.make();
    f->SetNumberOfWorkUnits(3);
    std::vector<float> seen;
    f->AddObserver(itk::ProgressEvent(), [&](const itk::EventObject &) { seen.push_back(f->GetProgress()); });
    f->Update();
    ASSERT_FALSE(seen.empty());
    EXPECT_EQ(seen.back(), 1.0f);
    for (std::size_t i = 1; i < seen.size(); ++i)
      EXPECT_LE(seen[i - 1], seen[i]) << "progress went back at event " << i;
    // More than the pipeline's own 0 and 1: the filter's loops report as their work units complete.
    std::vector<float> inside;
    for (float p : seen)
      if (p > 0.0f && p < 1.0f && (inside.empty() || p != inside.back()))
        inside.push_back(p);
    EXPECT_GE(inside.size(), 2u);
  }
}

TEST(FilterConventions, AbortGenerateDataStopsTheRun)
{
  for (const Case & c : Cases())
  {
    SCOPED_TRACE(c.name);
    auto                        fullThreader = RecordingThreader::New();
    itk::ProcessObject::Pointer reference = c.make();
    reference->SetMultiThreader(fullThreader);
    reference->SetNumberOfWorkUnits(3);
    reference->Update();

    itk::ProcessObject::Pointer f = c.make();
    auto                        threader = RecordingThreader::New();
    f->SetMultiThreader(threader);
    f->SetNumberOfWorkUnits(3);
    bool                aborted = false;
    float               abortedAt = -1.0f;
    const unsigned long progressTag = f->AddObserver(itk::ProgressEvent(), [&](const itk::EventObject &) {
      const float p = f->GetProgress();
      if (abortedAt < 0.0f && p > 0.0f && p < 1.0f) // a host's cancel button during the run
      {
        abortedAt = p;
        f->AbortGenerateDataOn();
      }
    });
    f->AddObserver(itk::AbortEvent(), [&](const itk::EventObject &) { aborted = true; });
    EXPECT_THROW(f->Update(), itk::ProcessAborted);
    EXPECT_TRUE(aborted) << "no AbortEvent";
    ASSERT_GT(abortedAt, 0.0f);
    // The run stopped in the loop that saw the abort: no loop after it ran (a filter of one loop stops in it).
    if (fullThreader->m_WorkUnits.size() > 1)
    {
      EXPECT_LT(threader->m_WorkUnits.size(), fullThreader->m_WorkUnits.size()) << "aborted at " << abortedAt;
    }

    // The next update runs to the end and gives the full result.
    f->RemoveObserver(progressTag);
    EXPECT_NO_THROW(f->Update());
    EXPECT_TRUE(OutputBytes(f) == OutputBytes(reference));
  }
}
