#!/usr/bin/env python3
"""Writes the seed corpora of tests/fuzz/corpus/ (small, valid or nearly valid
inputs of every parser). Run from the source tree: tests/fuzz/make_corpus.py.
Crashers found later are added beside the seeds by hand (regression inputs)."""
import gzip, os, shutil, struct, glob

root = os.path.dirname(os.path.abspath(__file__))
src = os.path.dirname(os.path.dirname(root))
corpus = os.path.join(root, "corpus")


def put(harness, name, data):
    d = os.path.join(corpus, harness)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


# Scenarios and endoscope specs: the shipped ones.
for p in sorted(glob.glob(os.path.join(src, "assets/scenarios/*.json"))):
    put("scenario", os.path.basename(p), open(p, "rb").read())
for p in sorted(glob.glob(os.path.join(src, "assets/endoscopes/*.json"))):
    put("endoscope_spec", os.path.basename(p), open(p, "rb").read())

# Branch tables: the simple format and the head of the Schmidt tree.
put("branch_table", "simple.csv",
    "id,parent,radius_mm,x1,y1,z1,x2,y2,z2\n0,-1,8,0,0,0,0,0,-60\n"
    "1,0,5,0,0,-60,35,0,-100\n2,0,5,0,0,-60,-35,0,-100\n")
with open(os.path.join(src, "assets/anatomies/schmidt2004-human-bronchial-tree.csv")) as f:
    put("branch_table", "schmidt-head.csv", "".join(f.readlines()[:16]))

# Meshes: a tetrahedron in every format; the first byte picks the format.
V = [(0, 0, 0), (10, 0, 0), (0, 10, 0), (0, 0, 10)]
F = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]
stl = "solid t\n" + "".join(
    "facet normal 0 0 0\nouter loop\n" + "".join("vertex %g %g %g\n" % V[i] for i in f) +
    "endloop\nendfacet\n" for f in F) + "endsolid t\n"
binstl = b"\0" * 80 + struct.pack("<I", len(F)) + b"".join(
    struct.pack("<12fH", 0, 0, 0, *[c for i in f for c in V[i]], 0) for f in F)
obj = "".join("v %g %g %g\n" % v for v in V) + "".join("f %d %d %d\n" % tuple(i + 1 for i in f) for f in F)
ply = ("ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
       "element face 4\nproperty list uchar int vertex_indices\nend_header\n" +
       "".join("%g %g %g\n" % v for v in V) + "".join("3 %d %d %d\n" % f for f in F))
off = "OFF\n4 4 0\n" + "".join("%g %g %g\n" % v for v in V) + "".join("3 %d %d %d\n" % f for f in F)
vtp = ('<?xml version="1.0"?>\n<VTKFile type="PolyData" version="0.1" byte_order="LittleEndian">\n'
       '<PolyData><Piece NumberOfPoints="4" NumberOfPolys="4">\n'
       '<Points><DataArray type="Float32" NumberOfComponents="3" format="ascii">' +
       " ".join("%g %g %g" % v for v in V) + '</DataArray></Points>\n'
       '<Polys><DataArray type="Int64" Name="connectivity" format="ascii">' +
       " ".join("%d %d %d" % f for f in F) + '</DataArray>\n'
       '<DataArray type="Int64" Name="offsets" format="ascii">3 6 9 12</DataArray></Polys>\n'
       '</Piece></PolyData>\n</VTKFile>\n')
for name, sel, data in [("ascii.stl", 0, stl.encode()), ("binary.stl", 0, binstl),
                        ("tet.obj", 1, obj.encode()), ("tet.ply", 2, ply.encode()),
                        ("tet.off", 3, off.encode()), ("tet.vtp", 4, vtp.encode())]:
    put("mesh", name, bytes([sel]) + data)

# CT headers: 4 x 4 x 4 int16 voxels; the first byte picks the format
# (0 .nii, 1 .nii.gz, 2 .nrrd, 3 .nhdr, 4 .mha, 5 .mhd). Detached headers
# name ct.raw, which the harness writes.
voxels = struct.pack("<64h", *([-1000] * 32 + [40] * 32))
hdr = bytearray(352)
struct.pack_into("<i", hdr, 0, 348)
struct.pack_into("<8h", hdr, 40, 3, 4, 4, 4, 1, 1, 1, 1)
struct.pack_into("<hh", hdr, 70, 4, 16)  # datatype int16, bitpix
struct.pack_into("<8f", hdr, 76, 1, 1.5, 1.5, 2, 1, 1, 1, 1)
struct.pack_into("<f", hdr, 108, 352)  # vox_offset
struct.pack_into("<ff", hdr, 112, 1, 0)  # scl_slope, scl_inter
struct.pack_into("<hh", hdr, 252, 1, 1)  # qform_code, sform_code
struct.pack_into("<3f", hdr, 256, 0, 0, 0)  # quatern b c d
struct.pack_into("<12f", hdr, 280, 1.5, 0, 0, 0, 0, 1.5, 0, 0, 0, 0, 2, 0)  # srow x y z
hdr[344:348] = b"n+1\0"
nii = bytes(hdr) + voxels
nrrd = ("NRRD0004\ntype: short\ndimension: 3\nspace: left-posterior-superior\nsizes: 4 4 4\n"
        "space directions: (1.5,0,0) (0,1.5,0) (0,0,2)\nendian: little\nencoding: raw\n"
        "space origin: (0,0,0)\n\n").encode() + voxels
