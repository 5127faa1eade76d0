"""Checks by hand that Blender imports a `pirouette export` glTF: every joint a bone, the skinned
body bound to the armature, the whole dance as the action. Not run by CI (it needs Blender):

    pirouette export SONG.mid -o /tmp/dance.glb
    blender -b --python tests/blender/check_gltf.py -- /tmp/dance.glb [EXPECTED_JOINTS EXPECTED_SECONDS]

Prints the armature's bone count, the mesh's skin, and the action's frame range (Blender resamples
to its scene rate), and exits with status 1 when the bones or the action's length in seconds (to
a frame) differ from the expected numbers given. Debian's Blender 3.4 glTF importer uses
`numpy.bool`, which numpy 1.24 removed, so it is aliased back first.
"""

import sys

import bpy
import numpy

if not hasattr(numpy, "bool"):
    numpy.bool = bool

argv = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else []
if not argv:
    print("usage: blender -b --python check_gltf.py -- DANCE.glb [JOINTS SECONDS]")
    sys.exit(2)
path = argv[0]

bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.gltf(filepath=path)

armatures = [o for o in bpy.context.scene.objects if o.type == "ARMATURE"]
meshes = [o for o in bpy.context.scene.objects if o.type == "MESH"]
if len(armatures) != 1:
    print(f"FAIL: {len(armatures)} armatures")
    sys.exit(1)
arm = armatures[0]
bones = len(arm.data.bones)
skinned = [m for m in meshes if any(mod.type == "ARMATURE" and mod.object == arm for mod in m.modifiers)]
action = arm.animation_data.action if arm.animation_data else None
start, end = (action.frame_range if action else (0, -1))
scene_fps = bpy.context.scene.render.fps
print(f"bones {bones}, skinned meshes {len(skinned)} ({sum(len(m.data.vertices) for m in skinned)} vertices), "
      f"action {action.name if action else None} frames {start:.0f}-{end:.0f} at {scene_fps} fps, "
      f"fcurves {len(action.fcurves) if action else 0}")
ok = action is not None and len(skinned) == 1
if len(argv) >= 3:
    want_bones, want_seconds = int(argv[1]), float(argv[2])
    seconds = (end - start) / scene_fps
    print(f"action lasts {seconds:.2f} s")
    ok = ok and bones == want_bones and abs(seconds - want_seconds) <= 1.5 / scene_fps
print("OK" if ok else "FAIL")
sys.exit(0 if ok else 1)
