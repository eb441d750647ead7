# SPDX-License-Identifier: BSD-3-Clause
"""ObscuraTransferFunction as a host runs it: the volume property validates against Slicer's schema and its opacity
points are the optimised opacities, the report holds what figs. 8.3 and 8.4 plot, the segment's importance raises
its visibility share, the focus share, background, appearance and slot map options do what they say, and bad inputs
fail with one line and leave nothing behind."""
import csv
import gzip
import json
import os
import shutil
import struct
import subprocess
import unittest

import jsonschema

BIN = os.environ["OBSCURA_BIN"]
SOURCE = os.environ["OBSCURA_SOURCE"]
TMP = os.path.join(os.environ.get("OBSCURA_TEST_TMP", "/tmp"), "transfer-function")
DATA = os.path.join(SOURCE, "Testing", "Data")
VOLUME = os.path.join(DATA, "test-volume.mha")
LABELS = os.path.join(DATA, "test-sphere-labels.mha")
SCHEMA = os.path.join(DATA, "volume-property-schema-v1.0.0.json")
MODULE = os.path.join(BIN, "ObscuraTransferFunction")


def run(*args):
    rp = os.path.join(TMP, "rp.txt")
    if os.path.exists(rp):
        os.remove(rp)
    proc = subprocess.run([MODULE] + list(args) + ["--returnparameterfile", rp], capture_output=True, text=True,
                          timeout=300)
    results = {}
    if proc.returncode == 0:
        with open(rp) as f:
            for line in f:
                k, v = line.split(" = ", 1)
                results[k] = v.strip()
    return proc, results


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


