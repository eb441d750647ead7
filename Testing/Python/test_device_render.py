# SPDX-License-Identifier: BSD-3-Clause
"""ObscuraRender and ObscuraScene on the render kernel (issue 16): with OBSCURA_CUDA_EMULATE=1, --device cuda runs
the renderer's kernel through the CPU-emulated launch, which gives the CPU path's image bit for bit, so the PNGs
(and a turntable's GIF) must be the same bytes as --device cpu's, the focus measures and sample counts the same
numbers, and the return parameters and the report must say which device rendered."""
import hashlib
import json
import os
import shutil
import subprocess
import unittest

BIN = os.environ["OBSCURA_BIN"]
TMP = os.path.join(os.environ.get("OBSCURA_TEST_TMP", "/tmp"), "device-render")
DATA = os.path.join(os.environ["OBSCURA_SOURCE"], "Testing", "Data")
MRICRON = os.environ.get("OBSCURA_MRICRON_DATA", "/usr/share/mricron/templates")
CT = os.path.join(os.environ.get("OBSCURA_SHARED", ""), "data", "CT_AVM.nii.gz")
EMULATED = "CUDA kernels, emulated on the CPU"


def digest(path):
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def return_parameters(path):
    values = {}
    with open(path) as f:
        for line in f:
            if " = " in line:
                name, value = line.rstrip("\n").split(" = ", 1)
                values[name] = value
    return values


class DeviceRender(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        shutil.rmtree(TMP, ignore_errors=True)
        os.makedirs(TMP)

    def render(self, name, device, *args):
        """ObscuraRender with --device `device` (cuda: emulated); the image's digest and the return parameters."""
        out = os.path.join(TMP, "%s-%s.png" % (name, device))
        rp = out + ".rp.txt"
        env = dict(os.environ)
        env.pop("OBSCURA_CUDA_EMULATE", None)
        if device == "cuda":
            env["OBSCURA_CUDA_EMULATE"] = "1"
        proc = subprocess.run([os.path.join(BIN, "ObscuraRender")] + list(args) +
                              [out, "--device", device, "--threads", "2", "--returnparameterfile", rp],
                              capture_output=True, text=True, timeout=600, env=env)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        return out, return_parameters(rp)

    def compare(self, name, *args, measures=True):
        cpu, cpu_rp = self.render(name, "cpu", *args)
        cuda, cuda_rp = self.render(name, "cuda", *args)
        self.assertEqual(cpu_rp["computeDevice"], "CPU")
        self.assertEqual(cuda_rp["computeDevice"], EMULATED)
        self.assertEqual(digest(cpu), digest(cuda), name)
        # The kernel marched the CPU path's samples (empty-space leaps included) and measured the same image.
        self.assertEqual(cpu_rp["renderSamples"], cuda_rp["renderSamples"])
        self.assertGreater(int(cpu_rp["renderSamples"]), 1000)
        keys = [k for k in cpu_rp if k.startswith(("focus", "context", "fog", "object"))]
        if measures:
            self.assertIn("contextCoverage", keys)
        for key in keys:
            self.assertEqual(cpu_rp[key], cuda_rp[key], key)
        return cpu, cuda

    def test_shaded_ct_is_the_same_png_on_the_kernel(self):
        if not os.path.isfile(CT):
            self.skipTest("CT_AVM.nii.gz not present")
        self.compare("ct", CT, "--preset", "CT-Angio", "--size", "96,80", "--projection", "perspective",
                     "--viewpoints", "12", "--viewpoint", "4")

    def test_mip_is_the_same_png_on_the_kernel(self):
        self.compare("mip", os.path.join(MRICRON, "ch2.nii.gz"), "--preset", "MR-Brain", "--size", "80,80",
                     "--blend", "mip", "--viewpoints", "12", "--viewpoint", "2", measures=False)

    def test_cutaway_of_the_hippocampi_is_the_same_png_and_measures_on_the_kernel(self):
        self.compare("cutaway", os.path.join(MRICRON, "ch2bet.nii.gz"), "--preset", "MR-Brain", "--size", "96,96",
                     "--mask", os.path.join(MRICRON, "aal.nii.gz"), "--segments", "Hippocampus_L,Hippocampus_R",
                     "--focusContext", "cutaway", "--contextOpacity", "0.15", "--viewpoints", "12", "--viewpoint", "7")

    def test_turntable_is_the_same_gif_on_the_kernel(self):
        args = (os.path.join(DATA, "test-volume.mha"), "--transferFunction", os.path.join(DATA, "test-ramp.vp.json"),
                "--size", "48,40", "--turntable", "5", "--viewpoints", "12", "--viewpoint", "2")
        cpu, cuda = self.compare("turntable", *args, measures=False)
        gifs = [p[:-4] + "-turntable.gif" for p in (cpu, cuda)]
        self.assertEqual(digest(gifs[0]), digest(gifs[1]))

    def test_the_scene_report_names_the_render_stages_device(self):
        devices = {}
        for device in ("cpu", "cuda"):
            out = os.path.join(TMP, "scene-" + device)
            env = dict(os.environ)
            env.pop("OBSCURA_CUDA_EMULATE", None)
            if device == "cuda":
                env["OBSCURA_CUDA_EMULATE"] = "1"
            proc = subprocess.run([os.path.join(BIN, "ObscuraScene"), os.path.join(DATA, "test-scene.json"),
                                   "--outputDirectory", out, "--device", device], capture_output=True, text=True,
                                  timeout=300, env=env, cwd=DATA)
            self.assertEqual(proc.returncode, 0, proc.stderr)
            with open(os.path.join(out, "report.json")) as f:
                report = json.load(f)
            stages = {s["name"]: s for s in report["stages"]}
            devices[device] = (stages["render"]["device"], digest(os.path.join(out, "render.png")))
        self.assertEqual(devices["cpu"][0], "CPU")
        self.assertEqual(devices["cuda"][0], EMULATED)
        self.assertEqual(devices["cpu"][1], devices["cuda"][1])


if __name__ == "__main__":
    unittest.main()
