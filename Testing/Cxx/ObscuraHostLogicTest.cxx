// SPDX-License-Identifier: BSD-3-Clause
// obscura-test-links: Obscura::Host
// A host drives vtkObscuraLogic exactly as a Slicer-style module would (vtkImageData and vtkVolumeProperty in,
// VTK objects out, no files in between), and gets the same voxels, tables and best views as the command-line
// modules run on the same data.
#include "obscuraError.h"
#include "obscuraTestData.h"
#include "obscuraTestErrors.h"
#include "obscuraTransferFunction.h"
#include "obscuraVTKConversions.h"
#include "obscuraViewpointSphere.h"
#include "obscuraVolumeIO.h"
#include "obscuraOpacityModulation.h"
#include "vtkObscuraLogic.h"
#include <gtest/gtest.h>
#include <glm/geometric.hpp>
#include <vtkCallbackCommand.h>
#include <vtkCamera.h>
#include <vtkCommand.h>
#include <vtkDoubleArray.h>
#include <vtkDataArray.h>
#include <vtkFloatArray.h>
#include <vtkImageData.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>
#include <vtkTable.h>
#include <vtkPlane.h>
#include <vtkVolumeProperty.h>
#include <fstream>
#include <map>
#include <sstream>

using namespace obscura;

namespace
{
const std::string kVolume = obscura_test::kSourceDir + "/Testing/Data/test-volume.mha";

struct Host
{
  std::string dir =
    obscura_test::ScratchDir("HostLogic", ::testing::UnitTest::GetInstance()->current_test_info()->name());
  vtkSmartPointer<vtkImageData>      image = ToVTKImage(ReadVolume(kVolume)); // what the host holds in memory
  vtkSmartPointer<vtkVolumeProperty> property =
    TransferFunction::ReadVolumePropertyJson(obscura_test::kSourceDir + "/Testing/Data/test-ramp.vp.json")
      .ToVolumeProperty();
  vtkNew<vtkObscuraLogic> logic;
  std::string             tfFile = dir + "/tf.vp.json";

  Host()
  {
    EXPECT_TRUE(logic->SetVolume(image));
    EXPECT_TRUE(logic->SetVolumeProperty(property));
    logic->SetViewpoints(12);
    // The module reads the transfer function the host set, as the logic understood it.
    TransferFunction::FromVolumeProperty(property).WriteVolumePropertyJson(tfFile);
  }
  /** Runs a module; returns its return parameters. */
  std::map<std::string, std::string>
  Module(const std::string & name, const std::string & args) const
  {
    const std::string rp = dir + "/" + name + ".rp.txt";
    const std::string cmd =
      obscura_test::kBinDir + "/" + name + " " + args + " --returnparameterfile " + rp + " > /dev/null";
    EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
    std::map<std::string, std::string> values;
    std::ifstream                      in(rp);
    for (std::string line; std::getline(in, line);)
    {
      const std::size_t eq = line.find(" = ");
      if (eq != std::string::npos)
        values[line.substr(0, eq)] = line.substr(eq + 3);
    }
    return values;
  }
};

void
ExpectSameVoxels(vtkImageData * fromLogic, const std::string & moduleOutput)
{
  ASSERT_NE(fromLogic, nullptr);
  const VolumeType::Pointer a = FromVTKImage(fromLogic), b = ReadVolume(moduleOutput);
  ASSERT_EQ(a->GetLargestPossibleRegion(), b->GetLargestPossibleRegion());
  EXPECT_EQ(a->GetOrigin(), b->GetOrigin());
  EXPECT_EQ(a->GetSpacing(), b->GetSpacing());
  const std::size_t n = a->GetLargestPossibleRegion().GetNumberOfPixels();
  std::size_t       differing = 0;
  for (std::size_t i = 0; i < n; ++i)
    differing += a->GetBufferPointer()[i] != b->GetBufferPointer()[i];
  EXPECT_EQ(differing, 0u) << moduleOutput;
}
} // namespace

