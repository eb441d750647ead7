<?xml version="1.0" encoding="utf-8"?>
<!-- SPDX-License-Identifier: BSD-3-Clause -->
<executable>
  <category>Obscura</category>
  <title>Obscura Transfer Function</title>
  <description><![CDATA[Automatic transfer functions by informational divergence (M. Ruiz 2011, ch. 8): steepest descent on the opacity per bin, with the analytic gradient, minimises the divergence between the visibility distribution p(B) seen from a set of viewpoints and a target distribution q(B) built from occurrence, depth, intensity or gradient and an importance given by intensity ranges or by segments of a mask. Return parameters: divergence, initialDivergence, objective, iterations, converged, stopReason, bins, visibleEnergyFraction, seconds, and with a mask segmentVisibilityShare, initialSegmentVisibilityShare, segmentVoxelShare (listed segments together); backgroundRange (lo:hi or none) and backgroundVoxelShare (voxels in the background bins, which get no target and zero opacity); with a focus (the listed segments, or the intensity ranges weighted above the rest) focusShareTarget, initialFocusShare, focusShareReached (shares of the target and of the initial and final visibility distributions) and with focusShare focusShareAsked; opacityScale and, with an initial, colour or appearance function, luminance and presetLuminance (mean luminance over the object of a small render of the design and of that function); finalDivergenceScaled and with a focus focusShareScaled (the divergence and the focus' share at the written, scaled opacities).]]></description>
  <version>0.1.0</version>
  <documentation-url></documentation-url>
  <license>BSD-3-Clause</license>
  <contributor>Obscura project</contributor>
  <parameters>
    <label>Input and output</label>
    <description><![CDATA[The volume and the designed volume property.]]></description>
    <image>
      <name>inputVolume</name>
      <label>Input volume</label>
      <description><![CDATA[Volume file or DICOM study directory.]]></description>
      <channel>input</channel>
      <index>0</index>
    </image>
    <file fileExtensions=".vp.json">
      <name>outputVolumeProperty</name>
      <label>Output volume property</label>
      <description><![CDATA[Slicer volume property (.vp.json): one scalar opacity point per bin centre reproducing the optimised opacities (per sample distance), the colour function given or a preset.]]></description>
      <channel>output</channel>
      <index>1</index>
    </file>
    <boolean>
      <name>compress</name>
      <longflag>compress</longflag>
      <label>Compress output volumes</label>
      <description><![CDATA[Write the output volumes gzip-compressed (zlib level 1) for smaller files; by default they are written raw, which hosts read and the module writes fastest.]]></description>
      <default>false</default>
    </boolean>
  </parameters>
  <parameters>
    <label>Design</label>
    <description><![CDATA[Target, importance, divergence, optimiser.]]></description>
    <string>
      <name>seriesUID</name>
      <longflag>seriesUID</longflag>
      <label>DICOM series UID</label>
      <description><![CDATA[Series to read from a DICOM study; empty reads the largest 3D series.]]></description>
      <default></default>
    </string>
    <string>
      <name>target</name>
      <longflag>target</longflag>
      <label>Target distribution</label>
      <description><![CDATA[Target q(B) (sec. 8.4.1): a product of uniform, occurrence, depth (eq. 8.9), intensity (eq. 8.10) and gradient (eq. 8.11, needs gradientBins) joined by *, e.g. occurrence*gradient; then multiplied by the importance and normalised.]]></description>
      <default>occurrence</default>
    </string>
    <string>
      <name>mask</name>
      <longflag>mask</longflag>
      <label>Mask</label>
      <description><![CDATA[Label map or .seg.nrrd whose segments get their own bins (the thesis' mask bit, one slot per listed segment).]]></description>
      <default></default>
    </string>
    <string>
      <name>segments</name>
      <longflag>segments</longflag>
      <label>Segment importance</label>
      <description><![CDATA[Segments of the mask by name or value with their importance, and * for everything else (context), e.g. Hippocampus_L=1,Hippocampus_R=1,*=0.2. A segment without =w has importance 1; * defaults to 1.]]></description>
      <default></default>
    </string>
    <string>
      <name>intensityImportance</name>
      <longflag>intensityImportance</longflag>
      <label>Intensity importance</label>
      <description><![CDATA[Importance by intensity ranges (bin centres in [lo,hi]), e.g. 200:3000=1,*=0.2 (first matching range; * defaults to 1).]]></description>
      <default></default>
    </string>
    <string-enumeration>
      <name>divergence</name>
      <longflag>divergence</longflag>
      <label>Divergence</label>
      <description><![CDATA[global (GID, eq. 8.12), viewpoint (VID, eq. 8.13, one viewpoint) or euclidean (Correa and Ma).]]></description>
      <default>global</default>
      <element>global</element>
      <element>viewpoint</element>
      <element>euclidean</element>
    </string-enumeration>
    <integer>
      <name>viewpoint</name>
      <longflag>viewpoint</longflag>
      <label>Viewpoint</label>
      <description><![CDATA[Index of the viewpoint used by the viewpoint divergence.]]></description>
      <default>0</default>
    </integer>
    <string-enumeration>
      <name>gradient</name>
      <longflag>gradient</longflag>
      <label>Gradient</label>
      <description><![CDATA[exact: the derivative of the rendered objective with occlusion (a second, adjoint cast per iteration); thesis: eqs. 8.16-8.26, which take the transparency in front of every sample as fixed (one cast per iteration).]]></description>
      <default>thesis</default>
      <element>exact</element>
      <element>thesis</element>
    </string-enumeration>
    <double>
      <name>beta</name>
      <longflag>beta</longflag>
      <label>Beta</label>
      <description><![CDATA[Weight of the opacity term in F = (1 - beta) D - beta E/Emax (eq. 8.14), in [0, 1].]]></description>
      <default>0</default>
    </double>
    <integer-enumeration>
      <name>viewpoints</name>
      <longflag>viewpoints</longflag>
      <label>Viewpoints</label>
      <description><![CDATA[Uniformly distributed viewpoints.]]></description>
      <default>6</default>
      <element>6</element>
      <element>12</element>
      <element>20</element>
      <element>42</element>
      <element>162</element>
      <element>642</element>
    </integer-enumeration>
    <integer>
      <name>bins</name>
      <longflag>bins</longflag>
      <label>Intensity bins</label>
      <description><![CDATA[0: the data's own intensity levels when it has at most 4096 on a regular lattice (else 256); or 2..4096 uniform bins.]]></description>
      <default>0</default>
    </integer>
    <integer>
      <name>gradientBins</name>
      <longflag>gradientBins</longflag>
      <label>Gradient bins</label>
      <description><![CDATA[Gradient-magnitude bins for 2D intensity x gradient bins (e.g. 16, with 256 intensity bins by default); 0 for 1D.]]></description>
      <default>0</default>
    </integer>
    <double>
      <name>threshold</name>
      <longflag>threshold</longflag>
      <label>Threshold</label>
      <description><![CDATA[Stop when the divergence falls below this (with beta > 0: when F improves by less over 5 iterations).]]></description>
      <default>0.001</default>
    </double>
    <integer>
      <name>maxIterations</name>
      <longflag>maxIterations</longflag>
      <label>Iteration cap</label>
      <description><![CDATA[Most iterations of the steepest descent.]]></description>
      <default>100</default>
    </integer>
    <string>
      <name>initialTransferFunction</name>
      <longflag>initialTransferFunction</longflag>
      <label>Initial transfer function</label>
      <description><![CDATA[Start from this .vp.json or preset (MR-Brain, CT-Bone, CT-Angio, CT-Bone-Gradient, MRA-Vessels); empty starts from the linear ramp 0..0.05 per sample.]]></description>
      <default></default>
    </string>
    <string>
      <name>color</name>
      <longflag>color</longflag>
      <label>Colour function</label>
      <description><![CDATA[Take the colour function from this .vp.json or preset; empty: with a mask the focus+context colours (thesis fig. 8.7: each focus segment its colour from the label table, the .seg.nrrd or a categorical palette, the context a grey ramp), else the colours of the initial or appearance function, else a grey ramp.]]></description>
      <default></default>
    </string>
    <string>
      <name>report</name>
      <longflag>report</longflag>
      <label>Report folder</label>
      <description><![CDATA[Output folder: objective.csv/.svg (per iteration, fig. 8.4), distributions.csv/.svg (target, initial and final, fig. 8.3), segments.csv, opacities.csv.]]></description>
      <default></default>
    </string>
    <string>
      <name>augmentedVolume</name>
      <longflag>augmentedVolume</longflag>
      <label>Augmented volume</label>
      <description><![CDATA[Output with a mask: the volume plus the segment offset (slot x intensity span), the axis the written transfer function maps.]]></description>
      <default></default>
    </string>
    <double>
      <name>raySpacing</name>
      <longflag>raySpacing</longflag>
      <label>Ray spacing (mm)</label>
      <description><![CDATA[Distance between parallel rays; 0 uses the smallest voxel spacing.]]></description>
      <default>0</default>
    </double>
    <double>
      <name>sampleDistance</name>
      <longflag>sampleDistance</longflag>
      <label>Sample distance (mm)</label>
      <description><![CDATA[Distance between samples along a ray and the written unit distance; 0 uses the smallest voxel spacing.]]></description>
      <default>0</default>
    </double>
    <string>
      <name>background</name>
      <longflag>background</longflag>
      <label>Background</label>
      <description><![CDATA[The background, which is not a tissue: its context bins (those whose intensity centre lies in the range, or that hold the whole range) get no target mass and zero opacity, throughout the optimisation. Empty or auto: detected (the border's intensity mode at an extreme of the range, grown from the border); lo:hi an explicit range (e.g. -1024:-900); none: no background. Segment bins are never background.]]></description>
      <default></default>
    </string>
    <double>
      <name>focusShare</name>
      <longflag>focusShare</longflag>
      <label>Focus share</label>
      <description><![CDATA[Share s in (0, 1) of the target the focus gets: the listed segments with importance > 0 (with a mask), else the intensity-importance ranges weighted above *. The focus' weights are rescaled by one common factor w = s C / ((1 - s) F) (F, C: focus and context target masses), so the target keeps its shape within the focus and within the context and explicit importances keep their ratios. 1 would give the context no target mass (it would vanish), 0 the focus; both are refused, and so is a focus of fewer than 27 voxels. Unset: the importances as given.]]></description>
    </double>
    <string>
      <name>appearance</name>
      <longflag>appearance</longflag>
      <label>Appearance</label>
      <description><![CDATA[Preset (MR-Brain, CT-Angio, ...) or .vp.json whose shading, lighting, interpolation, gradient opacity and colours the written function keeps when neither initialTransferFunction nor color is given (only the opacity is designed). The designed opacities are scaled (1 - (1 - alpha)^k, k >= 1) until a small render is at least 0.75 as bright over the object as this function's own render.]]></description>
      <default></default>
    </string>
    <double>
      <name>opacityScale</name>
      <longflag>opacityScale</longflag>
      <label>Opacity scale</label>
      <description><![CDATA[k of the written opacities 1 - (1 - alpha)^k: 0 chooses it so the design renders at least 0.75 as bright as its appearance (initial, colour or appearance function; without one 1); 1 writes the design as optimised; at most 256. A large k costs a small deep focus much of its share (focusShareScaled).]]></description>
      <default>0</default>
    </double>
    <string>
      <name>slotMap</name>
      <longflag>slotMap</longflag>
      <label>Slot map</label>
      <description><![CDATA[Output with a mask: a label map of the slot of every voxel (0 context, s the s-th listed segment), so that a renderer can classify per slot without the border mixing of the augmented volume.]]></description>
      <default></default>
    </string>
  </parameters>
  <parameters>
    <label>Compute device</label>
    <description><![CDATA[Where the stages that have a CUDA kernel run.]]></description>
    <string-enumeration>
      <name>device</name>
      <longflag>device</longflag>
      <label>Device</label>
      <description><![CDATA[auto: the CUDA kernels when this build has them and a GPU answers, else the CPU path with a one-line notice; cpu: the CPU path; cuda: the CUDA kernels, an error when no GPU answers. The return parameter computeDevice (with auto's fallback notice) and the report say which device ran each stage.]]></description>
      <default>auto</default>
      <element>auto</element>
      <element>cpu</element>
      <element>cuda</element>
    </string-enumeration>
  </parameters>
</executable>
