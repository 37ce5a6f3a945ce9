# SPDX-License-Identifier: MIT
# An independent reading of .fbx and .glb/.gltf files by Blender's importers (the optional oracle
# of tests/formats/fbx/blender_fbx_oracle_test.cpp, tests/cli/fbx_cli_test.cpp and
# tests/cli/gltf_skin_cli_test.cpp):
#   blender -b --factory-startup --python-exit-code 3 --python scripts/blender_readback.py -- REQUEST.json
# REQUEST.json: [{"file": PATH, "times": [seconds, ...], "vertices": [index, ...]}, ...]. For
# each file, in a fresh empty scene: import it (by its extension), then print one line
#   MOCAP_BLENDER_READBACK {"file", "fps", "armatures", "empties", "bones": [{"name", "parent"}],
#   "heads": {bone: [[x, y, z] per time]}, "vertices": [[[x, y, z] per requested vertex] per time]}
# in Blender's world (metres, +Z up). Time t is evaluated at frame offset + t x scene.render.fps
# with the fraction as the subframe: Blender's FBX importer keys t at frame 1 + t x fps (an
# offset of one frame), its glTF importer at t x fps. Bone heads are the pose bones' heads (joint
# origins); vertices are the evaluated (skinned) mesh's, in the file's vertex order. Debian's
# Blender 3.4 glTF importer still uses numpy.bool, which NumPy 1.24 removed: it is restored first.
import json
import math
import sys

import numpy

if not hasattr(numpy, "bool"):
    numpy.bool = bool

import bpy  # noqa: E402


def read(entry):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    gltf = entry["file"].lower().endswith((".glb", ".gltf"))
    if gltf:
        bpy.ops.import_scene.gltf(filepath=entry["file"])
    else:
        bpy.ops.import_scene.fbx(filepath=entry["file"])
    offset = 0.0 if gltf else 1.0
    scene = bpy.context.scene
    armatures = [o for o in scene.objects if o.type == "ARMATURE"]
    meshes = [o for o in scene.objects if o.type == "MESH"]
    out = {"file": entry["file"], "fps": scene.render.fps / scene.render.fps_base, "armatures": len(armatures),
           "empties": len([o for o in scene.objects if o.type == "EMPTY"]), "bones": [], "heads": {}, "vertices": []}
    for arm in armatures:
        for bone in arm.data.bones:
            out["bones"].append({"name": bone.name, "parent": bone.parent.name if bone.parent else None})
            out["heads"][bone.name] = []
    for t in entry["times"]:
        frame = offset + t * scene.render.fps
        whole = math.floor(frame)
        scene.frame_set(int(whole), subframe=frame - whole)
        for arm in armatures:
            for pbone in arm.pose.bones:
                out["heads"][pbone.name].append(list(arm.matrix_world @ pbone.head))
        wanted = entry.get("vertices", [])
        if meshes and wanted:
            depsgraph = bpy.context.evaluated_depsgraph_get()
            evaluated = meshes[0].evaluated_get(depsgraph)
            data = evaluated.to_mesh()
            out["vertices"].append([list(evaluated.matrix_world @ data.vertices[i].co) for i in wanted])
            evaluated.to_mesh_clear()
    return out


request = json.load(open(sys.argv[sys.argv.index("--") + 1]))
for entry in request:
    print("MOCAP_BLENDER_READBACK " + json.dumps(read(entry)), flush=True)