TEST(HostLogic, VisibilityChannelMatchesTheModule)
{
  Host       h;
  const auto rp = h.Module("ObscuraVisibilityChannel",
                           kVolume + " --transferFunction " + h.tfFile + " --viewpoints 12 --ambientOcclusion " +
                             h.dir + "/ao.nrrd --viewpointTable " + h.dir + "/vp.csv");
  ExpectSameVoxels(h.logic->ComputeAmbientOcclusion(), h.dir + "/ao.nrrd");
  // The focus+context factor (eq. 3.9) of the same casts, thresholds and gains as the module's.
  h.Module("ObscuraVisibilityChannel",
           kVolume + " --transferFunction " + h.tfFile +
             " --viewpoints 12 --tl 0.3 --th 0.7 --kl 0.5 --kh 2 --focusContext " + h.dir + "/fc.nrrd");
  ExpectSameVoxels(h.logic->ComputeFocusContextOpacity(0.3, 0.7, 0.5, 2.0), h.dir + "/fc.nrrd");

  vtkSmartPointer<vtkTable> table = h.logic->ComputeViewpointMeasures();
  ASSERT_EQ(table->GetNumberOfRows(), 12);
  // The table equals the module's CSV, value for value (17 significant digits round-trip).
  std::ifstream csv(h.dir + "/vp.csv");
  std::string   line;
  std::getline(csv, line);
  EXPECT_EQ(line, "index,x,y,z,visibility,p_v,VE,VMI,INF");
  for (vtkIdType r = 0; std::getline(csv, line); ++r)
  {
    std::istringstream in(line);
    std::string        cell;
    for (int c = 0; std::getline(in, cell, ','); ++c)
      EXPECT_EQ(table->GetValue(r, c).ToDouble(), std::stod(cell)) << "row " << r << " column " << c;
  }
  const std::pair<int, const char *> measures[] = { { vtkObscuraLogic::ViewpointEntropy, "VE" },
                                                    { vtkObscuraLogic::ViewpointMutualInformation, "VMI" },
                                                    { vtkObscuraLogic::Informativeness, "INF" } };
  for (const auto & [measure, name] : measures)
    EXPECT_EQ(std::to_string(h.logic->GetBestViewRow(table, measure)), rp.at(std::string("bestView") + name)) << name;

  // The best-view camera looks at the volume centre from the best viewpoint's direction.
  vtkNew<vtkCamera> camera;
  EXPECT_TRUE(h.logic->GetBestViewCamera(table, vtkObscuraLogic::ViewpointMutualInformation, camera));
  EXPECT_EQ(h.logic->GetLastErrorMessage(), "");
  const glm::dvec3 position(camera->GetPosition()[0], camera->GetPosition()[1], camera->GetPosition()[2]);
  const glm::dvec3 focal(camera->GetFocalPoint()[0], camera->GetFocalPoint()[1], camera->GetFocalPoint()[2]);
  const glm::dvec3 best = ViewpointSphere(12).Direction(std::stoi(rp.at("bestViewVMI")));
  EXPECT_NEAR(glm::dot(glm::normalize(position - focal), best), 1.0, 1e-12);
  EXPECT_TRUE(camera->GetParallelProjection());

  // The sphere carries the measures as point data, one point per viewpoint.
  vtkSmartPointer<vtkPolyData> sphere = h.logic->GetViewpointSphere(table);
  ASSERT_EQ(sphere->GetNumberOfPoints(), 12);
  vtkDataArray * ve = sphere->GetPointData()->GetArray("VE");
  ASSERT_NE(ve, nullptr);
  for (vtkIdType r = 0; r < 12; ++r)
    EXPECT_EQ(ve->GetTuple1(r), table->GetValueByName(r, "VE").ToDouble());
}

