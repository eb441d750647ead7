# SPDX-License-Identifier: BSD-3-Clause
"""vtkObscuraLogic from Python, as a VTK script, a notebook or a Slicer scripted module uses it: `import obscura` (the
VTK module Obscura::Host, Logic/Host/vtk.module, wrapped by VTK 9.1's Python wrapping), VTK's own readers in,
vtkImageData, vtkTable and vtkCamera out, and the voxels the command-line modules write, to the bit."""
import os
import subprocess
import sys
import unittest

PYTHONPATH = os.environ.get("OBSCURA_PYTHONPATH")
BIN = os.environ.get("OBSCURA_BIN", "")
SOURCE = os.environ.get("OBSCURA_SOURCE", os.path.join(os.path.dirname(__file__), "..", ".."))
ITK_DATA = os.environ.get("OBSCURA_ITK_DATA", "/usr/share/doc/insighttoolkit5-examples/examples/Data")
TMP = os.path.join(os.environ.get("OBSCURA_TEST_TMP", "/tmp"), "host-python")
VOLUME = os.path.join(SOURCE, "Testing", "Data", "test-volume.mha")  # 24 x 20 x 16 synthetic, identity direction
NIFTI = os.path.join(ITK_DATA, "KmeansTest_T1UCharRaw.nii.gz")       # a real MR slab, 8-bit

if PYTHONPATH:
    sys.path.insert(0, PYTHONPATH)
import numpy  # noqa: E402
from vtkmodules.util.misc import calldata_type  # noqa: E402
from vtkmodules.util.numpy_support import vtk_to_numpy  # noqa: E402
from vtkmodules.util.vtkConstants import VTK_STRING  # noqa: E402
from vtkmodules.vtkCommonCore import vtkCommand  # noqa: E402
from vtkmodules.vtkIOImage import vtkMetaImageReader, vtkNIFTIImageReader, vtkNrrdReader  # noqa: E402
from vtkmodules.vtkRenderingCore import vtkCamera  # noqa: E402

import obscura  # noqa: E402


def read(reader_class, path):
    reader = reader_class()
    reader.SetFileName(path)
    reader.Update()
    return reader.GetOutput()


def voxels(image):
    return vtk_to_numpy(image.GetPointData().GetScalars())


def module(name, *args):
    p = subprocess.run([os.path.join(BIN, name)] + list(args), capture_output=True, text=True,
                       stdin=subprocess.DEVNULL, timeout=300)
    if p.returncode != 0:
        raise AssertionError("%s failed:\n%s" % (name, p.stderr))


