# SPDX-License-Identifier: BSD-3-Clause
"""ObscuraVolumetricAO --aoGradient (thesis sec. 6.4.2) as a host chains it: the gradient is scaled to [0, 1] with
its maximum at 1, and ObscuraRender takes it as a saliency volume."""
import os
import shutil
import subprocess
import unittest

BIN = os.environ["OBSCURA_BIN"]
TMP = os.path.join(os.environ.get("OBSCURA_TEST_TMP", "/tmp"), "ao-gradient-module")
MRICRON = os.environ.get("OBSCURA_MRICRON_DATA", "/usr/share/mricron/templates")


def run(module, *args):
    rp = os.path.join(TMP, module + ".rp.txt")
    proc = subprocess.run([os.path.join(BIN, module), *args, "--returnparameterfile", rp],
                          capture_output=True, text=True, timeout=300)
    values = {}
    if os.path.exists(rp):
        with open(rp) as f:
            for line in f:
                k, _, v = line.partition(" = ")
                values[k] = v.strip()
    return proc, values


class AOGradientModule(unittest.TestCase):
    def setUp(self):
        shutil.rmtree(TMP, ignore_errors=True)
        os.makedirs(TMP)

    def test_gradient_is_normalised_and_renders_as_saliency(self):
        volume = os.path.join(MRICRON, "ch2.nii.gz")
        ao, gradient = os.path.join(TMP, "ao.nrrd"), os.path.join(TMP, "ao-gradient.nrrd")
        proc, _ = run("ObscuraVolumetricAO", volume, ao, "--radius", "3", "--aoGradient", gradient)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assertIn("<filter-start><filter-name>AO gradient</filter-name>", proc.stdout)
        for path, low, high in ((ao, 0.0, 1.0), (gradient, 0.0, 1.0)):
            proc, info = run("ObscuraVolumeInfo", path)
            self.assertEqual(proc.returncode, 0, proc.stderr)
            self.assertGreaterEqual(float(info["minimum"]), low)
            self.assertLessEqual(float(info["maximum"]), high)
        self.assertEqual(float(info["maximum"]), 1.0)  # scaled so the steepest voxel is 1
        image = os.path.join(TMP, "salient.png")
        proc, _ = run("ObscuraRender", volume, image, "--size", "32,32", "--saliency", gradient,
                      "--saliencyThreshold", "0.1", "--saliencyGain", "2")
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assertTrue(os.path.getsize(image) > 0)

    def test_gradient_path_equal_to_the_input_is_refused(self):
        volume = os.path.join(MRICRON, "ch2.nii.gz")
        proc, _ = run("ObscuraVolumetricAO", volume, os.path.join(TMP, "ao.nrrd"), "--aoGradient", volume)
        self.assertNotEqual(proc.returncode, 0)
        self.assertEqual(len(proc.stderr.strip().splitlines()), 1, proc.stderr)
        self.assertFalse(os.path.exists(os.path.join(TMP, "ao.nrrd")))


if __name__ == "__main__":
    unittest.main()
