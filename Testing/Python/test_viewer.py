# SPDX-License-Identifier: BSD-3-Clause
"""ObscuraView (Widgets/Viewer), the interactive viewer, driven as a person drives it: keys typed one after another
(--keys, after the first render) in an off-screen window on an X display (Testing/Scripts/with-display.sh starts a
private Xvfb without one), its screenshots read back: an effect darkens the object and switching it off gives the
plain picture back, the turntable turns, the legend is drawn, the segment focus is in colour over a grey context,
and a bad input is one line and a non-zero exit. The study is ch2bet averaged over 2 x 2 x 2 voxels (--shrink 2)
in a 256 x 256 window, so each session takes seconds on two cores."""
import os
import shutil
import subprocess
import unittest

import numpy
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkIOImage import vtkPNGReader

SOURCE = os.environ.get("OBSCURA_SOURCE", os.path.join(os.path.dirname(__file__), "..", ".."))
PROGRAMS = os.environ.get("OBSCURA_PROGRAMS", os.path.join(SOURCE, "build", "bin"))
VIEWER = os.path.join(PROGRAMS, "ObscuraView")
WITH_DISPLAY = os.path.join(SOURCE, "Testing", "Scripts", "with-display.sh")
MRICRON = os.environ.get("OBSCURA_MRICRON_DATA", "/usr/share/mricron/templates")
BRAIN = os.path.join(MRICRON, "ch2bet.nii.gz")
ATLAS = os.path.join(MRICRON, "aal.nii.gz")
TMP = os.path.join(os.environ.get("OBSCURA_TEST_TMP", "/tmp"), "viewer")
SIZE = 256
BACKGROUND = numpy.array([0.08, 0.08, 0.1]) * 255  # the viewer's background colour


def view(folder, *args, keys=""):
    """Runs the viewer off-screen with `keys`, screenshots into TMP/folder; the process and the screenshots, in the
    order taken, as float arrays (rows from the top)."""
    out = os.path.join(TMP, folder)
    shutil.rmtree(out, ignore_errors=True)
    os.makedirs(out)
    command = [WITH_DISPLAY, VIEWER] + list(args) + ["--offscreen", "--shrink", "2", "--size", "%dx%d" % (SIZE, SIZE),
                                                     "--screenshots", out]
    if keys:
        command += ["--keys", keys]
    p = subprocess.run(command, capture_output=True, text=True, stdin=subprocess.DEVNULL, timeout=300)
    shots = [read_png(os.path.join(out, name)) for name in sorted(os.listdir(out))]
    return p, shots


def read_png(path):
    reader = vtkPNGReader()
    reader.SetFileName(path)
    reader.Update()
    image = reader.GetOutput()
    width, height, _ = image.GetDimensions()
    rgb = vtk_to_numpy(image.GetPointData().GetScalars()).reshape(height, width, -1)[::-1, :, :3]
    return rgb.astype(numpy.float64)


def luminance(rgb):
    return rgb @ numpy.array([0.2126, 0.7152, 0.0722])


def saturation(rgb):
    top = rgb.max(axis=2)
    return numpy.where(top > 0, (top - rgb.min(axis=2)) / numpy.maximum(top, 1e-9), 0.0)


def object_pixels(rgb):
    """The pixels that are not background."""
    return numpy.abs(rgb - BACKGROUND).max(axis=2) > 8


