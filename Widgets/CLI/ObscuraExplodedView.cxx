/** \file
 * \brief ObscuraExplodedView: the most structured view by entropy rate, slab partitioning by information gain
 * (top-down) or normalised mutual information (bottom-up) and the exploded rendering (thesis ch. 4). A thin front
 * end over obscura::RunExplodedView. */
#include "ObscuraExplodedViewDescription.h"
#include "obscuraExplodedViewLogic.h"
#include "obscuraModule.h"

int main(int argc, char ** argv)
{
  obscura::Module module("ObscuraExplodedView", kModuleDescription);
  obscura::ExplodedViewJob job;
  std::string preset = "MR-Brain", tfFile, strategy = "top-down";
  std::vector<int> size{ 512, 512 };
  CLI::App & app = module.App();
  app.add_option("inputVolume", job.volume, "Volume file or DICOM study directory")->required();
  app.add_option("--seriesUID", job.series, "DICOM series UID");
  app.add_option("--strategy", strategy, "top-down|bottom-up")->check(CLI::IsMember({ "top-down", "bottom-up" }));
  app.add_option("--slabs", job.slabs, "Number of slabs")->check(CLI::PositiveNumber);
  app.add_option("--threshold", job.threshold, "Minimum gain (top-down) or NMI (bottom-up)");
  app.add_option("--viewpoints", job.viewpoints, "Viewpoint sphere size")->check(CLI::IsMember({ 12, 42, 162, 642, 2562 }));
  app.add_option("--raySpacing", job.entropy.raySpacing, "mm between rays; 0: twice the smallest spacing")->check(CLI::NonNegativeNumber);
  app.add_option("--sampleDistance", job.entropy.sampleDistance, "mm between samples; 0: smallest spacing")
    ->check(CLI::NonNegativeNumber);
  app.add_option("--bins", job.entropy.bins, "Intensity bins")->check(CLI::Range(2, 255));
  app.add_option("--blockLength", job.entropy.blockLength, "Block length L")->check(CLI::Range(1, 8));
  app.add_option("--mask", job.mask, "Label map or .seg.nrrd restricting the partition");
  app.add_option("--labels", job.labels, "Segment names or label values of the mask");
  app.add_option("--gap", job.gap, "mm between exploded slabs; 0: a tenth of the bounding radius")->check(CLI::NonNegativeNumber);
  app.add_option("--transferFunction", tfFile, "Slicer volume property (.vp.json) for --render");
  app.add_option("--preset", preset, "Built-in transfer function for --render")
    ->check(CLI::IsMember({ "MR-Brain", "CT-Bone", "CT-Angio", "CT-Bone-Gradient", "MRA-Vessels" }));
  app.add_option("--size", size, "width,height of --render")->delimiter(',')->expected(2)->check(CLI::PositiveNumber);
  app.add_option("--slabTable", job.slabTable, "Output: CSV slab table");
  app.add_option("--planes", job.planes, "Output: cutting planes (.vtp)");
  app.add_option("--render", job.render, "Output: exploded rendering (PNG)");
  app.add_option("--viewpointTable", job.viewpointTable, "Output: CSV entropy rate per viewpoint");
  app.add_option("--viewpointSphere", job.viewpointSphere, "Output: viewpoint sphere (.vtp) coloured by entropy rate");

  return module.Run(argc, argv, [&](obscura::Module & m) {
    job.strategy = obscura::ParseSlabStrategy(strategy, "strategy");
    job.transferFunction = tfFile.empty() ? preset : tfFile;
    job.width = size[0];
    job.height = size[1];
    for (const std::string * o : { &job.slabTable, &job.planes, &job.render, &job.viewpointTable, &job.viewpointSphere })
      if (!o->empty())
        m.RegisterOutput(*o);
    const obscura::NamedResults results =
      obscura::RunExplodedView(job, [&](const std::string & stage, double) { m.Progress().Start(stage); });
    for (const auto & [name, value] : results)
      m.Results().Set(name, value);
  });
}
