"""ObscuraTransferFunction as a host runs it: the volume property validates against Slicer's schema and its opacity
points are the optimised opacities, the report holds what figs. 8.3 and 8.4 plot, the segment's importance raises
its visibility share, and bad inputs fail with one line and leave nothing behind."""
import csv
import json
import os
import shutil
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


if __name__ == "__main__":
    unittest.main()
