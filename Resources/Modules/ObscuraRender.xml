<?xml version="1.0" encoding="utf-8"?>
<!-- SPDX-License-Identifier: BSD-3-Clause -->
<executable>
  <category>Obscura</category>
  <title>Obscura Volume Render</title>
  <description><![CDATA[Direct volume rendering by ray casting (front-to-back compositing with early ray termination, Blinn-Phong shading on gradient normals, or maximum-intensity projection) of a volume or DICOM study into a PNG image, with the camera on the viewpoint sphere or along a given direction. Optional per-voxel ambient term (e.g. an ambient occlusion volume) and mask focus+context. Only what the requested image needs is computed: gradients only for shading or gradient opacity. Renders are framed on the visible object. Return parameters: renderSamples (samples interpolated), viewDirection (x,y,z used), framing, backgroundRange, backgroundVoxelShare, and the image-space focus measures of composited renders: focusCoverage (share of the focus silhouette's pixels where the focus gives at least half the opacity), focusImageShare, contextCoverage (share of the context's pixels with opacity at least 0.2) and fogLevel (mean opacity outside the object). Thesis: M. Ruiz 2011, sec. 2.3.]]></description>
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
    <string-enumeration>
      <name>preset</name>
      <longflag>preset</longflag>
      <label>Preset</label>
      <description><![CDATA[Built-in transfer function, used when no volume property file is given.]]></description>
      <default>MR-Brain</default>
      <element>CT-Angio</element>
      <element>CT-Bone</element>
      <element>CT-Bone-Gradient</element>
      <element>MR-Brain</element>
      <element>MRA-Vessels</element>
    </string-enumeration>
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
    <integer-enumeration>
      <name>viewpoints</name>
      <longflag>viewpoints</longflag>
      <label>Viewpoint sphere</label>
      <description><![CDATA[Number of viewpoints of the sphere the camera sits on.]]></description>
      <default>42</default>
      <element>12</element>
      <element>42</element>
      <element>162</element>
      <element>642</element>
      <element>2562</element>
    </integer-enumeration>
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
    <string-enumeration>
      <name>projection</name>
      <longflag>projection</longflag>
      <label>Projection</label>
      <description><![CDATA[Orthographic (parallel) or perspective camera.]]></description>
      <default>parallel</default>
      <element>parallel</element>
      <element>perspective</element>
    </string-enumeration>
    <double>
      <name>sampleDistance</name>
      <longflag>sampleDistance</longflag>
      <label>Sample distance (mm)</label>
      <description><![CDATA[Distance between samples along a ray; 0 uses half the smallest voxel spacing.]]></description>
      <default>0</default>
    </double>
    <string-enumeration>
      <name>blend</name>
      <longflag>blend</longflag>
      <label>Blend mode</label>
      <description><![CDATA[Front-to-back compositing or maximum-intensity projection.]]></description>
      <default>composite</default>
      <element>composite</element>
      <element>mip</element>
    </string-enumeration>
    <double>
      <name>depthCue</name>
      <longflag>depthCue</longflag>
      <label>Depth cueing</label>
      <description><![CDATA[Composite blending: each sample's colour darkens linearly with its depth along the view through the volume's bounding sphere, to 1 - depthCue at the far side, so what lies behind reads as behind (opacity unchanged). In [0, 1]; 0: off.]]></description>
      <default>0</default>
      <constraints>
        <minimum>0</minimum>
        <maximum>1</maximum>
        <step>0.05</step>
      </constraints>
    </double>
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
    <string-enumeration>
      <name>ambientMode</name>
      <longflag>ambientMode</longflag>
      <label>Ambient mode</label>
      <description><![CDATA[How the ambient volume lights the image: scale (it scales the ambient coefficient), additive (thesis eq. 3.7, weighted by ambientWeight) or only (eq. 3.6: ambient lighting alone). One of: scale, additive, only, obscurance (thesis eq. 5.5: the diffuse and specular light multiplied by the obscurance, no ambient term).]]></description>
      <default>scale</default>
      <element>scale</element>
      <element>additive</element>
      <element>only</element>
      <element>obscurance</element>
    </string-enumeration>
    <double>
      <name>ambientWeight</name>
      <longflag>ambientWeight</longflag>
      <label>Ambient weight</label>
      <description><![CDATA[w_AO of eq. 3.7 in [0,1] (additive mode).]]></description>
      <default>0.5</default>
    </double>
    <double>
      <name>ambientLow</name>
      <longflag>ambientLow</longflag>
      <label>Obscurance low</label>
      <description><![CDATA[Thesis sec. 5.5.1: ambient values below low become 0 (black).]]></description>
      <default>0</default>
      <constraints>
        <minimum>0</minimum>
        <maximum>1</maximum>
        <step>0.05</step>
      </constraints>
    </double>
    <double>
      <name>ambientHigh</name>
      <longflag>ambientHigh</longflag>
      <label>Obscurance high</label>
      <description><![CDATA[Thesis sec. 5.5.1: ambient values above high become 1 (unoccluded); values between low and high are kept.]]></description>
      <default>1</default>
      <constraints>
        <minimum>0</minimum>
        <maximum>1</maximum>
        <step>0.05</step>
      </constraints>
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
      <description><![CDATA[Opacity factor of the context where it hides the focus segments (cutaway), or everywhere outside them (uniform).]]></description>
      <default>0.15</default>
      <constraints>
        <minimum>0</minimum>
        <maximum>1</maximum>
        <step>0.05</step>
      </constraints>
    </double>
    <string-enumeration>
      <name>focusContext</name>
      <longflag>focusContext</longflag>
      <label>Focus+context</label>
      <description><![CDATA[How the context is thinned around the focus segments: cutaway (only where it hides them: over their projected silhouette and a margin around it, keeping the rest of the context as the transfer function shows it) or uniform (every context voxel's opacity times contextOpacity, the behaviour before 0.2).]]></description>
      <default>cutaway</default>
      <element>cutaway</element>
      <element>uniform</element>
    </string-enumeration>
    <string-enumeration>
      <name>focusColors</name>
      <longflag>focusColors</longflag>
      <label>Focus colours</label>
      <description><![CDATA[segments: the focus segments in their colours (the label table's, e.g. aal.nii.lut beside the atlas, a .seg.nrrd segment's, else a fixed palette) over a greyscale context (thesis fig. 8.7); transferFunction: the transfer function's colours everywhere.]]></description>
      <default>segments</default>
      <element>segments</element>
      <element>transferFunction</element>
    </string-enumeration>
    <string>
      <name>focusRanges</name>
      <longflag>focusRanges</longflag>
      <label>Focus intensities</label>
      <description><![CDATA[Without a mask: intensity ranges lo:hi,lo:hi that are the focus of the coverage measures (e.g. 250:563 for contrast-filled vessels).]]></description>
      <default></default>
    </string>
    <string>
      <name>slotMap</name>
      <longflag>slotMap</longflag>
      <label>Slot map</label>
      <description><![CDATA[Slot per voxel written by ObscuraTransferFunction --slotMap: the volume property is then read on its augmented axis (slot s at value + s * span, thesis sec. 8.4.1.2), each sample classified by its nearest voxel's slot.]]></description>
      <default></default>
    </string>
  </parameters>
  <parameters>
    <label>Framing and measures</label>
    <description><![CDATA[What the camera frames, what is background, and the image-space focus measures.]]></description>
    <string-enumeration>
      <name>framing</name>
      <longflag>framing</longflag>
      <label>Framing</label>
      <description><![CDATA[object: the camera frames the box of the voxels the transfer function shows, background excluded, so the object spans 0.9 of the image's smaller side; volume: the volume's bounding sphere.]]></description>
      <default>object</default>
      <element>object</element>
      <element>volume</element>
    </string-enumeration>
    <double>
      <name>zoom</name>
      <longflag>zoom</longflag>
      <label>Zoom</label>
      <description><![CDATA[Magnification of the framed view (greater than 1 magnifies).]]></description>
      <default>1</default>
    </double>
    <integer>
      <name>turntable</name>
      <longflag>turntable</longflag>
      <label>Turntable frames</label>
      <description><![CDATA[Also renders this many frames around the patient's vertical (superior) axis through the framed object, starting from --turntableStart's view, at one scale for every frame (tightened onto what 12 previews around the turn draw; returns turntableObjectSpan, the frames' lowest..highest objectSpan), and writes them as an animated GIF beside the output image (render.png gives render-turntable.gif, looping, one turn in 3 s: N/3 frames a second, 4 to 25). The gradient and classification are computed once for all frames; the bytes are the same for any thread count. 0: no turntable; else 2..360.]]></description>
      <default>0</default>
      <constraints>
        <minimum>0</minimum>
        <maximum>360</maximum>
        <step>1</step>
      </constraints>
    </integer>
    <string-enumeration>
      <name>turntableStart</name>
      <longflag>turntableStart</longflag>
      <label>Turntable start</label>
      <description><![CDATA[Where the turntable starts: best, the best view (the lowest viewpoint mutual information, thesis sec. 3.3, over a 12-viewpoint sphere at a ray spacing of two voxels; the still image is rendered from it too; returns turntableStartViewpoint and turntableStartVMI); view, the --viewpoint or --direction given.]]></description>
      <default>best</default>
      <element>best</element>
      <element>view</element>
    </string-enumeration>
    <string>
      <name>backgroundRange</name>
      <longflag>backgroundRange</longflag>
      <label>Background intensities</label>
      <description><![CDATA[auto (detected: the border's intensity mode grown from the volume's border, then closed), lo:hi (that range, grown from the border), or none. The background is not part of the object: it is left out of the framing and the fog measure.]]></description>
      <default>auto</default>
    </string>
    <string>
      <name>coverageMap</name>
      <longflag>coverageMap</longflag>
      <label>Coverage map</label>
      <description><![CDATA[Output (composited renders): PNG of the focus measures: covered focus green, hidden focus red, kept context light grey, thin context dark grey, fog blue.]]></description>
      <default></default>
    </string>
  </parameters>
  <parameters>
    <label>Illustrative effects</label>
    <description><![CDATA[Spatial importance (thesis ch. 7) and saliency (ch. 5, 6) effects.]]></description>
    <string>
      <name>importance</name>
      <longflag>importance</longflag>
      <label>Spatial importance volume</label>
      <description><![CDATA[ΔD = G*V - V on the volume grid (ObscuraSpatialImportance); used by the importance colour, opacity and stippling effects.]]></description>
      <default></default>
    </string>
    <string-enumeration>
      <name>importanceColor</name>
      <longflag>importanceColor</longflag>
      <label>Importance colour</label>
      <description><![CDATA[Colour modulation: none, raw (I + λ ΔD, eq. 7.3) or absolute (I + λ |ΔD|, eq. 7.4); ΔD in units of the intensity range of the volume.]]></description>
      <default>none</default>
      <element>none</element>
      <element>raw</element>
      <element>absolute</element>
    </string-enumeration>
    <double>
      <name>importanceLambda</name>
      <longflag>importanceLambda</longflag>
      <label>λ</label>
      <description><![CDATA[Factor λ of eqs. 7.3-7.4 (the thesis uses -10..20).]]></description>
      <default>0</default>
    </double>
    <boolean>
      <name>importanceOpacity</name>
      <longflag>importanceOpacity</longflag>
      <label>Importance opacity</label>
      <description><![CDATA[Opacity modulation by the normalised |ΔD| (eq. 7.5) with tl, th, kl, kh.]]></description>
      <default>false</default>
    </boolean>
    <double>
      <name>tl</name>
      <longflag>tl</longflag>
      <label>t_l</label>
      <description><![CDATA[Low threshold of eq. 7.5.]]></description>
      <default>1</default>
    </double>
    <double>
      <name>th</name>
      <longflag>th</longflag>
      <label>t_h</label>
      <description><![CDATA[High threshold of eq. 7.5.]]></description>
      <default>1</default>
    </double>
    <double>
      <name>kl</name>
      <longflag>kl</longflag>
      <label>k_l</label>
      <description><![CDATA[Factor below t_l (eq. 7.5).]]></description>
      <default>1</default>
    </double>
    <double>
      <name>kh</name>
      <longflag>kh</longflag>
      <label>k_h</label>
      <description><![CDATA[Factor above t_h (eq. 7.5).]]></description>
      <default>1</default>
    </double>
    <boolean>
      <name>stipple</name>
      <longflag>stipple</longflag>
      <label>Stippling</label>
      <description><![CDATA[Stipple rendering by the normalised |ΔD| (eq. 7.6): white samples where |ΔD| >= t or f |ΔD| >= r, black otherwise, r a seeded per-sample random number.]]></description>
      <default>false</default>
    </boolean>
    <double>
      <name>stippleThreshold</name>
      <longflag>stippleThreshold</longflag>
      <label>Stipple threshold t</label>
      <description><![CDATA[t of eq. 7.6.]]></description>
      <default>1</default>
    </double>
    <double>
      <name>stippleDensity</name>
      <longflag>stippleDensity</longflag>
      <label>Stipple density f</label>
      <description><![CDATA[f of eq. 7.6.]]></description>
      <default>1</default>
    </double>
    <integer>
      <name>stippleSeed</name>
      <longflag>stippleSeed</longflag>
      <label>Stipple seed</label>
      <description><![CDATA[Seed of the per-sample random numbers (same seed, same image).]]></description>
      <default>1</default>
    </integer>
    <string>
      <name>saliency</name>
      <longflag>saliency</longflag>
      <label>Saliency volume</label>
      <description><![CDATA[Saliency in [0,1] on the volume grid (ObscuraObscurances --saliency, or ObscuraVolumetricAO --aoGradient) for saliency opacity modulation (thesis sec. 5.5.2, 6.4.2).]]></description>
      <default></default>
    </string>
    <double>
      <name>saliencyThreshold</name>
      <longflag>saliencyThreshold</longflag>
      <label>Saliency threshold</label>
      <description><![CDATA[Voxels with saliency below it become transparent.]]></description>
      <default>0.2</default>
      <constraints>
        <minimum>0</minimum>
        <maximum>1</maximum>
        <step>0.05</step>
      </constraints>
    </double>
    <double>
      <name>saliencyGain</name>
      <longflag>saliencyGain</longflag>
      <label>Saliency gain</label>
      <description><![CDATA[Opacity factor at saliency 1, rising linearly from 1 at the threshold (2 doubles the most salient).]]></description>
      <default>1</default>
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
