<?xml version="1.0" encoding="utf-8"?>
<!-- SPDX-License-Identifier: BSD-3-Clause -->
<executable>
  <category>Obscura.Utilities</category>
  <title>Volume Information</title>
  <description><![CDATA[Reads a volume (NRRD, NIfTI, MetaImage, a DICOM file or a DICOM study directory) as Obscura reads it for rendering (float32, rescale slope and intercept applied) and reports its geometry and intensity range: the return parameters dimensions, spacing, origin (physical LPS, mm), minimum, maximum and mean (computed in double). Optionally writes the volume as read, e.g. to convert a DICOM study to NRRD.]]></description>
  <version>0.1.0</version>
  <documentation-url></documentation-url>
  <license>BSD-3-Clause</license>
  <contributor>Obscura project</contributor>
  <parameters>
    <label>Input/Output</label>
    <description><![CDATA[The volume to inspect and an optional copy of it.]]></description>
    <image>
      <name>inputVolume</name>
      <label>Input volume</label>
      <description><![CDATA[Volume file or DICOM study directory.]]></description>
      <channel>input</channel>
      <index>0</index>
    </image>
    <image>
      <name>outputVolume</name>
      <label>Output volume</label>
      <description><![CDATA[Optional: the volume as read (float32, same origin, spacing and direction), in the format its extension names (.nrrd, .nii, .nii.gz, .mha).]]></description>
      <channel>output</channel>
      <index>1</index>
    </image>
    <string>
      <name>seriesUID</name>
      <longflag>seriesUID</longflag>
      <label>DICOM series UID</label>
      <description><![CDATA[Series to read when the input is a DICOM study holding several; empty reads the largest series with a single slice orientation (skipping scouts and localizers).]]></description>
      <default></default>
    </string>
  </parameters>
</executable>
