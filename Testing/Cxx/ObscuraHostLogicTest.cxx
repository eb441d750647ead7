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
#include "vtkObscuraLogic.h"
#include <gtest/gtest.h>
#include <glm/geometric.hpp>
#include <vtkCamera.h>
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
    logic->SetVolume(image);
    logic->SetVolumeProperty(property);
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
  for (const char * measure : { "VE", "VMI", "INF" })
    EXPECT_EQ(std::to_string(vtkObscuraLogic::BestViewRow(table, measure)), rp.at(std::string("bestView") + measure))
      << measure;

  // The best-view camera looks at the volume centre from the best viewpoint's direction.
  vtkNew<vtkCamera> camera;
  h.logic->GetBestViewCamera(table, "VMI", camera);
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
  ObscuranceSettings os;
  os.directions = 42;
  os.dmax = 8;
  os.saliency = true;
  const auto obscurance = h.logic->ComputeObscurances(os);
  ExpectSameVoxels(obscurance.obscurance, h.dir + "/o.nrrd");
  ExpectSameVoxels(obscurance.saliency, h.dir + "/s.nrrd");
  EXPECT_EQ(obscurance.colorBleeding, nullptr); // not asked, not computed

  h.Module("ObscuraVolumetricAO", kVolume + " " + h.dir + "/vao.nrrd --method gaussian --radius 2");
  VolumetricAOSettings ao;
  ao.method = itk::VolumetricAmbientOcclusionEnums::Method::GaussianCDF;
  ao.radius = 2;
  ExpectSameVoxels(h.logic->ComputeVolumetricAmbientOcclusion(ao), h.dir + "/vao.nrrd");

  h.Module("ObscuraSpatialImportance", kVolume + " " + h.dir + "/dd.nrrd --radius 2");
  ExpectSameVoxels(h.logic->ComputeSpatialImportance(2), h.dir + "/dd.nrrd");
}

TEST(HostLogic, ExplodedViewMatchesTheModule)
{
  Host       h;
  const auto rp =
    h.Module("ObscuraExplodedView", kVolume + " --viewpoints 12 --slabs 3 --slabTable " + h.dir + "/slabs.csv");
  obscura::ExplodedViewJob job;
  job.viewpoints = 12;
  job.slabs = 3;
  const auto parts = h.logic->ComputeExplodedView(job);
  ASSERT_EQ(std::to_string(parts.table.Slabs()), rp.at("slabCount"));
  EXPECT_EQ(parts.planes.size(), std::size_t(parts.table.Slabs() - 1));
  EXPECT_EQ(parts.transforms.size(), std::size_t(parts.table.Slabs()));
  EXPECT_EQ(parts.planesPolyData->GetNumberOfCells(), parts.table.Slabs() - 1);
  ASSERT_EQ(parts.entropyRates->GetNumberOfRows(), 12);
  vtkIdType best = 0;
  for (vtkIdType r = 1; r < 12; ++r)
    if (parts.entropyRates->GetValue(r, 4).ToDouble() < parts.entropyRates->GetValue(best, 4).ToDouble())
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
    EXPECT_EQ(parts.table.start[i], std::stod(cells[5])) << "slab " << i;
    EXPECT_EQ(parts.table.end[i], std::stod(cells[6])) << "slab " << i;
  }
  // A vtkPlane per inner face, on the axis through the centre.
  for (std::size_t k = 0; k < parts.planes.size(); ++k)
  {
    const double * n = parts.planes[k]->GetNormal();
    EXPECT_NEAR(n[0] * parts.table.axis.x + n[1] * parts.table.axis.y + n[2] * parts.table.axis.z, 1.0, 1e-12);
  }
}

