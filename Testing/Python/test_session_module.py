# SPDX-License-Identifier: BSD-3-Clause
"""ObscuraSession (what ./obscura demo runs) as a host runs it: it computes only what the renders and outputs need,
writes every file its report lists, and refuses a bad session with one line and no outputs."""
import json
import os
import re
import shutil
import subprocess
import unittest

BIN = os.environ["OBSCURA_BIN"]
TMP = os.path.join(os.environ.get("OBSCURA_TEST_TMP", "/tmp"), "session-module")
DATA = os.path.join(os.environ["OBSCURA_SOURCE"], "Testing", "Data")


def session(name, **changes):
    """A copy of the test session with some entries replaced, written beside the test data it names."""
    with open(os.path.join(DATA, "test-session.json")) as f:
        s = json.load(f)
    s.update(changes)
    for key in ("volume", "transferFunction"):
        s[key] = os.path.join(DATA, s[key])
    s["mask"]["path"] = os.path.join(DATA, s["mask"]["path"])
    path = os.path.join(TMP, name + ".json")
    with open(path, "w") as f:
        json.dump(s, f)
    return path


def run(path, out):
    return subprocess.run([os.path.join(BIN, "ObscuraSession"), path, "--outputDirectory", out,
                           "--returnparameterfile", os.path.join(TMP, os.path.basename(out) + ".rp.txt")],
                          capture_output=True, text=True, timeout=300)


