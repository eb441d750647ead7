# SPDX-License-Identifier: BSD-3-Clause
"""`cmake --install` into a scratch prefix, as a user or a packager runs it, then the install used from outside the
build: its layout, a move of the whole prefix (nothing may point back into the build or source tree: the modules
find their presets from their own path), and a downstream project (Testing/Downstream) that configures with
find_package(Obscura), builds, installs into the moved prefix and runs."""
import os
import shutil
import struct
import subprocess
import unittest

BUILD = os.environ["OBSCURA_BUILD"]
SOURCE = os.environ["OBSCURA_SOURCE"]
CMAKE = os.environ.get("OBSCURA_CMAKE", "cmake")
CCACHE = os.environ.get("OBSCURA_CCACHE", "")
MODULE_DIR = os.environ.get("OBSCURA_MODULE_DIR", "lib/Obscura/cli-modules")
BUILT_MODULES = os.environ["OBSCURA_BIN"]
TMP = os.path.join(os.environ.get("OBSCURA_TEST_TMP", "/tmp"), "package-install")

# The synthetic volume: values 0..23 in file order on a 4 x 3 x 2 grid, so min 0, max 23, mean 11.5.
SIZE = (4, 3, 2)
SPACING = (0.5, 0.75, 1.25)
ORIGIN = (-4.0, 2.0, 10.0)


def write_volume(path, scale=1.0):
    """A raw little-endian float NRRD in LPS (values i * scale), written with the standard library only."""
    header = ("NRRD0004\ntype: float\ndimension: 3\nspace: left-posterior-superior\nsizes: %d %d %d\n"
              "space directions: (%g,0,0) (0,%g,0) (0,0,%g)\nspace origin: (%g,%g,%g)\nencoding: raw\n"
              "endian: little\n\n") % (SIZE + SPACING + ORIGIN)
    count = SIZE[0] * SIZE[1] * SIZE[2]
    with open(path, "wb") as f:
        f.write(header.encode("ascii"))
        f.write(struct.pack("<%df" % count, *(i * scale for i in range(count))))


def run(args, **kwargs):
    return subprocess.run(args, capture_output=True, text=True, stdin=subprocess.DEVNULL, timeout=240, **kwargs)


class PresetLookup:
    """Checks shared with test_package_deb: the modules under `prefix` read the presets under `prefix`."""

    def check_presets_from(self, prefix, scratch):
        modules = os.path.join(prefix, MODULE_DIR)
        presets = os.path.join(prefix, "share", "obscura", "Presets")
        volume = os.path.join(scratch, "ramp.nrrd")
        write_volume(volume, scale=10.0)  # 0..230: MR-Brain's range is 0..255
        # Taken out of this copy only: a module that still read the source tree's presets would find it.
        os.remove(os.path.join(presets, "CT-Bone.vp.json"))
        render = os.path.join(modules, "ObscuraRender")
        png = os.path.join(scratch, "render.png")
        p = run([render, volume, png, "--preset", "MR-Brain", "--size", "16,16"])
        self.assertEqual(p.returncode, 0, p.stderr)
        self.assertTrue(os.path.getsize(png) > 0)
        p = run([render, volume, png, "--preset", "CT-Bone", "--size", "16,16"])
        self.assertEqual(p.returncode, 1, p.stdout)
        self.assertIn('no preset "CT-Bone" in %s ' % os.path.normpath(presets), p.stderr)

    def check_volume_info(self, prefix, scratch):
        volume = os.path.join(scratch, "info.nrrd")
        write_volume(volume)
        p = run([os.path.join(prefix, MODULE_DIR, "ObscuraVolumeInfo"), volume])
        self.assertEqual(p.returncode, 0, p.stderr)
        lines = p.stdout.splitlines()
        for expected in ("Dimensions  4 x 3 x 2 (24 voxels)", "Spacing     0.5 x 0.75 x 1.25 mm",
                         "Origin      -4, 2, 10 mm (LPS)", "Minimum     0", "Maximum     23", "Mean        11.5"):
            self.assertIn(expected, lines)


    def check_python_package(self, prefix):
        """`import obscura` from the install: the wrapped vtkObscuraLogic computes on a vtkImageData."""
        script = ("import obscura\n"
                  "from vtkmodules.vtkCommonDataModel import vtkImageData\n"
                  "from vtkmodules.util.vtkConstants import VTK_FLOAT\n"
                  "image = vtkImageData(); image.SetDimensions(6, 5, 4); image.AllocateScalars(VTK_FLOAT, 1)\n"
                  "image.GetPointData().GetScalars().Fill(2.0)\n"
                  "logic = obscura.vtkObscuraLogic()\n"
                  "assert logic.SetVolume(image), logic.GetLastErrorMessage()\n"
                  "delta = logic.ComputeSpatialImportance(1)\n"
                  "print(obscura.__file__)\n"
                  "print(delta.GetDimensions(), delta.GetScalarRange())\n")
        # No LD_LIBRARY_PATH: the Python module finds libvtkObscuraHost.so beside the package ($ORIGIN/../../..).
        env = dict(os.environ, PYTHONPATH=os.path.join(prefix, "lib", "python3", "dist-packages"))
        env.pop("LD_LIBRARY_PATH", None)
        p = run(["/usr/bin/python3", "-c", script], env=env, cwd="/")
        self.assertEqual(p.returncode, 0, p.stderr)
        lines = p.stdout.splitlines()
        self.assertTrue(lines[0].startswith(os.path.join(prefix, "lib", "python3", "dist-packages", "obscura")), lines)
        self.assertEqual(lines[1], "(6, 5, 4) (0.0, 0.0)")  # a constant volume: G*V - V = 0 everywhere


