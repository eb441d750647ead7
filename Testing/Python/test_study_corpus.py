# SPDX-License-Identifier: BSD-3-Clause
"""The main job on every real study the set-up installs or ../shared holds, with no tuning (issue 18, item 5): the
default session (Testing/Data/corpus-session.json: every effect but the mask's, the heavy stages at small settings,
transfer function and radii chosen from the data) must run, and in every measured render the object must span at
least 70% of the frame's smaller side, fog it by under 0.01 and show a mean luminance (its own colour, opacity
weighted: obscuraFocusMeasures.h's ShownLuminance) between 0.25 and 0.85. Each figure is printed beside its bar;
each study skips visibly where its data is absent."""
import json
import os
import shutil
import subprocess
import unittest

BIN = os.environ["OBSCURA_BIN"]
TMP = os.path.join(os.environ.get("OBSCURA_TEST_TMP", "/tmp"), "study-corpus")
SESSION = os.path.join(os.environ["OBSCURA_SOURCE"], "Testing", "Data", "corpus-session.json")
MRICRON = os.environ.get("OBSCURA_MRICRON_DATA", "")
SHARED = os.path.join(os.environ.get("OBSCURA_SHARED", ""), "data")
ITK = os.environ.get("OBSCURA_ITK_DATA", "")
PYDICOM = os.environ.get("OBSCURA_PYDICOM_DATA", "")

STUDIES = {
    "ch2bet": os.path.join(MRICRON, "ch2bet.nii.gz"),
    "ch2better": os.path.join(MRICRON, "ch2better.nii.gz"),
    "MR_Gd": os.path.join(SHARED, "MR_Gd.nii.gz"),
    "chris_MRA": os.path.join(SHARED, "chris_MRA.nii.gz"),
    "CT_AVM": os.path.join(SHARED, "CT_AVM.nii.gz"),
    "KmeansTest_T1UCharRaw": os.path.join(ITK, "KmeansTest_T1UCharRaw.nii.gz"),
    "BrainProtonDensity3Slices": os.path.join(ITK, "BrainProtonDensity3Slices.mha"),
    "CT5N": os.path.join(PYDICOM, "dicomdirtests", "98892001", "CT5N"),
}
FOG_BAR = 0.01
SPAN_BAR = 0.7
LUMINANCE_BAR = (0.25, 0.85)


class StudyCorpus(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        shutil.rmtree(TMP, ignore_errors=True)
        os.makedirs(TMP)

    def test_the_default_session_runs_on_every_study_without_fog(self):
        ran = 0
        missed = []  # every render that misses a bar, all reported together
        for name, path in STUDIES.items():
            with self.subTest(study=name):
                if not os.path.exists(path):
                    print("SKIP %s: %s is absent" % (name, path))
                    continue
                out = os.path.join(TMP, name)
                proc = subprocess.run([os.path.join(BIN, "ObscuraSession"), SESSION, "--outputDirectory", out,
                                       "--volume", path], capture_output=True, text=True, timeout=900)
                self.assertEqual(proc.returncode, 0, proc.stderr)
                ran += 1
                with open(os.path.join(out, "report.json")) as f:
                    report = json.load(f)
                results = report["results"]
                renders = sorted(k[len("fogLevel_"):] for k in results if k.startswith("fogLevel_"))
                self.assertGreaterEqual(len(renders), 9, name)  # every render but the exploded one is measured
                self.assertTrue(report["notes"], "the report says what was chosen for " + name)
                print("%s (transfer function %s):" % (name, results.get("transferFunctionChosen")))
                for r in renders:
                    fog = float(results["fogLevel_" + r])
                    span = float(results.get("objectSpan_" + r, "0"))
                    luminance = float(results.get("objectLuminance_" + r, "nan"))
                    opacity = float(results.get("objectOpacity_" + r, "nan"))
                    print("  %-28s fog %.4f (bar < %g)  span %.3f (bar >= %g)  luminance %.3f (bar %g..%g)  opacity %.2f"
                          % (r, fog, FOG_BAR, span, SPAN_BAR, luminance, *LUMINANCE_BAR, opacity))
                    if fog >= FOG_BAR:
                        missed.append("%s %s: fog %.4f" % (name, r, fog))
                    if span < SPAN_BAR:
                        missed.append("%s %s: span %.3f" % (name, r, span))
                    if not LUMINANCE_BAR[0] <= luminance <= LUMINANCE_BAR[1]:
                        missed.append("%s %s: luminance %.3f" % (name, r, luminance))
        self.assertEqual(missed, [])
        if ran == 0:
            self.skipTest("no real study is installed")


if __name__ == "__main__":
    unittest.main()
