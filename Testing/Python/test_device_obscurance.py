# SPDX-License-Identifier: BSD-3-Clause
"""The obscurance and exploded-view modules on the CUDA kernels (issue 16), emulated on the CPU
(OBSCURA_CUDA_EMULATE=1 --device cuda), against --device cpu: the kernels do the CPU paths' operations in their
order (fixed-point and integer sums), so the volumes, the colour bleeding, the saliency, the entropy-rate table and
the return parameters must be the same bits, and computeDevice must say which device ran."""
import json
import os
import random
import shutil
import subprocess
import unittest

from test_bad_inputs import write_mha
from test_exploded_view_module import write_tf
from test_session_module import session

BIN = os.environ["OBSCURA_BIN"]
TMP = os.path.join(os.environ.get("OBSCURA_TEST_TMP", "/tmp"), "device-obscurance")
CT = os.path.join(os.environ.get("OBSCURA_SHARED", ""), "data", "CT_AVM.nii.gz")


def run(module, device, *args, emulate=True):
    """Runs a module on a device; returns the process and its return parameters."""
    rp = os.path.join(TMP, "%s-%s.rp.txt" % (module, device))
    env = dict(os.environ)
    env.pop("OBSCURA_CUDA_EMULATE", None)
    if emulate:
        env["OBSCURA_CUDA_EMULATE"] = "1"
    proc = subprocess.run([os.path.join(BIN, module)] + [str(a) for a in args] +
                          ["--device", device, "--returnparameterfile", rp],
                          capture_output=True, text=True, timeout=600, env=env)
    params = {}
    if proc.returncode == 0:
        with open(rp) as f:
            params = dict(line.rstrip("\n").split(" = ", 1) for line in f if " = " in line)
    return proc, params


def payload(path):
    with open(path, "rb") as f:
        return f.read()


