// SPDX-License-Identifier: BSD-3-Clause
// Issue 13's bar on real data: the focus a user names is visible, in colour, through its context, in the main
// job's own renders (the demo's session settings) and on a second brain and a CT angiography. Labelled
// "acceptance", not "unit": whole sessions on real volumes, run once in the Release build, not under the sanitizers.
#include "obscuraFraming.h"
#include "obscuraScene.h"
#include "obscuraSession.h"
#include "obscuraTestData.h"
#include "obscuraTransferFunctionDesignLogic.h"
#include <gtest/gtest.h>
#include <filesystem>
#include <iostream>
#include <map>

using namespace obscura;
namespace fs = std::filesystem;

namespace
{
const std::string kTemplates = "/usr/share/mricron/templates/";

std::map<std::string, std::string>
Results(const NamedResults & results)
{
  std::map<std::string, std::string> out;
  for (const auto & [k, v] : results)
    out[k] = v;
  return out;
}
double
Number(const std::map<std::string, std::string> & r, const std::string & key)
{
  const auto it = r.find(key);
  if (it == r.end())
  {
    ADD_FAILURE() << "no result " << key;
    return std::nan("");
  }
  return std::stod(it->second);
}
std::string
TestDir()
{
  const std::string dir =
    obscura_test::TempDir() + "/focus-" + ::testing::UnitTest::GetInstance()->current_test_info()->name();
  fs::remove_all(dir);
  return dir;
}
/** The demo's session (Resources/Scenes/demo.json) with only what the focus renders need: the best views, the
 * designed transfer function, the focus and designed-transfer-function renders. */
Session
DemoFocusSession(const std::string & volume)
{
  Session s = ReadSession(obscura_test::kResourcesDir + "/Scenes/demo.json");
  s.volume = volume;
  s.outputs = { SessionOutput::ViewpointMeasures, SessionOutput::DesignedTransferFunction };
  s.renders = { { "focus", RenderEffect::MaskFocus }, { "designed", RenderEffect::DesignedTF } };
  return s;
}
void
ExpectTheFocusIsShown(const std::map<std::string, std::string> & r)
{
  for (const char * render : { "focus", "designed" })
  {
    const std::string id = render;
    EXPECT_GE(Number(r, "focusCoverage_" + id), 0.8) << render;
    EXPECT_GE(Number(r, "contextCoverage_" + id), 0.5) << render;
    EXPECT_LT(Number(r, "fogLevel_" + id), 0.01) << render;
  }
}
} // namespace

TEST(FocusAcceptance, DemoSessionShowsTheHippocampiThroughTheBrain)
{
  if (!fs::exists(kTemplates + "ch2bet.nii.gz") || !fs::exists(kTemplates + "aal.nii.gz"))
    GTEST_SKIP() << "no mricron templates";
  const std::string dir = TestDir();
  const auto        r = Results(RunSession(DemoFocusSession(kTemplates + "ch2bet.nii.gz"), dir).run.results);
  ExpectTheFocusIsShown(r);
  EXPECT_TRUE(fs::exists(dir + "/coverage-focus.png"));
  EXPECT_TRUE(fs::exists(dir + "/coverage-designed.png"));
}

TEST(FocusAcceptance, Ch2BetterWithTheAtlasResampledToItsGrid)
{
  if (!fs::exists(kTemplates + "ch2better.nii.gz") || !fs::exists(kTemplates + "aal.nii.gz"))
    GTEST_SKIP() << "no mricron templates";
  ExpectTheFocusIsShown(Results(RunSession(DemoFocusSession(kTemplates + "ch2better.nii.gz"), TestDir()).run.results));
}

TEST(FocusAcceptance, CtAngiographyVesselsByIntensityImportance)
{
  // No mask: the focus is the contrast-filled vessels' intensities, given importance 1 against 0.2 for the rest.
  const std::string ct = obscura_test::kSharedData + "/CT_AVM.nii.gz";
  if (!fs::exists(ct))
    GTEST_SKIP() << "no " << ct;
  const std::string         dir = TestDir();
  TransferFunctionDesignJob job;
  job.volume = ct;
  job.intensityImportance = ParseIntensityImportance("250:563=1,*=0.2", "test");
  job.appearance = "CT-Angio";
  job.focusShare = 0.8;
  job.viewpoints = 6;
  job.raySpacing = 2.0;
  job.maxIterations = 50;
  job.output = dir + "/designed.vp.json";
  fs::create_directories(dir);
  const auto design = Results(RunTransferFunctionDesign(job).results);
  EXPECT_EQ(design.at("converged"), "true");
  // The designed function and the preset it starts from, from the same view (anterior), framed alike.
  Scene designed;
  designed.volume = ct;
  designed.transferFunction = job.output;
  designed.focusRanges = "250:563";
  designed.direction = glm::dvec3(0, -1, 0);
  designed.width = designed.height = 384;
  designed.outputs.image = dir + "/designed.png";
  Scene preset = designed;
  preset.transferFunction = "CT-Angio";
  preset.outputs.image = dir + "/preset.png";
  const auto d = Results(RunScene(designed).results);
  const auto p = Results(RunScene(preset).results);
  EXPECT_GE(Number(d, "focusCoverage"), 0.8);
  EXPECT_LT(Number(d, "fogLevel"), 0.01);
  EXPECT_GE(Number(d, "objectLuminance"), 0.7 * Number(p, "objectLuminance"));
  std::cout << "CT_AVM designed: focusCoverage " << d.at("focusCoverage") << ", fog " << d.at("fogLevel")
            << ", luminance " << d.at("objectLuminance") << " (preset " << p.at("objectLuminance")
            << ", its focusCoverage " << p.at("focusCoverage") << "); design " << design.at("iterations")
            << " iterations, focus share " << design.at("focusShareReached") << ", opacity scale "
            << design.at("opacityScale") << std::endl;
}
