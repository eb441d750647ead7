# SPDX-License-Identifier: BSD-3-Clause
"""Volumetric ambient occlusion in VTK's interactive GPU volume rendering: python3 volumetric_ao_view.py BRAIN.nii.gz
[SCREENSHOT.png] (with a screenshot path it renders once and writes it instead of opening the interactor)."""
import sys, vtk, obscura
reader = vtk.vtkNIFTIImageReader(); reader.SetFileName(sys.argv[1]); reader.Update()
logic = obscura.vtkObscuraLogic(); logic.SetVolume(reader.GetOutput()); logic.SetTransferFunctionPreset("MR-Brain")
ao = logic.ComputeVolumetricAmbientOcclusion()
mapper = vtk.vtkGPUVolumeRayCastMapper(); mapper.SetInputData(reader.GetOutput())
volume = vtk.vtkVolume(); volume.SetMapper(mapper); volume.SetProperty(logic.GetVolumeProperty())
renderer = vtk.vtkRenderer(); renderer.AddVolume(volume); window = vtk.vtkRenderWindow(); window.AddRenderer(renderer)
illumination = obscura.vtkObscuraVolumeIllumination(); illumination.Attach(renderer, volume); illumination.SetAmbientVolume(ao)
illumination.SetAmbientMode(illumination.AmbientAdditive)  # thesis eq. 3.7
camera = renderer.GetActiveCamera(); camera.SetPosition(-1, 0, 0); camera.SetViewUp(0, 0, 1); renderer.ResetCamera(); camera.Zoom(1.6)
window.SetSize(600, 600)
if len(sys.argv) > 2:
    window.SetOffScreenRendering(1); window.Render(); grab = vtk.vtkWindowToImageFilter(); grab.SetInput(window)
    writer = vtk.vtkPNGWriter(); writer.SetInputConnection(grab.GetOutputPort()); writer.SetFileName(sys.argv[2]); writer.Write()
else:
    interactor = vtk.vtkRenderWindowInteractor(); interactor.SetRenderWindow(window); window.Render(); interactor.Start()
