# SPDX-License-Identifier: BSD-3-Clause
"""Bad input gets a clear error and loses nothing (the foundation's contract, driven through ObscuraRender).

Each case runs the module as a host would and checks: a non-zero exit, exactly one line on stderr that names the
offending file and says what is wrong, no output image and no return parameter file left behind, and the inputs
byte-identical afterwards.
"""
import hashlib
import math
import os
import shutil
import struct
import subprocess
import unittest

BIN = os.environ["OBSCURA_BIN"]
TMP = os.path.join(os.environ.get("OBSCURA_TEST_TMP", "/tmp"), "bad-inputs")
PYDICOM = os.environ.get("OBSCURA_PYDICOM_DATA", "/usr/lib/python3/dist-packages/pydicom/data/test_files")
ITK_DATA = os.environ.get("OBSCURA_ITK_DATA", "/usr/share/doc/insighttoolkit5-examples/examples/Data")


def write_mha(path, size=(8, 8, 8), spacing=(1, 1, 1), origin=(0, 0, 0), values=None, element="MET_FLOAT"):
    n = size[0] * size[1] * size[2]
    values = values if values is not None else [float(i % 50) for i in range(n)]
    header = "\n".join(["ObjectType = Image", "NDims = 3", "BinaryData = True", "BinaryDataByteOrderMSB = False",
                        "CompressedData = False", "TransformMatrix = 1 0 0 0 1 0 0 0 1",
                        "Offset = %g %g %g" % origin, "ElementSpacing = %g %g %g" % spacing,
                        "DimSize = %d %d %d" % size, "ElementType = " + element, "ElementDataFile = LOCAL", ""])
    code = {"MET_FLOAT": "f", "MET_UCHAR": "B"}[element]
    with open(path, "wb") as f:
        f.write(header.encode("ascii") + struct.pack("<%d%s" % (n, code), *values))


def digest(path):
    if os.path.isdir(path):
        h = hashlib.sha256()
        for root, _, files in sorted(os.walk(path)):
            for name in sorted(files):
                with open(os.path.join(root, name), "rb") as f:
                    h.update(name.encode() + f.read())
        return h.hexdigest()
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


class BadInputs(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        shutil.rmtree(TMP, ignore_errors=True)
        os.makedirs(TMP)
        cls.good = os.path.join(TMP, "good.mha")
        write_mha(cls.good)

    def run_render(self, volume, *extra, inputs=(), problem=None, names=None):
        out = os.path.join(TMP, "out.png")
        rp = os.path.join(TMP, "rp.txt")
        for p in (out, rp):
            if os.path.exists(p):
                os.remove(p)
        watched = [p for p in (volume,) + tuple(inputs) if os.path.exists(p)]
        before = {p: digest(p) for p in watched}
        proc = subprocess.run([os.path.join(BIN, "ObscuraRender"), volume, out, "--size", "32,32",
                               "--returnparameterfile", rp] + list(extra),
                              capture_output=True, text=True, timeout=120)
        self.assertNotEqual(proc.returncode, 0, proc.stdout + proc.stderr)
        lines = proc.stderr.strip().splitlines()
        self.assertEqual(len(lines), 1, proc.stderr)
        self.assertIn(names or volume, lines[0])
        if problem:
            self.assertRegex(lines[0].lower(), problem)
        self.assertFalse(os.path.exists(out), "output image left behind")
        self.assertFalse(os.path.exists(rp), "return parameter file written by a failed run")
        self.assertEqual([f for f in os.listdir(TMP) if ".tmp" in f], [], "temporary file left behind")
        for p, d in before.items():
            self.assertEqual(digest(p), d, p + " was modified")
        return lines[0]

    def test_missing_file(self):
        self.run_render(os.path.join(TMP, "nothing-here.nrrd"), problem="does not exist|no such|not found|cannot")

    def test_unreadable_file(self):
        path = os.path.join(TMP, "garbage.nrrd")
        with open(path, "wb") as f:
            f.write(b"this is not an image\n" * 10)
        self.run_render(path, problem="not a valid|cannot read|corrupt|unknown")

    def test_truncated_dicom_study(self):
        study = os.path.join(TMP, "truncated-study")
        shutil.copytree(os.path.join(PYDICOM, "dicomdirtests", "98892001", "CT5N"), study)
        victim = os.path.join(study, sorted(os.listdir(study))[2])
        with open(victim, "rb") as f:
            data = f.read()
        with open(victim, "wb") as f:
            f.write(data[: len(data) // 3])
        self.run_render(study, problem="truncated|corrupt|cannot read|irregular|missing|not")

    def test_empty_study(self):
        study = os.path.join(TMP, "empty-study")
        os.makedirs(study, exist_ok=True)
        self.run_render(study, problem="no dicom")

    def test_2d_image(self):
        path = os.path.join(ITK_DATA, "BrainProtonDensitySliceBorder20.mhd")
        if not os.path.exists(path):
            self.skipTest("insighttoolkit5-examples not installed")
        self.run_render(path, problem="2d")

    def test_zero_and_negative_spacing(self):
        for name, spacing in (("zero.mha", (1, 0, 1)), ("negative.mha", (1, 1, -2))):
            path = os.path.join(TMP, name)
            write_mha(path, spacing=spacing)
            with self.subTest(spacing=spacing):
                self.run_render(path, problem="spacing")

    def test_nan_and_inf_voxels(self):
        for name, bad in (("nan.mha", math.nan), ("inf.mha", math.inf)):
            values = [1.0] * 512
            values[77] = bad
            path = os.path.join(TMP, name)
            write_mha(path, values=values)
            with self.subTest(value=bad):
                self.run_render(path, problem="nan|inf")

    def test_transfer_function_that_does_not_parse(self):
        tf = os.path.join(TMP, "broken.vp.json")
        with open(tf, "w") as f:
            f.write('{"volumeProperties": [ {"components": ')
        self.run_render(self.good, "--transferFunction", tf, inputs=(tf,), names=tf, problem="json|parse")

    def test_mask_that_does_not_overlap(self):
        mask = os.path.join(TMP, "far-mask.mha")
        write_mha(mask, origin=(5000, 0, 0), values=[1] * 512, element="MET_UCHAR")
        tf = os.path.join(os.path.dirname(__file__), "..", "Data", "test-ramp.vp.json")  # visible on 0..49
        self.run_render(self.good, "--mask", mask, "--transferFunction", tf, inputs=(mask, tf), names=mask,
                        problem="overlap")

    def test_output_onto_an_input_is_refused(self):
        png = os.path.join(TMP, "input-image.png")
        with open(png, "wb") as f:
            f.write(b"\x89PNG keep me")
        before = digest(png)
        proc = subprocess.run([os.path.join(BIN, "ObscuraRender"), self.good, png, "--ambient", png],
                              capture_output=True, text=True, timeout=60)
        self.assertNotEqual(proc.returncode, 0)
        self.assertEqual(len(proc.stderr.strip().splitlines()), 1, proc.stderr)
        self.assertEqual(digest(png), before)


if __name__ == "__main__":
    unittest.main()
