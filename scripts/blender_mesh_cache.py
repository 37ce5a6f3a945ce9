# SPDX-License-Identifier: MIT
# Blender's Mesh Cache modifier on a rest mesh and its point cache (the optional oracle of
# tests/cli/blender_mesh_cache_test.cpp):
#   blender -b --factory-startup --python-exit-code 3 --python scripts/blender_mesh_cache.py -- \
#       REST.obj CACHE.(pc2|mdd) FRAME [FRAME ...]
# Imports REST.obj with Blender's OBJ importer (no axis change: forward -Z, up Y is the identity
# on the file's numbers only after Blender's own conversion, so both axes are set to keep them),
# adds a Mesh Cache modifier reading CACHE (frame f of the scene = frame f of the cache, no
# interpolation) and prints one line
#   MOCAP_BLENDER_MESH_CACHE {"vertices": V, "polygons": [[v0, v1, v2] ...], "uvs": [[u, v] per
#   loop] or null, "frames": {"f": [[x, y, z] per vertex]}}
# with the evaluated mesh's vertices in the mesh's own coordinates.
import json
import sys

import bpy


def main(rest, cache, frames):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.wm.obj_import(filepath=rest, forward_axis="Y", up_axis="Z")
    obj = [o for o in bpy.context.scene.objects if o.type == "MESH"][0]
    mesh = obj.data
    out = {"vertices": len(mesh.vertices), "polygons": [list(p.vertices) for p in mesh.polygons], "uvs": None,
           "frames": {}}
    if mesh.uv_layers:
        out["uvs"] = [list(l.uv) for l in mesh.uv_layers.active.data]
    mod = obj.modifiers.new("cache", "MESH_CACHE")
    mod.cache_format = "PC2" if cache.lower().endswith(".pc2") else "MDD"
    mod.filepath = cache
    mod.time_mode = "FRAME"
    mod.play_mode = "SCENE"
    mod.frame_start = 0
    mod.frame_scale = 1
    mod.interpolation = "NONE"
    mod.forward_axis = "POS_Y"
    mod.up_axis = "POS_Z"
    scene = bpy.context.scene
    for f in frames:
        scene.frame_set(f)
        evaluated = obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
        out["frames"][str(f)] = [list(v.co) for v in evaluated.data.vertices]
    print("MOCAP_BLENDER_MESH_CACHE " + json.dumps(out))


args = sys.argv[sys.argv.index("--") + 1:]
main(args[0], args[1], [int(f) for f in args[2:]])
