<?xml version="1.0" encoding="utf-8"?>
<!-- SPDX-License-Identifier: BSD-3-Clause -->
<executable>
  <category>Obscura.Illumination</category>
  <title>Obscura Obscurances</title>
  <description><![CDATA[Volumetric obscurances: for every direction of the viewpoint sphere the volume is swept with parallel voxel lines, and each voxel's nearest occluder (the first voxel of strictly higher density within the maximum distance) gives rho(d); the obscurance is the cosine-weighted mean over the hemisphere around the voxel's normal (eq. 5.1; 1: open, 0: fully occluded), or with --domain sphere the mean over all directions. A stack of still-unoccluded voxels in decreasing density makes the cost independent of the maximum distance. Optional colour bleeding (the occluder's transfer-function colour weighted by rho, the ambient colour for unoccluded directions), saliency (the obscurance gradient by 4D linear regression on a box reaching 2 voxels of the smallest spacing along every axis, 5x5x5 voxels on isotropic volumes, scaled to [0,1]) and a table of viewpoint saliency (saliency-weighted voxel visibility per viewpoint, also per unit of projected area). Return parameters: obscuranceMinimum, obscuranceMean, directions; with a saliency output maximumObscuranceGradient; with a viewpoint table mostSalientViewpoint, leastSalientViewpoint, mostSalientPerAreaViewpoint. Thesis: M. Ruiz 2011, chapter 5 (eqs. 5.1, 5.3, 5.4, 5.6).]]></description>
  <version>0.1.0</version>
  <documentation-url></documentation-url>
  <license>BSD-3-Clause</license>
  <contributor>Obscura project</contributor>
  <parameters>
    <label>Input/Output</label>
    <description><![CDATA[Volume and obscurance volume.]]></description>
    <image>
      <name>inputVolume</name>
      <label>Input volume</label>
      <description><![CDATA[Volume file (NRRD, NIfTI, MetaImage) or DICOM study directory.]]></description>
      <channel>input</channel>
      <index>0</index>
    </image>
    <image>
      <name>outputVolume</name>
      <label>Obscurance volume</label>
      <description><![CDATA[Obscurance in [0,1] on the input's grid (float).]]></description>
      <channel>output</channel>
      <index>1</index>
    </image>
    <string>
      <name>seriesUID</name>
      <longflag>seriesUID</longflag>
      <label>DICOM series UID</label>
      <description><![CDATA[Series to read from a DICOM study; empty reads the largest 3D series.]]></description>
      <default></default>
    </string>
    <boolean>
      <name>compress</name>
      <longflag>compress</longflag>
      <label>Compress output volumes</label>
      <description><![CDATA[Write the output volumes gzip-compressed (zlib level 1) for smaller files; by default they are written raw, which hosts read and the module writes fastest.]]></description>
      <default>false</default>
    </boolean>
  </parameters>
  <parameters>
    <label>Obscurances</label>
    <description><![CDATA[Directions, distance function and density.]]></description>
    <integer-enumeration>
      <name>directions</name>
      <longflag>directions</longflag>
      <label>Directions</label>
      <description><![CDATA[Directions of the viewpoint sphere.]]></description>
      <default>162</default>
      <element>12</element>
      <element>42</element>
      <element>162</element>
      <element>642</element>
      <element>2562</element>
    </integer-enumeration>
    <double>
      <name>dmax</name>
      <longflag>dmax</longflag>
      <label>Maximum distance (voxels)</label>
      <description><![CDATA[Occluders farther than this (in voxels of the smallest spacing) are ignored (rho = 1).]]></description>
      <default>64</default>
      <constraints>
        <minimum>0.01</minimum>
        <maximum>100000</maximum>
        <step>1</step>
      </constraints>
    </double>
    <string-enumeration>
      <name>rho</name>
      <longflag>rho</longflag>
      <label>Distance function</label>
      <description><![CDATA[rho(d): sqrt(d/dmax), linear d/dmax, exponential 1-exp(-d/dmax) or all-or-nothing 0 (ambient occlusion).]]></description>
      <default>sqrt</default>
      <element>sqrt</element>
      <element>linear</element>
      <element>exponential</element>
      <element>all-or-nothing</element>
    </string-enumeration>
    <string-enumeration>
      <name>density</name>
      <longflag>density</longflag>
      <label>Density</label>
      <description><![CDATA[What the occlusion test compares: the intensities (independent of the transfer function) or the opacity the transfer function assigns.]]></description>
      <default>intensity</default>
      <element>intensity</element>
      <element>opacity</element>
    </string-enumeration>
    <string-enumeration>
      <name>domain</name>
      <longflag>domain</longflag>
      <label>Directions integrated</label>
      <description><![CDATA[hemisphere (eq. 5.1): the directions around the voxel's normal (the density gradient's, towards lower density), each weighted by its cosine to the normal and divided by the sum of the weights, so an open flat surface gets 1; voxels without a gradient use the whole sphere. sphere: the unweighted mean over every direction (an open flat surface gets about 0.5; Obscura's rule before).]]></description>
      <default>hemisphere</default>
      <element>hemisphere</element>
      <element>sphere</element>
    </string-enumeration>
    <string>
      <name>transferFunction</name>
      <longflag>transferFunction</longflag>
      <label>Transfer function</label>
      <description><![CDATA[Slicer volume property (.vp.json) or preset name (MR-Brain, CT-Bone, CT-Angio, CT-Bone-Gradient, MRA-Vessels). Needed for opacity density, colour bleeding and the viewpoint table.]]></description>
      <default></default>
    </string>
  </parameters>
  <parameters>
    <label>Colour bleeding and saliency</label>
    <description><![CDATA[Optional outputs, computed only when their path is given.]]></description>
    <double-vector>
      <name>ambientColor</name>
      <longflag>ambientColor</longflag>
      <label>Ambient colour</label>
      <description><![CDATA[r,g,b in [0,1] added for unoccluded directions in colour bleeding.]]></description>
      <default>1,1,1</default>
    </double-vector>
    <string>
      <name>colorBleeding</name>
      <longflag>colorBleeding</longflag>
      <label>Colour bleeding volume</label>
      <description><![CDATA[RGB (3-component float) volume of spectral obscurances; needs a transfer function.]]></description>
      <default></default>
    </string>
    <string>
      <name>saliency</name>
      <longflag>saliency</longflag>
      <label>Saliency volume</label>
      <description><![CDATA[Obscurance gradient magnitude scaled to [0,1] (float).]]></description>
      <default></default>
    </string>
    <string>
      <name>viewpointTable</name>
      <longflag>viewpointTable</longflag>
      <label>Viewpoint saliency table</label>
      <description><![CDATA[CSV: viewpoint,x,y,z,saliency,projectedArea,saliencyPerArea, one row per viewpoint; needs a transfer function.]]></description>
      <default></default>
    </string>
    <integer-enumeration>
      <name>viewpoints</name>
      <longflag>viewpoints</longflag>
      <label>Viewpoints</label>
      <description><![CDATA[Viewpoints of the saliency table.]]></description>
      <default>42</default>
      <element>12</element>
      <element>42</element>
      <element>162</element>
      <element>642</element>
      <element>2562</element>
    </integer-enumeration>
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
