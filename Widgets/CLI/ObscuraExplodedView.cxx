// SPDX-License-Identifier: BSD-3-Clause
/** \file
 * \brief ObscuraExplodedView: the most structured view by entropy rate, slab partitioning by information gain
 * (top-down) or normalised mutual information (bottom-up) and the exploded rendering (thesis ch. 4). A thin front
 * end over obscura::RunExplodedView. */
#include "ObscuraExplodedViewDescription.h"
#include "obscuraExplodedViewLogic.h"
#include "obscuraModule.h"

int
main(int argc, char ** argv)
{
  obscura::Module          module("ObscuraExplodedView", kModuleDescription);
  obscura::ExplodedViewJob job;
  std::string              preset, tfFile;
  std::vector<int>         size;
  module.Bind("inputVolume", job.volume);
  module.Bind("seriesUID", job.series);
  module.Bind("strategy", job.strategy);
  module.Bind("slabs", job.slabs)->check(CLI::PositiveNumber);
  module.Bind("threshold", job.threshold);
  module.Bind("viewpoints", job.viewpoints);
  module.Bind("raySpacing", job.entropy.raySpacing)->check(CLI::NonNegativeNumber);
  module.Bind("sampleDistance", job.entropy.sampleDistance)->check(CLI::NonNegativeNumber);
  module.Bind("bins", job.entropy.bins)->check(CLI::Range(2, 255));
  module.Bind("blockLength", job.entropy.blockLength)->check(CLI::Range(1, 8));
  module.Bind("mask", job.mask);
  module.Bind("labels", job.labels);
  module.Bind("gap", job.gap)->check(CLI::NonNegativeNumber);
  module.Bind("transferFunction", tfFile);
  module.Bind("preset", preset);
  module.Bind("contextOpacity", job.contextOpacity)->check(CLI::Range(0.0, 1.0));
  module.Bind("size", size)->check(CLI::PositiveNumber);
  module.Bind("slabTable", job.slabTable);
  module.Bind("planes", job.planes);
  module.Bind("render", job.render);
  module.Bind("coverageMap", job.coverageMap);
  module.Bind("viewpointTable", job.viewpointTable);
  module.Bind("viewpointSphere", job.viewpointSphere);

  obscura::ComputeDevice device{};
  module.Bind("device", device);

  return module.Run(argc, argv, [&](obscura::Module & m) {
    // The run's device: a one-line notice when auto falls back; cuda without a GPU fails here, before any work.
    const obscura::DeviceChoice deviceChoice = m.Device(device);
    job.device = deviceChoice;
    job.transferFunction = tfFile.empty() ? preset : tfFile;
    job.width = size[0];
    job.height = size[1];
    for (const std::string * o :
         { &job.slabTable, &job.planes, &job.render, &job.viewpointTable, &job.viewpointSphere, &job.coverageMap })
      if (!o->empty())
        m.RegisterOutput(*o);
    const obscura::NamedResults results =
      obscura::RunExplodedView(job, m.StageProgress(obscura::Module::ProgressFractions::OfTheRun));
    for (const auto & [name, value] : results)
      m.Results().Set(name, value);
  });
}
