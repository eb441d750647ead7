# SPDX-License-Identifier: BSD-3-Clause
"""ObscuraRender as a host runs it on real inputs: DICOM studies (a folder and a DICOMDIR), volumes, and the same
bytes for any thread count."""
import hashlib
import os
import shutil
import struct
import subprocess
import unittest

BIN = os.environ["OBSCURA_BIN"]
TMP = os.path.join(os.environ.get("OBSCURA_TEST_TMP", "/tmp"), "render-module")
PYDICOM = os.environ.get("OBSCURA_PYDICOM_DATA", "/usr/lib/python3/dist-packages/pydicom/data/test_files")
MRICRON = os.environ.get("OBSCURA_MRICRON_DATA", "/usr/share/mricron/templates")
DATA = os.path.join(os.environ["OBSCURA_SOURCE"], "Testing", "Data")


def png_size(path):
    with open(path, "rb") as f:
        head = f.read(24)
    assert head[:8] == b"\x89PNG\r\n\x1a\n", path
    return struct.unpack(">II", head[16:24])


def render(*args, env=None):
    out = os.path.join(TMP, "out-%d.png" % abs(hash(args)))
    rp = out + ".rp.txt"
    proc = subprocess.run([os.path.join(BIN, "ObscuraRender")] + [a if a != "OUT" else out for a in args] +
                          ["--returnparameterfile", rp], capture_output=True, text=True, timeout=300, env=env)
    return proc, out, rp


class RenderModule(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        shutil.rmtree(TMP, ignore_errors=True)
        os.makedirs(TMP)

    def check(self, proc, out, size):
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assertEqual(png_size(out), size)
        self.assertIn("<filter-end><filter-name>render</filter-name>", proc.stdout)

    def test_dicom_folder_and_dicomdir_give_the_same_image(self):
        study = os.path.join(PYDICOM, "dicomdirtests")
        tf = os.path.join(DATA, "test-ramp.vp.json")
        images = []
        for source in (study, os.path.join(study, "DICOMDIR")):
            # CT5N (the default series) is in HU, about -900..85: a ramp over 5..200 shows its soft tissue.
            proc, out, rp = render(source, "OUT", "--size", "40,30", "--transferFunction", tf, "--direction", "0,0,1")
            self.check(proc, out, (40, 30))
            with open(out, "rb") as f:
                images.append(hashlib.sha256(f.read()).hexdigest())
        self.assertEqual(images[0], images[1])

    def test_threads_do_not_change_a_byte(self):
        volume = os.path.join(MRICRON, "ch2.nii.gz")
        digests = []
        for threads in ("1", "2", "3"):
            proc, out, rp = render(volume, "OUT", "--size", "96,96", "--threads", threads, "--viewpoints", "12",
                                   "--viewpoint", "3")
            self.check(proc, out, (96, 96))
            with open(out, "rb") as f:
                digests.append(hashlib.sha256(f.read()).hexdigest())
            with open(rp) as f:
                self.assertRegex(f.read(), r"renderSamples = [1-9][0-9]*")
        self.assertEqual(len(set(digests)), 1)

    def test_thread_count_follows_the_flag_then_the_environment(self):
        volume = os.path.join(DATA, "test-volume.mha")
        tf = os.path.join(DATA, "test-ramp.vp.json")
        for env_threads, flag, expected in (("1", None, "1"), ("3", None, "3"), ("1", "2", "2")):
            env = dict(os.environ, ITK_GLOBAL_DEFAULT_NUMBER_OF_THREADS=env_threads)
            extra = ["--threads", flag] if flag else []
            proc, out, rp = render(volume, "OUT", "--size", "16,16", "--transferFunction", tf, *extra, env=env)
            self.check(proc, out, (16, 16))
            with open(rp) as f:
                self.assertIn("threads = " + expected + "\n", f.read())

    def test_mip_and_perspective(self):
        volume = os.path.join(DATA, "test-volume.mha")
        proc, out, _ = render(volume, "OUT", "--size", "20,20", "--blend", "mip", "--projection", "perspective",
                              "--transferFunction", os.path.join(DATA, "test-ramp.vp.json"))
        self.check(proc, out, (20, 20))

    def test_illustrative_effects_are_reproducible_and_change_the_image(self):
        # Spatial importance of ch2, then stippling combined with eq. 7.5 opacity (fig. 7.9), and eq. 7.4 colour.
        volume = os.path.join(MRICRON, "ch2.nii.gz")
        delta = os.path.join(TMP, "ch2-deltaD.nrrd")
        proc = subprocess.run([os.path.join(BIN, "ObscuraSpatialImportance"), volume, delta, "--radius", "3"],
                              capture_output=True, text=True, timeout=300)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        common = ("--size", "64,64", "--viewpoints", "12", "--viewpoint", "3")

        def digest(*extra):
            proc, out, _ = render(volume, "OUT", *common, *extra)
            self.check(proc, out, (64, 64))
            with open(out, "rb") as f:
                return hashlib.sha256(f.read()).hexdigest()
        plain = digest()
        stipple = ("--importance", delta, "--stipple", "--stippleThreshold", "1", "--stippleDensity", "2",
                   "--importanceOpacity", "--tl", "1", "--th", "1", "--kl", "1")
        runs = {digest(*stipple, "--threads", t) for t in ("1", "2")}
        self.assertEqual(len(runs), 1)
        self.assertNotIn(plain, runs)
        self.assertNotEqual(digest(*stipple, "--stippleSeed", "7"), runs.pop())
        colour = digest("--importance", delta, "--importanceColor", "absolute", "--importanceLambda", "10")
        self.assertNotEqual(colour, plain)
        saliency = digest("--saliency", delta, "--saliencyThreshold", "0.5")  # any [0,1] volume will do
        self.assertNotEqual(saliency, plain)

    def test_an_effect_without_its_volume_is_refused(self):
        volume = os.path.join(DATA, "test-volume.mha")
        proc, out, _ = render(volume, "OUT", "--size", "16,16", "--stipple")
        self.assertEqual(proc.returncode, 1)
        self.assertEqual(len(proc.stderr.strip().splitlines()), 1, proc.stderr)
        self.assertIn("importance volume", proc.stderr)
        self.assertFalse(os.path.exists(out))


if __name__ == "__main__":
    unittest.main()
