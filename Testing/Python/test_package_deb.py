# SPDX-License-Identifier: BSD-3-Clause
"""The Debian package CPack makes of the build (`cpack -G DEB`): its control fields and file list, then the package
unpacked into a scratch root (`dpkg -x`, what `dpkg -i` would put under /) and its modules run from there, reading
the presets under that root."""
import os
import re
import shutil
import subprocess
import unittest
import xml.etree.ElementTree as ET

from test_package_install import MODULE_DIR, PresetLookup, run

BUILD = os.environ["OBSCURA_BUILD"]
CPACK = os.environ.get("OBSCURA_CPACK", "cpack")
BUILT_MODULES = os.environ["OBSCURA_BIN"]
TMP = os.path.join(os.environ.get("OBSCURA_TEST_TMP", "/tmp"), "package-deb")


@unittest.skipUnless(shutil.which("dpkg-deb"), "dpkg-deb is not installed")
class DebianPackage(unittest.TestCase, PresetLookup):
    @classmethod
    def setUpClass(cls):
        shutil.rmtree(TMP, ignore_errors=True)
        os.makedirs(TMP)
        out = os.path.join(TMP, "out")
        p = run([CPACK, "-G", "DEB", "--config", os.path.join(BUILD, "CPackConfig.cmake"), "-B", out])
        if p.returncode != 0:
            raise AssertionError("cpack failed:\n" + p.stdout[-4000:] + p.stderr[-4000:])
        debs = [f for f in os.listdir(out) if f.endswith(".deb")]
        if len(debs) != 1:
            raise AssertionError("cpack made %s in %s" % (debs, out))
        cls.deb = os.path.join(out, debs[0])
        cls.root = os.path.join(TMP, "root")
        p = run(["dpkg-deb", "-x", cls.deb, cls.root])
        if p.returncode != 0:
            raise AssertionError("dpkg -x failed: " + p.stderr)
        cls.prefix = os.path.join(cls.root, "usr")

    def field(self, name):
        return run(["dpkg-deb", "-f", self.deb, name]).stdout.strip()

    def test_control_fields(self):
        self.assertEqual(self.field("Package"), "obscura")
        self.assertEqual(self.field("Architecture"), "amd64")
        depends = self.field("Depends")
        # dpkg-shlibdeps found the libraries the modules load: ITK's, VTK's and the C++ runtime's packages.
        for package in ("libinsighttoolkit5", "libvtk9", "libstdc++6", "libgdcm"):
            self.assertRegex(depends, r"(^|, )%s[^,]* \(>= " % re.escape(package), depends)

    def test_modules_in_the_module_folder(self):
        folder = os.path.join(self.prefix, MODULE_DIR)
        self.assertEqual(sorted(os.listdir(folder)), sorted(os.listdir(BUILT_MODULES)))
        for name in os.listdir(folder):
            p = run([os.path.join(folder, name), "--xml"])
            self.assertEqual(p.returncode, 0, name)
            self.assertEqual(ET.fromstring(p.stdout).tag, "executable", name)

    def test_unpacked_volume_info(self):
        scratch = os.path.join(TMP, "info")
        os.makedirs(scratch)
        self.check_volume_info(self.prefix, scratch)

    def test_unpacked_python_package(self):
        self.check_python_package(self.prefix)

    def test_unpacked_modules_read_their_presets(self):
        scratch = os.path.join(TMP, "presets")
        os.makedirs(scratch)
        self.check_presets_from(self.prefix, scratch)


if __name__ == "__main__":
    unittest.main()
