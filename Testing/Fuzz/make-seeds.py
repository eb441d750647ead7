#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""Writes the fuzz targets' seed corpora (corpus/<target>/) from real files: small crops of the CT, MR and atlas
volumes (their own headers, the grid cut to a few voxels), the DICOM test files, the atlases' label tables, the
presets, scenes and sessions. Run it again only to change the seeds: the files it wrote are committed."""
import glob, gzip, os, shutil, struct, sys
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
SHARED = os.path.join(ROOT, "..", "shared", "data")
MRICRON = "/usr/share/mricron/templates"
PYDICOM = "/usr/lib/python3/dist-packages/pydicom/data/test_files"
NIFTI_TYPES = {2: np.uint8, 4: np.int16, 8: np.int32, 16: np.float32, 64: np.float64, 256: np.int8, 512: np.uint16}


def out(target, name, data):
    os.makedirs(os.path.join(HERE, "corpus", target), exist_ok=True)
    with open(os.path.join(HERE, "corpus", target, name), "wb") as f:
        f.write(data)


def crop_nifti(path, size=(10, 9, 3)):
    """The file's header (and extensions) with dim[] cut to `size`, and the centre block of its voxels."""
    raw = gzip.open(path).read() if path.endswith(".gz") else open(path, "rb").read()
    dim = list(struct.unpack_from("<8h", raw, 40))
    datatype = struct.unpack_from("<h", raw, 70)[0]
    offset = int(struct.unpack_from("<f", raw, 108)[0])
    voxels = np.frombuffer(raw, NIFTI_TYPES[datatype], dim[1] * dim[2] * dim[3], offset).reshape(dim[3], dim[2], dim[1])
    lo = [(n - s) // 2 for n, s in zip(dim[1:4], size)]
    block = voxels[lo[2]:lo[2] + size[2], lo[1]:lo[1] + size[1], lo[0]:lo[0] + size[0]]
    header = bytearray(raw[:offset])
    struct.pack_into("<8h", header, 40, 3, *size, 1, 1, 1, 1)
    return bytes(header), np.ascontiguousarray(block)


def nrrd(block, spacing, extra="", encoding="raw"):
    kind = {np.dtype(np.int16): "short", np.dtype(np.uint8): "uchar", np.dtype(np.float32): "float",
            np.dtype(np.uint16): "ushort", np.dtype(np.int32): "int"}[block.dtype]
    z, y, x = block.shape
    text = (f"NRRD0004\ntype: {kind}\ndimension: 3\nspace: left-posterior-superior\nsizes: {x} {y} {z}\n"
            f"space directions: ({spacing[0]},0,0) (0,{spacing[1]},0) (0,0,{spacing[2]})\n"
            f"kinds: domain domain domain\nendian: little\nencoding: {encoding}\nspace origin: (-10.5,20.25,3)\n{extra}\n")
    data = block.tobytes()
    if encoding == "gzip":
        data = gzip.compress(data, 1)
    elif encoding == "ascii":
        data = " ".join(str(v) for v in block.ravel()).encode()
    return text.encode() + data


def metaimage(block, spacing, compressed=False):
    kind = {np.dtype(np.int16): "MET_SHORT", np.dtype(np.uint8): "MET_UCHAR", np.dtype(np.float32): "MET_FLOAT"}[block.dtype]
    z, y, x = block.shape
    data = block.tobytes()
    if compressed:
        import zlib
        data = zlib.compress(data, 1)
    text = (f"ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
            f"CompressedData = {compressed}\n" + (f"CompressedDataSize = {len(data)}\n" if compressed else "") +
            f"TransformMatrix = 1 0 0 0 0.866 0.5 0 -0.5 0.866\nOffset = -3 4.5 10\nCenterOfRotation = 0 0 0\n"
            f"AnatomicalOrientation = RAI\nElementSpacing = {spacing[0]} {spacing[1]} {spacing[2]}\n"
            f"DimSize = {x} {y} {z}\nElementType = {kind}\nElementDataFile = LOCAL\n")
    return text.encode() + data


def main():
    crops = []
    for path in sorted(glob.glob(os.path.join(SHARED, "*.nii.gz"))) + [os.path.join(MRICRON, "aal.nii.gz"),
                                                                       os.path.join(MRICRON, "JHU-WhiteMatter-labels-2mm.nii.gz")]:
        if not os.path.exists(path):
            continue
        name = os.path.basename(path).split(".")[0]
        header, block = crop_nifti(path)
        out("nifti", name + ".nii", header + block.tobytes())
        pixdim = struct.unpack_from("<8f", header, 76)
        crops.append((name, block, pixdim[1:4]))
    if crops:  # a two-slice file, and one with scl_slope and a qform only
        name, block, spacing = crops[0]
        header = bytearray(crop_nifti(os.path.join(SHARED, name + ".nii.gz"), (6, 5, 2))[0])
        out("nifti", name + "-two-slices.nii", bytes(header) + block[:2, :5, :6].tobytes())
        struct.pack_into("<ff", header, 112, 0.5, -1024.0)
        struct.pack_into("<hh", header, 252, 1, 0)
        out("nifti", name + "-rescaled-qform.nii", bytes(header) + block[:2, :5, :6].tobytes())
    for name, block, spacing in crops:
        out("nrrd", name + ".nrrd", nrrd(block, spacing))
        out("metaimage", name + ".mha", metaimage(block, spacing))
    if crops:
        name, block, spacing = crops[0]
        out("nrrd", name + "-gzip.nrrd", nrrd(block, spacing, encoding="gzip"))
        out("nrrd", name + "-ascii.nrrd", nrrd(block[:2, :4, :4], spacing, encoding="ascii"))
        out("nrrd", name + "-float.nrrd", nrrd(block.astype(np.float32) * 0.25, spacing, "Modality:=CT\n"))
        out("metaimage", name + "-zlib.mha", metaimage(block, spacing, compressed=True))
        out("metaimage", name + "-float.mha", metaimage(block.astype(np.float32), spacing))
    for path in glob.glob(os.path.join(ROOT, "Testing", "Data", "*.mha")):
        shutil.copy(path, os.path.join(HERE, "corpus", "metaimage"))
    for name in ["CT_small", "MR_small", "MR_truncated", "rtdose", "rtdose_1frame", "ExplVR_BigEnd", "no_meta",
                 "liver_1frame"]:
        path = os.path.join(PYDICOM, name + ".dcm")
        if os.path.exists(path):
            out("dicom", name + ".dcm", open(path, "rb").read())

    labels = [c for c in crops if c[1].dtype == np.uint8]
    if labels:  # Slicer's keys on a small label map
        name, block, spacing = labels[0]
        small = (block[:3, :6, :6] % 3).astype(np.uint8)
        keys = "Segmentation_MasterRepresentation:=Binary labelmap\nSegmentation_ContainedRepresentationNames:=Binary labelmap|\n"
        for n, (label, colour) in enumerate([(1, "0.9 0.2 0.1"), (2, "0.1 0.5 0.9")]):
            keys += (f"Segment{n}_ID:=Segment_{n + 1}\nSegment{n}_Name:=part {n + 1}\nSegment{n}_LabelValue:={label}\n"
                     f"Segment{n}_Layer:=0\nSegment{n}_Color:={colour}\nSegment{n}_Extent:=0 5 0 5 0 2\n"
                     f"Segment{n}_Tags:=TerminologyEntry:Segmentation category and type|\n")
        out("segmentation", "two-segments.seg.nrrd", nrrd(small, (1, 1, 1), keys))
        out("segmentation", "gzip.seg.nrrd", nrrd(small, (1, 1, 1), keys, "gzip"))
        out("segmentation", "no-label-values.seg.nrrd",
            nrrd(small, (1, 1, 1), "Segment0_Name:=a\nSegment1_Name:=b\n"))
    for path in sorted(glob.glob(os.path.join(MRICRON, "*.txt"))):
        lines = open(path, "rb").read().splitlines()[:24]
        out("label-table", os.path.basename(path), b"\n".join(lines) + b"\n")
    for path in sorted(glob.glob(os.path.join(ROOT, "Resources", "Presets", "*.vp.json"))) + \
            [os.path.join(ROOT, "Testing", "Data", "test-ramp.vp.json")]:
        out("volume-property", os.path.basename(path), open(path, "rb").read())
    for path in sorted(glob.glob(os.path.join(ROOT, "Resources", "Scenes", "*.json"))) + \
            [os.path.join(ROOT, "Testing", "Data", "test-scene.json")]:
        out("scene", os.path.basename(path), open(path, "rb").read())
    for name in ["test-session.json", "corpus-session.json"]:
        out("session", name, open(os.path.join(ROOT, "Testing", "Data", name), "rb").read())


if __name__ == "__main__":
    sys.exit(main())
