# SPDX-License-Identifier: BSD-3-Clause
"""The separable and volumetric-AO kernels (issue 16) as a host runs them: ObscuraSpatialImportance and
ObscuraVolumetricAO with --device cuda through the CPU-emulated launch (OBSCURA_CUDA_EMULATE=1) write the voxels
--device cpu writes, bit for bit (the emulated kernels' bound is 0), and computeDevice names the device that ran."""
import json
import os
import shutil
import subprocess
import unittest

BIN = os.environ["OBSCURA_BIN"]
TMP = os.path.join(os.environ.get("OBSCURA_TEST_TMP", "/tmp"), "device-separable")
MRICRON = os.environ.get("OBSCURA_MRICRON_DATA", "/usr/share/mricron/templates")
SHARED = os.environ.get("OBSCURA_SHARED", "")
DATA = os.path.join(os.environ.get("OBSCURA_SOURCE", os.path.join(os.path.dirname(__file__), "..", "..")), "Testing",
                    "Data")


def run(module, *args, emulate=True):
    rp = os.path.join(TMP, module + ".rp.txt")
    if os.path.exists(rp):
        os.remove(rp)
    env = dict(os.environ)
    env.pop("OBSCURA_CUDA_EMULATE", None)
    if emulate:
        env["OBSCURA_CUDA_EMULATE"] = "1"
    proc = subprocess.run([os.path.join(BIN, module), *args, "--returnparameterfile", rp],
                          capture_output=True, text=True, timeout=600, env=env)
    values = {}
    if os.path.exists(rp):
        with open(rp) as f:
            for line in f:
                k, _, v = line.partition(" = ")
                values[k] = v.strip()
    return proc, values


def voxels(path):
    """The data of an uncompressed NRRD file (everything after the header's blank line)."""
    with open(path, "rb") as f:
        data = f.read()
    header, sep, body = data.partition(b"\n\n")
    assert sep and b"encoding: raw" in header, path
    return body


class DeviceSeparable(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        shutil.rmtree(TMP, ignore_errors=True)
        os.makedirs(TMP)
        ct = os.path.join(SHARED, "data", "CT_AVM.nii.gz") if SHARED else ""
        cls.ct = ct if ct and os.path.exists(ct) else ""
        cls.brain = os.path.join(MRICRON, "ch2bet.nii.gz")

    def both(self, module, volume, name, *args, outputs=()):
        """Runs `module` on cpu and on emulated cuda; returns the two runs' return parameters."""
        values = {}
        for device in ("cpu", "cuda"):
            extra = []
            for flag in outputs:
                extra += [flag, os.path.join(TMP, "%s-%s%s.nrrd" % (name, device, flag.replace("--", "-")))]
            proc, values[device] = run(module, volume, os.path.join(TMP, "%s-%s.nrrd" % (name, device)), *args,
                                       *extra, "--device", device)
            self.assertEqual(proc.returncode, 0, proc.stderr)
        for suffix in [""] + [flag.replace("--", "-") for flag in outputs]:
            cpu = voxels(os.path.join(TMP, "%s-cpu%s.nrrd" % (name, suffix)))
            cuda = voxels(os.path.join(TMP, "%s-cuda%s.nrrd" % (name, suffix)))
            self.assertGreater(len(cpu), 0)
            self.assertEqual(len(cpu), len(cuda), suffix)
            self.assertTrue(cpu == cuda, "%s%s: the emulated kernels' voxels differ from the CPU's" % (name, suffix))
        self.assertEqual(values["cpu"]["computeDevice"], "CPU")
        self.assertIn("emulated", values["cuda"]["computeDevice"])
        return values

    def test_spatial_importance_kernels_equal_the_cpu(self):
        volume = self.ct or self.brain
        if not os.path.exists(volume):
            self.skipTest("no " + volume)
        values = self.both("ObscuraSpatialImportance", volume, "importance", "--radius", "6")
        for key in ("minimum", "maximum", "radiusVoxels"):
            self.assertEqual(values["cpu"][key], values["cuda"][key], key)

    def test_volumetric_ao_kernels_equal_the_cpu(self):
        if not os.path.exists(self.brain):
            self.skipTest("no " + self.brain)
        for method, extra in (("cdf", ()), ("gaussian", ("--neighbourhood", "tangent")), ("chebyshev", ())):
            values = self.both("ObscuraVolumetricAO", self.brain, "ao-" + method, "--method", method, "--radius",
                               "3", *extra, outputs=("--variance",) if method == "gaussian" else ())
            for key in ("meanOcclusion", "tieValue", "radiusVoxels"):
                self.assertEqual(values["cpu"][key], values["cuda"][key], (method, key))
            self.assertEqual(values["cpu"]["tieValue"] == "none", method == "chebyshev")

    def test_session_stages_run_the_kernels_and_say_so(self):
        """A session with only the two stages: their volumes equal the CPU's, and each stage's device is named."""
        reports = {}
        for device in ("cpu", "cuda"):
            session = {"name": "device " + device, "volume": os.path.join(DATA, "test-volume.mha"),
                       "device": device, "volumetricAO": {"method": "cdf", "radius": 3},
                       "spatialImportance": {"radius": 3}, "outputs": ["volumetricAO", "spatialImportance"]}
            path = os.path.join(TMP, "session-%s.json" % device)
            with open(path, "w") as f:
                json.dump(session, f)
            out = os.path.join(TMP, "session-" + device)
            rp = os.path.join(TMP, "session-%s.rp.txt" % device)
            env = dict(os.environ, OBSCURA_CUDA_EMULATE="1")
            proc = subprocess.run([os.path.join(BIN, "ObscuraSession"), path, "--outputDirectory", out,
                                   "--returnparameterfile", rp], capture_output=True, text=True, timeout=600, env=env)
            self.assertEqual(proc.returncode, 0, proc.stderr)
            with open(os.path.join(out, "report.json")) as f:
                reports[device] = {s["name"]: s for s in json.load(f)["stages"]}
        for stage in ("volumetric AO", "spatial importance"):
            self.assertTrue(reports["cuda"][stage]["computed"], stage)
            self.assertEqual(reports["cpu"][stage]["device"], "CPU", stage)
            self.assertIn("emulated", reports["cuda"][stage]["device"], stage)
        for name in ("volumetric-ao.nrrd", "spatial-importance.nrrd"):
            cpu = voxels(os.path.join(TMP, "session-cpu", name))
            self.assertTrue(cpu == voxels(os.path.join(TMP, "session-cuda", name)), name)

    def test_cuda_without_a_gpu_or_emulation_fails_in_one_line(self):
        proc, values = run("ObscuraSpatialImportance", self.brain, os.path.join(TMP, "refused.nrrd"), "--device",
                           "cuda", emulate=False)
        if proc.returncode == 0:
            self.skipTest("a CUDA device answers here: " + values.get("computeDevice", ""))
        self.assertEqual(len(proc.stderr.strip().splitlines()), 1, proc.stderr)
        self.assertIn("--device cuda", proc.stderr)
        self.assertFalse(os.path.exists(os.path.join(TMP, "refused.nrrd")))


if __name__ == "__main__":
    unittest.main()
