# SPDX-License-Identifier: BSD-3-Clause
"""ObscuraExplodedView driven as a host would: a stacked, textured six-layer volume (the most structured view is the
stacking axis; bottom-up and top-down cuts fall between the layers), ch2 when installed, and bad inputs (one line on
stderr naming the file and the problem, non-zero exit, no outputs left)."""
import csv
import json
import os
import random
import shutil
import subprocess
import unittest

from test_bad_inputs import write_mha

BIN = os.environ["OBSCURA_BIN"]
TMP = os.path.join(os.environ.get("OBSCURA_TEST_TMP", "/tmp"), "exploded-view")
MRICRON = os.environ.get("OBSCURA_MRICRON_DATA", "/usr/share/mricron/templates")


def run(*args):
    return subprocess.run([os.path.join(BIN, "ObscuraExplodedView")] + [str(a) for a in args],
                          capture_output=True, text=True, timeout=600)


def write_tf(path):
    """A volume property showing the layers' intensities 0..7 (MR-Brain shows none of them)."""
    points = [{"x": x, "y": y, "midpoint": 0.5, "sharpness": 0.0} for x, y in ((-1.0, 0.3), (8.0, 0.3))]
    colour = [{"x": 0.0, "color": [1.0, 1.0, 1.0], "midpoint": 0.5, "sharpness": 0.0}]
    with open(os.path.join(os.environ["OBSCURA_SOURCE"], "Resources", "Presets", "MR-Brain.vp.json")) as f:
        vp = json.load(f)
    comp = vp["volumeProperties"][0]["components"][0]
    comp["scalarOpacity"]["points"] = points
    comp["rgbTransferFunction"]["points"] = colour
    comp["shade"] = False
    vp["volumeProperties"][0]["effectiveRange"] = [-1.0, 8.0]
    with open(path, "w") as f:
        json.dump(vp, f)
    return path


def read_params(path):
    with open(path) as f:
        return dict(line.strip().split(" = ", 1) for line in f if " = " in line)


