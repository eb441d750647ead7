# SPDX-License-Identifier: BSD-3-Clause
"""ObscuraVisibilityChannel and ObscuraTransferFunction under --device: with OBSCURA_CUDA_EMULATE=1, --device cuda runs
every cast on the visibility kernels (the CPU-emulated launch of the same per-thread code a GPU runs) and must give
the CPU run's VOMI, AO and viewpoint table, and its designed transfer function, within the kernels' bounds, and say
so in computeDevice."""
import json
import csv
import os
import shutil
import struct
import subprocess
import unittest

BIN = os.environ["OBSCURA_BIN"]
TMP = os.path.join(os.environ.get("OBSCURA_TEST_TMP", "/tmp"), "device-visibility")
DATA = os.path.join(os.environ["OBSCURA_SOURCE"], "Testing", "Data")
VOLUME = os.path.join(DATA, "test-volume.mha")
RAMP = os.path.join(DATA, "test-ramp.vp.json")
CT = os.path.join(os.environ.get("OBSCURA_SHARED", ""), "data", "CT_AVM.nii.gz")
EMULATE = "CUDA kernels, emulated on the CPU"


def read_mha(path):
    """The voxels of an uncompressed float MetaImage (what the module writes by default)."""
    with open(path, "rb") as f:
        data = f.read()
    header, _, raw = data.partition(b"ElementDataFile = LOCAL\n")
    fields = dict(line.split(" = ", 1) for line in header.decode().splitlines() if " = " in line)
    assert fields.get("CompressedData", "False") == "False", path
    assert fields["ElementType"] == "MET_FLOAT", path
    return struct.unpack("<%df" % (len(raw) // 4), raw)


def run(device, tag, *args, emulate=True, module="ObscuraVisibilityChannel"):
    rp = os.path.join(TMP, tag + ".rp.txt")
    env = dict(os.environ)
    env.pop("OBSCURA_CUDA_EMULATE", None)
    if emulate:
        env["OBSCURA_CUDA_EMULATE"] = "1"
    proc = subprocess.run([os.path.join(BIN, module)] + list(args) +
                          ["--device", device, "--returnparameterfile", rp],
                          capture_output=True, text=True, timeout=600, env=env)
    results = {}
    if proc.returncode == 0:
        with open(rp) as f:
            for line in f:
                k, v = line.split(" = ", 1)
                results[k] = v.strip()
    return proc, results


def read_table(path):
    with open(path) as f:
        return list(csv.DictReader(f))


class DeviceVisibilityChannel(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        shutil.rmtree(TMP, ignore_errors=True)
        os.makedirs(TMP)

    def compare(self, volume, tf, tag, *extra):
        """Runs cpu then emulated cuda; `tf` is the transfer-function arguments."""
        outputs = {}
        for device in ("cpu", "cuda"):
            files = {k: os.path.join(TMP, "%s-%s-%s" % (tag, device, k)) for k in ("vomi.mha", "ao.mha", "table.csv")}
            proc, r = run(device, tag + "-" + device, volume, *tf, "--vomi", files["vomi.mha"],
                          "--ambientOcclusion", files["ao.mha"], "--viewpointTable", files["table.csv"], *extra)
            self.assertEqual(proc.returncode, 0, proc.stderr)
            outputs[device] = (r, files)
        (rc, fc), (rg, fg) = outputs["cpu"], outputs["cuda"]
        self.assertEqual(rc["computeDevice"], "CPU")
        self.assertEqual(rg["computeDevice"], EMULATE)
        # vis(z|v) agrees to a few double roundings (the kernel's 64-bit fixed point at 2^-57 or finer); VOMI and AO
        # are floats, so they may move by a float rounding where a value sits on a boundary: 1e-6 of the largest VOMI.
        vomi_c, vomi_g = read_mha(fc["vomi.mha"]), read_mha(fg["vomi.mha"])
        self.assertEqual(len(vomi_c), len(vomi_g))
        largest = max(vomi_c)
        self.assertGreater(largest, 0.1)
        self.assertLessEqual(max(abs(a - b) for a, b in zip(vomi_c, vomi_g)), 1e-6 * largest)
        ao_c, ao_g = read_mha(fc["ao.mha"]), read_mha(fg["ao.mha"])
        self.assertLessEqual(max(abs(a - b) for a, b in zip(ao_c, ao_g)), 1e-6)
        self.assertAlmostEqual(float(rg["mutualInformation"]), float(rc["mutualInformation"]), delta=1e-9)
        for key in ("bestViewVE", "bestViewVMI", "bestViewINF", "viewpointsUsed"):
            self.assertEqual(rg[key], rc[key], key)
        tc, tg = read_table(fc["table.csv"]), read_table(fg["table.csv"])
        self.assertEqual(len(tc), len(tg))
        for row_c, row_g in zip(tc, tg):
            for col in ("VE", "VMI", "INF", "p_v"):
                a, b = float(row_c[col]), float(row_g[col])
                self.assertLessEqual(abs(a - b), 1e-9 * max(1.0, abs(a)), (col, row_c["index"]))
        return rc

    def test_synthetic_volume_42_viewpoints(self):
        self.compare(VOLUME, ["--transferFunction", RAMP], "synthetic", "--viewpoints", "42")

    @unittest.skipUnless(os.path.exists(CT), "no ../shared/data/CT_AVM.nii.gz")
    def test_ct_angiogram_12_viewpoints(self):
        r = self.compare(CT, ["--preset", "CT-Angio"], "ct", "--viewpoints", "12", "--raySpacing", "1.5")
        self.assertGreater(float(r["mutualInformation"]), 0.0)

    def test_cuda_without_a_device_or_emulation_is_a_one_line_error(self):
        proc, r = run("cuda", "no-device", VOLUME, "--transferFunction", RAMP, "--viewpoints", "12", emulate=False)
        if proc.returncode == 0:  # a machine with a GPU: the kernels ran there
            self.assertTrue(r["computeDevice"].startswith("CUDA ("), r["computeDevice"])
            return
        lines = [l for l in proc.stderr.splitlines() if l.strip()]
        self.assertEqual(len(lines), 1, proc.stderr)
        self.assertIn("--device cuda", lines[0])


class DeviceTransferFunctionDesign(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        os.makedirs(TMP, exist_ok=True)

    def test_design_on_the_kernel_matches_the_cpu_design(self):
        designs = {}
        for device in ("cpu", "cuda"):
            out = os.path.join(TMP, "design-%s.vp.json" % device)
            proc, r = run(device, "design-" + device, VOLUME, out, "--viewpoints", "12", "--threshold", "0.01",
                          module="ObscuraTransferFunction")
            self.assertEqual(proc.returncode, 0, proc.stderr)
            with open(out) as f:
                designs[device] = (r, json.load(f))
        (rc, jc), (rg, jg) = designs["cpu"], designs["cuda"]
        self.assertEqual(rc["computeDevice"], "CPU")
        self.assertEqual(rg["computeDevice"], EMULATE)
        # e_b and O_b agree to a few double roundings per bin (128-bit fixed point), so every iteration takes the
        # same steps: the same count, and the objective and divergence to far better than their printed digits.
        self.assertEqual(rg["iterations"], rc["iterations"])
        self.assertEqual(rg["stopReason"], rc["stopReason"])
        for key in ("objective", "divergence", "initialDivergence", "visibleEnergyFraction"):
            a, b = float(rc[key]), float(rg[key])
            self.assertLessEqual(abs(a - b), 1e-9 * max(1.0, abs(a)), key)
        # The volume property: the same structure, every number (the opacities) within 1e-9 of the CPU design's.
        self.assertJsonClose(jg, jc, 1e-9)

    def assertJsonClose(self, a, b, tolerance, where="$"):
        if isinstance(b, dict):
            self.assertIsInstance(a, dict, where)
            self.assertEqual(sorted(a), sorted(b), where)
            for k in b:
                self.assertJsonClose(a[k], b[k], tolerance, where + "." + k)
        elif isinstance(b, list):
            self.assertIsInstance(a, list, where)
            self.assertEqual(len(a), len(b), where)
            for i, (x, y) in enumerate(zip(a, b)):
                self.assertJsonClose(x, y, tolerance, "%s[%d]" % (where, i))
        elif isinstance(b, float) and not isinstance(b, bool):
            self.assertLessEqual(abs(a - b), tolerance * max(1.0, abs(b)), where)
        else:
            self.assertEqual(a, b, where)


if __name__ == "__main__":
    unittest.main()
