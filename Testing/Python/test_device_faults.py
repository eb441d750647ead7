# SPDX-License-Identifier: BSD-3-Clause
"""A device that fails (issue 30): the emulated launch (OBSCURA_CUDA_EMULATE=1) injects the faults a GPU can have
(OBSCURA_CUDA_FAULT: a failing launch, a failing allocation, too little memory, a kernel family whose self-check
result is wrong) and the kernels' own limits are passed. Under --device auto each stage that meets one runs on the
CPU, says so in computeDevice (and a session's report names the stage, its device and why), and writes the bytes
--device cpu writes; under --device cuda the run fails with one line on stderr, a non-zero exit and no output."""
import json
import os
import shutil
import subprocess
import unittest

BIN = os.environ["OBSCURA_BIN"]
TMP = os.path.join(os.environ.get("OBSCURA_TEST_TMP", "/tmp"), "device-faults")
DATA = os.path.join(os.environ["OBSCURA_SOURCE"], "Testing", "Data")
VOLUME = os.path.join(DATA, "test-volume.mha")
RAMP = os.path.join(DATA, "test-ramp.vp.json")
# Every allocation on a device of 1000 bytes fails: every kernel path of the run gives way.
NO_MEMORY = "memory=1000"


def run(module, device, out, *args, fault=None, emulate=True):
    """Runs `module` writing `out` (the last positional argument); the process and its return parameters."""
    rp = out + ".rp.txt"
    for path in (out, rp):
        if os.path.exists(path):
            os.remove(path)
    env = dict(os.environ)
    for key in ("OBSCURA_CUDA_EMULATE", "OBSCURA_CUDA_FAULT"):
        env.pop(key, None)
    if emulate:
        env["OBSCURA_CUDA_EMULATE"] = "1"
    if fault:
        env["OBSCURA_CUDA_FAULT"] = fault
    proc = subprocess.run([os.path.join(BIN, module), *args, out, "--device", device, "--returnparameterfile", rp],
                          capture_output=True, text=True, timeout=600, env=env)
    values = {}
    if os.path.exists(rp):
        with open(rp) as f:
            for line in f:
                name, _, value = line.rstrip("\n").partition(" = ")
                values[name] = value
    return proc, values


def content(path):
    with open(path, "rb") as f:
        return f.read()