TEST(HostLogic, DesignedTransferFunctionMatchesTheModule)
{
  Host       h;
  const auto rp =
    h.Module("ObscuraTransferFunction", kVolume + " " + h.dir + "/designed.vp.json --viewpoints 6 --maxIterations 5");
  obscura::TransferFunctionDesignJob job;
  job.viewpoints = 6;
  job.maxIterations = 5;
  const auto designed = h.logic->DesignTransferFunction(job);
  ASSERT_NE(designed.property, nullptr);
  EXPECT_EQ(designed.augmentedVolume, nullptr); // no segments: the volume itself is what it maps
  const auto fromModule =
    TransferFunction::ReadVolumePropertyJson(h.dir + "/designed.vp.json").GetScalarOpacityPoints();
  const auto fromLogic = TransferFunction::FromVolumeProperty(designed.property).GetScalarOpacityPoints();
  ASSERT_EQ(fromLogic.size(), fromModule.size());
  for (std::size_t i = 0; i < fromLogic.size(); ++i)
  {
    EXPECT_EQ(fromLogic[i].x, fromModule[i].x) << i;
    EXPECT_NEAR(fromLogic[i].y, fromModule[i].y, 1e-15) << i;
  }
  // beta = 0: the objective is the divergence, and the best-so-far kept is the history's minimum.
  ASSERT_GE(designed.history->GetNumberOfRows(), 1);
  double lowest = designed.history->GetValueByName(0, "divergence").ToDouble();
  for (vtkIdType r = 1; r < designed.history->GetNumberOfRows(); ++r)
    lowest = std::min(lowest, designed.history->GetValueByName(r, "divergence").ToDouble());
  EXPECT_EQ(lowest, designed.divergence);
  EXPECT_NEAR(designed.divergence, std::stod(rp.at("divergence")), 1e-15);
}

TEST(HostLogic, ColourBleedingComesBackAsThreeComponents)
{
  Host               h;
  ObscuranceSettings os;
  os.directions = 12;
  os.dmax = 4;
  os.density = itk::ObscuranceEnums::Density::Opacity;
  os.colorBleeding = true;
  const auto out = h.logic->ComputeObscurances(os);
  ASSERT_NE(out.colorBleeding, nullptr);
  EXPECT_EQ(out.colorBleeding->GetNumberOfScalarComponents(), 3);
  EXPECT_EQ(out.colorBleeding->GetNumberOfPoints(), h.image->GetNumberOfPoints());
  for (int c = 0; c < 3; ++c)
  {
    double range[2];
    out.colorBleeding->GetPointData()->GetScalars()->GetRange(range, c);
    EXPECT_GE(range[0], 0.0) << c;
    EXPECT_LE(range[1], 1.0) << c;
  }
}

TEST(HostLogic, MisuseIsAClearError)
{
  vtkNew<vtkObscuraLogic> logic;
  obscura_test::ExpectMessage(obscura_test::ErrorOf([&] { logic->ComputeSpatialImportance(2); }), { "set a volume" });
  Host h;
  obscura_test::ExpectMessage(obscura_test::ErrorOf([&] { h.logic->SetTransferFunctionPreset("Sparkle"); }),
                              { "Sparkle", "preset" });
  vtkNew<vtkImageData> small;
  small->SetDimensions(2, 2, 2);
  small->AllocateScalars(VTK_UNSIGNED_SHORT, 1);
  obscura_test::ExpectMessage(obscura_test::ErrorOf([&] { h.logic->SetLabelMap(small); }), { "label map", "grid" });
  vtkNew<vtkTable> empty;
  obscura_test::ExpectMessage(obscura_test::ErrorOf([&] { vtkObscuraLogic::BestViewRow(empty, "VE"); }), { "VE" });
  obscura_test::ExpectMessage(obscura_test::ErrorOf([&] { vtkObscuraLogic::BestViewRow(empty, "XYZ"); }), { "XYZ" });
  obscura::TransferFunctionDesignJob design;
  design.segments = { { "1", 1.0 }, { "*", 0.2 } };
  obscura_test::ExpectMessage(obscura_test::ErrorOf([&] { h.logic->DesignTransferFunction(design); }), { "label map" });
  obscura::ExplodedViewJob exploded;
  exploded.viewpoints = 13;
  obscura_test::ExpectMessage(obscura_test::ErrorOf([&] { h.logic->ComputeExplodedView(exploded); }), { "13" });
  h.logic->SetViewpoints(13);
  obscura_test::ExpectMessage(obscura_test::ErrorOf([&] { h.logic->ComputeAmbientOcclusion(); }), { "13" });
}
