<?xml version="1.0" encoding="utf-8"?>
<executable>
  <category>Obscura</category>
  <title>Obscura Volume Render</title>
  <description><![CDATA[Direct volume rendering by ray casting (front-to-back compositing with early ray termination, Blinn-Phong shading on gradient normals, or maximum-intensity projection) of a volume or DICOM study into a PNG image, with the camera on the viewpoint sphere or along a given direction. Optional per-voxel ambient term (e.g. an ambient occlusion volume) and mask focus+context. Only what the requested image needs is computed: gradients only for shading or gradient opacity. Return parameters: renderSamples (samples interpolated), viewDirection (x,y,z used). Thesis: M. Ruiz 2011, sec. 2.3.]]></description>
  <version>0.1.0</version>
  <documentation-url></documentation-url>
  <license>BSD-3-Clause</license>
  <contributor>Obscura project</contributor>
  <parameters>
    <label>Input/Output</label>
    <description><![CDATA[Volume and image.]]></description>
    <image>
      <name>inputVolume</name>
      <label>Input volume</label>
      <description><![CDATA[Volume file (NRRD, NIfTI, MetaImage) or DICOM study directory.]]></description>
      <channel>input</channel>
      <index>0</index>
    </image>
    <image fileExtensions=".png">
      <name>outputImage</name>
      <label>Output image</label>
      <description><![CDATA[Rendered RGBA image (PNG).]]></description>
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
  </parameters>
  <parameters>
    <label>Transfer function</label>
    <description><![CDATA[Classification: a Slicer volume property file or a built-in preset.]]></description>
    <string>
      <name>transferFunction</name>
      <longflag>transferFunction</longflag>
      <label>Volume property</label>
      <description><![CDATA[Slicer volume property (.vp.json). Overrides the preset. Its shade flag and lighting are used.]]></description>
    
      <default></default>
    </string>
    <string>
      <name>preset</name>
      <longflag>preset</longflag>
      <label>Preset</label>
      <description><![CDATA[Built-in transfer function, used when no volume property file is given. One of: MR-Brain, CT-Bone, CT-Angio, CT-Bone-Gradient, MRA-Vessels.]]></description>
      <default>MR-Brain</default>
    </string>
  </parameters>
  <parameters>
    <label>Camera and image</label>
    <description><![CDATA[Where the camera is and what the image looks like.]]></description>
    <integer-vector>
      <name>size</name>
      <longflag>size</longflag>
      <label>Image size</label>
      <description><![CDATA[Width,height in pixels.]]></description>
      <default>512,512</default>
    </integer-vector>
    <integer>
      <name>viewpoints</name>
      <longflag>viewpoints</longflag>
      <label>Viewpoint sphere</label>
      <description><![CDATA[Number of viewpoints of the sphere the camera sits on. One of: 12, 42, 162, 642, 2562.]]></description>
      <default>42</default>
    </integer>
    <integer>
      <name>viewpoint</name>
      <longflag>viewpoint</longflag>
      <label>Viewpoint</label>
      <description><![CDATA[Index of the camera's viewpoint on the sphere.]]></description>
      <default>0</default>
      <constraints>
        <minimum>0</minimum>
        <maximum>2561</maximum>
        <step>1</step>
      </constraints>
    </integer>
    <double-vector>
      <name>direction</name>
      <longflag>direction</longflag>
      <label>View direction</label>
      <description><![CDATA[x,y,z from the volume centre towards the camera (physical LPS); overrides the viewpoint.]]></description>
      <default></default>
    </double-vector>
    <string>
      <name>projection</name>
      <longflag>projection</longflag>
      <label>Projection</label>
      <description><![CDATA[Orthographic (parallel) or perspective camera. One of: parallel, perspective.]]></description>
      <default>parallel</default>
    </string>
    <double>
      <name>sampleDistance</name>
      <longflag>sampleDistance</longflag>
      <label>Sample distance (mm)</label>
      <description><![CDATA[Distance between samples along a ray; 0 uses half the smallest voxel spacing.]]></description>
      <default>0</default>
    </double>
    <string>
      <name>blend</name>
      <longflag>blend</longflag>
      <label>Blend mode</label>
      <description><![CDATA[Front-to-back compositing or maximum-intensity projection. One of: composite, mip.]]></description>
      <default>composite</default>
    </string>
    <double-vector>
      <name>background</name>
      <longflag>background</longflag>
      <label>Background colour</label>
      <description><![CDATA[r,g,b in [0,1].]]></description>
      <default>0,0,0</default>
    </double-vector>
  </parameters>
  <parameters>
    <label>Effects</label>
    <description><![CDATA[Per-voxel modulation hooks.]]></description>
    <string>
      <name>ambient</name>
      <longflag>ambient</longflag>
      <label>Ambient volume</label>
      <description><![CDATA[Per-voxel ambient term on the volume's grid (e.g. ambient occlusion in [0,1]).]]></description>
    
      <default></default>
    </string>
    <string>
      <name>ambientMode</name>
      <longflag>ambientMode</longflag>
      <label>Ambient mode</label>
      <description><![CDATA[How the ambient volume lights the image: scale (it scales the ambient coefficient), additive (thesis eq. 3.7, weighted by ambientWeight) or only (eq. 3.6: ambient lighting alone). One of: scale, additive, only.]]></description>
      <default>scale</default>
    </string>
    <double>
      <name>ambientWeight</name>
      <longflag>ambientWeight</longflag>
      <label>Ambient weight</label>
      <description><![CDATA[w_AO of eq. 3.7 in [0,1] (additive mode).]]></description>
      <default>0.5</default>
    </double>
    <string>
      <name>opacityModulation</name>
      <longflag>opacityModulation</longflag>
      <label>Opacity modulation volume</label>
      <description><![CDATA[Per-voxel opacity factor on the volume's grid, e.g. ObscuraVisibilityChannel --focusContext (VOMI focus+context, eq. 3.9); it can come from another transfer function than the one rendered.]]></description>
      <default></default>
    </string>
    <string>
      <name>mask</name>
      <longflag>mask</longflag>
      <label>Mask</label>
      <description><![CDATA[Label map or .seg.nrrd for mask focus+context; resampled onto the volume's grid.]]></description>
    
      <default></default>
    </string>
    <string>
      <name>segments</name>
      <longflag>segments</longflag>
      <label>Segments</label>
      <description><![CDATA[Names or label values of the focus segments, comma separated; empty selects all.]]></description>
      <default></default>
    </string>
    <double>
      <name>contextOpacity</name>
      <longflag>contextOpacity</longflag>
      <label>Context opacity</label>
      <description><![CDATA[Opacity factor outside the focus segments (used with a mask).]]></description>
      <default>0.15</default>
      <constraints>
        <minimum>0</minimum>
        <maximum>1</maximum>
        <step>0.05</step>
      </constraints>
    </double>
  </parameters>
</executable>
