// SPDX-License-Identifier: BSD-3-Clause
// Every <string-enumeration> of the module descriptions lists exactly the names the code accepts: the names of its
// enum (EnumNames, the one definition the module binds), or the built-in presets.
#include "obscuraEnumNames.h"
#include "obscuraError.h"
#include "obscuraExplodedViewLogic.h"
#include "obscuraFilterDevice.h"
#include "obscuraObscuranceLogic.h"
#include "obscuraScene.h"
#include "obscuraTestData.h"
#include "obscuraTransferFunction.h"
#include "obscuraTransferFunctionDesignLogic.h"
#include "obscuraViewpointSphere.h"
#include "obscuraVolumetricAOLogic.h"

#include "obscuraOptionNames.h"
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <regex>
#include <set>
#include <sstream>

namespace
{
using Names = std::vector<std::string>;

/** The <element>s of each <string-enumeration> (or another tag) of the descriptions, by "<Module>.<parameter>". */
std::map<std::string, Names>
Enumerations(const std::string & tag = "string-enumeration")
{
  std::map<std::string, Names> found;
  const std::regex             block("<" + tag + ">([\\s\\S]*?)</" + tag + ">");
  const std::regex             name("<name>\\s*([^<]*?)\\s*</name>");
  const std::regex             element("<element>\\s*([^<]*?)\\s*</element>");
  for (const auto & entry : std::filesystem::directory_iterator(obscura_test::kResourcesDir + "/Modules"))
  {
    if (entry.path().extension() != ".xml")
      continue;
    std::ifstream     in(entry.path());
    std::stringstream text;
    text << in.rdbuf();
    const std::string xml = text.str();
    for (std::sregex_iterator b(xml.begin(), xml.end(), block), end; b != end; ++b)
    {
      const std::string body = (*b)[1];
      std::smatch       n;
      EXPECT_TRUE(std::regex_search(body, n, name)) << entry.path();
      Names & elements = found[entry.path().stem().string() + "." + n[1].str()];
      for (std::sregex_iterator e(body.begin(), body.end(), element); e != end; ++e)
        elements.push_back((*e)[1]);
    }
  }
  return found;
}

const char * const kModulesWithDevice[] = { "ObscuraExplodedView",     "ObscuraObscurances",
                                            "ObscuraRender",           "ObscuraScene",
                                            "ObscuraSession",          "ObscuraSpatialImportance",
                                            "ObscuraTransferFunction", "ObscuraVisibilityChannel",
                                            "ObscuraVolumetricAO" };

/** The parameters a main binds to an enum, and that enum's names. */
std::map<std::string, Names>
EnumBoundOptions()
{
  using namespace obscura;
  std::map<std::string, Names> options{
    { "ObscuraObscurances.rho", NamesOf<itk::ObscuranceEnums::Rho>() },
    { "ObscuraObscurances.density", NamesOf<itk::ObscuranceEnums::Density>() },
    { "ObscuraObscurances.domain", NamesOf<itk::ObscuranceEnums::Domain>() },
    { "ObscuraVolumetricAO.method", NamesOf<itk::VolumetricAmbientOcclusionEnums::Method>() },
    { "ObscuraVolumetricAO.neighbourhood", NamesOf<itk::VolumetricAmbientOcclusionEnums::Neighbourhood>() },
    { "ObscuraVolumetricAO.erf", NamesOf<ErfEvaluation>() },
    { "ObscuraVolumetricAO.ties", NamesOf<TieTreatment>() },
    { "ObscuraExplodedView.strategy", NamesOf<SlabStrategy>() },
    { "ObscuraTransferFunction.divergence", NamesOf<DivergenceKind>() },
    { "ObscuraTransferFunction.gradient", NamesOf<GradientModel>() },
    { "ObscuraRender.ambientMode", NamesOf<Scene::AmbientMode>() },
    { "ObscuraRender.focusContext", NamesOf<Scene::FocusContext>() },
    { "ObscuraRender.framing", NamesOf<Scene::Framing>() },
    { "ObscuraRender.turntableStart", NamesOf<Scene::TurntableStart>() },
    { "ObscuraRender.importanceColor", NamesOf<Scene::Importance::Color>() },
    { "ObscuraRender.projection", NamesOf<Scene::Projection>() },
    { "ObscuraRender.blend", NamesOf<BlendMode>() },
  };
  for (const char * module : kModulesWithDevice)
    options[std::string(module) + ".device"] = NamesOf<ComputeDevice>();
  return options;
}

} // namespace

TEST(ModuleOptions, AnEnumBoundParameterListsItsEnumsNamesInOrder)
{
  const std::map<std::string, Names> declared = Enumerations();
  for (const auto & [parameter, names] : EnumBoundOptions())
  {
    ASSERT_EQ(declared.count(parameter), 1u) << parameter << " is no <string-enumeration>";
    EXPECT_EQ(declared.at(parameter), names) << parameter;
  }
}

TEST(ModuleOptions, APresetParameterListsTheBuiltInPresets)
{
  const std::map<std::string, Names> declared = Enumerations();
  for (const char * parameter :
       { "ObscuraRender.preset", "ObscuraVisibilityChannel.preset", "ObscuraExplodedView.preset" })
  {
    ASSERT_EQ(declared.count(parameter), 1u) << parameter;
    EXPECT_EQ(declared.at(parameter), obscura::TransferFunction::PresetNames()) << parameter;
  }
}

TEST(ModuleOptions, EveryEnumerationHasItsDefinitionHere)
{
  std::set<std::string> known;
  for (const auto & [parameter, names] : EnumBoundOptions())
    known.insert(parameter);
  // Bound to the scene's flags: the element is the whole choice (projection perspective, blend mip, focusColors).
  for (const char * parameter : { "ObscuraRender.preset",
                                  "ObscuraVisibilityChannel.preset",
                                  "ObscuraExplodedView.preset",
                                  "ObscuraRender.focusColors" })
    known.insert(parameter);
  for (const auto & [parameter, elements] : Enumerations())
    EXPECT_EQ(known.count(parameter), 1u) << parameter << ": which names does the code accept?";
}

TEST(ModuleOptions, AViewpointCountListsTheSpheresThereAre)
{
  Names sphere;
  for (int count = 1; count <= 3000; ++count)
    if (obscura::ViewpointSphere::IsValidCount(count))
      sphere.push_back(std::to_string(count));
  const std::map<std::string, Names> declared = Enumerations("integer-enumeration");
  for (const char * parameter : { "ObscuraExplodedView.viewpoints",
                                  "ObscuraObscurances.directions",
                                  "ObscuraObscurances.viewpoints",
                                  "ObscuraRender.viewpoints",
                                  "ObscuraVisibilityChannel.viewpoints" })
  {
    ASSERT_EQ(declared.count(parameter), 1u) << parameter;
    EXPECT_EQ(declared.at(parameter), sphere) << parameter;
  }
  Names design; // the octahedron's 6, the icosahedron's face centres (20) and the spheres but the largest
  for (int count = 1; count <= 3000; ++count)
    try
    {
      obscura::DesignViewpoints(count);
      design.push_back(std::to_string(count));
    }
    catch (const obscura::Error &)
    {}
  ASSERT_EQ(declared.count("ObscuraTransferFunction.viewpoints"), 1u);
  EXPECT_EQ(declared.at("ObscuraTransferFunction.viewpoints"), design);
}