TEST(HostLogic, ObscurancesVolumetricAOAndSpatialImportanceMatchTheModules)
{
  Host h;
  h.Module("ObscuraObscurances",
           kVolume + " " + h.dir + "/o.nrrd --directions 42 --dmax 8 --saliency " + h.dir + "/s.nrrd");
  h.logic->SetObscuranceDirections(42);
  h.logic->SetObscuranceMaximumDistance(8);
  ASSERT_TRUE(h.logic->ComputeObscurances(false, true));
  ExpectSameVoxels(h.logic->GetObscurance(), h.dir + "/o.nrrd");
  ExpectSameVoxels(h.logic->GetSaliency(), h.dir + "/s.nrrd");
  EXPECT_EQ(h.logic->GetColorBleeding(), nullptr); // not asked, not computed

  h.Module("ObscuraVolumetricAO", kVolume + " " + h.dir + "/vao.nrrd --method gaussian --radius 2");
  h.logic->SetVolumetricAOMethod(vtkObscuraLogic::MethodGaussianCDF);
  h.logic->SetVolumetricAORadius(2);
  ExpectSameVoxels(h.logic->ComputeVolumetricAmbientOcclusion(), h.dir + "/vao.nrrd");

  h.Module("ObscuraVolumetricAO",
           kVolume + " " + h.dir + "/vao2.nrrd --method gaussian --radius 2 --aoGradient " + h.dir + "/grad.nrrd");
  vtkImageData * const gradient = h.logic->ComputeVolumetricAOGradient();
  ExpectSameVoxels(gradient, h.dir + "/grad.nrrd");

  h.Module("ObscuraSpatialImportance", kVolume + " " + h.dir + "/dd.nrrd --radius 2");
  vtkImageData * const importance = h.logic->ComputeSpatialImportance(2);
  ExpectSameVoxels(importance, h.dir + "/dd.nrrd");

  // The opacity factors, voxel for voxel their definitions (sec. 5.5.2 and eq. 7.5).
  vtkSmartPointer<vtkImageData> salient = h.logic->ComputeSaliencyOpacity(gradient, 0.1, 2.0);
  vtkSmartPointer<vtkImageData> important = h.logic->ComputeImportanceOpacity(importance, 0.2, 0.6, 0.3, 1.5);
  ASSERT_NE(salient, nullptr);
  ASSERT_NE(important, nullptr);
  const vtkIdType n = gradient->GetNumberOfPoints();
  double          peak = 0.0;
  for (vtkIdType i = 0; i < n; ++i)
    peak = std::max(peak, std::abs(importance->GetPointData()->GetScalars()->GetComponent(i, 0)));
  ASSERT_GT(peak, 0.0);
  std::size_t wrong = 0, zero = 0;
  for (vtkIdType i = 0; i < n; ++i)
  {
    const float g = float(gradient->GetPointData()->GetScalars()->GetComponent(i, 0));
    const float d = float(importance->GetPointData()->GetScalars()->GetComponent(i, 0));
    wrong += salient->GetPointData()->GetScalars()->GetComponent(i, 0) != obscura::SaliencyOpacityFactor(g, 0.1, 2.0);
    const float x = std::abs(d) * (1.0f / float(peak));
    wrong += important->GetPointData()->GetScalars()->GetComponent(i, 0) !=
             obscura::ThresholdedOpacityFactor(x, 0.2, 0.6, 0.3, 1.5);
    zero += g < 0.1f;
  }
  EXPECT_EQ(wrong, 0u);
  EXPECT_GT(zero, 0u); // the threshold does remove voxels
  EXPECT_EQ(h.logic->ComputeSaliencyOpacity(nullptr, 0.1, 2.0), nullptr);
  EXPECT_EQ(h.logic->GetLastErrorMessage(), "saliency opacity: no measure volume given");
}

TEST(HostLogic, ExplodedViewMatchesTheModule)
{
  Host       h;
  const auto rp =
    h.Module("ObscuraExplodedView", kVolume + " --viewpoints 12 --slabs 3 --slabTable " + h.dir + "/slabs.csv");
  h.logic->SetExplodedViewpoints(12);
  h.logic->SetSlabs(3);
  vtkTable * const table = h.logic->ComputeExplodedView();
  ASSERT_NE(table, nullptr);
  const vtkIdType slabs = table->GetNumberOfRows();
  ASSERT_EQ(std::to_string(slabs), rp.at("slabCount"));
  EXPECT_EQ(h.logic->GetNumberOfCuttingPlanes(), slabs - 1);
  EXPECT_EQ(h.logic->GetNumberOfSlabTransforms(), slabs);
  EXPECT_EQ(h.logic->GetCuttingPlane(int(slabs - 1)), nullptr); // past the last plane
  EXPECT_EQ(h.logic->GetSlabTransform(-1), nullptr);
  EXPECT_EQ(h.logic->GetCuttingPlanesPolyData()->GetNumberOfCells(), slabs - 1);
  vtkTable * const rates = h.logic->GetEntropyRates();
  ASSERT_EQ(rates->GetNumberOfRows(), 12);
  vtkIdType best = 0;
  for (vtkIdType r = 1; r < 12; ++r)
    if (rates->GetValue(r, 4).ToDouble() < rates->GetValue(best, 4).ToDouble())
      best = r;
  EXPECT_EQ(std::to_string(best), rp.at("bestViewpoint"));
  // The slab faces equal the module's table to the last digit.
  std::ifstream csv(h.dir + "/slabs.csv");
  std::string   line;
  std::getline(csv, line);
  for (int i = 0; std::getline(csv, line); ++i)
  {
    std::vector<std::string> cells;
    std::istringstream       in(line);
    for (std::string c; std::getline(in, c, ',');)
      cells.push_back(c);
    ASSERT_GE(cells.size(), 7u);
    EXPECT_EQ(table->GetValueByName(i, "start").ToDouble(), std::stod(cells[5])) << "slab " << i;
    EXPECT_EQ(table->GetValueByName(i, "end").ToDouble(), std::stod(cells[6])) << "slab " << i;
  }
  // A vtkPlane per inner face, on the axis through the centre.
  const double * axis = h.logic->GetExplodedAxis();
  for (int k = 0; k < h.logic->GetNumberOfCuttingPlanes(); ++k)
  {
    const double * n = h.logic->GetCuttingPlane(k)->GetNormal();
    EXPECT_NEAR(n[0] * axis[0] + n[1] * axis[1] + n[2] * axis[2], 1.0, 1e-12);
  }
}

