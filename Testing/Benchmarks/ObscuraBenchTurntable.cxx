// SPDX-License-Identifier: BSD-3-Clause
/** \file
 * \brief ObscuraBenchTurntable: a 36-frame turntable of 512^2 renders on CT_AVM (CT-Angio, shaded, framed on the
 * object), against 36 times the render stage of one still render of the same scene.
 *
 * The turntable's bar (issue 17): under 8 s with 2 threads, gradient and classification computed once, and at most
 * 1.2 times 36 single renders' render stage alone. The turntable's time is the scene's classify, background,
 * gradient and turntable work (turntableSeconds: framing, 36 renders and the GIF), the volume's read left out, as
 * it is from the single render's stage. Usage: ObscuraBenchTurntable SHARED_DIR [RUNS]. */
#include "obscuraBenchUtilities.h"
#include "obscuraScene.h"
#include "obscuraVolumeIO.h"
#include "itkMultiThreaderBase.h"
#include <nlohmann/json.hpp>
#include <filesystem>
#include <iostream>

using json = nlohmann::json;

namespace
{
double
Stage(const obscura::SceneReport & r, const std::string & name)
{
  for (const auto & st : r.stages)
    if (st.name == name)
      return st.seconds;
  return 0.0;
}
double
ResultNumber(const obscura::SceneReport & r, const std::string & name)
{
  for (const auto & [k, v] : r.results)
    if (k == name)
      return std::stod(v);
  return 0.0;
}
} // namespace

int
main(int argc, char ** argv)
{
  const std::string shared = argc > 1 ? argv[1] : "";
  const int         runs = argc > 2 ? std::max(1, std::atoi(argv[2])) : 3;
  const std::string ct = shared + "/data/CT_AVM.nii.gz";
  json              out = { { "machine", obscura_bench::Machine() },
                            { "threads", itk::MultiThreaderBase::GetGlobalDefaultNumberOfThreads() },
                            { "goals", { { "turntable_36x512_CT_AVM_seconds", 8.0 }, { "vs_36_single_render_stages", 1.2 } } } };
  if (shared.empty() || !std::filesystem::exists(ct))
  {
    out["skipped"] = "no " + ct;
    std::cout << out.dump(2) << std::endl;
    return 0;
  }
  try
  {
    const std::string dir = (std::filesystem::temp_directory_path() / "obscura-bench-turntable").string();
    std::filesystem::create_directories(dir);
    obscura::Scene scene;
    scene.name = "turntable bench";
    scene.volume = ct;
    scene.transferFunction = "CT-Angio";
    scene.outputs.image = dir + "/still.png";
    obscura::SceneCache cache; // the volume read once; gradients are not cached, so each run computes its own
    std::vector<double> single, turntable, once, frames;
    for (int r = 0; r < runs; ++r)
    {
      cache.gradients.clear();
      const obscura::SceneReport still = obscura::RunScene(scene, {}, &cache);
      if (cache.volumes.empty())
        cache.volumes[ct] = obscura::ReadVolume(ct);
      single.push_back(Stage(still, "render"));
      obscura::Scene turn = scene;
      turn.turntable = 36;
      turn.outputs.turntable = dir + "/turntable.gif";
      cache.gradients.clear();
      cache.backgrounds.clear();
      const obscura::SceneReport t = obscura::RunScene(turn, {}, &cache);
      const double computedOnce = Stage(t, "classify") + Stage(t, "detect background") + Stage(t, "gradient");
      once.push_back(computedOnce);
      frames.push_back(ResultNumber(t, "turntableSeconds"));
      turntable.push_back(computedOnce + frames.back());
      std::cerr << "bench turntable: run " << r << ": " << turntable.back() << " s, single render stage "
                << single.back() << " s" << std::endl;
    }
    const double median = obscura_bench::Median(turntable), stage = obscura_bench::Median(single);
    out["turntable_36x512_CT_AVM"] = { { "runs", runs },
                                       { "turntable_seconds", median },
                                       { "computed_once_seconds", obscura_bench::Median(once) },
                                       { "frames_and_gif_seconds", obscura_bench::Median(frames) },
                                       { "single_render_stage_seconds", stage },
                                       { "vs_36_single_render_stages", median / (36.0 * stage) },
                                       { "all_turntable_seconds", turntable },
                                       { "all_single_render_stage_seconds", single } };
    std::filesystem::remove_all(dir);
  }
  catch (const std::exception & e)
  {
    std::cerr << "ObscuraBenchTurntable: error: " << e.what() << std::endl;
    return 1;
  }
  std::cout << out.dump(2) << std::endl;
  return 0;
}
