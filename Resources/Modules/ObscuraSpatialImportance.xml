<?xml version="1.0" encoding="utf-8"?>
<!-- SPDX-License-Identifier: BSD-3-Clause -->
<executable>
  <category>Obscura.Illumination</category>
  <title>Obscura Spatial Importance</title>
  <description><![CDATA[Spatial importance map Delta D = G*V - V of a volume (thesis M. Ruiz 2011, eq. 7.1): the difference between a Gaussian blur of the intensities and the intensities, positive next to denser material and negative next to lighter material. The Gaussian has a radius of R voxels, sigma = R/3, taps sampled at voxel centres and normalised to sum 1, clamped borders (sec. 7.3.2). The output is float32 on the input's grid (origin, spacing, direction). Return parameters: radiusVoxels (x,y,z radius used), minimum and maximum of Delta D.]]></description>
  <version>0.1.0</version>
  <documentation-url></documentation-url>
  <license>BSD-3-Clause</license>
  <contributor>Obscura project</contributor>
  <parameters>
    <label>Input/Output</label>
    <description><![CDATA[Volume and spatial importance map.]]></description>
    <image>
      <name>inputVolume</name>
      <label>Input volume</label>
      <description><![CDATA[Volume file (NRRD, NIfTI, MetaImage) or DICOM study directory.]]></description>
      <channel>input</channel>
      <index>0</index>
    </image>
    <image>
      <name>outputVolume</name>
      <label>Spatial importance</label>
      <description><![CDATA[Delta D, float32 (.nrrd, .nii, .nii.gz, .mha).]]></description>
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
    <label>Filter</label>
    <description><![CDATA[The Gaussian's radius.]]></description>
    <integer>
      <name>radius</name>
      <longflag>radius</longflag>
      <label>Radius (voxels)</label>
      <description><![CDATA[Kernel radius R in voxels on every axis (the thesis' parameter); sigma = R/3.]]></description>
      <default>10</default>
      <constraints>
        <minimum>0</minimum>
        <maximum>200</maximum>
        <step>1</step>
      </constraints>
    </integer>
    <double>
      <name>radiusMm</name>
      <longflag>radiusMm</longflag>
      <label>Radius (mm)</label>
      <description><![CDATA[When above 0, the radius in millimetres instead, rounded to whole voxels on each axis (the same physical size on a non-cubic grid).]]></description>
      <default>0</default>
    </double>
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
