# SPDX-License-Identifier: BSD-3-Clause
# Obscura cohort workflow (Resources/Workflow/Snakefile). Relative paths are relative to the working directory
# (snakemake --directory DIR, or where snakemake is started).

# A folder of studies: each entry is a volume file (.nrrd .nhdr .nii .nii.gz .mha .mhd) or a DICOM study directory.
# The study is named after the entry (file name without its extension).
studies: studies
# Where the per-study results, the logs and summary.csv go.
results: results
# Folder holding the module executables; empty: the install's lib/Obscura/cli-modules (an installed Snakefile), else
# build/lib/Obscura/cli-modules of the repository holding this Snakefile.
bin: ""
# ITK threads per job (also the job's thread count for Snakemake's scheduler and for cluster submission).
threads: 1
# Memory a job asks a cluster for (resources.mem_mb in --cluster commands and profiles).
mem_mb: 4000

# Transfer function: a Slicer .vp.json (empty: the built-in preset below).
transferFunction: ""
preset: MR-Brain

# ObscuraVisibilityChannel --ambientOcclusion (VOMI ambient occlusion, chapter 3).
visibility:
  viewpoints: 12          # 12, 42, 162, 642 or 2562
  raySpacing: 0           # mm between rays; 0: the smallest voxel spacing
  extra: ""               # further flags, passed as written
# ObscuraObscurances (chapter 5).
obscurances:
  directions: 12          # 12, 42, 162, 642 or 2562
  dmax: 8                 # maximum occluder distance (voxels)
  rho: sqrt               # sqrt, linear, exponential, all-or-nothing
  density: intensity      # intensity or opacity (opacity uses the transfer function)
  extra: ""
# ObscuraVolumetricAO (chapter 6).
volumetricAO:
  radius: 3               # sphere radius (voxels)
  method: cdf             # cdf, gaussian, chebyshev, exact
  extra: ""
# ObscuraSpatialImportance (chapter 7).
spatialImportance:
  radius: 3               # kernel radius (voxels), sigma = radius / 3
  extra: ""
# ObscuraRender with an ambient volume.
render:
  ambient: visibility     # which AO lights the render: visibility, obscurances or volumetricAO
  ambientMode: scale      # scale, additive, only, obscurance
  size: [256, 256]
  viewpoint: 0            # index on the sphere of visibility.viewpoints directions
  extra: ""