class ExplodedViewModule(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        shutil.rmtree(TMP, ignore_errors=True)
        os.makedirs(TMP)
        # Six layers of 5 slices along z; each layer repeats its own random 20x20 pattern of 8 levels.
        rng = random.Random(4)
        patterns = [[float(rng.randrange(8)) for _ in range(400)] for _ in range(6)]
        cls.layers = os.path.join(TMP, "layers.mha")
        write_mha(cls.layers, size=(20, 20, 30), values=[patterns[z // 5][i] for z in range(30) for i in range(400)])
        labels = [0] * (20 * 20 * 30)
        labels[5 + 20 * 5 + 400 * 7] = 3
        cls.labels = os.path.join(TMP, "labels.mha")
        write_mha(cls.labels, size=(20, 20, 30), values=labels, element="MET_UCHAR")

    def slabs(self, strategy):
        table, planes, rp = (os.path.join(TMP, strategy + n) for n in (".csv", ".vtp", ".txt"))
        proc = run(self.layers, "--strategy", strategy, "--slabs", 6, "--bins", 8, "--viewpoints", 42,
                   "--slabTable", table, "--planes", planes, "--returnparameterfile", rp)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        params = read_params(rp)
        axis = [abs(float(v)) for v in params["axis"].split(",")]
        self.assertAlmostEqual(axis[2], 1.0, places=12)  # the stacking axis: rays along it see constant runs
        self.assertEqual(params["slabCount"], "6")
        self.assertEqual(params["viewpointsEvaluated"], "21")
        with open(table) as f:
            rows = list(csv.DictReader(f))
        self.assertEqual(len(rows), 6)
        # Slabs of 5 slices of 1 mm each, centred on the volume: faces at -15, -10, ..., 15 mm along the axis.
        for r, want in zip(rows, range(-15, 15, 5)):
            self.assertAlmostEqual(float(r["start_mm"]), want, places=9)
            self.assertAlmostEqual(float(r["end_mm"]), want + 5, places=9)
        for r in rows:
            self.assertEqual(r["slices"], "5")
        self.assertTrue(os.path.getsize(planes) > 0)

    def test_bottom_up_cuts_between_layers(self):
        self.slabs("bottom-up")

    def test_top_down_cuts_between_layers(self):
        self.slabs("top-down")

    def test_ch2_with_every_output(self):
        ch2 = os.path.join(MRICRON, "ch2.nii.gz")
        if not os.path.exists(ch2):
            self.skipTest("mricron-data not installed")
        outs = [os.path.join(TMP, n) for n in ("ch2.csv", "ch2.vtp", "ch2.png", "ch2-views.csv", "ch2-views.vtp")]
        rp = os.path.join(TMP, "ch2.txt")
        proc = run(ch2, "--viewpoints", 12, "--slabs", 4, "--raySpacing", 4, "--slabTable", outs[0], "--planes",
                   outs[1], "--render", outs[2], "--size", "96,96", "--viewpointTable", outs[3], "--viewpointSphere",
                   outs[4], "--returnparameterfile", rp)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        params = read_params(rp)
        self.assertEqual(params["slabCount"], "4")
        with open(outs[3]) as f:
            views = list(csv.DictReader(f))
        self.assertEqual(len(views), 12)
        self.assertEqual(sum(int(v["cast"]) for v in views), 6)
        best = int(params["bestViewpoint"])
        self.assertEqual(min(float(v["entropy_rate"]) for v in views), float(views[best]["entropy_rate"]))
        for o in outs:
            self.assertGreater(os.path.getsize(o), 0, o)

    def expect_error(self, args, names, problem, outputs=()):
        for o in outputs:
            if os.path.exists(o):
                os.remove(o)
        proc = run(*args)
        self.assertNotEqual(proc.returncode, 0)
        lines = proc.stderr.strip().splitlines()
        self.assertEqual(len(lines), 1, proc.stderr)
        self.assertIn("ObscuraExplodedView: error:", lines[0])
        self.assertIn(names, lines[0])
        self.assertRegex(lines[0].lower(), problem)
        for o in outputs:
            self.assertFalse(os.path.exists(o), o + " left behind")

    def test_bad_inputs(self):
        table = os.path.join(TMP, "bad.csv")
        self.expect_error([os.path.join(TMP, "missing.nrrd"), "--slabTable", table], "missing.nrrd",
                          "does not exist|no such|not found|cannot", [table])
        self.expect_error([self.layers, "--strategy", "sideways", "--slabTable", table], "strategy", "sideways", [table])
        self.expect_error([self.layers, "--bins", 300, "--slabTable", table], "bins", "300|range", [table])
        self.expect_error([self.layers, "--mask", self.labels, "--labels", "9", "--slabTable", table], "9",
                          "not|no ", [table])
        self.expect_error([self.layers, "--slabTable", self.layers], "layers.mha", "input", [])

    def test_focus_render_returns_its_measures(self):
        # A ball of label 3 inside the layers: the planes cut through it (every plane within its extent along z), the
        # render and its coverage map are written, and the four focus measures come back as return parameters.
        labels = [0] * (20 * 20 * 30)
        for z in range(30):
            for y in range(20):
                for x in range(20):
                    if (x - 12) ** 2 + (y - 9) ** 2 + (z - 17) ** 2 <= 25:
                        labels[x + 20 * y + 400 * z] = 3
        ball = os.path.join(TMP, "ball.mha")
        write_mha(ball, size=(20, 20, 30), values=labels, element="MET_UCHAR")
        tf = os.path.join(TMP, "layers.vp.json")
        outs = [os.path.join(TMP, n) for n in ("ball.csv", "ball.png", "ball-coverage.png")]
        rp = os.path.join(TMP, "ball.txt")
        proc = run(self.layers, "--mask", ball, "--labels", "3", "--slabs", 4, "--bins", 8, "--viewpoints", 42,
                   "--transferFunction", write_tf(tf), "--slabTable", outs[0],
                   "--render", outs[1], "--coverageMap", outs[2], "--size", "64,48", "--returnparameterfile", rp)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        params = read_params(rp)
        for key in ("focusCoverage", "focusImageShare", "contextCoverage", "fogLevel", "contextOpacity"):
            self.assertIn(key, params)
            self.assertTrue(0.0 <= float(params[key]) <= 1.0, key)
        self.assertGreaterEqual(float(params["focusCoverage"]), 0.5)
        axis_z = float(params["axis"].split(",")[2])
        self.assertAlmostEqual(abs(axis_z), 1.0, places=12)
        with open(outs[0]) as f:
            rows = list(csv.DictReader(f))
        centre = (17 - 14.5) * axis_z  # the ball's centre along the axis, from the volume centre
        for r in rows[1:]:
            self.assertLessEqual(abs(float(r["start_mm"]) - centre), 4.5 + 1e-9)
        for o in outs:
            self.assertGreater(os.path.getsize(o), 0, o)

    def test_focus_render_bad_inputs(self):
        table, cov = os.path.join(TMP, "bad2.csv"), os.path.join(TMP, "bad2.png")
        self.expect_error([self.layers, "--mask", self.labels, "--labels", "3", "--coverageMap", cov, "--slabTable",
                           table], "coverageMap", "render", [table, cov])
        self.expect_error([self.layers, "--contextOpacity", 1.5, "--slabTable", table], "contextOpacity",
                          "1.5|range|\\[0", [table])

    def test_one_voxel_mask(self):
        table, rp = os.path.join(TMP, "one.csv"), os.path.join(TMP, "one.txt")
        proc = run(self.layers, "--mask", self.labels, "--labels", "3", "--slabs", 4, "--slabTable", table,
                   "--returnparameterfile", rp)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        params = read_params(rp)
        self.assertEqual(params["slabCount"], "1")
        self.assertEqual(params["countedVoxels"], "1")
        self.assertEqual(float(params["entropyRate"]), 0.0)  # runs of one sample: no block to predict


if __name__ == "__main__":
    unittest.main()
