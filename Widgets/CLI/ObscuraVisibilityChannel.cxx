// SPDX-License-Identifier: BSD-3-Clause
/** \file
 * \brief ObscuraVisibilityChannel: voxel mutual information (VOMI), ambient occlusion, colour ambient occlusion,
 * focus+context opacity and the viewpoint measures VE, VMI, INF (thesis ch. 3). A thin front end over
 * obscura::RunVisibilityChannel. */
#include "ObscuraVisibilityChannelDescription.h"
#include "obscuraModule.h"
#include "obscuraVisibilityChannelLogic.h"

int
main(int argc, char ** argv)
{
  obscura::Module               module("ObscuraVisibilityChannel", kModuleDescription);
  obscura::VisibilityChannelJob job;
  std::string                   preset, tfFile, viewpointColors;
  module.Bind("inputVolume", job.volume);
  module.Bind("seriesUID", job.series);
  module.Bind("transferFunction", tfFile);
  module.Bind("preset", preset);
  module.Bind("viewpoints", job.viewpoints);
  module.Bind("subsetViewpoint", job.subsetViewpoint);
  module.Bind("viewpointColors", viewpointColors);
  module.Bind("raySpacing", job.raySpacing)->check(CLI::NonNegativeNumber);
  module.Bind("sampleDistance", job.sampleDistance)->check(CLI::NonNegativeNumber);
  module.Bind("mask", job.mask);
  module.Bind("segments", job.segments);
  module.Bind("vomi", job.vomi);
  module.Bind("ambientOcclusion", job.ambientOcclusion);
  module.Bind("colorAmbientOcclusion", job.colorAmbientOcclusion);
  module.Bind("focusContext", job.focusContext);
  module.Bind("tl", job.tl)->check(CLI::Range(0.0, 1.0));
  module.Bind("th", job.th)->check(CLI::Range(0.0, 1.0));
  module.Bind("kl", job.kl)->check(CLI::NonNegativeNumber);
  module.Bind("kh", job.kh)->check(CLI::NonNegativeNumber);
  module.Bind("viewpointTable", job.viewpointTable);
  module.Bind("viewpointSphere", job.viewpointSphere);

  bool compress = false;
  module.Bind("compress", compress);

  obscura::ComputeDevice device{};
  module.Bind("device", device);

  return module.Run(argc, argv, [&](obscura::Module & m) {
    // The run's device: a one-line notice when auto falls back; cuda without a GPU fails here, before any work.
    job.device = m.Device(device);
    obscura::SetDefaultWriteCompression(compress ? obscura::WriteCompression::Gzip : obscura::WriteCompression::Raw);
    if (!job.colorAmbientOcclusion.empty()) // the colours are only read for colour ambient occlusion
      job.viewpointColors = obscura::ParseViewpointColors(viewpointColors, "viewpointColors");
    job.transferFunction = tfFile.empty() ? preset : tfFile;
    for (const std::string * o : { &job.vomi,
                                   &job.ambientOcclusion,
                                   &job.colorAmbientOcclusion,
                                   &job.focusContext,
                                   &job.viewpointTable,
                                   &job.viewpointSphere })
      if (!o->empty())
        m.RegisterOutput(*o);
    const obscura::NamedResults results =
      obscura::RunVisibilityChannel(job, m.StageProgress(obscura::Module::ProgressFractions::OfTheRun));
    for (const auto & [name, value] : results)
      m.Results().Set(name, value);
  });
}