class HostLogicFromPython(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        os.makedirs(TMP, exist_ok=True)

    def assertSameVoxels(self, image, module_output):
        self.assertIsNotNone(image)
        expected = read(vtkNrrdReader, module_output)
        self.assertEqual(image.GetDimensions(), expected.GetDimensions())
        a, b = voxels(image), voxels(expected)
        self.assertEqual(a.shape, b.shape)
        self.assertEqual(int(numpy.count_nonzero(a != b)), 0, module_output)
        return a

    def test_the_class_is_wrapped_with_its_enumerations(self):
        logic = obscura.vtkObscuraLogic()
        self.assertTrue(logic.IsA("vtkObject"))
        self.assertEqual(obscura.vtkObscuraLogic.MethodGaussianCDF, 1)
        self.assertEqual(obscura.vtkObscuraLogic.ViewpointMutualInformation, 1)
        logic.SetViewpoints(162)
        self.assertEqual(logic.GetViewpoints(), 162)
        logic.SetDesignBeta(2.0)  # clamped to [0, 1] as in C++
        self.assertEqual(logic.GetDesignBeta(), 1.0)

    def test_volumetric_ao_of_a_nifti_read_by_vtk_is_the_modules(self):
        if not os.path.exists(NIFTI):
            self.skipTest("no " + NIFTI)
        logic = obscura.vtkObscuraLogic()
        self.assertTrue(logic.SetVolume(read(vtkNIFTIImageReader, NIFTI)), logic.GetLastErrorMessage())
        logic.SetVolumetricAOMethod(obscura.vtkObscuraLogic.MethodGaussianCDF)
        logic.SetVolumetricAORadius(2)
        ao = logic.ComputeVolumetricAmbientOcclusion()
        out = os.path.join(TMP, "vao.nrrd")
        module("ObscuraVolumetricAO", NIFTI, out, "--method", "gaussian", "--radius", "2")
        values = self.assertSameVoxels(ao, out)
        self.assertGreater(float(values.max()), float(values.min()))  # not a constant: the brain is occluded
        self.assertTrue(0.0 <= float(values.min()) and float(values.max()) <= 1.0)

    def test_visibility_channel_and_best_view(self):
        logic = obscura.vtkObscuraLogic()
        self.assertTrue(logic.SetVolume(read(vtkMetaImageReader, VOLUME)))
        self.assertTrue(logic.SetTransferFunctionPreset("MR-Brain"))
        logic.SetViewpoints(12)
        out = os.path.join(TMP, "ao.nrrd")
        module("ObscuraVisibilityChannel", VOLUME, "--preset", "MR-Brain", "--viewpoints", "12",
               "--ambientOcclusion", out)
        self.assertSameVoxels(logic.ComputeAmbientOcclusion(), out)
        table = logic.ComputeViewpointMeasures()
        self.assertEqual(table.GetNumberOfRows(), 12)
        vmi = vtk_to_numpy(table.GetColumnByName("VMI"))
        row = logic.GetBestViewRow(table, obscura.vtkObscuraLogic.ViewpointMutualInformation)
        self.assertEqual(row, int(numpy.argmin(vmi)))  # VMI: smallest is best, lowest row on ties
        camera = vtkCamera()
        self.assertTrue(logic.GetBestViewCamera(table, obscura.vtkObscuraLogic.ViewpointMutualInformation, camera))
        direction = numpy.subtract(camera.GetPosition(), camera.GetFocalPoint())
        direction /= numpy.linalg.norm(direction)
        expected = [table.GetValueByName(row, axis).ToDouble() for axis in ("x", "y", "z")]
        self.assertLess(float(numpy.abs(direction - expected).max()), 1e-9)
        sphere = logic.GetViewpointSphere(table)
        self.assertEqual(sphere.GetNumberOfPoints(), 12)
        self.assertIsNotNone(sphere.GetPointData().GetArray("VMI"))

    def test_obscurances_design_and_exploded_view_through_their_getters(self):
        logic = obscura.vtkObscuraLogic()
        self.assertTrue(logic.SetVolume(read(vtkMetaImageReader, VOLUME)))
        logic.SetObscuranceDirections(12)
        logic.SetObscuranceMaximumDistance(4)
        self.assertTrue(logic.ComputeObscurances(True, True))
        self.assertEqual(logic.GetColorBleeding().GetNumberOfScalarComponents(), 3)
        self.assertEqual(logic.GetObscurance().GetNumberOfPoints(), logic.GetSaliency().GetNumberOfPoints())
        logic.SetDesignViewpoints(6)
        logic.SetDesignMaxIterations(3)
        prop = logic.DesignTransferFunction()
        self.assertTrue(prop.IsA("vtkVolumeProperty"))
        self.assertGreaterEqual(logic.GetDesignHistory().GetNumberOfRows(), 1)
        logic.SetExplodedViewpoints(12)
        logic.SetSlabs(3)
        slabs = logic.ComputeExplodedView()
        self.assertIsNotNone(slabs)
        self.assertEqual(logic.GetNumberOfSlabTransforms(), slabs.GetNumberOfRows())
        self.assertEqual(logic.GetNumberOfCuttingPlanes(), slabs.GetNumberOfRows() - 1)
        self.assertEqual(len(logic.GetExplodedAxis()), 3)

    def test_a_failure_is_none_and_one_error_event(self):
        logic = obscura.vtkObscuraLogic()
        messages = []

        @calldata_type(VTK_STRING)
        def on_error(caller, event, message):
            messages.append(message)

        logic.AddObserver(vtkCommand.ErrorEvent, on_error)
        self.assertIsNone(logic.ComputeVolumetricAmbientOcclusion())
        self.assertEqual(len(messages), 1)
        self.assertIn("set a volume", messages[0])
        self.assertEqual(logic.GetLastErrorMessage(), messages[0])
        self.assertFalse(logic.SetTransferFunctionPreset("Sparkle"))
        self.assertIn("Sparkle", messages[-1])


EXAMPLE = os.path.join(SOURCE, "Resources", "Examples", "volumetric_ao_view.py")
WITH_DISPLAY = os.path.join(SOURCE, "Testing", "Scripts", "with-display.sh")
BRAIN = os.path.join(os.environ.get("OBSCURA_MRICRON_DATA", "/usr/share/mricron/templates"), "ch2bet.nii.gz")


class HostViewFromPython(unittest.TestCase):
    """The README's script: volumetric AO from vtkObscuraLogic on VTK's GPU ray caster (Mesa under Xvfb)."""

    def screenshot(self, script_text, name):
        script = os.path.join(TMP, name + ".py")
        png = os.path.join(TMP, name + ".png")
        with open(script, "w") as f:
            f.write(script_text)
        env = dict(os.environ, PYTHONPATH=PYTHONPATH or "")
        p = subprocess.run([WITH_DISPLAY, sys.executable, script, BRAIN, png], capture_output=True, text=True,
                           stdin=subprocess.DEVNULL, timeout=300, env=env)
        self.assertEqual(p.returncode, 0, p.stderr)
        from vtkmodules.vtkIOImage import vtkPNGReader
        rgb = voxels(read(vtkPNGReader, png))[:, :3].astype(float) / 255.0
        return rgb @ numpy.array([0.2126, 0.7152, 0.0722])

    def test_the_example_darkens_the_creases_as_the_effect_should(self):
        if not os.path.exists(BRAIN):
            self.skipTest(BRAIN + " is not present")
        os.makedirs(TMP, exist_ok=True)
        text = open(EXAMPLE).read()
        lines = text.splitlines()
        self.assertLessEqual(len([l for l in lines if l and not l.startswith((" ", '"', "[")) and "import" not in l]),
                             14, "the example stays a short script")
        with_ao = self.screenshot(text, "example-ao")
        # The same script without its two lines of Obscura's illumination: VTK's own picture.
        plain = self.screenshot("\n".join(l for l in lines if not l.startswith("illumination")) + "\n", "example-plain")
        drawn = plain > 0.02
        self.assertGreater(drawn.mean(), 0.2, "the brain fills the view")
        self.assertEqual(int(numpy.count_nonzero(drawn & ~(with_ao > 0.0))), 0, "the same object")
        # Ambient occlusion darkens: the object as a whole, and its darkest quarter (sulci) far more than the rest.
        ratio = with_ao[drawn] / plain[drawn]
        self.assertLess(with_ao[drawn].mean(), 0.97 * plain[drawn].mean())
        order = numpy.argsort(ratio)
        quarter = len(order) // 4
        self.assertLess(ratio[order[:quarter]].mean(), ratio[order[quarter:]].mean() - 0.1)


if __name__ == "__main__":
    unittest.main()