class PackageInstall(unittest.TestCase, PresetLookup):
    @classmethod
    def setUpClass(cls):
        shutil.rmtree(TMP, ignore_errors=True)
        os.makedirs(TMP)
        cls.prefix = os.path.join(TMP, "prefix")
        p = run([CMAKE, "--install", BUILD, "--prefix", cls.prefix])
        if p.returncode != 0:
            raise AssertionError("cmake --install failed:\n" + p.stdout + p.stderr)
        # Everything below runs on a moved copy: an install must not depend on where it was made.
        cls.moved = os.path.join(TMP, "moved", "obscura")
        shutil.copytree(cls.prefix, cls.moved, symlinks=True)
        shutil.rmtree(cls.prefix)

    def test_layout(self):
        self.assertEqual(sorted(os.listdir(os.path.join(self.moved, MODULE_DIR))), sorted(os.listdir(BUILT_MODULES)))
        for path in ("include/Obscura/vtkObscuraLogic.h", "include/Obscura/vtkObscuraHostModule.h",
                     "lib/libvtkObscuraHost.so", "lib/python3/dist-packages/obscura/__init__.py", "include/Obscura/itkSpatialImportanceImageFilter.h",
                     "include/Obscura/obscuraModule.h", "lib/libObscuraLogic.a", "lib/libObscuraWidgets.a",
                     "lib/cmake/Obscura/ObscuraConfig.cmake", "lib/cmake/Obscura/ObscuraConfigVersion.cmake",
                     "lib/cmake/Obscura/ObscuraTargets.cmake", "share/obscura/Presets/MR-Brain.vp.json",
                     "share/obscura/ColorMaps/viridis.csv", "share/obscura/Scenes/demo.json",
                     "share/obscura/Modules/ObscuraVolumeInfo.xml", "share/obscura/Workflow/Snakefile"):
            self.assertTrue(os.path.isfile(os.path.join(self.moved, path)), path)

    def test_package_files_name_neither_tree(self):
        cmake_dir = os.path.join(self.moved, "lib", "cmake", "Obscura")
        for name in os.listdir(cmake_dir):
            with open(os.path.join(cmake_dir, name)) as f:
                text = f.read()
            for tree in (os.path.realpath(BUILD), os.path.realpath(SOURCE), TMP):
                self.assertNotIn(tree, text, "%s names %s" % (name, tree))

    def test_moved_modules_read_their_presets(self):
        scratch = os.path.join(TMP, "presets")
        os.makedirs(scratch)
        self.check_presets_from(self.moved, scratch)

    def test_moved_volume_info(self):
        scratch = os.path.join(TMP, "info")
        os.makedirs(scratch)
        self.check_volume_info(self.moved, scratch)

    def test_moved_python_package(self):
        self.check_python_package(self.moved)

    def test_downstream_project(self):
        build = os.path.join(TMP, "downstream-build")
        configure = [CMAKE, "-S", os.path.join(SOURCE, "Testing", "Downstream"), "-B", build,
                     "-DCMAKE_BUILD_TYPE=Release", "-DCMAKE_PREFIX_PATH=" + self.moved,
                     "-DCMAKE_INSTALL_PREFIX=" + self.moved]
        if CCACHE:
            configure.append("-DCMAKE_CXX_COMPILER_LAUNCHER=" + CCACHE)
        for step in (configure, [CMAKE, "--build", build, "-j", "2"], [CMAKE, "--install", build]):
            p = run(step)
            self.assertEqual(p.returncode, 0, " ".join(step) + "\n" + p.stdout[-4000:] + p.stderr[-4000:])
        with open(os.path.join(build, "CMakeCache.txt")) as f:
            cache = f.read()
        self.assertIn("Obscura_DIR:PATH=" + os.path.join(self.moved, "lib", "cmake", "Obscura"), cache)
        p = run([os.path.join(self.moved, "bin", "ObscuraDownstream")])
        self.assertEqual(p.returncode, 0, p.stdout + p.stderr)
        lines = p.stdout.splitlines()
        self.assertEqual(len(lines), 7, p.stdout)
        self.assertTrue(all(line.startswith("ok ") for line in lines[:5]), p.stdout)
        self.assertEqual(lines[5], "presets: " + os.path.join(self.moved, "share", "obscura", "Presets"))
        self.assertEqual(lines[6], "colour maps: " + os.path.join(self.moved, "share", "obscura", "ColorMaps"))


if __name__ == "__main__":
    unittest.main()
