# SPDX-License-Identifier: BSD-3-Clause
"""Extreme inputs through the modules as a host runs them: one- and two-slice files through every module (each reads
them: a slab as thick as its spacing means to each what a thick volume does; one DICOM slice and a 2D image, which
carry no slice thickness, are refused at read with the reason); spacings from 1e-6 to 1e6 mm, a 0.02 mm micro-CT and
a 0.1 x 0.1 x 10 mm grid through the readers, ObscuraVolumeInfo and ObscuraRender; intensities scaled to denormals,
1e30 and towards float's maximum through ObscuraRender. The policy these tests pin is the README's "Non-finite and
out-of-range values"."""
import csv
import json
import math
import os
import shutil
import struct
import subprocess
import unittest

from test_bad_inputs import write_mha
from test_report_screenshot import read_png

BIN = os.environ["OBSCURA_BIN"]
TMP = os.path.join(os.environ.get("OBSCURA_TEST_TMP", "/tmp"), "extreme-inputs")
DATA = os.path.join(os.environ["OBSCURA_SOURCE"], "Testing", "Data")
RAMP = os.path.join(DATA, "test-ramp.vp.json")  # visible on 0..200
PYDICOM = os.environ.get("OBSCURA_PYDICOM_DATA", "/usr/lib/python3/dist-packages/pydicom/data/test_files")


def ball(size):
    """Values 0..120 falling off linearly from the centre of the grid over half its width (x fastest)."""
    nx, ny, nz = size
    cx, cy, cz = (nx - 1) / 2, (ny - 1) / 2, (nz - 1) / 2
    r = max(nx, ny) / 2
    return [max(0.0, 120.0 * (1 - (((x - cx) ** 2 + (y - cy) ** 2 + (z - cz) ** 2) ** 0.5) / r))
            for z in range(nz) for y in range(ny) for x in range(nx)]


def write_nrrd(path, size, spacing, values):
    header = ("NRRD0004\ntype: float\ndimension: 3\nspace: left-posterior-superior\nsizes: %d %d %d\n"
              "space directions: (%r,0,0) (0,%r,0) (0,0,%r)\nkinds: domain domain domain\nendian: little\n"
              "encoding: raw\nspace origin: (0,0,0)\n\n" % (tuple(size) + tuple(spacing)))
    with open(path, "wb") as f:
        f.write(header.encode("ascii") + struct.pack("<%df" % len(values), *values))


def write_nifti(path, size, spacing, values):
    """A NIfTI-1 single file (float32, qform and sform the scaled identity, millimetres)."""
    h = bytearray(352)
    struct.pack_into("<i", h, 0, 348)
    struct.pack_into("<8h", h, 40, 3, size[0], size[1], size[2], 1, 1, 1, 1)
    struct.pack_into("<2h", h, 70, 16, 32)  # float32, 32 bits
    struct.pack_into("<8f", h, 76, 1.0, spacing[0], spacing[1], spacing[2], 1, 1, 1, 1)
    struct.pack_into("<3f", h, 108, 352.0, 1.0, 0.0)  # vox_offset, scl_slope, scl_inter
    h[123] = 2  # xyzt_units: mm
    struct.pack_into("<2h", h, 252, 1, 1)  # qform_code, sform_code
    for row, s in enumerate(spacing):
        srow = [0.0] * 4
        srow[row] = s
        struct.pack_into("<4f", h, 280 + 16 * row, *srow)
    h[344:348] = b"n+1\0"
    with open(path, "wb") as f:
        f.write(bytes(h) + struct.pack("<%df" % len(values), *values))


