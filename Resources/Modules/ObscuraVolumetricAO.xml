<?xml version="1.0" encoding="utf-8"?>
<!-- SPDX-License-Identifier: BSD-3-Clause -->
<executable>
  <category>Obscura.Illumination</category>
  <title>Obscura Volumetric Ambient Occlusion</title>
  <description><![CDATA[Volumetric ambient occlusion (thesis M. Ruiz 2011, ch. 6): for each voxel p the unoccluded share Pr[v <= v_p] of the sphere of radius R around it (eq. 6.4), in [0, 1] (1: nothing denser around), estimated from separable box statistics of the sphere's bounding box: CDF reconstruction t^beta from minimum, maximum and mean (eqs. 6.5-6.8), Gaussian CDF from mean and variance (eq. 6.9, erf by Winitzki's approximation, eqs. 6.10-6.11, or exactly), Penner's one-sided Chebyshev estimate, or the exact count (slow reference). Ties: a neighbour equal to v_p counts as unoccluded; the CDF and Gaussian estimators add the exact share of the box at the background value (the input's minimum) as a point mass unless ties is none. Optionally writes the box variance, or the variance opacity factor min(sigma^2/sigma^2_max, 1) of eq. 6.13. Return parameters: radiusVoxels (x,y,z radius used), meanOcclusion (mean AO over the volume), tieValue (background value used, or none).]]></description>
  <version>0.1.0</version>
  <documentation-url></documentation-url>
  <license>BSD-3-Clause</license>
  <contributor>Obscura project</contributor>
  <parameters>
    <label>Input/Output</label>
    <description><![CDATA[Volume and ambient occlusion volume.]]></description>
    <image>
      <name>inputVolume</name>
      <label>Input volume</label>
      <description><![CDATA[Volume file (NRRD, NIfTI, MetaImage) or DICOM study directory.]]></description>
      <channel>input</channel>
      <index>0</index>
    </image>
    <image>
      <name>outputVolume</name>
      <label>Ambient occlusion</label>
      <description><![CDATA[AO in [0, 1], float32 on the input's grid (.nrrd, .nii, .nii.gz, .mha); usable as ObscuraRender --ambient.]]></description>
      <channel>output</channel>
      <index>1</index>
    </image>
    <string>
      <name>variance</name>
      <longflag>variance</longflag>
      <label>Variance volume</label>
      <description><![CDATA[Optional output: the variance of the box (or the eq. 6.13 factor when sigmaMax2 is above 0), float32.]]></description>
      <default></default>
    </string>
    <string>
      <name>aoGradient</name>
      <longflag>aoGradient</longflag>
      <label>AO gradient</label>
      <description><![CDATA[Also write |∇AO| by the 4D linear regression of Neumann et al. (5x5x5, inverse-distance weights), scaled to [0,1]: the opacity modulation of thesis sec. 6.4.2 (use it as ObscuraRender --saliency).]]></description>
      <default></default>
    </string>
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
    <label>Estimator</label>
    <description><![CDATA[How the share is estimated and over which neighbourhood.]]></description>
    <string-enumeration>
      <name>method</name>
      <longflag>method</longflag>
      <label>Method</label>
      <description><![CDATA[One of: cdf (t^beta reconstruction), gaussian (Gaussian CDF), chebyshev (Penner), exact (count over the sphere, O(R^3) per voxel).]]></description>
      <default>cdf</default>
      <element>cdf</element>
      <element>gaussian</element>
      <element>chebyshev</element>
      <element>exact</element>
    </string-enumeration>
    <integer>
      <name>radius</name>
      <longflag>radius</longflag>
      <label>Radius (voxels)</label>
      <description><![CDATA[Sphere radius R in voxels; the box statistics use the (2R+1)^3 box around it.]]></description>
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
      <description><![CDATA[When above 0, the radius in millimetres instead, rounded to whole voxels on each axis (an ellipsoid in voxels on a non-cubic grid).]]></description>
      <default>0</default>
    </double>
    <string-enumeration>
      <name>erf</name>
      <longflag>erf</longflag>
      <label>Error function</label>
      <description><![CDATA[For the Gaussian CDF. One of: approx (Winitzki, the thesis' choice), exact (std::erf).]]></description>
      <default>approx</default>
      <element>approx</element>
      <element>exact</element>
    </string-enumeration>
    <string-enumeration>
      <name>ties</name>
      <longflag>ties</longflag>
      <label>Ties</label>
      <description><![CDATA[One of: background (the exact share of the box at the input's minimum is a point mass of the CDF; for cdf, t^beta of the other voxels runs between their own minimum and maximum), none (the continuous estimate alone, as in the thesis).]]></description>
      <default>background</default>
      <element>background</element>
      <element>none</element>
    </string-enumeration>
    <string-enumeration>
      <name>neighbourhood</name>
      <longflag>neighbourhood</longflag>
      <label>Neighbourhood</label>
      <description><![CDATA[One of: centred (the sphere of radius R around the voxel), tangent (the tangent sphere of eq. 6.4: diameter R, touching the voxel on the side of lower values along the gradient; its bounding box of radius R/2 for the box estimates).]]></description>
      <default>centred</default>
      <element>centred</element>
      <element>tangent</element>
    </string-enumeration>
    <double>
      <name>sigmaMax2</name>
      <longflag>sigmaMax2</longflag>
      <label>Maximum variance</label>
      <description><![CDATA[sigma^2_max of eq. 6.13 (the thesis uses 5); above 0 the variance output holds min(sigma^2/sigma^2_max, 1), an opacity factor.]]></description>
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