nhdr = ("NRRD0004\ntype: short\ndimension: 3\nsizes: 4 4 4\nspacings: 1.5 1.5 2\n"
        "endian: little\nencoding: raw\ndata file: ct.raw\n")
mha = ("ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
       "DimSize = 4 4 4\nElementSpacing = 1.5 1.5 2\nOffset = 0 0 0\nElementType = MET_SHORT\n"
       "ElementDataFile = LOCAL\n").encode() + voxels
mhd = ("ObjectType = Image\nNDims = 3\nDimSize = 4 4 4\nElementSpacing = 1.5 1.5 2\n"
       "ElementType = MET_SHORT\nElementDataFile = ct.raw\n")
for name, sel, data in [("ct.nii", 0, nii), ("ct.nii.gz", 1, gzip.compress(nii, mtime=0)),
                        ("ct.nrrd", 2, nrrd), ("ct.nhdr", 3, nhdr.encode()), ("ct.mha", 4, mha),
                        ("ct.mhd", 5, mhd.encode())]:
    put("ct_header", name, bytes([sel]) + data)


# DICOM: one CT slice, explicit VR little endian, 4 x 4 int16.
def el(group, elem, vr, value):
    if isinstance(value, str):
        value = value.encode()
        if len(value) % 2:
            value += b"\0" if vr == "UI" else b" "
    if vr in ("OB", "OW", "SQ", "UN", "UT"):
        return struct.pack("<HH2sHI", group, elem, vr.encode(), 0, len(value)) + value
    return struct.pack("<HH2sH", group, elem, vr.encode(), len(value)) + value


meta_body = (el(0x0002, 0x0001, "OB", b"\0\1") + el(0x0002, 0x0002, "UI", "1.2.840.10008.5.1.4.1.1.2") +
             el(0x0002, 0x0003, "UI", "1.2.3.4.5.6.7") + el(0x0002, 0x0010, "UI", "1.2.840.10008.1.2.1"))
meta = el(0x0002, 0x0000, "UL", struct.pack("<I", len(meta_body))) + meta_body
body = b"".join([
    el(0x0008, 0x0016, "UI", "1.2.840.10008.5.1.4.1.1.2"), el(0x0008, 0x0018, "UI", "1.2.3.4.5.6.7"),
    el(0x0008, 0x0060, "CS", "CT"), el(0x0010, 0x0010, "PN", "Fuzz^Seed"),
    el(0x0018, 0x0050, "DS", "2"), el(0x0020, 0x000D, "UI", "1.2.3.4"),
    el(0x0020, 0x000E, "UI", "1.2.3.4.5"), el(0x0020, 0x0013, "IS", "1"),
    el(0x0020, 0x0032, "DS", "0\\0\\0"), el(0x0020, 0x0037, "DS", "1\\0\\0\\0\\1\\0"),
    el(0x0028, 0x0002, "US", struct.pack("<H", 1)), el(0x0028, 0x0004, "CS", "MONOCHROME2"),
    el(0x0028, 0x0010, "US", struct.pack("<H", 4)), el(0x0028, 0x0011, "US", struct.pack("<H", 4)),
    el(0x0028, 0x0030, "DS", "1.5\\1.5"), el(0x0028, 0x0100, "US", struct.pack("<H", 16)),
    el(0x0028, 0x0101, "US", struct.pack("<H", 16)), el(0x0028, 0x0102, "US", struct.pack("<H", 15)),
    el(0x0028, 0x0103, "US", struct.pack("<H", 1)), el(0x0028, 0x1052, "DS", "-1024"),
    el(0x0028, 0x1053, "DS", "1"), el(0x7FE0, 0x0010, "OW", struct.pack("<16h", *([0] * 8 + [1064] * 8)))])
put("dicom", "slice.dcm", b"\0" * 128 + b"DICM" + meta + body)
