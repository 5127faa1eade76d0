"""Checks by hand that Blender imports a `pirouette export` BVH: every joint a bone, the whole
dance as the action. Not run by CI (it needs Blender):

    pirouette export SONG.mid -o /tmp/dance.bvh
    blender -b --python tests/blender/check_bvh.py -- /tmp/dance.bvh [EXPECTED_JOINTS EXPECTED_FRAMES]

Prints the armature's bone count and the action's frame range, and exits with status 1 when they
differ from the expected numbers given. The files are in centimetres: import scale 0.01 gives
metres. Debian's Blender 3.4 BVH importer opens files with mode 'rU', which Python 3.11 rejects, so
`open` is wrapped to drop the 'U'.
"""

import builtins
import sys

import bpy

_open = builtins.open


def _open_without_u(file, mode="r", *args, **kwargs):
    if isinstance(mode, str) and "U" in mode:
        mode = mode.replace("U", "") or "r"
    return _open(file, mode, *args, **kwargs)


builtins.open = _open_without_u

argv = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else []
if not argv:
    print("usage: blender -b --python check_bvh.py -- DANCE.bvh [JOINTS FRAMES]")
    sys.exit(2)
path = argv[0]

# Start from an empty scene so the only armature is the imported one.
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_anim.bvh(filepath=path, global_scale=0.01, update_scene_fps=True, update_scene_duration=True)

armatures = [o for o in bpy.context.scene.objects if o.type == "ARMATURE"]
if len(armatures) != 1:
    print(f"expected one armature, found {len(armatures)}")
    sys.exit(1)
armature = armatures[0]
bones = len(armature.data.bones)
action = armature.animation_data.action if armature.animation_data else None
if action is None:
    print("the armature has no action")
    sys.exit(1)
start, end = action.frame_range
frames = int(round(end - start)) + 1
hips = armature.data.bones[0]
print(f"bones: {bones}")
print(f"action: {action.name}, frames {start:.0f}..{end:.0f} ({frames} frames), "
      f"{len(action.fcurves)} curves")
print(f"scene fps: {bpy.context.scene.render.fps / bpy.context.scene.render.fps_base:.3f}")
print(f"root bone: {hips.name}, head {tuple(round(v, 3) for v in hips.head_local)}")

# The hips' height at frame 1 (metres, with the 0.01 import scale): the dancer stands.
bpy.context.scene.frame_set(int(start))
pose_hips = armature.pose.bones[hips.name]
world = armature.matrix_world @ pose_hips.head
print(f"hips at frame {start:.0f}: {tuple(round(v, 3) for v in world)}")

if len(argv) >= 3:
    want_bones, want_frames = int(argv[1]), int(argv[2])
    if bones != want_bones or frames != want_frames:
        print(f"MISMATCH: expected {want_bones} bones and {want_frames} frames")
        sys.exit(1)
    print("OK")