class TransferFunctionModule(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        shutil.rmtree(TMP, ignore_errors=True)
        os.makedirs(TMP)

    def design(self, name, segments):
        out = os.path.join(TMP, name + ".vp.json")
        report = os.path.join(TMP, name)
        proc, r = run(VOLUME, out, "--mask", LABELS, "--segments", segments, "--report", report,
                      "--augmentedVolume", os.path.join(TMP, name + ".nrrd"))
        self.assertEqual(proc.returncode, 0, proc.stderr)
        return out, report, r

    def test_output_validates_and_reproduces_the_opacities(self):
        out, report, r = self.design("weighted", "1=1,*=0.2")
        with open(out) as f:
            document = json.load(f)
        with open(SCHEMA) as f:
            jsonschema.validate(document, json.load(f))
        self.assertEqual(r["converged"], "true")
        self.assertLess(float(r["divergence"]), 0.001)
        self.assertLess(float(r["divergence"]), float(r["initialDivergence"]))
        # One opacity point per bin, in bin order, holding the optimised opacity.
        points = document["volumeProperties"][0]["components"][0]["scalarOpacity"]["points"]
        opacities = rows(os.path.join(report, "opacities.csv"))
        self.assertEqual(len(points), len(opacities))
        for point, row in zip(points, opacities):
            self.assertAlmostEqual(point["y"], float(row["finalOpacity"]), places=12)
        # Report: the objective per iteration and the three distributions (each sums to 1).
        history = rows(os.path.join(report, "objective.csv"))
        self.assertEqual(len(history), int(r["iterations"]) + 1)
        self.assertAlmostEqual(float(history[0]["divergence"]), float(r["initialDivergence"]), places=12)
        dist = rows(os.path.join(report, "distributions.csv"))
        for column in ("target", "initial", "final"):
            self.assertAlmostEqual(sum(float(d[column]) for d in dist), 1.0, places=9)
        for plot in ("objective.svg", "distributions.svg"):
            with open(os.path.join(report, plot)) as f:
                self.assertIn("<svg", f.read())
        segments = rows(os.path.join(report, "segments.csv"))
        self.assertEqual([s["name"] for s in segments][0], "*")
        self.assertAlmostEqual(float(segments[1]["finalShare"]), float(r["segmentVisibilityShare"]), places=12)

    def test_importance_raises_the_segment_share(self):
        _, _, weighted = self.design("weighted2", "1=1,*=0.2")
        _, _, plain = self.design("plain", "1=1,*=1")
        self.assertGreater(float(weighted["segmentVisibilityShare"]), float(plain["segmentVisibilityShare"]))

    def test_bad_inputs_are_one_line_errors_and_leave_nothing(self):
        out = os.path.join(TMP, "bad.vp.json")
        report = os.path.join(TMP, "bad-report")
        for args, needle in ((["--mask", LABELS, "--segments", "7=1"], "7"),
                             (["--segments", "1=1"], "mask"),
                             (["--target", "occurrence*colour"], "colour"),
                             (["--target", "gradient"], "gradient"),
                             (["--initialTransferFunction", os.path.join(TMP, "none.vp.json")], "none.vp.json"),
                             (["--intensityImportance", "10-20=1"], "intensityImportance"),
                             (["--viewpoint", "9"], "viewpoint")):
            proc, _ = run(VOLUME, out, "--report", report, *args)
            self.assertNotEqual(proc.returncode, 0, args)
            self.assertEqual(len(proc.stderr.strip().splitlines()), 1, proc.stderr)
            self.assertIn(needle, proc.stderr)
            self.assertFalse(os.path.exists(out), args)
            self.assertFalse(os.path.exists(report), args)


    def test_focus_share_background_appearance_and_slot_map(self):
        out = os.path.join(TMP, "share.vp.json")
        report = os.path.join(TMP, "share")
        slots = os.path.join(TMP, "share-slots.nrrd")
        appearance = os.path.join(DATA, "test-ramp.vp.json")
        proc, r = run(VOLUME, out, "--mask", LABELS, "--segments", "1", "--focusShare", "0.3", "--report", report,
                      "--slotMap", slots, "--appearance", appearance, "--background", "none")
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assertEqual(float(r["focusShareAsked"]), 0.3)
        self.assertAlmostEqual(float(r["focusShareTarget"]), 0.3, places=9)
        self.assertEqual(r["backgroundRange"], "none")
        self.assertEqual(float(r["backgroundVoxelShare"]), 0.0)
        for name in ("initialFocusShare", "focusShareReached", "focusShareScaled", "finalDivergenceScaled"):
            self.assertTrue(0.0 <= float(r[name]) < 10.0, name)
        # The written property keeps the appearance's shading and lighting; only the opacity is designed, scaled.
        with open(appearance) as f:
            look = json.load(f)["volumeProperties"][0]["components"][0]
        with open(out) as f:
            written = json.load(f)["volumeProperties"][0]["components"][0]
        self.assertEqual(written["shade"], look["shade"])
        self.assertEqual(written["lighting"], look["lighting"])
        scale = float(r["opacityScale"])
        self.assertGreaterEqual(scale, 1.0)
        if scale < 256.0:
            self.assertGreaterEqual(float(r["luminance"]), 0.75 * float(r["presetLuminance"]))
        # An explicit scale is written as given.
        fixed = os.path.join(TMP, "share-fixed.vp.json")
        proc, rf = run(VOLUME, fixed, "--mask", LABELS, "--segments", "1", "--focusShare", "0.3", "--appearance",
                       appearance, "--opacityScale", "1")
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assertEqual(float(rf["opacityScale"]), 1.0)
        self.assertEqual(rf["finalDivergenceScaled"], rf["divergence"])
        self.assertEqual(rf["focusShareScaled"], rf["focusShareReached"])
        self.assertNotIn("luminance", rf)
        points = written["scalarOpacity"]["points"]
        opacities = rows(os.path.join(report, "opacities.csv"))
        for point, row in zip(points, opacities):
            alpha = float(row["finalOpacity"])
            self.assertAlmostEqual(float(row["writtenOpacity"]), 1.0 - (1.0 - alpha) ** scale, places=9)
            self.assertAlmostEqual(point["y"], float(row["writtenOpacity"]), places=12)
        # The slot map: 0 context, 1 the listed segment, as many voxels as segmentVoxelShare says.
        with open(slots, "rb") as f:
            raw = f.read()
        head, data = raw.split(b"\n\n", 1)
        fields = dict(line.split(": ", 1) for line in head.decode().splitlines()[1:] if ": " in line)
        self.assertEqual(fields["type"], "unsigned short")
        sizes = [int(v) for v in fields["sizes"].split()]
        count = sizes[0] * sizes[1] * sizes[2]
        if fields.get("encoding") == "gzip":
            data = gzip.decompress(data)
        values = struct.unpack("<%dH" % count, data[:2 * count])
        self.assertEqual(set(values), {0, 1})
        self.assertAlmostEqual(values.count(1) / count, float(r["segmentVoxelShare"]), places=9)

    def test_new_options_bad_inputs_are_one_line_errors_and_leave_nothing(self):
        out = os.path.join(TMP, "bad-new.vp.json")
        report = os.path.join(TMP, "bad-new-report")
        slots = os.path.join(TMP, "bad-new-slots.nrrd")
        mask = ["--mask", LABELS, "--segments", "1"]
        for args, needle in ((mask + ["--focusShare", "0"], "focusShare"),
                             (mask + ["--focusShare", "1"], "context vanishes"),
                             (mask + ["--focusShare", "1.5"], "focusShare"),
                             (mask + ["--focusShare", "half"], "focusShare"),
                             (["--focusShare", "0.4"], "needs a focus"),
                             (["--background", "10-20"], "background"),
                             (["--background", "20:10"], "background"),
                             (["--appearance", "No-Such-Preset"], "No-Such-Preset"),
                             (["--appearance", os.path.join(TMP, "none.vp.json")], "none.vp.json"),
                             (["--slotMap", slots], "slotMap"),
                             (["--opacityScale", "0.5"], "opacityScale"),
                             (mask + ["--slotMap", slots, "--focusShare", "0"], "focusShare")):
            proc, _ = run(VOLUME, out, "--report", report, *args)
            self.assertNotEqual(proc.returncode, 0, args)
            self.assertEqual(len(proc.stderr.strip().splitlines()), 1, proc.stderr)
            self.assertIn(needle, proc.stderr)
            for path in (out, report, slots):
                self.assertFalse(os.path.exists(path), (args, path))


if __name__ == "__main__":
    unittest.main()
