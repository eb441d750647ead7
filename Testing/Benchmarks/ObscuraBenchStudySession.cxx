// SPDX-License-Identifier: BSD-3-Clause
/** \file
 * \brief The main job's time on each real study, as a user meets it (issue 18, item 5): `./obscura demo STUDY`, i.e.
 * the demo session on the study's data with the transfer function and radii chosen from it, whole (volume read to
 * report). Beside it, ITK's own read of the same volume, the part of the time no Obscura stage can remove. One row
 * per study found; argv[1] is the shared folder (../shared), argv[2] the session (default: the demo's). */
#include "obscuraBenchUtilities.h"
#include "obscuraResources.h"
#include "obscuraSession.h"
#include "obscuraVolumeIO.h"
#include "itkMultiThreaderBase.h"
#include <nlohmann/json.hpp>
#include <filesystem>
#include <iostream>

using namespace obscura;
using namespace obscura_bench;
using json = nlohmann::json;

int
main(int argc, char ** argv)
{
  const std::string shared = argc > 1 ? argv[1] : "";
  const std::string sessionFile = argc > 2 ? argv[2] : obscura::ResourceDirectory("Scenes") + "/demo.json";
  const std::string itk = "/usr/share/doc/insighttoolkit5-examples/examples/Data";
  const std::vector<std::pair<std::string, std::string>> studies = {
    { "ch2bet", "/usr/share/mricron/templates/ch2bet.nii.gz" },
    { "MR_Gd", shared + "/data/MR_Gd.nii.gz" },
    { "chris_MRA", shared + "/data/chris_MRA.nii.gz" },
    { "CT_AVM", shared + "/data/CT_AVM.nii.gz" },
    { "KmeansTest_T1UCharRaw", itk + "/KmeansTest_T1UCharRaw.nii.gz" },
    { "CT5N", "/usr/lib/python3/dist-packages/pydicom/data/test_files/dicomdirtests/98892001/CT5N" },
    { "ch2better", "/usr/share/mricron/templates/ch2better.nii.gz" },
  };
  json              out = { { "machine", Machine() },
                            { "threads", itk::MultiThreaderBase::GetGlobalDefaultNumberOfThreads() },
                            { "session", sessionFile },
                            { "studies", json::array() } };
  const std::string dir = (std::filesystem::temp_directory_path() / "obscura-bench-study-session").string();
  try
  {
    const Session demo = ReadSession(sessionFile);
    for (const auto & [name, path] : studies)
    {
      if (!Exists(path))
        continue;
      std::filesystem::remove_all(dir);
      const double  read = Seconds([&] { ReadVolume(path); });
      SessionReport report;
      const double  whole = Seconds([&] { report = RunSession(StudySession(demo, path, "", "", ""), dir); });
      json          row = { { "study", name }, { "session_s", whole }, { "itk_read_s", read } };
      for (const auto & st : report.run.stages)
        if (st.run)
          row["stages_s"][st.name] = st.seconds;
      out["studies"].push_back(row);
      std::cerr << "bench: " << name << " " << whole << " s" << std::endl;
    }
    std::filesystem::remove_all(dir);
  }
  catch (const std::exception & e)
  {
    std::cerr << "ObscuraBenchStudySession: error: " << e.what() << std::endl;
    return 1;
  }
  std::cout << out.dump(2) << std::endl;
  return 0;
}
