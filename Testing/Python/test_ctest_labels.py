# SPDX-License-Identifier: BSD-3-Clause
"""Where each GoogleTest case runs (Testing/CMakeLists.txt): the tests a source file names on its
`// obscura-real-data:` lines, and every test of a *RealDataTest.cxx file, carry the label realdata (the Release run
only); every other case of the drivers carries unit (the sanitizer builds too), acceptance, or hostview (the host-view
driver ObscuraHostTests, which needs an X display: the Release run only). A name that matches no
test would silently leave a slow real-data test under the sanitizers, so each must match one."""
import fnmatch
import os
import pathlib
import re
import subprocess
import unittest

SOURCE = pathlib.Path(os.environ.get("OBSCURA_SOURCE", pathlib.Path(__file__).resolve().parents[2]))
BUILD = os.environ.get("OBSCURA_BUILD")
CASE = re.compile(r"^TEST(?:_F|_P)?\((\w+),\s*(\w+)\)", re.M)


def listed(label):
    """The ctest entries with LABEL in this build."""
    out = subprocess.run(["ctest", "-N", "-L", "^%s$" % label], cwd=BUILD, check=True, capture_output=True,
                         text=True).stdout
    return set(re.findall(r"Test +#\d+: (\S+)", out))


def test_sources():
    return sorted(list(SOURCE.glob("Logic/*/Testing/*Test.cxx")) + list(SOURCE.glob("Testing/Cxx/*Test.cxx")))


class CtestLabelsTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        if not BUILD:
            raise unittest.SkipTest("OBSCURA_BUILD not set (run through ctest)")
        cls.realdata, cls.unit, cls.acceptance = listed("realdata"), listed("unit"), listed("acceptance")
        cls.hostview = listed("hostview")

    def test_every_real_data_name_is_a_test_with_that_label(self):
        for src in test_sources():
            text = src.read_text()
            cases = ["%s.%s" % m for m in CASE.findall(text)]
            patterns = [p for line in re.findall(r"^// obscura-real-data: (.*)$", text, re.M) for p in line.split()]
            if src.name.endswith("RealDataTest.cxx"):
                patterns += cases
            for p in patterns:
                mine = fnmatch.filter(cases, p)
                self.assertTrue(mine, "%s: '%s' names no test of this file" % (src.name, p))
                for case in mine:
                    self.assertIn(case, self.realdata | self.hostview,
                                  "%s: %s is not labelled realdata" % (src.name, case))
                    self.assertNotIn(case, self.unit, "%s: %s still runs under the sanitizers" % (src.name, case))

    def test_every_case_has_exactly_one_label(self):
        every = set()
        for src in test_sources():
            every.update("%s.%s" % m for m in CASE.findall(src.read_text()))
        labelled = [self.realdata, self.unit, self.acceptance, self.hostview]
        for case in sorted(every):
            # A TEST_P case is listed per parameter as [Prefix/]Suite.Name/Parameter.
            holders = [s for s in labelled if case in s or any(re.search(r"(^|/)%s/" % re.escape(case), t) for t in s)]
            self.assertEqual(len(holders), 1, case)


if __name__ == "__main__":
    unittest.main()