class DeviceObscurance(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        shutil.rmtree(TMP, ignore_errors=True)
        os.makedirs(TMP)
        # Random blobs of 8 levels on an anisotropic grid: partly occluded everywhere, many density ties.
        rng = random.Random(16)
        size = (22, 18, 14)
        centres = [(rng.uniform(0, 22), rng.uniform(0, 18), rng.uniform(0, 14), rng.uniform(2, 5)) for _ in range(9)]
        values = []
        for z in range(size[2]):
            for y in range(size[1]):
                for x in range(size[0]):
                    inside = sum((x - cx) ** 2 + (y - cy) ** 2 + (z - cz) ** 2 < r * r for cx, cy, cz, r in centres)
                    values.append(float(min(7, 2 * inside + rng.randrange(2))))
        cls.volume = os.path.join(TMP, "blobs.mha")
        write_mha(cls.volume, size=size, spacing=(0.9, 1.1, 1.6), values=values)
        cls.tf = write_tf(os.path.join(TMP, "levels.vp.json"))

    def obscurances(self, device, *args):
        out, colour, saliency = (os.path.join(TMP, "%s-%s.mha" % (name, device))
                                 for name in ("obscurance", "colour", "saliency"))
        proc, params = run("ObscuraObscurances", device, self.volume, out, "--directions", 42, "--dmax", 30,
                           "--transferFunction", self.tf, "--colorBleeding", colour, "--saliency", saliency, *args)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        return payload(out), payload(colour) + payload(saliency), params

    def test_obscurances_on_the_emulated_kernel_are_the_cpu_bits(self):
        for rho in ("sqrt", "exponential"):
            o_cpu, c_cpu, p_cpu = self.obscurances("cpu", "--rho", rho)
            o_gpu, c_gpu, p_gpu = self.obscurances("cuda", "--rho", rho)
            self.assertEqual(o_cpu, o_gpu, rho)
            self.assertEqual(c_cpu, c_gpu, rho)
            self.assertEqual(p_cpu["computeDevice"], "CPU")
            self.assertIn("emulated", p_gpu["computeDevice"])
            for key in ("obscuranceMinimum", "obscuranceMean", "maximumObscuranceGradient"):
                self.assertEqual(p_cpu[key], p_gpu[key], key)
            # Not a trivial volume: some voxel is well occluded.
            self.assertLess(float(p_cpu["obscuranceMinimum"]), 0.8)

    def test_a_dmax_beyond_the_kernels_stack_is_a_one_line_error_under_cuda(self):
        """Under auto the same d_max runs on the CPU (test_device_faults)."""
        proc, _ = run("ObscuraObscurances", "cuda", self.volume, os.path.join(TMP, "far.mha"), "--dmax", 400)
        self.assertNotEqual(proc.returncode, 0)
        lines = proc.stderr.strip().splitlines()
        self.assertEqual(len(lines), 1, proc.stderr)
        self.assertIn("the CUDA obscurance sweep holds", lines[0])
        self.assertIn("--device auto or cpu", lines[0])
        self.assertFalse(os.path.exists(os.path.join(TMP, "far.mha")))

    def test_exploded_view_rates_on_the_emulated_kernel_are_the_cpu_bits(self):
        tables, params = {}, {}
        for device in ("cpu", "cuda"):
            table = os.path.join(TMP, "rates-%s.csv" % device)
            proc, params[device] = run("ObscuraExplodedView", device, self.volume, "--viewpoints", 162,
                                       "--bins", 8, "--slabs", 3, "--viewpointTable", table)
            self.assertEqual(proc.returncode, 0, proc.stderr)
            tables[device] = payload(table)
        self.assertEqual(tables["cpu"], tables["cuda"])
        self.assertEqual(params["cpu"]["computeDevice"], "CPU")
        self.assertIn("emulated", params["cuda"]["computeDevice"])
        for key in ("bestViewpoint", "entropyRate", "axis", "viewpointsEvaluated"):
            self.assertEqual(params["cpu"][key], params["cuda"][key], key)
        self.assertGreater(float(params["cpu"]["entropyRate"]), 0.0)

    def test_the_sessions_obscurance_and_exploded_view_stages_on_the_emulated_kernels(self):
        """The test session on either device: the same files, and the report names each stage's device."""
        import test_session_module
        test_session_module.TMP = TMP
        files, stages = {}, {}
        for device in ("cpu", "cuda"):
            out = os.path.join(TMP, "session-" + device)
            env = dict(os.environ, OBSCURA_CUDA_EMULATE="1")
            proc = subprocess.run([os.path.join(BIN, "ObscuraSession"), session("session-" + device, device=device),
                                   "--outputDirectory", out], capture_output=True, text=True, timeout=600, env=env)
            self.assertEqual(proc.returncode, 0, proc.stderr)
            files[device] = [payload(os.path.join(out, name)) for name in
                             ("obscurance.nrrd", "color-bleeding.nrrd", "entropy-rates.csv", "slabs.csv")]
            with open(os.path.join(out, "report.json")) as f:
                stages[device] = {s["name"]: s["device"] for s in json.load(f)["stages"]}
        self.assertEqual(files["cpu"], files["cuda"])
        for stage in ("obscurances", "exploded view"):
            self.assertEqual(stages["cpu"][stage], "CPU", stage)
            self.assertIn("emulated", stages["cuda"][stage], stage)

    def test_ct_avm_on_the_emulated_kernels(self):
        if not os.path.exists(CT):
            self.skipTest("../shared/data/CT_AVM.nii.gz is not present")
        out = {}
        for device in ("cpu", "cuda"):
            path = os.path.join(TMP, "ct-%s.mha" % device)
            proc, params = run("ObscuraObscurances", device, CT, path, "--directions", 12, "--dmax", 8)
            self.assertEqual(proc.returncode, 0, proc.stderr)
            out[device] = (payload(path), params["obscuranceMean"])
            table = os.path.join(TMP, "ct-rates-%s.csv" % device)
            proc, _ = run("ObscuraExplodedView", device, CT, "--viewpoints", 42, "--viewpointTable", table)
            self.assertEqual(proc.returncode, 0, proc.stderr)
            out[device] += (payload(table),)
        self.assertEqual(out["cpu"], out["cuda"])


if __name__ == "__main__":
    unittest.main()
