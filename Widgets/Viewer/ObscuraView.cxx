// SPDX-License-Identifier: BSD-3-Clause
/** \file
 * \brief ObscuraView: an interactive viewer of a study (a volume file or DICOM folder) with Obscura's illumination
 * effects on VTK's GPU ray caster (vtkObscuraVolumeIllumination), Qt-free.
 *
 * The study opens with its data-chosen transfer function (ChooseStudyDefaults) from its best view (the lowest
 * viewpoint mutual information, thesis sec. 3.3), framed on the voxels it shows. Each effect's volume is computed by
 * vtkObscuraLogic the first time its key switches it on, then kept: switching it off and on again is a uniform.
 * The keys are listed on screen with their state; --keys types keys after the first render (a test's script).
 *
 * Keys: 1 VOMI ambient occlusion, 2 volumetric AO, 3 obscurance (eq. 5.5), 4 colour bleeding (one of 1-4 at a
 * time; its key again switches it off), the opacity factors 5 VOMI focus+context (eq. 3.9), 7 saliency (sec.
 * 5.5.2), 8 AO gradient (sec. 6.4.2), 9 importance (eq. 7.5) (one at a time), 0 importance colour (eq. 7.4), 6
 * segment focus+context (with --mask), t turntable about the patient's vertical (T: a screenshot a frame), s screenshot
 * (view-NNN.png, the next free number), r back to the best view, h hide the text, q quit. The mouse turns the view
 * (VTK's trackball). */
#include "obscuraError.h"
#include "obscuraViewer.h"
#include "obscuraVolumeIO.h"

#include <CLI/CLI.hpp>
#include <vtkAutoInit.h>

#include <filesystem>
#include <iostream>
#include <sstream>

VTK_MODULE_INIT(vtkRenderingOpenGL2);
VTK_MODULE_INIT(vtkRenderingVolumeOpenGL2);
VTK_MODULE_INIT(vtkInteractionStyle);
VTK_MODULE_INIT(vtkRenderingFreeType);

using obscura::viewer::kProgram;
using obscura::viewer::Options;
using obscura::viewer::Viewer;

namespace
{
std::vector<std::string>
SplitKeys(const std::string & list)
{
  std::vector<std::string> keys;
  std::stringstream        in(list);
  for (std::string key; std::getline(in, key, ',');)
    if (!key.empty())
      keys.push_back(key);
  return keys;
}
} // namespace

int
main(int argc, char ** argv)
{
  Options     o;
  CLI::App    app("ObscuraView: a study with Obscura's illumination effects on VTK's GPU ray caster; the keys are "
                  "listed in the window.",
               kProgram);
  std::string size, keys;
  app.add_option("study", o.study, "the volume: a file (NRRD, NIfTI, MetaImage, DICOM) or a DICOM folder")->required();
  app.add_option("--mask", o.mask, "a label map or .seg.nrrd, resampled onto the study (key 6: focus+context)");
  app.add_option("--segments", o.segments, "the mask's focus segments, names or values (default: all)");
  app.add_option("--size", size, "window size WxH (default 800x800)");
  app.add_option("--keys", keys, "keys typed after the first render, comma-separated (e.g. 2,s,q)");
  app.add_option("--screenshots", o.screenshots, "where 's' writes view-NNN.png (default: the current folder)");
  app.add_flag("--offscreen", o.offscreen, "no window on screen: render, type --keys, exit");
  app.add_option("--shrink", o.shrink, "average the study over N x N x N voxel bins first (default 1)")
    ->check(CLI::Range(1, 16));
  app.add_option("--frames", o.frames, "turntable frames per turn (default 36)")->check(CLI::Range(2, 360));
  app.add_option("--viewpoints", o.viewpoints, "viewpoints searched for the best view (default 42)")
    ->check(CLI::IsMember({ 12, 42, 162, 642, 2562 }));
  try
  {
    app.parse(argc, argv);
    if (!size.empty())
    {
      char               x = 0;
      std::istringstream in(size);
      if (!(in >> o.width >> x >> o.height) || x != 'x' || !in.eof() || o.width < 64 || o.height < 64 ||
          o.width > 8192 || o.height > 8192)
        throw obscura::Error("--size", "'" + size + "' is not WxH with sides of 64 to 8192 pixels");
    }
    if (!o.segments.empty() && o.mask.empty())
      throw obscura::Error("--segments", "needs --mask");
    o.keys = SplitKeys(keys);
    for (const std::string & key : o.keys)
      if (!Viewer::IsKey(key))
        throw obscura::Error("--keys", "'" + key + "' is not a key (" + Viewer::KeyList() + ")");
    std::error_code ec;
    if (!std::filesystem::is_directory(o.screenshots, ec))
      throw obscura::Error(o.screenshots, "is not a folder (--screenshots)");
  }
  catch (const CLI::CallForHelp &)
  {
    std::cout << app.help();
    return 0;
  }
  catch (const CLI::ParseError & e)
  {
    std::cerr << kProgram << ": error: " << e.what() << " (--help lists the options)" << std::endl;
    return 2;
  }
  catch (const obscura::Error & e)
  {
    std::cerr << kProgram << ": error: " << e.what() << std::endl;
    return 2;
  }

  Viewer viewer(o);
  try
  {
    viewer.Load();
    viewer.Open();
  }
  catch (const itk::ExceptionObject & e)
  {
    std::cerr << kProgram << ": error: " << obscura::ItkErrorLine(e) << std::endl;
    return 1;
  }
  catch (const std::exception & e)
  {
    const std::string what = e.what();
    std::cerr << kProgram << ": error: " << what.substr(0, what.find('\n')) << std::endl;
    return 1;
  }
  for (const std::string & key : o.keys)
    if (!viewer.Key(key))
      return 0;
  if (!o.offscreen)
    viewer.Interact();
  return 0;
}
