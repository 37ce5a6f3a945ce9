# SPDX-License-Identifier: MIT
# Blender 3.4's own BVH -> FBX, timed (the peer bench/fbx_peers.sh measures against):
#   blender -b --factory-startup --python-exit-code 3 --python bench/blender_fbx_export.py -- IN.bvh OUT.fbx
# Prints one JSON line: import and export seconds, frames, output bytes. Blender's BVH importer
# opens files with mode 'rU', which the Python of Debian's Blender refuses: the module's `open` is
# replaced by one without 'U' (the file is read the same way).
import builtins
import json
import os
import sys
import time

import bpy
import io_anim_bvh.import_bvh as import_bvh


def open_without_u(path, mode="r", *args, **kwargs):
    return builtins.open(path, mode.replace("U", ""), *args, **kwargs)


def main():
    src, out = sys.argv[sys.argv.index("--") + 1:][:2]
    import_bvh.open = open_without_u
    start = time.perf_counter()
    bpy.ops.import_anim.bvh(filepath=src, update_scene_fps=True, update_scene_duration=True)
    imported = time.perf_counter()
    bpy.ops.export_scene.fbx(filepath=out, bake_anim=True, add_leaf_bones=False)
    exported = time.perf_counter()
    scene = bpy.context.scene
    print(json.dumps({"import_s": imported - start, "export_s": exported - imported,
                      "frames": scene.frame_end - scene.frame_start + 1, "fps": scene.render.fps,
                      "bytes": os.path.getsize(out)}))


main()
