# SPDX-License-Identifier: BSD-3-Clause
"""Every module on a real CT volume (../shared/data/CT_AVM.nii.gz, a CT angiogram): each one's main output checked
against what its definition guarantees (read independently here: NIfTI header and voxels, NRRD outputs, PNG pixels)
and against a stored fingerprint of its values (Testing/Data/ct-avm-fingerprints.json), so that a change of any
module's numbers on real data shows. Skips visibly where ../shared is absent (a user's clone).

The fingerprints are a regression record, not a definition: when a change of an algorithm is intended, rerun with
OBSCURA_UPDATE_FINGERPRINTS=1 and say in the commit why the numbers moved."""
import array
import gzip
import json
import os
import shutil
import struct
import subprocess
import sys
import unittest

sys.path.insert(0, os.path.dirname(__file__))
from test_report_screenshot import read_png  # noqa: E402

BIN = os.environ["OBSCURA_BIN"]
TMP = os.path.join(os.environ.get("OBSCURA_TEST_TMP", "/tmp"), "real-data-modules")
CT = os.path.join(os.environ.get("OBSCURA_SHARED", ""), "data", "CT_AVM.nii.gz")
FINGERPRINTS = os.path.join(os.environ["OBSCURA_SOURCE"], "Testing", "Data", "ct-avm-fingerprints.json")
UPDATE = os.environ.get("OBSCURA_UPDATE_FINGERPRINTS") == "1"
STRIDE = 9973  # the fingerprint's sample of voxels: every STRIDE-th in buffer order


def read_nifti(path):
    """(dims, spacing, voxels as floats after the scale slope and intercept) of a NIfTI-1 file, read by its spec."""
    with gzip.open(path, "rb") as f:
        data = f.read()
    dims = struct.unpack("<8h", data[40:56])
    datatype, = struct.unpack("<h", data[70:72])
    pixdim = struct.unpack("<8f", data[76:108])
    offset, slope, intercept = struct.unpack("<3f", data[108:120])
    codes = {2: "B", 4: "h", 8: "i", 16: "f", 512: "H", 256: "b", 768: "I", 64: "d"}
    values = array.array(codes[datatype])
    n = dims[1] * dims[2] * dims[3]
    values.frombytes(data[int(offset):int(offset) + n * values.itemsize])
    if slope not in (0.0, 1.0) or intercept != 0.0:
        values = array.array("d", (v * slope + intercept for v in values))
    return dims[1:4], pixdim[1:4], values


def read_nrrd(path):
    """(sizes, voxels) of an attached, raw, little-endian float NRRD as the modules write it by default."""
    with open(path, "rb") as f:
        data = f.read()
    end = data.index(b"\n\n")
    fields = {}
    for line in data[:end].decode().splitlines()[1:]:
        if ":" in line and not line.startswith("#"):
            key, value = line.split(":", 1)
            fields[key.strip()] = value.strip("= ").strip()
    assert fields["type"] == "float" and fields["encoding"] == "raw", (path, fields)
    sizes = [int(s) for s in fields["sizes"].split()]
    values = array.array("f")
    values.frombytes(data[end + 2:])
    assert len(values) == sizes[0] * sizes[1] * sizes[2], path
    return sizes, values


def returned(path):
    with open(path) as f:
        return dict(line.strip().split(" = ", 1) for line in f if " = " in line)


def summary(values):
    sample = values[::STRIDE]
    return {"mean": sum(values) / len(values), "min": min(values), "max": max(values), "sampleSum": sum(sample),
            "sampleSquares": sum(v * v for v in sample)}