TEST(HostLogic, DesignedTransferFunctionMatchesTheModule)
{
  Host       h;
  const auto rp =
    h.Module("ObscuraTransferFunction", kVolume + " " + h.dir + "/designed.vp.json --viewpoints 6 --maxIterations 5");
  h.logic->SetDesignViewpoints(6);
  h.logic->SetDesignMaxIterations(5);
  vtkVolumeProperty * const designed = h.logic->DesignTransferFunction();
  ASSERT_NE(designed, nullptr);
  EXPECT_EQ(h.logic->GetDesignAugmentedVolume(), nullptr); // no segments: the volume itself is what it maps
  const auto fromModule =
    TransferFunction::ReadVolumePropertyJson(h.dir + "/designed.vp.json").GetScalarOpacityPoints();
  const auto fromLogic = TransferFunction::FromVolumeProperty(designed).GetScalarOpacityPoints();
  ASSERT_EQ(fromLogic.size(), fromModule.size());
  for (std::size_t i = 0; i < fromLogic.size(); ++i)
  {
    EXPECT_EQ(fromLogic[i].x, fromModule[i].x) << i;
    EXPECT_NEAR(fromLogic[i].y, fromModule[i].y, 1e-15) << i;
  }
  // beta = 0: the objective is the divergence, and the best-so-far kept is the history's minimum.
  vtkTable * const history = h.logic->GetDesignHistory();
  ASSERT_GE(history->GetNumberOfRows(), 1);
  double lowest = history->GetValueByName(0, "divergence").ToDouble();
  for (vtkIdType r = 1; r < history->GetNumberOfRows(); ++r)
    lowest = std::min(lowest, history->GetValueByName(r, "divergence").ToDouble());
  EXPECT_EQ(lowest, h.logic->GetDesignDivergence());
  EXPECT_NEAR(h.logic->GetDesignDivergence(), std::stod(rp.at("divergence")), 1e-15);
}

TEST(HostLogic, ColourBleedingComesBackAsThreeComponents)
{
  Host h;
  h.logic->SetObscuranceDirections(12);
  h.logic->SetObscuranceMaximumDistance(4);
  h.logic->SetObscuranceDensityKind(vtkObscuraLogic::DensityOpacity);
  ASSERT_TRUE(h.logic->ComputeObscurances(true, false));
  vtkImageData * const bleeding = h.logic->GetColorBleeding();
  ASSERT_NE(bleeding, nullptr);
  EXPECT_EQ(bleeding->GetNumberOfScalarComponents(), 3);
  EXPECT_EQ(bleeding->GetNumberOfPoints(), h.image->GetNumberOfPoints());
  for (int c = 0; c < 3; ++c)
  {
    double range[2];
    bleeding->GetPointData()->GetScalars()->GetRange(range, c);
    EXPECT_GE(range[0], 0.0) << c;
    EXPECT_LE(range[1], 1.0) << c;
  }
}

namespace
{
/** Records what the logic's ErrorEvents carry. */
struct ErrorRecorder
{
  std::vector<std::string>   messages;
  vtkNew<vtkCallbackCommand> command;
  explicit ErrorRecorder(vtkObscuraLogic * logic)
  {
    command->SetClientData(this);
    command->SetCallback([](vtkObject *, unsigned long, void * self, void * message) {
      static_cast<ErrorRecorder *>(self)->messages.emplace_back(static_cast<const char *>(message));
    });
    logic->AddObserver(vtkCommand::ErrorEvent, command);
  }
};

/** A failed call: its message is one line, holds every one of \a words, is GetLastErrorMessage() and is what the
 * one ErrorEvent of the call carried. */
void
ExpectFailure(vtkObscuraLogic * logic, ErrorRecorder & events, std::initializer_list<std::string> words)
{
  const std::string message = logic->GetLastErrorMessage();
  EXPECT_FALSE(message.empty());
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  for (const std::string & w : words)
    EXPECT_NE(message.find(w), std::string::npos) << "\"" << w << "\" not in: " << message;
  ASSERT_EQ(events.messages.size(), 1u) << message;
  EXPECT_EQ(events.messages[0], message);
  events.messages.clear();
}
} // namespace