class DeviceFaults(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        shutil.rmtree(TMP, ignore_errors=True)
        os.makedirs(TMP)

    def faults(self, module, name, args, faults, notice, ext=".nrrd"):
        """`module` under each fault: auto falls back with `notice` in computeDevice and writes --device cpu's
        bytes; cuda fails in one line and writes nothing."""
        cpu_out = os.path.join(TMP, name + "-cpu" + ext)
        proc, values = run(module, "cpu", cpu_out, *args, emulate=False)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assertEqual(values["computeDevice"], "CPU")
        cpu = content(cpu_out)
        for fault in faults:
            with self.subTest(fault=fault):
                out = os.path.join(TMP, "%s-auto-%s%s" % (name, fault.replace("=", ""), ext))
                proc, values = run(module, "auto", out, *args, fault=fault)
                self.assertEqual(proc.returncode, 0, proc.stderr)
                self.assertIn(notice, values["computeDevice"])
                self.assertTrue(content(out) == cpu, "%s under %s: not the CPU's bytes" % (name, fault))
                out = os.path.join(TMP, "%s-cuda-%s%s" % (name, fault.replace("=", ""), ext))
                proc, _ = run(module, "cuda", out, *args, fault=fault)
                self.assertNotEqual(proc.returncode, 0)
                self.assertEqual(len(proc.stderr.strip().splitlines()), 1, proc.stderr)
                self.assertIn(notice.split(":")[0], proc.stderr)
                self.assertFalse(os.path.exists(out), out)

    def test_obscurances_fall_back_on_each_fault(self):
        self.faults("ObscuraObscurances", "obscurance", [VOLUME, "--dmax", "8", "--directions", "42"],
                    ["launch=0", "allocation=0", "allocation=2", NO_MEMORY], "volumetric obscurances: CUDA failed")

    def test_obscurance_stack_limit_falls_back(self):
        """d_max of 300 voxels passes the GPU sweep's stack: the CPU's grows."""
        self.faults("ObscuraObscurances", "obscurance-dmax", [VOLUME, "--dmax", "300", "--directions", "12"],
                    [""], "volumetric obscurances: the CUDA obscurance sweep holds")

    def test_volumetric_ao_falls_back_on_each_fault(self):
        """The CDF's passes are several launches: launch=1 fails after the first pass wrote part of the output."""
        self.faults("ObscuraVolumetricAO", "ao", [VOLUME, "--method", "cdf", "--radius", "2"],
                    ["launch=0", "launch=1", "allocation=1", NO_MEMORY], "volumetric ambient occlusion: CUDA failed")

    def test_spatial_importance_falls_back(self):
        self.faults("ObscuraSpatialImportance", "importance", [VOLUME, "--radius", "2"], ["launch=1", NO_MEMORY],
                    "clamped Gaussian: CUDA failed")

    def test_visibility_channel_falls_back(self):
        """Every cast fails on a device without memory: the VOMI is the CPU's, bit for bit."""
        self.faults("ObscuraVisibilityChannel", "vomi",
                    [VOLUME, "--transferFunction", RAMP, "--viewpoints", "12", "--vomi"], [NO_MEMORY],
                    "visibility cast: CUDA failed")

    def test_render_falls_back(self):
        """The render's launches (launch 0 is the gradient's): the image is the CPU's; a device without memory
        fails the gradient first, then the render."""
        args = ["--size", "48,40", "--transferFunction", RAMP, VOLUME]
        self.faults("ObscuraRender", "render", args, ["launch=1", "launch=2"], "render: CUDA failed", ext=".png")
        self.faults("ObscuraRender", "render-memory", args, [NO_MEMORY], "gradient: CUDA failed", ext=".png")

    def test_failed_self_check_runs_on_the_cpu(self):
        """A kernel family whose self-check result is wrong: auto runs everything on the CPU, naming the check."""
        self.faults("ObscuraVolumetricAO", "ao-check", [VOLUME, "--method", "cdf", "--radius", "2"],
                    ["check=0", "check=3"], "the kernel self-check failed")

    def test_session_names_each_stage_that_fell_back(self):
        """A session on a device without memory: its outputs are the CPU session's, its report gives each stage's
        device (the CPU) and why."""
        outputs, reports = {}, {}
        for device, fault in (("cpu", None), ("auto", NO_MEMORY)):
            session = {"name": "faults " + device, "volume": VOLUME, "device": device,
                       "volumetricAO": {"method": "cdf", "radius": 2}, "spatialImportance": {"radius": 2},
                       "outputs": ["volumetricAO", "spatialImportance"]}
            path = os.path.join(TMP, "session-%s.json" % device)
            with open(path, "w") as f:
                json.dump(session, f)
            out = os.path.join(TMP, "session-" + device)
            env = dict(os.environ, OBSCURA_CUDA_EMULATE="1")
            if fault:
                env["OBSCURA_CUDA_FAULT"] = fault
            proc = subprocess.run([os.path.join(BIN, "ObscuraSession"), path, "--outputDirectory", out],
                                  capture_output=True, text=True, timeout=600, env=env)
            self.assertEqual(proc.returncode, 0, proc.stderr)
            with open(os.path.join(out, "report.json")) as f:
                report = json.load(f)
            reports[device] = {s["name"]: s for s in report["stages"]}
            outputs[device] = {n: content(os.path.join(out, n)) for n in ("volumetric-ao.nrrd",
                                                                          "spatial-importance.nrrd")}
            if fault:
                self.assertIn("ran on the CPU", report["results"]["computeDevice"])
        self.assertEqual(outputs["cpu"], outputs["auto"])
        for stage, why in (("volumetric AO", "volumetric ambient occlusion: CUDA failed"),
                           ("spatial importance", "clamped Gaussian: CUDA failed")):
            self.assertEqual(reports["auto"][stage]["device"], "CPU", stage)
            self.assertIn(why, reports["auto"][stage]["fallback"], stage)
            self.assertNotIn("fallback", reports["cpu"][stage], stage)

    def test_scene_names_each_stage_that_fell_back(self):
        """The test scene (gradient, visibility pass, render) on a device without memory: its image and visibility
        are the CPU scene's bytes, each kernel stage reports the CPU and why; under cuda it writes nothing."""
        results = {}
        for device, fault in (("cpu", None), ("auto", NO_MEMORY), ("cuda", NO_MEMORY)):
            folder = os.path.join(TMP, "scene-" + device)
            shutil.rmtree(folder, ignore_errors=True)
            os.makedirs(folder)
            for name in ("test-scene.json", "test-volume.mha", "test-sphere-labels.mha", "test-ramp.vp.json"):
                shutil.copy(os.path.join(DATA, name), folder)
            env = dict(os.environ, OBSCURA_CUDA_EMULATE="1")
            if fault:
                env["OBSCURA_CUDA_FAULT"] = fault
            proc = subprocess.run([os.path.join(BIN, "ObscuraScene"), "test-scene.json", "--device", device],
                                  capture_output=True, text=True, timeout=600, env=env, cwd=folder)
            results[device] = (proc, folder)
        proc, folder = results["cuda"]
        self.assertNotEqual(proc.returncode, 0)
        self.assertEqual(len(proc.stderr.strip().splitlines()), 1, proc.stderr)
        self.assertIn("CUDA failed", proc.stderr)
        for name in ("render.png", "visibility.nrrd", "report.json"):
            self.assertFalse(os.path.exists(os.path.join(folder, name)), name)
        for device in ("cpu", "auto"):
            self.assertEqual(results[device][0].returncode, 0, results[device][0].stderr)
        for name in ("render.png", "visibility.nrrd"):
            self.assertTrue(content(os.path.join(results["cpu"][1], name)) ==
                            content(os.path.join(results["auto"][1], name)), name)
        with open(os.path.join(results["auto"][1], "report.json")) as f:
            stages = {s["name"]: s for s in json.load(f)["stages"]}
        for stage, why in (("gradient", "gradient: CUDA failed"), ("visibility pass", "visibility cast: CUDA failed"),
                           ("render", "render: CUDA failed")):
            self.assertEqual(stages[stage]["device"], "CPU", stage)
            self.assertIn(why, stages[stage]["fallback"], stage)


if __name__ == "__main__":
    unittest.main()