@unittest.skipUnless(os.path.exists(CT), "no " + CT + " (../shared is not beside the clone)")
class RealDataModules(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        shutil.rmtree(TMP, ignore_errors=True)
        os.makedirs(TMP)
        cls.dims, cls.spacing, cls.voxels = read_nifti(CT)
        cls.lowest, cls.highest = min(cls.voxels), max(cls.voxels)
        with open(FINGERPRINTS) as f:
            cls.stored = json.load(f)
        cls.seen = {}

    @classmethod
    def tearDownClass(cls):
        if UPDATE:
            with open(FINGERPRINTS, "w") as f:
                json.dump(dict(sorted({**cls.stored, **cls.seen}.items())), f, indent=1)
                f.write("\n")

    def run_module(self, name, *args):
        rp = os.path.join(TMP, name + ".rp.txt")
        proc = subprocess.run([os.path.join(BIN, name), *args, "--returnparameterfile", rp], capture_output=True,
                              text=True, timeout=600)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        return returned(rp)

    def fingerprint(self, key, figures):
        """figures (name -> number) against the stored record, to 1e-6 relative (results are bit-identical for any
        thread count; the tolerance is for another compiler's rounding)."""
        self.seen[key] = figures
        if UPDATE:
            return
        self.assertIn(key, self.stored, "no stored fingerprint: run with OBSCURA_UPDATE_FINGERPRINTS=1")
        for name, value in figures.items():
            expected = self.stored[key][name]
            self.assertAlmostEqual(value, expected, delta=1e-6 * max(1.0, abs(expected)), msg="%s %s" % (key, name))

    def test_volume_info_reports_the_files_own_header_and_voxels(self):
        r = self.run_module("ObscuraVolumeInfo", CT)
        self.assertEqual([int(d) for d in r["dimensions"].split(",")], list(self.dims))
        for got, want in zip(r["spacing"].split(","), self.spacing):
            self.assertAlmostEqual(float(got), want, places=6)
        self.assertAlmostEqual(float(r["minimum"]), self.lowest, places=3)
        self.assertAlmostEqual(float(r["maximum"]), self.highest, places=3)
        self.assertAlmostEqual(float(r["mean"]), sum(self.voxels) / len(self.voxels), places=6)

    def test_spatial_importance_is_a_normalised_blur_minus_the_volume(self):
        out = os.path.join(TMP, "dd.nrrd")
        self.run_module("ObscuraSpatialImportance", CT, out, "--radius", "2")
        sizes, dd = read_nrrd(out)
        self.assertEqual(sizes, list(self.dims))
        # G*V = dD + V is a weighted mean of the volume (a normalised kernel): it stays within its range.
        blurred = [d + v for d, v in zip(dd[::97], self.voxels[::97])]
        self.assertGreaterEqual(min(blurred), self.lowest - 1e-3)
        self.assertLessEqual(max(blurred), self.highest + 1e-3)
        self.fingerprint("ObscuraSpatialImportance --radius 2", summary(dd))

    def test_volumetric_ao_is_a_fraction_and_open_air_is_unoccluded(self):
        out = os.path.join(TMP, "vao.nrrd")
        self.run_module("ObscuraVolumetricAO", CT, out, "--radius", "2")
        sizes, ao = read_nrrd(out)
        self.assertEqual(sizes, list(self.dims))
        self.assertGreaterEqual(min(ao), 0.0)
        self.assertLessEqual(max(ao), 1.0)
        # A voxel whose whole box of radius 2 is at the volume's minimum (air, 73% of CT_AVM) has no neighbour above
        # it: nothing occludes, AO exactly 1 (the tie mass counts equal neighbours as not occluding).
        nx, ny, nz = self.dims
        lowest, v = self.lowest, self.voxels
        clear = []
        for i in range(0, len(v), 211):
            x, y, z = i % nx, (i // nx) % ny, i // (nx * ny)
            if not (2 <= x < nx - 2 and 2 <= y < ny - 2 and 2 <= z < nz - 2) or v[i] != lowest:
                continue
            if all(v[i + dx + nx * (dy + ny * dz)] == lowest for dz in range(-2, 3) for dy in range(-2, 3)
                   for dx in range(-2, 3)):
                clear.append(ao[i])
        self.assertGreater(len(clear), 1000)
        self.assertEqual(min(clear), 1.0)
        self.fingerprint("ObscuraVolumetricAO --radius 2", summary(ao))

    def test_obscurances_are_fractions(self):
        out = os.path.join(TMP, "obscurance.nrrd")
        self.run_module("ObscuraObscurances", CT, out, "--directions", "12", "--dmax", "8")
        sizes, o = read_nrrd(out)
        self.assertEqual(sizes, list(self.dims))
        self.assertGreaterEqual(min(o), 0.0)
        self.assertLessEqual(max(o), 1.0)
        self.fingerprint("ObscuraObscurances --directions 12 --dmax 8", summary(o))

    def test_vomi_ambient_occlusion_spans_zero_to_one(self):
        out = os.path.join(TMP, "ao.nrrd")
        r = self.run_module("ObscuraVisibilityChannel", CT, "--preset", "CT-Angio", "--viewpoints", "12",
                            "--raySpacing", "1.44", "--ambientOcclusion", out)
        sizes, ao = read_nrrd(out)
        self.assertEqual(sizes, list(self.dims))
        # AO = 1 - I / max I: the most informative voxel is exactly 0, unseen voxels (I = 0) exactly 1.
        self.assertEqual(min(ao), 0.0)
        self.assertEqual(max(ao), 1.0)
        self.fingerprint("ObscuraVisibilityChannel --viewpoints 12 --raySpacing 1.44",
                         {**summary(ao), "maximumVOMI": float(r["maximumVOMI"])})

    def test_render_shows_the_vessels_on_the_background(self):
        out = os.path.join(TMP, "render.png")
        r = self.run_module("ObscuraRender", CT, out, "--preset", "CT-Angio", "--size", "128,128",
                            "--turntableStart", "view")
        width, height, channels, rows = read_png(out)
        self.assertEqual((width, height), (128, 128))
        # The corners are the (black) background; the object spans what the module reports.
        for row, col in ((0, 0), (0, width - 1), (height - 1, 0), (height - 1, width - 1)):
            self.assertEqual(tuple(rows[row][col * channels:col * channels + 3]), (0, 0, 0))
        lit = [(y, x) for y in range(height) for x in range(width) if max(rows[y][x * channels:x * channels + 3]) > 0]
        self.assertGreater(len(lit), width * height // 10)
        luminance = sum(0.2126 * rows[y][x * channels] + 0.7152 * rows[y][x * channels + 1] +
                        0.0722 * rows[y][x * channels + 2] for y, x in lit) / len(lit)
        self.assertGreater(float(r["objectSpan"]), 0.7)
        self.fingerprint("ObscuraRender --preset CT-Angio --size 128,128",
                         {"litPixels": float(len(lit)), "meanLitLuminance": luminance,
                          "objectSpan": float(r["objectSpan"])})

    def test_exploded_view_picks_an_axis_of_the_sphere(self):
        table = os.path.join(TMP, "slabs.csv")
        r = self.run_module("ObscuraExplodedView", CT, "--viewpoints", "12", "--slabTable", table)
        axis = [float(a) for a in r["axis"].split(",")]
        self.assertAlmostEqual(sum(a * a for a in axis), 1.0, places=9)
        with open(table) as f:
            slabs = f.read().strip().splitlines()[1:]
        self.assertEqual(len(slabs), int(r["slabCount"]))
        self.fingerprint("ObscuraExplodedView --viewpoints 12",
                         {"bestViewpoint": float(r["bestViewpoint"]), "entropyRate": float(r["entropyRate"]),
                          "slabCount": float(r["slabCount"])})

    def test_transfer_function_design_lowers_the_divergence(self):
        out = os.path.join(TMP, "tf.vp.json")
        r = self.run_module("ObscuraTransferFunction", CT, out, "--viewpoints", "6", "--maxIterations", "5")
        with open(out) as f:
            opacities = json.load(f)["volumeProperties"][0]["components"][0]["scalarOpacity"]["points"]
        self.assertTrue(all(0.0 <= p["y"] <= 1.0 for p in opacities))
        self.assertLessEqual(float(r["divergence"]), float(r["initialDivergence"]))
        self.fingerprint("ObscuraTransferFunction --viewpoints 6 --maxIterations 5",
                         {"divergence": float(r["divergence"]), "initialDivergence": float(r["initialDivergence"])})


if __name__ == "__main__":
    unittest.main()
