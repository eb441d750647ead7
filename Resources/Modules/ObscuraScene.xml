<?xml version="1.0" encoding="utf-8"?>
<!-- SPDX-License-Identifier: BSD-3-Clause -->
<executable>
  <category>Obscura</category>
  <title>Obscura Scene</title>
  <description><![CDATA[Runs an Obscura scene (JSON): inputs (volume or DICOM study, mask), transfer function, camera, the outputs wanted and the effects to render. A planner computes only what those outputs and effects need, and the run writes a report (JSON and HTML) of what was computed and how long each stage took. Return parameters: the scene's scalar results (visibleEnergy, segmentVisibilityFraction, renderSamples, viewDirection, ...).]]></description>
  <version>0.1.0</version>
  <documentation-url></documentation-url>
  <license>BSD-3-Clause</license>
  <contributor>Obscura project</contributor>
  <parameters>
    <label>Scene</label>
    <description><![CDATA[The scene and where its outputs go.]]></description>
    <file fileExtensions=".json">
      <name>sceneFile</name>
      <label>Scene file</label>
      <description><![CDATA[Scene JSON. Relative input paths are resolved against its folder.]]></description>
      <channel>input</channel>
      <index>0</index>
    </file>
    <directory>
      <name>outputDirectory</name>
      <longflag>outputDirectory</longflag>
      <label>Output directory</label>
      <description><![CDATA[Folder for the scene's relative output paths and report.html (created if missing); empty: the working directory.]]></description>
      <default></default>
    </directory>
    <string>
      <name>volume</name>
      <longflag>volume</longflag>
      <label>Volume override</label>
      <description><![CDATA[Volume file or DICOM study that replaces the scene's volume (its mask then still has to overlap it).]]></description>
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
