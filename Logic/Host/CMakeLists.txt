# SPDX-License-Identifier: BSD-3-Clause
# The VTK module Obscura::Host (vtk.module): the classes a VTK or Slicer host calls, built as VTK builds its own
# modules (export header vtkObscuraHostModule.h, wrapping hierarchy) so that vtk_module_wrap_python wraps them.
vtk_module_add_module(Obscura::Host CLASSES vtkObscuraLogic vtkObscuraVolumeIllumination
  SOURCES vtkObscuraLogicViews.cxx obscuraIlluminationShader.cxx obscuraSegmentFocusTexels.cxx
  PRIVATE_HEADERS vtkObscuraLogicInternals.h obscuraIlluminationShader.h obscuraSegmentFocusTexels.h)
# Everything below the host classes is Obscura's static libraries (compiled position-independent for this).
vtk_module_link(Obscura::Host PRIVATE ObscuraLogic)