def read_nrrd(path):
    """(sizes, spacing, values) of a raw float NRRD with a diagonal grid (spacing: the diagonal's magnitudes; a NIfTI
    input's RAS axes are flipped in LPS), as the modules write them."""
    with open(path, "rb") as f:
        data = f.read()
    header, _, raw = data.partition(b"\n\n")
    fields = dict(line.split(": ", 1) for line in header.decode().splitlines()[1:] if ": " in line)
    assert fields["type"] == "float" and fields["encoding"] == "raw", path
    sizes = tuple(int(s) for s in fields["sizes"].split())
    rows = [[float(x) for x in d.strip("()").split(",")] for d in fields["space directions"].split()]
    return sizes, tuple(abs(rows[i][i]) for i in range(3)), struct.unpack("<%df" % (len(raw) // 4), raw)


def write_volume(path, size, spacing, values):
    if path.endswith(".nrrd"):
        write_nrrd(path, size, spacing, values)
    elif path.endswith(".nii"):
        write_nifti(path, size, spacing, values)
    else:
        write_mha(path, size=size, spacing=spacing, values=values)


def run(module, *args):
    rp = os.path.join(TMP, module + ".rp.txt")
    if os.path.exists(rp):
        os.remove(rp)
    command = [os.path.join(BIN, module)] + [str(a) for a in args] + ["--returnparameterfile", rp]
    proc = subprocess.run(command, capture_output=True, text=True, timeout=300)
    if proc.returncode != 0:
        return proc, {}
    with open(rp) as f:
        return proc, dict(line.rstrip("\n").split(" = ", 1) for line in f)


class Slices(unittest.TestCase):
    """One and two slices (12 x 12 x n, 0.5 x 0.5 x 2 mm) in NRRD, NIfTI and MetaImage, through every module."""

    @classmethod
    def setUpClass(cls):
        shutil.rmtree(TMP, ignore_errors=True)
        os.makedirs(TMP)
        cls.files = {}
        for n in (1, 2):
            for ext in (".nrrd", ".nii", ".mha"):
                path = os.path.join(TMP, "slices%d%s" % (n, ext))
                write_volume(path, (12, 12, n), (0.5, 0.5, 2.0), ball((12, 12, n)))
                cls.files[n, ext] = path

    def outcome(self, module, volume, *args, outputs=()):
        """Runs a module; a success must have written its outputs, a refusal must be one line naming the file."""
        for o in outputs:
            if os.path.isdir(o):
                shutil.rmtree(o)
            elif os.path.exists(o):
                os.remove(o)
        proc, results = run(module, *args)
        if proc.returncode == 0:
            for o in outputs:
                self.assertTrue(os.path.exists(o), "%s: %s not written" % (module, o))
            return None, results, proc.stdout
        lines = proc.stderr.strip().splitlines()
        self.assertEqual(len(lines), 1, proc.stderr)
        self.assertIn(volume, lines[0])
        for o in outputs:
            self.assertFalse(os.path.exists(o), "%s left %s behind" % (module, o))
        return lines[0], results, proc.stdout

    def modules(self, v):
        """Each module's command on volume v, and the outputs a success writes."""
        out = lambda name: os.path.join(TMP, name)  # noqa: E731
        scene = out("scene.json")
        with open(scene, "w") as f:
            json.dump({"name": "slices", "volume": v, "transferFunction": RAMP, "render": {"size": [24, 24]},
                       "outputs": {"image": "render.png"}}, f)
        session = out("session.json")
        with open(os.path.join(DATA, "test-session.json")) as f:
            plan = json.load(f)
        plan.pop("mask")  # the demo's mask belongs to the demo's volume
        plan.update(volume=v, transferFunction=RAMP)
        plan["renders"] = [r for r in plan["renders"] if r.get("effect") != "maskFocus"]
        with open(session, "w") as f:
            json.dump(plan, f)
        return {
            "ObscuraVolumeInfo": ((v,), ()),
            "ObscuraRender": ((v, out("r.png"), "--size", "24,24", "--transferFunction", RAMP), (out("r.png"),)),
            "ObscuraObscurances": ((v, out("o.nrrd"), "--directions", "12", "--dmax", "4"), (out("o.nrrd"),)),
            "ObscuraVolumetricAO": ((v, out("ao.nrrd"), "--radius", "2"), (out("ao.nrrd"),)),
            "ObscuraSpatialImportance": ((v, out("si.nrrd"), "--radius", "2"), (out("si.nrrd"),)),
            "ObscuraVisibilityChannel": ((v, "--transferFunction", RAMP, "--viewpoints", "12", "--vomi",
                                          out("vomi.nrrd")), (out("vomi.nrrd"),)),
            "ObscuraTransferFunction": ((v, out("tf.vp.json"), "--viewpoints", "6"), (out("tf.vp.json"),)),
            "ObscuraExplodedView": ((v, "--transferFunction", RAMP, "--viewpoints", "12", "--slabTable",
                                     out("slabs.csv")), (out("slabs.csv"),)),
            "ObscuraScene": ((scene, "--outputDirectory", out("scene-out")), (out("scene-out"),)),
            "ObscuraSession": ((session, "--outputDirectory", out("session-out")), (out("session-out"),)),
        }

    def expect_defined(self, module, n, results, stdout):
        """What each module's run on n slices must give (its outputs on the input's 12 x 12 x n grid)."""
        out = lambda name: os.path.join(TMP, name)  # noqa: E731
        grid = ((12, 12, n), (0.5, 0.5, 2.0))
        if module == "ObscuraVolumeInfo":
            self.assertIn("12 x 12 x %d (%d voxels)" % (n, 144 * n), stdout)
            self.assertRegex(stdout, r"Spacing +0\.5 x 0\.5 x 2 mm")
        elif module == "ObscuraRender":
            width, height, channels, rows = read_png(out("r.png"))
            self.assertEqual((width, height), (24, 24))
            corner = rows[0][:channels]  # misses the slab: the background
            self.assertTrue(any(row[i:i + channels] != corner for row in rows for i in range(0, len(row), channels)))
        elif module == "ObscuraObscurances":
            self.assertEqual(read_nrrd(out("o.nrrd"))[:2], grid)
            self.assertTrue(all(0.0 <= v <= 1.0 for v in read_nrrd(out("o.nrrd"))[2]))
        elif module == "ObscuraVolumetricAO":
            self.assertEqual(read_nrrd(out("ao.nrrd"))[:2], grid)
            self.assertTrue(all(0.0 <= v <= 1.0 for v in read_nrrd(out("ao.nrrd"))[2]))
        elif module == "ObscuraSpatialImportance":
            self.assertEqual(read_nrrd(out("si.nrrd"))[:2], grid)
            self.assertTrue(all(math.isfinite(v) for v in read_nrrd(out("si.nrrd"))[2]))
        elif module == "ObscuraVisibilityChannel":
            self.assertEqual(read_nrrd(out("vomi.nrrd"))[:2], grid)
            self.assertTrue(all(v >= 0.0 and math.isfinite(v) for v in read_nrrd(out("vomi.nrrd"))[2]))
            self.assertGreaterEqual(float(results["mutualInformation"]), 0.0)
        elif module == "ObscuraTransferFunction":
            self.assertGreaterEqual(float(results["divergence"]), 0.0)
            self.assertLessEqual(float(results["divergence"]), float(results["initialDivergence"]))
            with open(out("tf.vp.json")) as f:
                self.assertIn("volumeProperties", json.load(f))
        elif module == "ObscuraExplodedView":
            with open(out("slabs.csv")) as f:
                slabs = list(csv.DictReader(f))
            self.assertEqual(len(slabs), int(results["slabCount"]))
            self.assertEqual(sum(int(s["voxels"]) for s in slabs), int(results["countedVoxels"]))
        elif module == "ObscuraScene":
            self.assertEqual(read_png(os.path.join(out("scene-out"), "render.png"))[:2], (24, 24))
        elif module == "ObscuraSession":
            self.assertTrue(any(name.endswith(".png") for name in os.listdir(out("session-out"))))

    def test_every_module_reads_one_and_two_slices(self):
        # A one-slice volume is a slab as thick as its spacing: every module computes on it what it computes on a
        # thick one (3D neighbourhoods are clamped at the faces, rays cross the slab), so none refuses it.
        # Every module on NRRD (one and two slices) and on a one-slice NIfTI; the other files (the formats' own
        # one-slice reads are the readers' tests) through ObscuraVolumeInfo and ObscuraRender.
        for (n, ext), v in sorted(self.files.items()):
            every = ext == ".nrrd" or (n, ext) == (1, ".nii")
            for module, (args, outputs) in self.modules(v).items():
                if not every and module not in ("ObscuraVolumeInfo", "ObscuraRender"):
                    continue
                with self.subTest(module=module, slices=n, format=ext):
                    refusal, results, stdout = self.outcome(module, v, *args, outputs=outputs)
                    self.assertIsNone(refusal)
                    self.expect_defined(module, n, results, stdout)

    def test_one_dicom_slice_and_a_2d_image_are_refused(self):
        # One DICOM slice has no slice spacing (a series' is measured between slices); a 2D image has no third
        # axis at all: both are refused at read by every module, with the reason.
        ct = os.path.join(PYDICOM, "CT_small.dcm")
        if not os.path.exists(ct):
            self.skipTest("python3-pydicom's test files not installed")
        png = os.path.join(TMP, "r.png")
        refusal, _, _ = self.outcome("ObscuraRender", ct, ct, png, outputs=(png,))
        self.assertIn("is one DICOM slice (128x128); a volume needs at least 2", refusal)
        flat = os.path.join(TMP, "flat.mha")
        with open(flat, "wb") as f:
            f.write(b"ObjectType = Image\nNDims = 2\nDimSize = 3 2\nElementType = MET_FLOAT\nElementDataFile = LOCAL\n"
                    + struct.pack("<6f", *range(6)))
        refusal, _, _ = self.outcome("ObscuraVolumeInfo", flat, flat)
        self.assertIn("is a 2D image (3x2); a 3D volume is needed", refusal)


def scaled_ramp(path, unit=1.0, scale=1.0, shade=True):
    """test-ramp.vp.json with its opacity per `unit` mm, every intensity (points, effective range) times `scale`, and
    no gradient opacity: every length or every intensity of a render scaled alike."""
    with open(RAMP) as f:
        vp = json.load(f)
    component = vp["volumeProperties"][0]["components"][0]
    component["scalarOpacityUnitDistance"] = unit
    component["disableGradientOpacity"] = True
    component["shade"] = shade
    for function in ("scalarOpacity", "rgbTransferFunction"):
        for point in component[function]["points"]:
            point["x"] *= scale
    vp["volumeProperties"][0]["effectiveRange"] = [x * scale for x in vp["volumeProperties"][0]["effectiveRange"]]
    with open(path, "w") as f:
        json.dump(vp, f)
    return path


class Spacings(unittest.TestCase):
    """A 16^3 ball at spacings from 1e-6 to 1e6 mm, a 0.02 mm micro-CT and 0.1 x 0.1 x 10 mm, in every format."""

    SPACINGS = ((1e-6,) * 3, (1e-3,) * 3, (0.02,) * 3, (1e3,) * 3, (1e6,) * 3, (0.1, 0.1, 10.0))

    @classmethod
    def setUpClass(cls):
        os.makedirs(TMP, exist_ok=True)

    def render(self, volume, unit):
        png = os.path.join(TMP, "spacing.png")
        proc, _ = run("ObscuraRender", volume, png, "--size", "32,32", "--transferFunction",
                      scaled_ramp(os.path.join(TMP, "ramp-%g.vp.json" % unit), unit))
        self.assertEqual(proc.returncode, 0, proc.stderr)
        return read_png(png)

    def test_spacings_are_read_and_rendered_like_a_millimetre(self):
        # Read: the header's spacing (NIfTI's pixdim is a float: 6e-8 relative). Rendered with the opacity unit
        # scaled alike, the image is the 1 mm one up to the rounding of sample positions: within 1 of 255 per
        # channel (isotropic spacings; the anisotropic grid is another shape).
        for ext in (".nrrd", ".nii", ".mha"):
            path = os.path.join(TMP, "mm" + ext)
            write_volume(path, (16, 16, 16), (1.0, 1.0, 1.0), ball((16, 16, 16)))
            reference = self.render(path, 1.0)
            for spacing in self.SPACINGS:
                path = os.path.join(TMP, "spacing-%g%s" % (spacing[2], ext))
                write_volume(path, (16, 16, 16), spacing, ball((16, 16, 16)))
                with self.subTest(spacing=spacing, format=ext):
                    proc, _ = run("ObscuraVolumeInfo", path)
                    self.assertEqual(proc.returncode, 0, proc.stderr)
                    line = next(ln for ln in proc.stdout.splitlines() if ln.startswith("Spacing"))
                    read = [float(x) for x in line.split()[1:-1:2]]
                    for r, s in zip(read, spacing):
                        self.assertAlmostEqual(r / s, 1.0, delta=1e-6)
                    image = self.render(path, spacing[0])
                    if spacing[0] == spacing[2]:
                        worst = max(abs(a - b) for ra, rb in zip(image[3], reference[3]) for a, b in zip(ra, rb))
                        self.assertLessEqual(worst, 1)


    def test_dicom_series_at_extreme_spacings(self):
        # pydicom's CT5N (5 slices) with its pixel spacing and slice positions rewritten: the series reader measures
        # the slice spacing between positions, so each grid is read as written (DICOM's decimal strings: exact to
        # 1e-6 relative), a 0.02 mm micro-CT as much as a 1e6 mm grid; slices closer than 0.001 mm are one
        # position to the reader, so a 1e-6 mm series is refused as duplicates, with that limit in the message.
        try:
            import pydicom
        except ImportError:
            self.skipTest("python3-pydicom not installed")
        source = os.path.join(PYDICOM, "dicomdirtests", "98892001", "CT5N")
        if not os.path.isdir(source):
            self.skipTest("python3-pydicom's test files not installed")
        for pixel, gap in ((0.02, 0.02), (1e-6, 1e-6), (1e6, 1e6), (0.1, 10.0)):
            study = os.path.join(TMP, "dicom-%g-%g" % (pixel, gap))
            shutil.rmtree(study, ignore_errors=True)
            os.makedirs(study)
            for name in sorted(os.listdir(source)):
                ds = pydicom.dcmread(os.path.join(source, name))
                k = round((float(ds.ImagePositionPatient[2]) + 1.2375) / 2.5)  # CT5N: 2.5 mm apart from -1.2375
                ds.PixelSpacing = ["%.10g" % pixel, "%.10g" % pixel]
                ds.ImagePositionPatient = ["0", "0", "%.10g" % (k * gap)]
                ds.save_as(os.path.join(study, name))
            with self.subTest(pixel=pixel, gap=gap):
                proc, _ = run("ObscuraVolumeInfo", study)
                if gap < 1e-3:
                    self.assertNotEqual(proc.returncode, 0)
                    self.assertIn(": has 4 duplicate slice positions (closer than 0.001 mm along the normal",
                                  proc.stderr)
                    continue
                self.assertEqual(proc.returncode, 0, proc.stderr)
                line = next(ln for ln in proc.stdout.splitlines() if ln.startswith("Spacing"))
                read = [float(x) for x in line.split()[1:-1:2]]
                for r, s in zip(read, (pixel, pixel, gap)):
                    self.assertAlmostEqual(r / s, 1.0, delta=1e-6)


class Intensities(unittest.TestCase):
    """A 16^3 ball scaled to denormals (2^-140), to 1e30 (2^100) and towards float's maximum (2^120: 1.6e38)."""

    @classmethod
    def setUpClass(cls):
        os.makedirs(TMP, exist_ok=True)

    def render(self, name, scale, shade, *extra):
        volume, png = os.path.join(TMP, name + ".nrrd"), os.path.join(TMP, name + ".png")
        write_nrrd(volume, (16, 16, 16), (1.0, 1.0, 1.0), [v * scale for v in ball((16, 16, 16))])
        tf = scaled_ramp(os.path.join(TMP, name + ".vp.json"), scale=scale, shade=shade)
        return run("ObscuraRender", volume, png, "--size", "32,32", "--transferFunction", tf, *extra)[0], png

    def test_power_of_two_scales_render_the_same_png(self):
        # Voxels and transfer function scaled alike by a power of two: the renderer classifies in double, so the
        # unshaded PNG is the unscaled one byte for byte (shading's float gradient of denormals loses bits).
        proc, png = self.render("scale-0", 1.0, False)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        with open(png, "rb") as f:
            reference = f.read()
        for exponent in (-140, 100, 120):
            with self.subTest(exponent=exponent):
                proc, png = self.render("scale%d" % exponent, 2.0 ** exponent, False)
                self.assertEqual(proc.returncode, 0, proc.stderr)
                with open(png, "rb") as f:
                    self.assertEqual(f.read(), reference)

    def test_shaded_power_of_two_scales_of_normal_numbers_render_the_same_png(self):
        # Shaded: the float gradient of normal numbers scales exactly too (its normals are the same), so 2^100 and
        # 2^120 give the unscaled shaded PNG byte for byte; denormals (2^-140) keep fewer bits of their central
        # differences, so their normals, and the image, are within 1 of 255 (their gradient is not "flat": only an
        # exactly zero one is).
        proc, png = self.render("shaded-0", 1.0, True)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        with open(png, "rb") as f:
            reference = f.read()
        for exponent in (100, 120):
            with self.subTest(exponent=exponent):
                proc, png = self.render("shaded%d" % exponent, 2.0 ** exponent, True)
                self.assertEqual(proc.returncode, 0, proc.stderr)
                with open(png, "rb") as f:
                    self.assertEqual(f.read(), reference)
        proc, png = self.render("shaded-140", 2.0 ** -140, True)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        rows, denormal = read_png(os.path.join(TMP, "shaded-0.png"))[3], read_png(png)[3]
        self.assertLessEqual(max(abs(a - b) for ra, rb in zip(rows, denormal) for a, b in zip(ra, rb)), 1)

    def test_the_default_preset_far_from_the_intensities_is_refused(self):
        # Without a transfer function ObscuraRender takes MR-Brain, which shows nothing of values near 1e30: a
        # one-line refusal naming the preset, the file and its range, not a black image.
        volume = os.path.join(TMP, "huge.nrrd")
        write_nrrd(volume, (16, 16, 16), (1.0, 1.0, 1.0), [v * 2.0 ** 100 for v in ball((16, 16, 16))])
        png = os.path.join(TMP, "huge.png")
        proc, _ = run("ObscuraRender", volume, png, "--size", "32,32")
        self.assertNotEqual(proc.returncode, 0)
        self.assertEqual(len(proc.stderr.strip().splitlines()), 1, proc.stderr)
        self.assertIn("MR-Brain: gives zero opacity over the whole intensity range of %s (0..1.35651e+32)" % volume,
                      proc.stderr)
        self.assertIn("nothing would be visible", proc.stderr)
        self.assertFalse(os.path.exists(png))

if __name__ == "__main__":
    unittest.main()