class ViewerSession(unittest.TestCase):
    """One session: h (text hidden), s, 2 (volumetric AO on), s, 2 (off), s, 5 (VOMI focus+context on), s, 5 (off),
    T (a 3-frame turntable, a screenshot a frame), h (text shown), s, q."""

    @classmethod
    def setUpClass(cls):
        if not os.path.isfile(BRAIN):
            raise unittest.SkipTest("no " + BRAIN + " (Debian package mricron-data)")
        cls.process, cls.shots = view("session", BRAIN, "--frames", "3", keys="h,s,2,s,2,s,5,s,5,T,h,s,q")

    def setUp(self):
        self.assertEqual(self.process.returncode, 0, self.process.stderr)
        self.assertEqual(len(self.shots), 8, self.process.stdout)
        self.plain, self.ao, self.off, self.focus = self.shots[:4]
        self.frames, self.legend = self.shots[4:7], self.shots[7]

    def test_the_study_opens_framed_from_its_best_view(self):
        self.assertIn("computing best view (VMI, 42 viewpoints)... ", self.process.stdout)
        self.assertEqual(self.plain.shape, (SIZE, SIZE, 3))
        drawn = object_pixels(self.plain)
        self.assertGreater(drawn.mean(), 0.3)  # the brain fills the view...
        rows, cols = numpy.nonzero(drawn)
        self.assertGreater(rows.min(), 0)  # ...and is whole
        self.assertLess(rows.max(), SIZE - 1)
        self.assertGreater(cols.min(), 0)
        self.assertLess(cols.max(), SIZE - 1)

    def test_volumetric_ao_darkens_the_object(self):
        self.assertRegex(self.process.stdout, r"computing volumetric AO\.\.\. [0-9.]+ s")
        drawn = object_pixels(self.plain)
        self.assertGreater(numpy.abs(self.ao - self.plain).max(), 32)
        plain, ao = luminance(self.plain)[drawn].mean(), luminance(self.ao)[drawn].mean()
        self.assertLess(ao, plain - 1.0, "mean luminance over the object: plain %.2f, AO %.2f" % (plain, ao))
        self.assertGreater(ao, 0.5 * plain)  # darker, not blank

    def test_switching_the_effect_off_gives_the_plain_picture_back(self):
        self.assertLessEqual(numpy.abs(self.off - self.plain).max(), 1.0)
        self.assertEqual(self.process.stdout.count("computing volumetric AO"), 1)  # computed once, kept

    def test_vomi_focus_context_thins_the_surface(self):
        self.assertRegex(self.process.stdout, r"computing VOMI focus\+context\.\.\. [0-9.]+ s")
        drawn = object_pixels(self.plain)
        self.assertGreater(numpy.abs(self.focus - self.plain)[drawn].mean(), 2.0)
        self.assertGreater(object_pixels(self.focus).mean(), 0.5 * drawn.mean())  # thinned, not emptied

    def test_the_turntable_frames_differ(self):
        for k, frame in enumerate(self.frames):
            self.assertGreater(object_pixels(frame).mean(), 0.2, "frame %d shows the brain" % k)
        for a in range(3):
            for b in range(a + 1, 3):
                self.assertGreater(numpy.abs(self.frames[a] - self.frames[b]).mean(), 2.0, "frames %d, %d" % (a, b))
        # The camera comes back: the picture after the turn is the one before it, where no text lies (the legend
        # fills the upper left, the progress line the bottom).
        rows, cols = slice(int(SIZE * 0.55), int(SIZE * 0.85)), slice(int(SIZE * 0.6), int(SIZE * 0.95))
        self.assertGreater(object_pixels(self.plain[rows, cols]).mean(), 0.5)
        self.assertLessEqual(numpy.abs(self.legend[rows, cols] - self.plain[rows, cols]).max(), 1.0)

    def test_the_legend_is_drawn(self):
        corner = (slice(0, SIZE // 4), slice(0, SIZE // 2))
        changed = numpy.abs(self.legend[corner] - self.off[corner]).max(axis=2) > 32
        self.assertGreater(changed.mean(), 0.05)
        # The text's light grey (0.92) on its dark box: far more such pixels than the brain's highlights have.
        light, before = [int((image[corner] > 180).all(axis=2).sum()) for image in (self.legend, self.off)]
        self.assertGreater(light, 200)
        self.assertGreater(light, 10 * before)


class ViewerOpacityAndColour(unittest.TestCase):
    """The other opacity factors and importance colour: h, s, 7 (saliency opacity), s, 8 (AO gradient opacity: 7
    goes off), s, 9 (importance opacity), s, 9 (off), 0 (importance colour), s, 0 (off), s, q."""

    @classmethod
    def setUpClass(cls):
        if not os.path.isfile(BRAIN):
            raise unittest.SkipTest("no " + BRAIN + " (Debian package mricron-data)")
        cls.process, cls.shots = view("opacity", BRAIN, keys="h,s,7,s,8,s,9,s,9,0,s,0,s,q")

    def setUp(self):
        self.assertEqual(self.process.returncode, 0, self.process.stderr)
        self.assertEqual(len(self.shots), 6, self.process.stdout)
        self.plain, self.saliency, self.gradient, self.importance, self.colour, self.off = self.shots
        self.drawn = object_pixels(self.plain)

    def test_each_opacity_factor_is_computed_once_and_changes_the_picture(self):
        for name, shot in (("saliency opacity", self.saliency), ("AO gradient opacity", self.gradient),
                           ("importance opacity", self.importance)):
            self.assertRegex(self.process.stdout, r"computing %s\.\.\. [0-9.]+ s" % name)
            self.assertEqual(self.process.stdout.count("computing " + name), 1)
            self.assertGreater(numpy.abs(shot - self.plain)[self.drawn].mean(), 1.0, name)
            self.assertGreater(object_pixels(shot).mean(), 0.5 * self.drawn.mean(), name + ": not emptied")
        # One factor at a time: AO gradient opacity replaced saliency opacity.
        self.assertGreater(numpy.abs(self.gradient - self.saliency)[self.drawn].mean(), 0.5)

    def test_importance_colour_brightens_and_switches_back(self):
        plain, colour = luminance(self.plain)[self.drawn].mean(), luminance(self.colour)[self.drawn].mean()
        self.assertGreater(colour, plain + 5.0, "eq. 7.4 adds lambda |Delta D|: %.1f -> %.1f" % (plain, colour))
        self.assertLessEqual(numpy.abs(self.off - self.plain).max(), 1.0)


class ViewerSegments(unittest.TestCase):
    def test_the_segment_focus_is_in_colour_over_a_grey_context(self):
        if not (os.path.isfile(BRAIN) and os.path.isfile(ATLAS)):
            self.skipTest("no " + BRAIN + " or " + ATLAS + " (Debian package mricron-data)")
        p, shots = view("segments", BRAIN, "--mask", ATLAS, "--segments", "Hippocampus_L,Hippocampus_R",
                        keys="h,s,6,s,6,s,q")
        self.assertEqual(p.returncode, 0, p.stderr)
        self.assertEqual(len(shots), 3, p.stdout)
        plain, focus, off = shots
        self.assertIn("computing segment focus+context... ", p.stdout)
        # MR-Brain's pinks stay below saturation 0.5; the hippocampi's atlas colour is far above it.
        self.assertEqual(int((saturation(plain) > 0.6).sum()), 0)
        coloured = int((saturation(focus) > 0.6).sum())
        self.assertGreater(coloured, 100)
        # The context is a grey ramp: most of the object has no colour.
        drawn = object_pixels(focus)
        self.assertGreater((saturation(focus)[drawn] < 0.15).mean(), 0.7)
        self.assertLessEqual(numpy.abs(off - plain).max(), 1.0)


class ViewerErrors(unittest.TestCase):
    def assertOneLineError(self, p, *words):
        self.assertNotEqual(p.returncode, 0)
        lines = p.stderr.strip().splitlines()
        self.assertEqual(len(lines), 1, p.stderr)
        self.assertTrue(lines[0].startswith("ObscuraView: error: "), lines[0])
        for w in words:
            self.assertIn(w, lines[0])

    def test_a_bad_study_path_is_one_line_naming_it(self):
        missing = os.path.join(TMP, "no-such-study.nii.gz")
        p, shots = view("bad-study", missing, keys="s")
        self.assertOneLineError(p, missing)
        self.assertEqual(shots, [])

    def test_a_bad_mask_or_segment_name_is_one_line(self):
        if not (os.path.isfile(BRAIN) and os.path.isfile(ATLAS)):
            self.skipTest("no " + BRAIN + " or " + ATLAS + " (Debian package mricron-data)")
        missing = os.path.join(TMP, "no-such-mask.nii.gz")
        self.assertOneLineError(view("bad-mask", BRAIN, "--mask", missing)[0], missing)
        self.assertOneLineError(view("bad-segment", BRAIN, "--mask", ATLAS, "--segments", "Hippocampus_X")[0],
                                "Hippocampus_X")
        self.assertOneLineError(view("bad-key", BRAIN, keys="2,z")[0], "--keys", "'z'")


if __name__ == "__main__":
    unittest.main()
