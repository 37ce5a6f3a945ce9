# SPDX-License-Identifier: MIT
# An independent reading of a .glb by Blender's glTF importer (optional oracle, not run in CI):
#   blender -b --factory-startup --python-exit-code 3 --python scripts/blender_gltf_height.py -- FILE.glb
# Prints one JSON line {"height": H, "points": N}: the extent along Blender's up axis (+Z; the
# importer turns glTF's +Y up into it) of the world positions of every imported node: the heads
# of armature bones (skin joints, rest pose) and the empties (nodes of a skeleton without a
# skin, each in its own TRS), in metres.
import json
import sys

import numpy

if not hasattr(numpy, "bool"):
    numpy.bool = numpy.bool_  # Blender 3.4's importer still uses the alias NumPy removed

import bpy

path = sys.argv[sys.argv.index("--") + 1]
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.gltf(filepath=path)
bpy.context.view_layer.update()
zs = []
for obj in bpy.context.scene.objects:
    if obj.type == "ARMATURE":
        zs.extend((obj.matrix_world @ bone.head_local).z for bone in obj.data.bones)
    elif obj.type == "EMPTY":
        zs.append(obj.matrix_world.translation.z)
print(json.dumps({"height": (max(zs) - min(zs)) if zs else None, "points": len(zs)}))
