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
  Session s = ReadSession(std::string(OBSCURA_RESOURCES_DIR) + "/Scenes/demo.json");
  s.volume = volume;
  s.outputs = { "viewpointMeasures", "designedTransferFunction" };
  s.renders = { { "focus", "maskFocus" }, { "designed", "designedTF" } };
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