TEST(HostLogic, EveryFailureIsAFalseOrNullReturnAndOneErrorEvent)
{
  // No volume yet: every computation fails the same way, and nothing is thrown.
  vtkNew<vtkObscuraLogic> bare;
  ErrorRecorder           bareEvents(bare);
  EXPECT_EQ(bare->ComputeSpatialImportance(2), nullptr);
  ExpectFailure(bare, bareEvents, { "vtkObscuraLogic", "set a volume" });
  EXPECT_EQ(bare->ComputeAmbientOcclusion(), nullptr);
  ExpectFailure(bare, bareEvents, { "set a volume" });
  EXPECT_EQ(bare->ComputeViewpointMeasures(), nullptr);
  ExpectFailure(bare, bareEvents, { "set a volume" });
  EXPECT_EQ(bare->ComputeVolumetricAmbientOcclusion(), nullptr);
  ExpectFailure(bare, bareEvents, { "set a volume" });
  EXPECT_FALSE(bare->ComputeObscurances());
  EXPECT_EQ(bare->GetObscurance(), nullptr);
  ExpectFailure(bare, bareEvents, { "set a volume" });
  EXPECT_EQ(bare->DesignTransferFunction(), nullptr);
  ExpectFailure(bare, bareEvents, { "set a volume" });
  EXPECT_EQ(bare->ComputeExplodedView(), nullptr);
  ExpectFailure(bare, bareEvents, { "set a volume" });
  EXPECT_EQ(bare->GetViewpointSphere(nullptr), nullptr);
  ExpectFailure(bare, bareEvents, { "set a volume" });
  EXPECT_FALSE(bare->SetLabelMap(nullptr));
  ExpectFailure(bare, bareEvents, { "set a volume" });

  // Bad inputs.
  EXPECT_FALSE(bare->SetVolume(nullptr));
  ExpectFailure(bare, bareEvents, { "volume" });
  vtkNew<vtkImageData> flat;
  flat->SetDimensions(4, 4, 1);
  flat->AllocateScalars(VTK_FLOAT, 1);
  EXPECT_FALSE(bare->SetVolume(flat));
  ExpectFailure(bare, bareEvents, { "volume" });
  vtkNew<vtkImageData> rgb;
  rgb->SetDimensions(3, 3, 3);
  rgb->AllocateScalars(VTK_FLOAT, 3);
  EXPECT_FALSE(bare->SetVolume(rgb));
  ExpectFailure(bare, bareEvents, { "volume", "3" });
  EXPECT_FALSE(bare->SetVolumeProperty(nullptr));
  ExpectFailure(bare, bareEvents, { "volume property" });
  EXPECT_FALSE(bare->SetTransferFunctionPreset("Sparkle"));
  ExpectFailure(bare, bareEvents, { "Sparkle", "preset" });

  Host                 h;
  ErrorRecorder        events(h.logic);
  vtkNew<vtkImageData> small;
  small->SetDimensions(2, 2, 2);
  small->AllocateScalars(VTK_UNSIGNED_SHORT, 1);
  EXPECT_FALSE(h.logic->SetLabelMap(small));
  ExpectFailure(h.logic, events, { "label map", "grid" });

  // Tables that do not fit, and measures that are not measures.
  vtkNew<vtkTable> empty;
  EXPECT_EQ(h.logic->GetBestViewRow(empty, vtkObscuraLogic::ViewpointEntropy), -1);
  ExpectFailure(h.logic, events, { "VE" });
  EXPECT_EQ(h.logic->GetBestViewRow(nullptr, vtkObscuraLogic::Informativeness), -1);
  ExpectFailure(h.logic, events, { "INF" });
  EXPECT_EQ(h.logic->GetBestViewRow(empty, 7), -1);
  ExpectFailure(h.logic, events, { "7", "ViewMeasure" });
  vtkNew<vtkCamera> camera;
  EXPECT_FALSE(h.logic->GetBestViewCamera(empty, vtkObscuraLogic::ViewpointMutualInformation, camera));
  ExpectFailure(h.logic, events, { "VMI" });
  vtkNew<vtkTable>       vmiOnly;
  vtkNew<vtkDoubleArray> vmi;
  vmi->SetName("VMI");
  vmi->InsertNextValue(0.5);
  vmiOnly->AddColumn(vmi);
  EXPECT_FALSE(h.logic->GetBestViewCamera(vmiOnly, vtkObscuraLogic::ViewpointMutualInformation, camera));
  ExpectFailure(h.logic, events, { "x column" });
  EXPECT_FALSE(h.logic->GetBestViewCamera(vmiOnly, vtkObscuraLogic::ViewpointMutualInformation, nullptr));
  ExpectFailure(h.logic, events, { "vtkCamera" });
  EXPECT_EQ(h.logic->GetViewpointSphere(vmiOnly), nullptr); // one row, a sphere of 12
  ExpectFailure(h.logic, events, { "12" });

  // Options out of their sets.
  h.logic->SetObscuranceDirections(13);
  EXPECT_FALSE(h.logic->ComputeObscurances());
  EXPECT_EQ(h.logic->GetObscurance(), nullptr);
  ExpectFailure(h.logic, events, { "ObscuranceDirections", "13" });
  h.logic->SetObscuranceDirections(12);
  h.logic->SetObscuranceMaximumDistance(-3.0); // clamped to 0, which is no range
  EXPECT_EQ(h.logic->GetObscuranceMaximumDistance(), 0.0);
  EXPECT_FALSE(h.logic->ComputeObscurances());
  EXPECT_EQ(h.logic->GetObscurance(), nullptr);
  ExpectFailure(h.logic, events, { "ObscuranceMaximumDistance" });
  h.logic->SetObscuranceMaximumDistance(4.0);
  h.logic->SetAmbientColor(1.0, 1.5, 0.0);
  EXPECT_FALSE(h.logic->ComputeObscurances(true));
  EXPECT_EQ(h.logic->GetColorBleeding(), nullptr);
  ExpectFailure(h.logic, events, { "AmbientColor" });
  h.logic->SetDesignViewpoints(7);
  EXPECT_EQ(h.logic->DesignTransferFunction(), nullptr);
  ExpectFailure(h.logic, events, { "DesignViewpoints", "7" });
  h.logic->SetDesignViewpoints(6);
  h.logic->SetDesignThreshold(0.0);
  EXPECT_EQ(h.logic->DesignTransferFunction(), nullptr);
  ExpectFailure(h.logic, events, { "DesignThreshold" });
  h.logic->SetDesignThreshold(0.001);
  h.logic->SetSegmentImportance(1, 1.0);
  h.logic->SetContextImportance(0.2);
  EXPECT_EQ(h.logic->DesignTransferFunction(), nullptr);
  ExpectFailure(h.logic, events, { "label map" });
  h.logic->RemoveAllSegmentImportances();
  h.logic->SetExplodedViewpoints(13);
  EXPECT_EQ(h.logic->ComputeExplodedView(), nullptr);
  ExpectFailure(h.logic, events, { "ExplodedViewpoints", "13" });
  h.logic->SetViewpoints(13);
  EXPECT_EQ(h.logic->ComputeAmbientOcclusion(), nullptr);
  ExpectFailure(h.logic, events, { "Viewpoints", "13" });
  EXPECT_EQ(h.logic->ComputeViewpointMeasures(), nullptr);
  ExpectFailure(h.logic, events, { "13" });
  EXPECT_EQ(h.logic->GetViewpointSphere(nullptr), nullptr);
  ExpectFailure(h.logic, events, { "13" });

  // Clamped and enumerated options stay in their ranges; a success clears the last message.
  h.logic->SetVolumetricAOMethod(42);
  EXPECT_EQ(h.logic->GetVolumetricAOMethod(), vtkObscuraLogic::MethodExact);
  h.logic->SetDesignBeta(2.0);
  EXPECT_EQ(h.logic->GetDesignBeta(), 1.0);
  h.logic->SetObscuranceRhoFunction(-1);
  EXPECT_EQ(h.logic->GetObscuranceRhoFunction(), vtkObscuraLogic::RhoAllOrNothing);
  EXPECT_NE(h.logic->ComputeSpatialImportance(1), nullptr);
  EXPECT_EQ(h.logic->GetLastErrorMessage(), "");
  EXPECT_TRUE(events.messages.empty());
}