class SessionModule(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        shutil.rmtree(TMP, ignore_errors=True)
        os.makedirs(TMP)

    def test_full_session_writes_what_its_report_lists(self):
        out = os.path.join(TMP, "full")
        proc = run(session("full"), out)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        with open(os.path.join(out, "report.json")) as f:
            report = json.load(f)
        computed = {s["name"]: s["computed"] for s in report["stages"]}
        for stage in ("visibility channel", "obscurances", "volumetric AO", "spatial importance", "render stipple",
                      "transfer function design", "exploded view"):
            self.assertTrue(computed[stage], stage)
        # The designed transfer function validates as a Slicer volume property and its slab table has its slabs.
        with open(os.path.join(out, "designed-transfer-function.vp.json")) as f:
            self.assertIn("volumeProperties", json.load(f))
        with open(os.path.join(out, "slabs.csv")) as f:
            self.assertEqual(len(f.read().strip().splitlines()) - 1, int(report["results"]["exploded_slabCount"]))
        self.assertIn("design_divergence", report["results"])
        for path in report["files"]:
            self.assertTrue(os.path.getsize(path) > 0, path)
        with open(os.path.join(out, "report.html")) as f:
            html = f.read()
        for figure in report["figures"]:
            self.assertIn('src="%s"' % os.path.relpath(figure["file"], out), html)
        # The renders use the best view by VMI, which the viewpoint table also gives.
        best = report["viewpoints"]["bestVMI"]
        vmi = report["viewpoints"]["VMI"]
        self.assertEqual(best, min(range(len(vmi)), key=lambda i: (vmi[i], i)))
        self.assertEqual(report["viewpoints"]["chosen"], best)
        # VE, VMI, INF spheres, and the focus' VMI over its voxels when the session renders a focus.
        focus = "VMI (focus)" in report["viewpoints"]
        self.assertEqual(html.count("<svg"), 4 if focus else 3)
        if focus:
            fvmi = report["viewpoints"]["VMI (focus)"]
            self.assertEqual(report["viewpoints"]["focusChosen"], min(range(len(fvmi)), key=lambda i: (fvmi[i], i)))
            for figure in report["figures"]:
                if figure["coverageMap"]:
                    self.assertIn('src="%s"' % os.path.relpath(figure["coverageMap"], out), html)

    def test_only_what_the_renders_need_is_computed(self):
        out = os.path.join(TMP, "shaded-only")
        proc = run(session("shaded-only", outputs=[], renders=[{"name": "plain", "effect": "shaded"}]), out)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        with open(os.path.join(out, "report.json")) as f:
            report = json.load(f)
        computed = {s["name"]: s["computed"] for s in report["stages"]}
        for stage in ("visibility channel", "obscurances", "volumetric AO", "spatial importance",
                      "transfer function design", "exploded view"):
            self.assertFalse(computed[stage], stage)
        self.assertEqual(sorted(os.listdir(out)), ["render-plain.png", "report.html", "report.json"])
        # Stippling alone needs the spatial importance and nothing else.
        out = os.path.join(TMP, "stipple-only")
        proc = run(session("stipple-only", outputs=[], renders=[{"name": "s", "effect": "stipple"}]), out)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        with open(os.path.join(out, "report.json")) as f:
            computed = {s["name"]: s["computed"] for s in json.load(f)["stages"]}
        self.assertTrue(computed["spatial importance"])
        self.assertFalse(computed["obscurances"] or computed["volumetric AO"] or computed["visibility channel"])

    def test_a_bad_session_is_one_line_and_leaves_nothing(self):
        out = os.path.join(TMP, "bad")
        for name, changes, words in (("effect", {"renders": [{"name": "x", "effect": "sparkle"}]}, "sparkle"),
                                     ("output", {"outputs": ["everything"]}, "everything"),
                                     ("views", {"viewpoints": 13}, "viewpoints")):
            proc = run(session("bad-" + name, **changes), out)
            self.assertEqual(proc.returncode, 1, proc.stderr)
            lines = proc.stderr.strip().splitlines()
            self.assertEqual(len(lines), 1, proc.stderr)
            self.assertIn(words, lines[0])
            self.assertTrue(re.match(r"ObscuraSession: error: ", lines[0]), lines[0])
            self.assertFalse(os.path.exists(out) and os.listdir(out), os.listdir(out) if os.path.exists(out) else None)

    def test_a_report_that_cannot_be_written_removes_the_whole_run(self):
        out = os.path.join(TMP, "blocked")
        os.makedirs(os.path.join(out, "report.html"))  # a folder where the page should go
        proc = run(session("blocked"), out)
        self.assertEqual(proc.returncode, 1, proc.stderr)
        self.assertEqual(len(proc.stderr.strip().splitlines()), 1, proc.stderr)
        self.assertEqual(os.listdir(out), ["report.html"])  # nothing of the run is left
        # A failing run leaves no output folder it made itself.
        fresh = os.path.join(TMP, "fresh", "out")
        proc = run(session("fresh", renders=[{"name": "x", "effect": "maskFocus"}],
                           mask={"path": os.path.join(DATA, "test-volume.mha"), "segments": "9999"}), fresh)
        self.assertEqual(proc.returncode, 1, proc.stderr)
        self.assertFalse(os.path.exists(fresh), os.listdir(fresh) if os.path.exists(fresh) else None)

    def test_a_study_replaces_the_sessions_data_not_only_its_volume(self):
        # The session's atlas belongs to its own volume: with a study and no mask of its own it is not applied, the
        # mask renders and the focus share are left out with their reason, and the report names the study.
        out = os.path.join(TMP, "study")
        study = os.path.join(TMP, "my-head.mha")
        shutil.copy(os.path.join(DATA, "test-volume.mha"), study)
        path = session("study", design={"focusShare": 0.4, "viewpoints": 6, "maxIterations": 5})
        proc = subprocess.run([os.path.join(BIN, "ObscuraSession"), path, "--outputDirectory", out, "--volume", study],
                              capture_output=True, text=True, timeout=300)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        with open(os.path.join(out, "report.json")) as f:
            report = json.load(f)
        self.assertEqual(report["name"], "Study my-head")
        self.assertEqual(report["volume"], study)
        self.assertFalse(report.get("mask"))
        stages = {s["name"]: s for s in report["stages"]}
        for left in ("render focus", "design focus share 0.4"):
            self.assertFalse(stages[left]["computed"], left)
            self.assertIn("needs a mask", stages[left]["reason"])
            self.assertIn("test-sphere-labels.mha", stages[left]["reason"])
        self.assertTrue(stages["render vomi-ao"]["computed"])
        self.assertFalse(os.path.exists(os.path.join(out, "render-focus.png")))
        with open(os.path.join(out, "report.html")) as f:
            html = f.read()
        self.assertIn("Study my-head", html)
        self.assertNotIn("test-sphere-labels.mha</code>, regions", html)
        # The intro names the transfer function "auto" chose, not the rule.
        chosen = report["results"]["transferFunctionChosen"]
        self.assertIn("transfer function %s (chosen from the data)" % chosen, html)
        self.assertNotIn("<code>auto</code>", html)
        # The study's own mask comes back in with --mask and --segments.
        out = os.path.join(TMP, "study-masked")
        proc = subprocess.run([os.path.join(BIN, "ObscuraSession"), path, "--outputDirectory", out, "--volume", study,
                               "--mask", os.path.join(DATA, "test-sphere-labels.mha"), "--segments", "1"],
                              capture_output=True, text=True, timeout=300)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        with open(os.path.join(out, "report.json")) as f:
            report = json.load(f)
        self.assertTrue({s["name"]: s for s in report["stages"]}["render focus"]["computed"])
        self.assertEqual(float(report["results"]["maskShareInObject"]), 1.0)

    def test_the_modality_flag_decides_the_auto_transfer_function_before_the_intensities(self):
        # A volume file carries no modality: the intensities decide, unless --modality names one (CT: a CT preset).
        study = os.path.join(TMP, "modality-head.mha")
        shutil.copy(os.path.join(DATA, "test-volume.mha"), study)
        path = session("modality", renders=[{"name": "shaded", "effect": "shaded"}], outputs=[])
        chosen = {}
        for modality in ("", "CT", "MR"):
            out = os.path.join(TMP, "modality-" + (modality or "none"))
            args = ["--modality", modality] if modality else []
            proc = subprocess.run([os.path.join(BIN, "ObscuraSession"), path, "--outputDirectory", out,
                                   "--volume", study] + args, capture_output=True, text=True, timeout=300)
            self.assertEqual(proc.returncode, 0, proc.stderr)
            with open(os.path.join(out, "report.json")) as f:
                report = json.load(f)
            chosen[modality] = report["results"]["transferFunctionChosen"]
            if modality:
                self.assertTrue(any(("modality " + modality).lower() in n.lower() for n in report["notes"]),
                                report["notes"])
            if not modality:
                self.assertTrue(any("no modality" in n for n in report["notes"]), report["notes"])
        # The synthetic head's range is not Hounsfield's: as CT the CT presets are transparent over it, so the rule
        # falls back to a grey ramp; as MR (or unnamed, from its intensities) an MR preset.
        self.assertEqual(chosen["CT"], "grey ramp", chosen)
        self.assertTrue(chosen["MR"].startswith("MR"), chosen)
        self.assertEqual(chosen[""], chosen["MR"], chosen)

    def test_study_options_that_do_not_fit_are_one_line_and_leave_nothing(self):
        path = session("study-bad")
        study = os.path.join(DATA, "test-volume.mha")
        for args, words in ((["--volume", study, "--segments", "1"], "segments: are given without a --mask"),
                            (["--seriesUID", "1.2.3"], "seriesUID: picks a series of a --volume DICOM study")):
            out = os.path.join(TMP, "study-bad")
            proc = subprocess.run([os.path.join(BIN, "ObscuraSession"), path, "--outputDirectory", out] + args,
                                  capture_output=True, text=True, timeout=300)
            self.assertEqual(proc.returncode, 1, proc.stderr)
            lines = proc.stderr.strip().splitlines()
            self.assertEqual(len(lines), 1, proc.stderr)
            self.assertIn(words, lines[0])
            self.assertFalse(os.path.exists(out))

    def test_the_mni_atlas_on_a_head_ct_is_refused(self):
        ct = os.path.join(os.environ.get("OBSCURA_SHARED", ""), "data", "CT_AVM.nii.gz")
        atlas = os.path.join(os.environ.get("OBSCURA_MRICRON_DATA", ""), "aal.nii.gz")
        if not (os.path.exists(ct) and os.path.exists(atlas)):
            self.skipTest("needs ../shared/data/CT_AVM.nii.gz and mricron-data's aal.nii.gz")
        out = os.path.join(TMP, "wrong-atlas")
        proc = subprocess.run([os.path.join(BIN, "ObscuraSession"), session("wrong-atlas"), "--outputDirectory", out,
                               "--volume", ct, "--mask", atlas, "--segments", "Hippocampus_L,Hippocampus_R"],
                              capture_output=True, text=True, timeout=300)
        self.assertEqual(proc.returncode, 1, proc.stderr)
        lines = proc.stderr.strip().splitlines()
        self.assertEqual(len(lines), 1, proc.stderr)
        for words in (atlas, ct, "does not belong to this study"):
            self.assertIn(words, lines[0])
        # Half the MNI hippocampi fall in the CT's object by chance (its dilated vessel tree): refused all the same.
        share = float(re.search(r"only ([0-9.]+)%", lines[0]).group(1))
        self.assertLess(share, 80.0)
        self.assertFalse(os.path.exists(out))


if __name__ == "__main__":
    unittest.main()
