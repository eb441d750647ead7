<?xml version="1.0" encoding="utf-8"?>
<!-- SPDX-License-Identifier: BSD-3-Clause -->
<executable>
  <category>Obscura.Illumination</category>
  <title>Obscura Visibility Channel</title>
  <description><![CDATA[The information channel between a sphere of viewpoints and the voxels (M. Ruiz 2011, ch. 3): voxel mutual information (VOMI), ambient occlusion and colour ambient occlusion from one ray-casting pass per viewpoint, focus+context opacity, and the viewpoint measures entropy (VE), mutual information (VMI) and informativeness (INF) with the best and worst views. Only what the requested outputs need is computed. Return parameters: mutualInformation, maximumVOMI, viewpointsUsed, and with a viewpoint table or sphere bestViewVE, worstViewVE, bestViewVMI, worstViewVMI, bestViewINF, worstViewINF (viewpoint indices).]]></description>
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
    <boolean>
      <name>compress</name>
      <longflag>compress</longflag>
      <label>Compress output volumes</label>
      <description><![CDATA[Write the output volumes gzip-compressed (zlib level 1) for smaller files; by default they are written raw, which hosts read and the module writes fastest.]]></description>
      <default>false</default>
    </boolean>
  </parameters>
  <parameters>
    <label>Channel</label>
    <description><![CDATA[Classification, viewpoints, outputs.]]></description>
    <string>
      <name>seriesUID</name>
      <longflag>seriesUID</longflag>
      <label>DICOM series UID</label>
      <description><![CDATA[Series to read from a DICOM study; empty reads the largest 3D series.]]></description>
      <default></default>
    </string>
    <string>
      <name>transferFunction</name>
      <longflag>transferFunction</longflag>
      <label>Volume property</label>
      <description><![CDATA[Slicer volume property (.vp.json) classifying the volume for visibility; overrides the preset.]]></description>
      <default></default>
    </string>
    <string-enumeration>
      <name>preset</name>
      <longflag>preset</longflag>
      <label>Preset</label>
      <description><![CDATA[Built-in transfer function used when no volume property is given.]]></description>
      <default>MR-Brain</default>
      <element>CT-Angio</element>
      <element>CT-Bone</element>
      <element>CT-Bone-Gradient</element>
      <element>MR-Brain</element>
      <element>MRA-Vessels</element>
    </string-enumeration>
    <integer-enumeration>
      <name>viewpoints</name>
      <longflag>viewpoints</longflag>
      <label>Viewpoints</label>
      <description><![CDATA[Size of the viewpoint sphere.]]></description>
      <default>42</default>
      <element>12</element>
      <element>42</element>
      <element>162</element>
      <element>642</element>
      <element>2562</element>
    </integer-enumeration>
    <integer>
      <name>subsetViewpoint</name>
      <longflag>subsetViewpoint</longflag>
      <label>Subset viewpoint</label>
      <description><![CDATA[If 0 or more: VOMI from this viewpoint and its neighbours only (to emphasise what it sees); -1 uses the whole sphere.]]></description>
      <default>-1</default>
    </integer>
    <string>
      <name>viewpointColors</name>
      <longflag>viewpointColors</longflag>
      <label>Viewpoint colours</label>
      <description><![CDATA[Colours at a few directions, interpolated over the sphere for colour AO: x,y,z=r,g,b;x,y,z=r,g,b (r,g,b in [0,1]). Default: a warm light from the patient's left, a cool one from the right.]]></description>
      <default>1,0,0=1,0.6,0.3;-1,0,0=0.3,0.6,1</default>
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
      <description><![CDATA[Distance between samples along a ray; 0 uses half the smallest voxel spacing.]]></description>
      <default>0</default>
    </double>
    <string>
      <name>mask</name>
      <longflag>mask</longflag>
      <label>Mask</label>
      <description><![CDATA[Label map or .seg.nrrd: only voxels of the selected segments form the voxel set (occluders outside still occlude).]]></description>
      <default></default>
    </string>
    <string>
      <name>segments</name>
      <longflag>segments</longflag>
      <label>Segments</label>
      <description><![CDATA[Names or label values of the mask's segments, comma separated; empty selects all.]]></description>
      <default></default>
    </string>
    <string>
      <name>vomi</name>
      <longflag>vomi</longflag>
      <label>VOMI volume</label>
      <description><![CDATA[Output: voxel mutual information I(z;V) in bits (NRRD, NIfTI or MetaImage). Voxels no viewpoint sees, and voxels outside the mask, have no information: 0.]]></description>
      <default></default>
    </string>
    <string>
      <name>ambientOcclusion</name>
      <longflag>ambientOcclusion</longflag>
      <label>Ambient occlusion volume</label>
      <description><![CDATA[Output: AO = 1 - VOMI / maximum VOMI, in [0,1]; 1 (unoccluded) where no viewpoint sees the voxel and outside the mask.]]></description>
      <default></default>
    </string>
    <string>
      <name>colorAmbientOcclusion</name>
      <longflag>colorAmbientOcclusion</longflag>
      <label>Colour ambient occlusion volume</label>
      <description><![CDATA[Output: RGB colour ambient occlusion (eq. 3.8) under the viewpoint colours, each channel divided by its own maximum, so that one colour on every viewpoint gives the plain AO; clamped to [0,1]; white where no viewpoint sees the voxel and outside the mask.]]></description>
      <default></default>
    </string>
    <string>
      <name>focusContext</name>
      <longflag>focusContext</longflag>
      <label>Focus+context opacity volume</label>
      <description><![CDATA[Output: opacity factor from normalised VOMI (eq. 3.9), to multiply any transfer function's opacity (ObscuraRender --opacityModulation); 1 outside the mask.]]></description>
      <default></default>
    </string>
    <double>
      <name>tl</name>
      <longflag>tl</longflag>
      <label>Low threshold</label>
      <description><![CDATA[Focus+context: normalised VOMI below this is scaled by kl.]]></description>
      <default>0</default>
    </double>
    <double>
      <name>th</name>
      <longflag>th</longflag>
      <label>High threshold</label>
      <description><![CDATA[Focus+context: normalised VOMI above this is scaled by kh.]]></description>
      <default>1</default>
    </double>
    <double>
      <name>kl</name>
      <longflag>kl</longflag>
      <label>Low factor</label>
      <description><![CDATA[Focus+context factor below the low threshold.]]></description>
      <default>1</default>
    </double>
    <double>
      <name>kh</name>
      <longflag>kh</longflag>
      <label>High factor</label>
      <description><![CDATA[Focus+context factor above the high threshold.]]></description>
      <default>1</default>
    </double>
    <string>
      <name>viewpointTable</name>
      <longflag>viewpointTable</longflag>
      <label>Viewpoint table</label>
      <description><![CDATA[Output: CSV with index, direction, visibility, p(v), VE, VMI and INF per viewpoint.]]></description>
      <default></default>
    </string>
    <string>
      <name>viewpointSphere</name>
      <longflag>viewpointSphere</longflag>
      <label>Viewpoint sphere</label>
      <description><![CDATA[Output: the viewpoint sphere as VTK XML polydata (.vtp) with one point array per measure.]]></description>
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
