<?xml version="1.0" encoding="utf-8"?>
<!-- SPDX-License-Identifier: BSD-3-Clause -->
<executable>
  <category>Obscura</category>
  <title>Obscura Study Session</title>
  <description><![CDATA[Runs a study session (JSON): one volume or DICOM study with its atlas, the thesis' techniques to apply (VOMI ambient occlusion and best views, obscurances, volumetric ambient occlusion, spatial importance) and the renders that show them. Only what the renders and outputs need is computed. Writes every computed volume (NRRD), the viewpoint table (CSV) and sphere (.vtp), mid-slice figures and renders (PNG), and report.html / report.json listing what was computed, why and how long it took. What ./obscura demo runs. Return parameters: the session's scalar results (mutualInformation, bestViewVE, bestViewVMI, bestViewINF, obscuranceMean, viewDirection, ...).]]></description>
  <version>0.1.0</version>
  <documentation-url></documentation-url>
  <license>BSD-3-Clause</license>
  <contributor>Obscura project</contributor>
  <parameters>
    <label>Session</label>
    <description><![CDATA[The session and where its outputs go.]]></description>
    <file fileExtensions=".json">
      <name>sessionFile</name>
      <label>Session file</label>
      <description><![CDATA[Session JSON (see Resources/Scenes/demo.json). Relative input paths are resolved against its folder.]]></description>
      <channel>input</channel>
      <index>0</index>
    </file>
    <directory>
      <name>outputDirectory</name>
      <longflag>outputDirectory</longflag>
      <label>Output directory</label>
      <description><![CDATA[Folder for every output and the report (created if missing); empty: the working directory.]]></description>
      <default></default>
    </directory>
    <string>
      <name>volume</name>
      <longflag>volume</longflag>
      <label>Study</label>
      <description><![CDATA[Volume file or DICOM study that replaces the session's data: its atlas is not applied to the study (an atlas belongs to its own volume) unless --mask names the study's own; renders that need a mask are then left out, and the report says why.]]></description>
      <default></default>
    </string>
    <string>
      <name>seriesUID</name>
      <longflag>seriesUID</longflag>
      <label>Series</label>
      <description><![CDATA[Series to read from a --volume DICOM study; empty reads the largest 3D series.]]></description>
      <default></default>
    </string>
    <string>
      <name>mask</name>
      <longflag>mask</longflag>
      <label>Mask</label>
      <description><![CDATA[Label map or .seg.nrrd of the study (replaces the session's); at least 80% of its selected voxels must lie inside the study's object (non-background voxels).]]></description>
      <default></default>
    </string>
    <string>
      <name>segments</name>
      <longflag>segments</longflag>
      <label>Segments</label>
      <description><![CDATA[Names or label values of the focus segments in the mask, comma separated (replaces the session's).]]></description>
      <default></default>
    </string>
    <string>
      <name>transferFunction</name>
      <longflag>transferFunction</longflag>
      <label>Transfer function</label>
      <description><![CDATA[A preset name, a Slicer volume property (.vp.json), or auto (chosen from the data: the modality, else the intensities). With --volume and none given: auto.]]></description>
      <default></default>
    </string>
    <string>
      <name>modality</name>
      <longflag>modality</longflag>
      <label>Modality</label>
      <description><![CDATA[The study's modality as DICOM names it (CT, MR, ...), for the auto transfer function: it is read before the intensity statistics. Empty: a DICOM study's own Modality, none for other files.]]></description>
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
