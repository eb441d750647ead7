<?xml version="1.0" encoding="utf-8"?>
<!-- SPDX-License-Identifier: BSD-3-Clause -->
<executable>
  <category>Obscura</category>
  <title>Obscura Exploded View</title>
  <description><![CDATA[Similarity-based exploded views (M. Ruiz 2011, ch. 4): the most structured view is the viewpoint of lowest entropy rate h = H(X^L) - H(X^(L-1)) of the intensities along a bundle of parallel rays (eq. 4.4); the volume, or the masked region, is resampled in slices perpendicular to it and partitioned into slabs top-down by information gain (Jensen-Shannon divergence, eq. 4.6) or bottom-up by normalised mutual information (eq. 4.8). Outputs: slab table, cutting planes, per-viewpoint entropy rates and an exploded rendering. With a mask the slabs open the focus: every inner cutting plane has focus voxels on both faces, and the rendering shows the focus segments in their colours (the mask's colour table) on the cut faces and between the slabs, the rest in grey, framed on the object and seen obliquely from the side of the focus. Return parameters: axis (x,y,z), bestViewpoint, entropyRate, slabCount, viewpointsEvaluated, countedVoxels; with a mask and a rendering also focusCoverage, focusImageShare, contextCoverage, fogLevel (image-space focus measures of the rendering) and contextOpacity.]]></description>
  <version>0.1.0</version>
  <documentation-url></documentation-url>
  <license>BSD-3-Clause</license>
  <contributor>Obscura project</contributor>
  <parameters>
    <label>Input</label>
    <description><![CDATA[The volume.]]></description>
    <image>
      <name>inputVolume</name>
      <label>Input volume</label>
      <description><![CDATA[Volume file or DICOM study directory.]]></description>
      <channel>input</channel>
      <index>0</index>
    </image>
  </parameters>
  <parameters>
    <label>Exploded view</label>
    <description><![CDATA[Most structured view, partitioning, outputs.]]></description>
    <string>
      <name>seriesUID</name>
      <longflag>seriesUID</longflag>
      <label>DICOM series UID</label>
      <description><![CDATA[Series to read from a DICOM study; empty reads the largest 3D series.]]></description>
      <default></default>
    </string>
    <string-enumeration>
      <name>strategy</name>
      <longflag>strategy</longflag>
      <label>Strategy</label>
      <description><![CDATA[Partitioning strategy. One of: top-down (greedy cuts of largest information gain, eq. 4.6), bottom-up (merges of adjacent slabs of highest normalised mutual information, eq. 4.8).]]></description>
      <default>top-down</default>
      <element>top-down</element>
      <element>bottom-up</element>
    </string-enumeration>
    <integer>
      <name>slabs</name>
      <longflag>slabs</longflag>
      <label>Slabs</label>
      <description><![CDATA[Number of slabs to reach (fewer when the threshold stops first or there are fewer slices).]]></description>
      <default>4</default>
    </integer>
    <double>
      <name>threshold</name>
      <longflag>threshold</longflag>
      <label>Threshold</label>
      <description><![CDATA[Top-down: a cut is made only if its information gain exceeds this; bottom-up: slabs merge only while their NMI exceeds this.]]></description>
      <default>0</default>
    </double>
    <integer-enumeration>
      <name>viewpoints</name>
      <longflag>viewpoints</longflag>
      <label>Viewpoints</label>
      <description><![CDATA[Size of the viewpoint sphere searched for the most structured view.]]></description>
      <default>42</default>
      <element>12</element>
      <element>42</element>
      <element>162</element>
      <element>642</element>
      <element>2562</element>
    </integer-enumeration>
    <double>
      <name>raySpacing</name>
      <longflag>raySpacing</longflag>
      <label>Ray spacing (mm)</label>
      <description><![CDATA[Entropy rate: distance x between parallel rays; 0 uses twice the smallest voxel spacing.]]></description>
      <default>0</default>
    </double>
    <double>
      <name>sampleDistance</name>
      <longflag>sampleDistance</longflag>
      <label>Sample distance (mm)</label>
      <description><![CDATA[Entropy rate: distance y between samples along a ray; 0 uses the smallest voxel spacing.]]></description>
      <default>0</default>
    </double>
    <integer>
      <name>bins</name>
      <longflag>bins</longflag>
      <label>Bins</label>
      <description><![CDATA[Intensity bins N for the entropy rate and the slab histograms, 2 to 255.]]></description>
      <default>32</default>
    </integer>
    <integer>
      <name>blockLength</name>
      <longflag>blockLength</longflag>
      <label>Block length</label>
      <description><![CDATA[Entropy rate: block length L of h = H(X^L) - H(X^(L-1)), 1 to 8.]]></description>
      <default>3</default>
    </integer>
    <string>
      <name>mask</name>
      <longflag>mask</longflag>
      <label>Mask</label>
      <description><![CDATA[Label map or .seg.nrrd: only voxels of the selected labels enter the entropy rate and the slab histograms; the cutting planes cut through their region (a plane in a gap of the focus is never made), and the rendering shows them in colour.]]></description>
      <default></default>
    </string>
    <string>
      <name>labels</name>
      <longflag>labels</longflag>
      <label>Labels</label>
      <description><![CDATA[Names or label values of the mask, comma separated; empty selects all.]]></description>
      <default></default>
    </string>
    <double>
      <name>gap</name>
      <longflag>gap</longflag>
      <label>Gap (mm)</label>
      <description><![CDATA[Distance between neighbouring slabs in the exploded rendering; 0 uses a tenth of the bounding radius.]]></description>
      <default>0</default>
    </double>
    <string>
      <name>transferFunction</name>
      <longflag>transferFunction</longflag>
      <label>Volume property</label>
      <description><![CDATA[Slicer volume property (.vp.json) for the rendering; overrides the preset.]]></description>
      <default></default>
    </string>
    <string-enumeration>
      <name>preset</name>
      <longflag>preset</longflag>
      <label>Preset</label>
      <description><![CDATA[Built-in transfer function for the rendering.]]></description>
      <default>MR-Brain</default>
      <element>CT-Angio</element>
      <element>CT-Bone</element>
      <element>CT-Bone-Gradient</element>
      <element>MR-Brain</element>
      <element>MRA-Vessels</element>
    </string-enumeration>
    <double>
      <name>contextOpacity</name>
      <longflag>contextOpacity</longflag>
      <label>Context opacity</label>
      <description><![CDATA[With a mask: factor in (0, 1] on the opacity of the context in front of the focus (what hides it from the camera; the rest of the brain keeps its opacity) in the rendering; 0 chooses it: 1 if the cut faces alone show the focus on at least half of its pixels (focusCoverage 0.5), else the first of 1/4, 1/16, ..., 4^-7 that does.]]></description>
      <default>0</default>
    </double>
    <integer-vector>
      <name>size</name>
      <longflag>size</longflag>
      <label>Image size</label>
      <description><![CDATA[Width and height of the rendering in pixels.]]></description>
      <default>512,512</default>
    </integer-vector>
    <string>
      <name>slabTable</name>
      <longflag>slabTable</longflag>
      <label>Slab table</label>
      <description><![CDATA[Output: CSV with one row per slab: axis, start and end offsets (mm along the axis from the volume centre), thickness, slices, counted voxels, translation and the gain or NMI of the boundary before it.]]></description>
      <default></default>
    </string>
    <string>
      <name>planes</name>
      <longflag>planes</longflag>
      <label>Cutting planes</label>
      <description><![CDATA[Output: the cutting planes as VTK XML polydata (.vtp), one quad per plane with cell data Boundary, Offset, Score.]]></description>
      <default></default>
    </string>
    <string>
      <name>render</name>
      <longflag>render</longflag>
      <label>Exploded rendering</label>
      <description><![CDATA[Output: PNG of the slabs displaced along the axis, seen from the side.]]></description>
      <default></default>
    </string>
    <string>
      <name>coverageMap</name>
      <longflag>coverageMap</longflag>
      <label>Coverage map</label>
      <description><![CDATA[Output (with a mask and a rendering): PNG of the focus measures per pixel: covered focus green, uncovered focus red, kept context light grey, faint context dark grey, fog outside the object blue.]]></description>
      <default></default>
    </string>
    <string>
      <name>viewpointTable</name>
      <longflag>viewpointTable</longflag>
      <label>Viewpoint table</label>
      <description><![CDATA[Output: CSV with the entropy rate per viewpoint (each antipodal pair is cast once: cast = 1 marks the one cast).]]></description>
      <default></default>
    </string>
    <string>
      <name>viewpointSphere</name>
      <longflag>viewpointSphere</longflag>
      <label>Viewpoint sphere</label>
      <description><![CDATA[Output: the viewpoint sphere as VTK XML polydata (.vtp) with the point array EntropyRate.]]></description>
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
