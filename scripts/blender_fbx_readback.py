# SPDX-License-Identifier: MIT
# An independent reading of .fbx files by Blender's FBX importer (the optional oracle of
# tests/formats/fbx/blender_fbx_oracle_test.cpp and tests/cli/fbx_cli_test.cpp):
#   blender -b --factory-startup --python-exit-code 3 --python scripts/blender_fbx_readback.py -- REQUEST.json
# REQUEST.json: [{"file": PATH, "times": [seconds, ...], "vertices": [index, ...]}, ...]. For
# each file, in a fresh empty scene: import it, then print one line
#   MOCAP_FBX_READBACK {"file", "fps", "bones": [{"name", "parent"}], "heads": {bone: [[x, y, z]
#   per time]}, "vertices": [[[x, y, z] per requested vertex] per time]}
# in Blender's world (metres, +Z up). Blender's importer keys time t at frame 1 + t x
# scene.render.fps (its animation offset of one frame at the scene's integer rate), so each time
# is evaluated at that frame, with the fraction as the subframe. Bone heads are the pose bones'
# heads (joint origins); vertices are the evaluated (skinned) mesh's, in the file's vertex order.
import json
import math
import sys

import bpy


def read(entry):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_scene.fbx(filepath=entry["file"])
    scene = bpy.context.scene
    armatures = [o for o in scene.objects if o.type == "ARMATURE"]
    meshes = [o for o in scene.objects if o.type == "MESH"]
    out = {"file": entry["file"], "fps": scene.render.fps / scene.render.fps_base, "bones": [], "heads": {},
           "vertices": []}
    for arm in armatures:
        for bone in arm.data.bones:
            out["bones"].append({"name": bone.name, "parent": bone.parent.name if bone.parent else None})
            out["heads"][bone.name] = []
    for t in entry["times"]:
        frame = 1.0 + t * scene.render.fps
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
    print("MOCAP_FBX_READBACK " + json.dumps(read(entry)), flush=True)
