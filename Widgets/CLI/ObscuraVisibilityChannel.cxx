/** \file
 * \brief ObscuraVisibilityChannel: voxel mutual information (VOMI), ambient occlusion, colour ambient occlusion,
 * focus+context opacity and the viewpoint measures VE, VMI, INF (thesis ch. 3). A thin front end over
 * obscura::RunVisibilityChannel. */
#include "ObscuraVisibilityChannelDescription.h"
#include "obscuraModule.h"
#include "obscuraVisibilityChannelLogic.h"

int main(int argc, char ** argv)
{
  obscura::Module module("ObscuraVisibilityChannel", kModuleDescription);
  obscura::VisibilityChannelJob job;
  std::string preset = "MR-Brain", tfFile, viewpointColors = "1,0,0=1,0.6,0.3;-1,0,0=0.3,0.6,1";
  CLI::App & app = module.App();
  app.add_option("inputVolume", job.volume, "Volume file or DICOM study directory")->required();
  app.add_option("--seriesUID", job.series, "DICOM series UID");
  app.add_option("--transferFunction", tfFile, "Slicer volume property (.vp.json)");
  app.add_option("--preset", preset, "Built-in transfer function")
    ->check(CLI::IsMember({ "MR-Brain", "CT-Bone", "CT-Angio", "CT-Bone-Gradient", "MRA-Vessels" }));
  app.add_option("--viewpoints", job.viewpoints, "Viewpoint sphere size")->check(CLI::IsMember({ 12, 42, 162, 642, 2562 }));
  app.add_option("--subsetViewpoint", job.subsetViewpoint, "VOMI from this viewpoint and its neighbours");
  app.add_option("--viewpointColors", viewpointColors, "x,y,z=r,g,b;... colours at a few directions");
  app.add_option("--raySpacing", job.raySpacing, "mm between rays; 0: smallest spacing")->check(CLI::NonNegativeNumber);
  app.add_option("--sampleDistance", job.sampleDistance, "mm between samples; 0: half the smallest spacing")
    ->check(CLI::NonNegativeNumber);
  app.add_option("--mask", job.mask, "Label map or .seg.nrrd restricting the voxels");
  app.add_option("--segments", job.segments, "Segment names or values");
  app.add_option("--vomi", job.vomi, "Output: VOMI volume (bits)");
  app.add_option("--ambientOcclusion", job.ambientOcclusion, "Output: AO volume");
  app.add_option("--colorAmbientOcclusion", job.colorAmbientOcclusion, "Output: RGB colour AO volume");
  app.add_option("--focusContext", job.focusContext, "Output: opacity factor volume (eq. 3.9)");
  app.add_option("--tl", job.tl, "Focus+context low threshold")->check(CLI::Range(0.0, 1.0));
  app.add_option("--th", job.th, "Focus+context high threshold")->check(CLI::Range(0.0, 1.0));
  app.add_option("--kl", job.kl, "Focus+context low factor")->check(CLI::NonNegativeNumber);
  app.add_option("--kh", job.kh, "Focus+context high factor")->check(CLI::NonNegativeNumber);
  app.add_option("--viewpointTable", job.viewpointTable, "Output: CSV of VE, VMI, INF per viewpoint");
  app.add_option("--viewpointSphere", job.viewpointSphere, "Output: viewpoint sphere (.vtp) coloured by each measure");

  return module.Run(argc, argv, [&](obscura::Module & m) {
    if (!job.colorAmbientOcclusion.empty()) // the colours are only read for colour ambient occlusion
      job.viewpointColors = obscura::ParseViewpointColors(viewpointColors, "viewpointColors");
    job.transferFunction = tfFile.empty() ? preset : tfFile;
    for (const std::string * o : { &job.vomi, &job.ambientOcclusion, &job.colorAmbientOcclusion, &job.focusContext,
                                   &job.viewpointTable, &job.viewpointSphere })
      if (!o->empty())
        m.RegisterOutput(*o);
    const obscura::NamedResults results =
      obscura::RunVisibilityChannel(job, [&](const std::string & stage, double) { m.Progress().Start(stage); });
    for (const auto & [name, value] : results)
      m.Results().Set(name, value);
  });
}
