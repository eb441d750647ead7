# SPDX-License-Identifier: BSD-3-Clause
"""ObscuraVisibilityChannel as a host runs it: a viewpoint subset, the viewpoint table against the returned best
views, and VOMI focus+context computed under one transfer function and applied to another in ObscuraRender."""
import csv
import os
import shutil
import struct
import subprocess
import unittest

BIN = os.environ["OBSCURA_BIN"]
TMP = os.path.join(os.environ.get("OBSCURA_TEST_TMP", "/tmp"), "visibility-channel")
DATA = os.path.join(os.environ["OBSCURA_SOURCE"], "Testing", "Data")
VOLUME = os.path.join(DATA, "test-volume.mha")
RAMP = os.path.join(DATA, "test-ramp.vp.json")
LABELS = os.path.join(DATA, "test-sphere-labels.mha")


def read_mha(path):
    """The voxels of an uncompressed MetaImage (what the modules write by default), channels interleaved."""
    with open(path, "rb") as f:
        data = f.read()
    header, _, raw = data.partition(b"ElementDataFile = LOCAL\n")
    fields = dict(line.split(" = ", 1) for line in header.decode().splitlines() if " = " in line)
    assert fields.get("CompressedData", "False") == "False", path
    fmt = {"MET_FLOAT": "f", "MET_UCHAR": "B", "MET_USHORT": "H"}[fields["ElementType"]]
    return struct.unpack("<%d%s" % (len(raw) // struct.calcsize(fmt), fmt), raw)


def run(module, *args):
    rp = os.path.join(TMP, module + ".rp.txt")
    proc = subprocess.run([os.path.join(BIN, module)] + list(args) + ["--returnparameterfile", rp],
                          capture_output=True, text=True, timeout=300)
    results = {}
    if proc.returncode == 0:
        with open(rp) as f:
            for line in f:
                k, v = line.split(" = ", 1)
                results[k] = v.strip()
    return proc, results


class VisibilityChannelModule(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        shutil.rmtree(TMP, ignore_errors=True)
        os.makedirs(TMP)

    def test_subset_and_table(self):
        table = os.path.join(TMP, "subset.csv")
        proc, r = run("ObscuraVisibilityChannel", VOLUME, "--transferFunction", RAMP, "--viewpoints", "42",
                      "--subsetViewpoint", "3", "--viewpointTable", table)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        with open(table) as f:
            rows = list(csv.DictReader(f))
        # Viewpoint 3 and its neighbours on the 42-sphere (5 for an icosahedron vertex).
        self.assertEqual(int(r["viewpointsUsed"]), len(rows))
        self.assertEqual(len(rows), 6)
        self.assertEqual(rows[0]["index"], "3")
        best = lambda col, pick: pick(rows, key=lambda row: float(row[col]))["index"]
        self.assertEqual(r["bestViewVE"], best("VE", max))
        self.assertEqual(r["bestViewVMI"], best("VMI", min))
        self.assertEqual(r["bestViewINF"], best("INF", max))
        self.assertAlmostEqual(sum(float(row["p_v"]) for row in rows), 1.0, places=12)

    def test_focus_context_from_one_transfer_function_applied_to_another(self):
        factor = os.path.join(TMP, "focus.nrrd")
        proc, _ = run("ObscuraVisibilityChannel", VOLUME, "--transferFunction", RAMP, "--viewpoints", "12",
                      "--focusContext", factor, "--tl", "0.3", "--th", "0.7", "--kl", "0.2", "--kh", "1.5")
        self.assertEqual(proc.returncode, 0, proc.stderr)
        images = []
        for extra in ([], ["--opacityModulation", factor]):
            out = os.path.join(TMP, "render%d.png" % len(images))
            proc, r = run("ObscuraRender", VOLUME, out, "--preset", "MR-Brain", "--size", "24,24", *extra)
            self.assertEqual(proc.returncode, 0, proc.stderr)
            with open(out, "rb") as f:
                images.append(f.read())
        self.assertNotEqual(images[0], images[1])  # the modulation changes the MR-Brain render

    def test_voxels_outside_the_mask_are_neutral(self):
        # Outside the mask a voxel is not in the channel's voxel set: VOMI 0, AO 1, white colour AO and focus+context
        # factor 1 (the transfer function's own opacity). Inside, the factor is eq. 3.9 on 1 - AO.
        out = {name: os.path.join(TMP, "masked-%s.mha" % name) for name in ("vomi", "ao", "cao", "fc")}
        tl, th, kl, kh = 0.2, 0.8, 0.5, 1.5
        proc, _ = run("ObscuraVisibilityChannel", VOLUME, "--transferFunction", RAMP, "--viewpoints", "12",
                      "--mask", LABELS, "--segments", "1", "--vomi", out["vomi"], "--ambientOcclusion", out["ao"],
                      "--colorAmbientOcclusion", out["cao"], "--focusContext", out["fc"],
                      "--tl", str(tl), "--th", str(th), "--kl", str(kl), "--kh", str(kh))
        self.assertEqual(proc.returncode, 0, proc.stderr)
        labels = read_mha(LABELS)
        vomi, ao, cao, fc = (read_mha(out[k]) for k in ("vomi", "ao", "cao", "fc"))
        self.assertEqual(len(cao), 3 * len(labels))
        inside = [z for z, label in enumerate(labels) if label == 1]
        outside = [z for z, label in enumerate(labels) if label != 1]
        self.assertTrue(inside and outside)
        for z in outside:
            self.assertEqual((vomi[z], ao[z], fc[z]), (0.0, 1.0, 1.0), z)
            self.assertEqual(cao[3 * z:3 * z + 3], (1.0, 1.0, 1.0), z)
        self.assertLess(min(ao[z] for z in inside), 0.5)  # the masked voxels do carry occlusion
        for z in inside:
            nv = 1.0 - ao[z]
            expected = kl * nv if nv < tl else kh * nv if nv > th else 1.0
            self.assertAlmostEqual(fc[z], expected, places=5)

    def test_unknown_viewpoint_count_and_bad_colours_are_one_line_errors(self):
        for args, needle in ((["--viewpoints", "100"], "viewpoints"),
                             (["--colorAmbientOcclusion", os.path.join(TMP, "c.nrrd"), "--viewpointColors", "1,0=1,1,1"],
                              "viewpointColors")):
            proc, _ = run("ObscuraVisibilityChannel", VOLUME, "--transferFunction", RAMP, *args)
            self.assertNotEqual(proc.returncode, 0)
            self.assertEqual(len(proc.stderr.strip().splitlines()), 1, proc.stderr)
            self.assertIn(needle, proc.stderr)
            self.assertFalse(os.path.exists(os.path.join(TMP, "c.nrrd")))


if __name__ == "__main__":
    unittest.main()
