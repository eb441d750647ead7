# SPDX-License-Identifier: BSD-3-Clause
"""The module folder as a host sees it: a host (3D Slicer's module paths) runs every executable in the folder with
`--xml` and a short timeout, and takes whatever answers with an Execution-Model <executable> as a module. The
folder ($OBSCURA_BIN, build/lib/Obscura/cli-modules) must hold the modules Resources/Modules describes, and nothing
else: a test or benchmark program there would run its whole suite, or a benchmark, when probed."""
import os
import stat
import subprocess
import tempfile
import unittest
import xml.etree.ElementTree as ET

BIN = os.environ["OBSCURA_BIN"]
SOURCE = os.environ["OBSCURA_SOURCE"]
TMP = os.environ.get("OBSCURA_TEST_TMP", tempfile.gettempdir())
DESCRIPTIONS = os.path.join(SOURCE, "Resources", "Modules")
# A host waits a few seconds for a description; a module prints its embedded one at once.
PROBE_TIMEOUT = 10


def probe(path):
    """What a host makes of `path`: None for a module, else why it is not one (one line)."""
    mode = os.stat(path).st_mode
    if not stat.S_ISREG(mode):
        return "not a regular file"
    if not os.access(path, os.X_OK):
        return "not executable"
    try:
        proc = subprocess.run([path, "--xml"], stdin=subprocess.DEVNULL, capture_output=True,
                              timeout=PROBE_TIMEOUT)
    except subprocess.TimeoutExpired:
        return "no answer to --xml within %d s" % PROBE_TIMEOUT
    if proc.returncode != 0:
        return "--xml exits %d" % proc.returncode
    try:
        root = ET.fromstring(proc.stdout)
    except ET.ParseError as e:
        return "--xml prints no XML (%s)" % e
    if root.tag != "executable":
        return "--xml prints <%s>, not an Execution-Model <executable>" % root.tag
    for child in ("title", "description", "parameters"):
        if root.find(child) is None:
            return "the <executable> has no <%s>" % child
    return None


class ModuleFolder(unittest.TestCase):
    def test_every_entry_is_a_module(self):
        entries = sorted(os.listdir(BIN))
        self.assertTrue(entries, "the module folder %s is empty" % BIN)
        refused = {name: probe(os.path.join(BIN, name)) for name in entries}
        refused = {name: why for name, why in refused.items() if why}
        self.assertEqual(refused, {}, "not modules, in %s" % BIN)

    def test_the_folder_holds_the_described_modules(self):
        described = sorted(f[:-len(".xml")] for f in os.listdir(DESCRIPTIONS) if f.endswith(".xml"))
        self.assertEqual(sorted(os.listdir(BIN)), described)

    def test_each_module_prints_its_own_description(self):
        for name in os.listdir(BIN):
            with open(os.path.join(DESCRIPTIONS, name + ".xml"), "rb") as f:
                expected = ET.fromstring(f.read()).findtext("title")
            out = subprocess.run([os.path.join(BIN, name), "--xml"], capture_output=True, timeout=PROBE_TIMEOUT)
            self.assertEqual(ET.fromstring(out.stdout).findtext("title"), expected, name)

    def test_the_probe_refuses_what_is_not_a_module(self):
        """The probe above can fail: each kind of stranger a folder could hold is refused."""
        folder = tempfile.mkdtemp(dir=TMP if os.path.isdir(TMP) else None)
        scripts = {
            "talks": "#!/bin/sh\necho 'running 312 tests'\n",
            "fails": "#!/bin/sh\nexit 3\n",
            "other-xml": "#!/bin/sh\necho '<testsuites/>'\n",
            "hangs": "#!/bin/sh\nexec sleep %d\n" % (PROBE_TIMEOUT + 20),
        }
        for name, text in scripts.items():
            path = os.path.join(folder, name)
            with open(path, "w") as f:
                f.write(text)
            os.chmod(path, 0o755)
        data = os.path.join(folder, "notes.txt")
        with open(data, "w") as f:
            f.write("not a program\n")
        self.assertEqual(probe(os.path.join(folder, "talks")).split(" (")[0], "--xml prints no XML")
        self.assertEqual(probe(os.path.join(folder, "fails")), "--xml exits 3")
        self.assertEqual(probe(os.path.join(folder, "other-xml")),
                         "--xml prints <testsuites>, not an Execution-Model <executable>")
        self.assertEqual(probe(os.path.join(folder, "hangs")), "no answer to --xml within %d s" % PROBE_TIMEOUT)
        self.assertEqual(probe(data), "not executable")
        self.assertEqual(probe(folder), "not a regular file")


if __name__ == "__main__":
    unittest.main()
