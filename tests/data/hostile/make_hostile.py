#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
# Writes the hostile mesh-side inputs of this folder (OBJ, PLY, caches, MakeHuman): each case is
# one small file (or one MakeHuman folder whose other two files are valid) that a reader must
# refuse, or accept with a warning, at a stated code and location. The expectations are in
# tests/formats/makehuman/hostile_mesh_inputs_test.cpp. Run from this folder: python3 make_hostile.py
import json
import os
import struct

TRIANGLE_OBJ = "v 0 0 0\nv 1 0 0\nv 0 1 0\ng body\nf 1 2 3\n"
SKELETON = {"bones": {"root": {"head": "a", "tail": "b", "parent": None},
                      "child": {"head": "b", "tail": "c", "parent": "root"}},
            "joints": {"a": [0], "b": [1], "c": [2]}}
WEIGHTS = {"weights": {"root": [[0, 1.0], [1, 0.5]], "child": [[1, 0.5], [2, 1.0]]}}


def write(path, data):
    mode = "wb" if isinstance(data, bytes) else "w"
    with open(path, mode) as f:
        f.write(data)


def makehuman(name, skeleton=None, weights=None, obj=TRIANGLE_OBJ, raw_skeleton=None, raw_weights=None):
    os.makedirs(name, exist_ok=True)
    write(os.path.join(name, "base.obj"), obj)
    write(os.path.join(name, "default.mhskel"), raw_skeleton or json.dumps(skeleton or SKELETON))
    write(os.path.join(name, "default_weights.mhw"), raw_weights or json.dumps(weights or WEIGHTS))


def with_bones(**changes):
    s = json.loads(json.dumps(SKELETON))
    for bone, fields in changes.items():
        s["bones"].setdefault(bone, {}).update(fields)
    return s


# OBJ: a face index past the vertices; a face of 10^6 corners (the fan would be 10^6 triangles).
write("obj_index_out_of_range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n")
write("obj_million_corners.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf" + " 1 2 3" * 333334 + "\n")
# Caches whose header declares 10^9 vertices (12 GB per frame) with no data behind it.
write("pc2_billion_points.pc2", b"POINTCACHE2\0" + struct.pack("<iiffi", 1, 10**9, 0.0, 1.0, 1))
write("mdd_billion_points.mdd", struct.pack(">ii", 1, 10**9) + struct.pack(">f", 0.0))

# PLY: a header declaring 10^9 vertices (over the limit), 10^7 vertices over 36 bytes of data, a
# face index past the vertices, a face of 10^6 corners, a coordinate beyond float32.
XYZ = "property float x\nproperty float y\nproperty float z\n"
FACES = "element face 1\nproperty list {} int vertex_indices\n"
TRIANGLE = struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0)


def ply(encoding, vertices, faces="", data=b""):
    header = "ply\nformat {} 1.0\nelement vertex {}\n{}{}end_header\n".format(encoding, vertices, XYZ, faces)
    return header.encode() + data


write("ply_billion_vertices.ply", ply("binary_little_endian", 10**9, data=TRIANGLE))
write("ply_vertices_beyond_data.ply", ply("binary_little_endian", 10**7, data=TRIANGLE))
write("ply_face_index_out_of_range.ply",
      ply("binary_little_endian", 3, FACES.format("uchar"), TRIANGLE + struct.pack("<B3i", 3, 0, 1, 7)))
write("ply_million_corners.ply", ply("binary_little_endian", 3, FACES.format("uint"), TRIANGLE + struct.pack("<I", 10**6)))
write("ply_coordinate_beyond_float.ply", ply("ascii", 3, data=b"0 0 0\n1 0 0\n0 1e39 0\n"))

# MakeHuman folders.
makehuman("mh_joint_vertex_out_of_range", skeleton=dict(SKELETON, joints={"a": [0], "b": [1], "c": [2, 7]}))
makehuman("mh_bone_cycle", skeleton=with_bones(x={"head": "a", "tail": "b", "parent": "y"},
                                               y={"head": "b", "tail": "c", "parent": "x"}))
makehuman("mh_bone_own_parent", skeleton=with_bones(child={"parent": "child"}))
makehuman("mh_unknown_parent", skeleton=with_bones(child={"parent": "spine"}))
makehuman("mh_unknown_head_joint", skeleton=with_bones(child={"head": "knee"}))
makehuman("mh_skeleton_syntax", raw_skeleton='{"bones": {"root": {"head": "a" "tail": "b"}}, "joints": {}}')
makehuman("mh_weight_vertex_out_of_range", weights={"weights": {"root": [[0, 1.0], [99, 1.0]], "child": [[1, 1.0], [2, 1.0]]}})
makehuman("mh_weight_not_finite", raw_weights='{"weights": {"root": [[0, 1.0], [1, 1e999]], "child": [[2, 1.0]]}}')
makehuman("mh_weight_beyond_float", raw_weights='{"weights": {"root": [[0, 1.0], [1, 1e39]], "child": [[2, 1.0]]}}')
makehuman("mh_weight_nan_literal", raw_weights='{"weights": {"root": [[0, 1.0], [1, NaN]], "child": [[2, 1.0]]}}')
makehuman("mh_weight_negative", weights={"weights": {"root": [[0, 1.0], [1, -0.5]], "child": [[1, 1.0], [2, 1.0]]}})
makehuman("mh_weights_sum_to_zero", weights={"weights": {"root": [[0, 1.0], [1, 1.0], [2, 0.0]], "child": [[2, 0.0]]}})
makehuman("mh_weights_unknown_bone", weights={"weights": {"root": [[0, 1.0], [1, 1.0]], "child": [[2, 1.0]], "ghost": [[0, 1.0]]}})

# Silhouette PNGs (tests/body/body_image_test.cpp). A 1 x 2 RGBA 16-bit image whose IDAT chunk
# declares 0x7e000012 bytes in a 75-byte file (found by the silhouette fuzzer): stb_image reads
# on past the end and inflates for seconds; refused before stb sees it, at that chunk (byte 33).
write("png_idat_past_end.png", bytes.fromhex(
    "89504e470d0a1a0a0000000d4948445200000001000000021006000000c9116a647e"
    "00001249444154789c63600083ffff191818214c00150402006835fa240000000049454e44ae426082"))
