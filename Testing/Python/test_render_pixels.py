# SPDX-License-Identifier: BSD-3-Clause
"""ObscuraRender's pixels against an expectation computed here: a sphere phantom of a uniform absorbing medium in one
colour, rendered unshaded with a parallel camera, has a disc of radius R for a silhouette, and a pixel whose ray
crosses a chord of length L inside the sphere composites to C (1 - (1 - a)^(L / u)) over black (a the opacity per
unit distance u: the Beer-Lambert transparency of the chord)."""
import json
import math
import os
import shutil
import struct
import subprocess
import unittest

from test_report_screenshot import read_png

BIN = os.environ["OBSCURA_BIN"]
TMP = os.path.join(os.environ.get("OBSCURA_TEST_TMP", "/tmp"), "render-pixels")
DATA = os.path.join(os.environ["OBSCURA_SOURCE"], "Testing", "Data")

N = 41  # voxels a side, spacing 1 mm: the sphere's centre is voxel 20
RADIUS = 12.0  # mm
OPACITY = 0.03  # per unit distance
UNIT = 1.0  # mm (scalarOpacityUnitDistance)
COLOUR = (1.0, 0.5, 0.25)
SIZE = 101  # pixels a side: the centre pixel's ray passes through the sphere's centre
ZOOM = 2.0


def write_sphere(path):
    """A MetaImage of the signed distance to the sphere, R - |x - c| (mm): its trilinear interpolation is the
    distance itself along any grid line through the centre and within ~h^2 / 8R elsewhere, so the opacity step at
    0 puts the surface at R."""
    c = 0.5 * (N - 1)
    values = [RADIUS - math.sqrt((x - c) ** 2 + (y - c) ** 2 + (z - c) ** 2)
              for z in range(N) for y in range(N) for x in range(N)]
    header = ("ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
              "DimSize = %d %d %d\nElementSpacing = 1 1 1\nOffset = 0 0 0\nTransformMatrix = 1 0 0 0 1 0 0 0 1\n"
              "ElementType = MET_FLOAT\nElementDataFile = LOCAL\n" % (N, N, N))
    with open(path, "wb") as f:
        f.write(header.encode())
        f.write(struct.pack("<%df" % len(values), *values))
    return min(values), max(values)


def write_transfer_function(path, lo, hi):
    """The test ramp's volume property, made unshaded: one colour everywhere, opacity 0 outside the sphere (distance
    < 0) and OPACITY inside."""
    with open(os.path.join(DATA, "test-ramp.vp.json")) as f:
        vp = json.load(f)
    prop = vp["volumeProperties"][0]
    prop["effectiveRange"] = [lo, hi]
    component = prop["components"][0]
    component["shade"] = False
    component["disableGradientOpacity"] = True
    component.pop("gradientOpacity", None)
    component["scalarOpacityUnitDistance"] = UNIT

    def point(x, **value):
        return dict(x=x, midpoint=0.5, sharpness=0.0, **value)
    component["rgbTransferFunction"]["points"] = [point(lo, color=list(COLOUR)), point(hi, color=list(COLOUR))]
    component["scalarOpacity"]["points"] = [point(lo, y=0.0), point(-1e-3, y=0.0), point(1e-3, y=OPACITY),
                                            point(hi, y=OPACITY)]
    with open(path, "w") as f:
        json.dump(vp, f)


def expected_byte(chord_mm, channel):
    """The 8-bit value of a channel for a ray crossing chord_mm of the medium (black background)."""
    alpha = 1.0 - (1.0 - OPACITY) ** (chord_mm / UNIT)
    return COLOUR[channel] * alpha * 255.0


class RenderPixels(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        shutil.rmtree(TMP, ignore_errors=True)
        os.makedirs(TMP)
        volume = os.path.join(TMP, "sphere.mha")
        tf = os.path.join(TMP, "sphere.vp.json")
        lo, hi = write_sphere(volume)
        write_transfer_function(tf, lo, hi)
        out = os.path.join(TMP, "sphere.png")
        proc = subprocess.run([os.path.join(BIN, "ObscuraRender"), volume, out, "--transferFunction", tf,
                               "--size", "%d,%d" % (SIZE, SIZE), "--direction", "0,0,1", "--projection", "parallel",
                               "--framing", "volume", "--zoom", str(ZOOM), "--sampleDistance", "0.05",
                               "--backgroundRange", "none", "--background", "0,0,0"],
                              capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, proc.stderr
        width, height, channels, rows = read_png(out)
        assert (width, height) == (SIZE, SIZE) and channels in (3, 4), (width, height, channels)
        cls.pixel = lambda self, row, col: rows[row][col * channels:col * channels + 3]
        # The volume framing: the view's half height is the radius of the sphere bounding the voxel box (half its
        # diagonal, N mm a side) over the zoom.
        cls.mm_per_pixel = 2.0 * (math.sqrt(3.0) * 0.5 * N / ZOOM) / SIZE

    def test_silhouette_is_a_disc_of_the_sphere_radius(self):
        inside = [(r, c) for r in range(SIZE) for c in range(SIZE) if self.pixel(r, c)[0] > 0]
        radius_px = RADIUS / self.mm_per_pixel
        # Area: pixel centres inside the disc (the Gauss circle count is within ~r^(2/3) of pi r^2).
        self.assertAlmostEqual(math.sqrt(len(inside) / math.pi), radius_px, delta=0.15)
        # Centred on the image's centre pixel, and round: every inside pixel's centre is within the radius.
        centre = 0.5 * (SIZE - 1)
        mean_r = sum(r for r, _ in inside) / len(inside)
        mean_c = sum(c for _, c in inside) / len(inside)
        self.assertAlmostEqual(mean_r, centre, delta=0.05)
        self.assertAlmostEqual(mean_c, centre, delta=0.05)
        farthest = max(math.hypot(r - centre, c - centre) for r, c in inside)
        self.assertLessEqual(farthest, radius_px + 0.01)
        self.assertGreater(farthest, radius_px - 1.0)

    def test_centre_pixel_is_the_colour_composited_over_the_diameter(self):
        centre = SIZE // 2
        got = self.pixel(centre, centre)
        for ch in range(3):
            # 8-bit rounding (0.5) and one sample more or less of the 0.05 mm march (0.2 of a step here).
            self.assertAlmostEqual(got[ch], expected_byte(2.0 * RADIUS, ch), delta=0.75, msg="channel %d" % ch)

    def test_every_pixel_of_the_centre_row_follows_its_chord(self):
        centre = SIZE // 2
        for col in range(SIZE):
            offset = abs(col - centre) * self.mm_per_pixel
            chord = 2.0 * math.sqrt(RADIUS ** 2 - offset ** 2) if offset < RADIUS else 0.0
            got = self.pixel(centre, col)
            for ch in range(3):
                self.assertAlmostEqual(got[ch], expected_byte(chord, ch), delta=1.0,
                                       msg="column %d (%.2f mm off centre), channel %d" % (col, offset, ch))


if __name__ == "__main__":
    unittest.main()
