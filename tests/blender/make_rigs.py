"""Builds the rigged test characters in tests/data/rigs/ with Blender, headless:

    blender -b --python tests/blender/make_rigs.py -- tests/data/rigs

One humanoid armature in T-pose (1.75 m, facing -Y in Blender, which glTF calls +Z), named three
ways — Mixamo (`mixamorig:LeftForeArm`), Rigify deform bones (`DEF-forearm.L`) and VRM
(`J_Bip_L_LowerArm`) — each with a body of boxes, one per bone, weighted to its bone (the box of a
limb also shares its joint ends with the neighbours, weight 0.5, so joints bend smoothly), exported
as a skinned .glb. Also a non-humanoid: a four-segment tail with made-up names.
"""

import os
import sys

import bpy
from mathutils import Vector

out_dir = sys.argv[sys.argv.index("--") + 1] if "--" in sys.argv else "."
os.makedirs(out_dir, exist_ok=True)

# (canonical, parent, head, tail) in metres, Blender axes (Z up, character faces -Y, its left is +X).
BONES = [
    ("hips", None, (0, 0, 0.95), (0, 0, 1.05)),
    ("spine", "hips", (0, 0, 1.05), (0, 0, 1.17)),
    ("chest", "spine", (0, 0, 1.17), (0, 0, 1.30)),
    ("upper_chest", "chest", (0, 0, 1.30), (0, 0, 1.44)),
    ("neck", "upper_chest", (0, 0, 1.44), (0, 0, 1.54)),
    ("head", "neck", (0, 0, 1.54), (0, 0, 1.75)),
    ("l_shoulder", "upper_chest", (0.03, 0, 1.41), (0.17, 0, 1.41)),
    ("l_upper_arm", "l_shoulder", (0.17, 0, 1.41), (0.45, 0, 1.41)),
    ("l_lower_arm", "l_upper_arm", (0.45, 0, 1.41), (0.71, 0, 1.41)),
    ("l_hand", "l_lower_arm", (0.71, 0, 1.41), (0.88, 0, 1.41)),
    ("r_shoulder", "upper_chest", (-0.03, 0, 1.41), (-0.17, 0, 1.41)),
    ("r_upper_arm", "r_shoulder", (-0.17, 0, 1.41), (-0.45, 0, 1.41)),
    ("r_lower_arm", "r_upper_arm", (-0.45, 0, 1.41), (-0.71, 0, 1.41)),
    ("r_hand", "r_lower_arm", (-0.71, 0, 1.41), (-0.88, 0, 1.41)),
    ("l_upper_leg", "hips", (0.09, 0, 0.93), (0.09, 0, 0.50)),
    ("l_lower_leg", "l_upper_leg", (0.09, 0, 0.50), (0.09, 0, 0.09)),
    ("l_foot", "l_lower_leg", (0.09, 0, 0.09), (0.09, -0.13, 0.02)),
    ("l_toes", "l_foot", (0.09, -0.13, 0.02), (0.09, -0.20, 0.02)),
    ("r_upper_leg", "hips", (-0.09, 0, 0.93), (-0.09, 0, 0.50)),
    ("r_lower_leg", "r_upper_leg", (-0.09, 0, 0.50), (-0.09, 0, 0.09)),
    ("r_foot", "r_lower_leg", (-0.09, 0, 0.09), (-0.09, -0.13, 0.02)),
    ("r_toes", "r_foot", (-0.09, -0.13, 0.02), (-0.09, -0.20, 0.02)),
]

SIDE = {"l": ("Left", ".L", "_L_"), "r": ("Right", ".R", "_R_")}
MIXAMO = {"hips": "Hips", "spine": "Spine", "chest": "Spine1", "upper_chest": "Spine2", "neck": "Neck",
          "head": "Head", "shoulder": "Shoulder", "upper_arm": "Arm", "lower_arm": "ForeArm", "hand": "Hand",
          "upper_leg": "UpLeg", "lower_leg": "Leg", "foot": "Foot", "toes": "ToeBase"}
RIGIFY = {"hips": "spine", "spine": "spine.001", "chest": "spine.002", "upper_chest": "spine.003",
          "neck": "spine.004", "head": "spine.006", "shoulder": "shoulder", "upper_arm": "upper_arm",
          "lower_arm": "forearm", "hand": "hand", "upper_leg": "thigh", "lower_leg": "shin", "foot": "foot",
          "toes": "toe"}
VRM = {"hips": "Hips", "spine": "Spine", "chest": "Chest", "upper_chest": "UpperChest", "neck": "Neck",
       "head": "Head", "shoulder": "Shoulder", "upper_arm": "UpperArm", "lower_arm": "LowerArm", "hand": "Hand",
       "upper_leg": "UpperLeg", "lower_leg": "LowerLeg", "foot": "Foot", "toes": "ToeBase"}


def name(style, canonical):
    side, part = (canonical[0], canonical[2:]) if canonical[1] == "_" and canonical[0] in "lr" else (None, canonical)
    if style == "mixamo":
        return "mixamorig:" + (SIDE[side][0] if side else "") + MIXAMO[part]
    if style == "rigify":
        return "DEF-" + RIGIFY[part] + (SIDE[side][1] if side else "")
    return "J_Bip" + (SIDE[side][2] if side else "_C_") + VRM[part]


def build(bones, out_path, style=None):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    arm_data = bpy.data.armatures.new("Armature")
    arm = bpy.data.objects.new("Armature", arm_data)
    bpy.context.scene.collection.objects.link(arm)
    bpy.context.view_layer.objects.active = arm
    bpy.ops.object.mode_set(mode="EDIT")
    names = {}
    for canonical, parent, head, tail in bones:
        n = name(style, canonical) if style else canonical
        names[canonical] = n
        b = arm_data.edit_bones.new(n)
        b.head, b.tail = Vector(head), Vector(tail)
        if parent:
            b.parent = arm_data.edit_bones[names[parent]]
            b.use_connect = False
    bpy.ops.object.mode_set(mode="OBJECT")
    # A box per bone.
    verts, faces, groups = [], [], []
    for canonical, parent, head, tail in bones:
        h, t = Vector(head), Vector(tail)
        axis = (t - h)
        length = axis.length
        r = max(0.025, min(0.07, 0.2 * length))
        d = axis.normalized()
        side = d.orthogonal().normalized()
        up = d.cross(side).normalized()
        base = len(verts)
        for end in (h, t):
            for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                verts.append(end + side * r * sx + up * r * sy)
        faces += [(base + a, base + b, base + c, base + e) for a, b, c, e in
                  ((0, 1, 2, 3), (7, 6, 5, 4), (0, 4, 5, 1), (1, 5, 6, 2), (2, 6, 7, 3), (3, 7, 4, 0))]
        groups.append((names[canonical], base, names.get(parent)))
    mesh = bpy.data.meshes.new("Body")
    mesh.from_pydata([tuple(v) for v in verts], [], faces)
    mesh.update()
    body = bpy.data.objects.new("Body", mesh)
    bpy.context.scene.collection.objects.link(body)
    for bone_name, base, parent_name in groups:
        g = body.vertex_groups.get(bone_name) or body.vertex_groups.new(name=bone_name)
        g.add(list(range(base + 4, base + 8)), 1.0, "REPLACE")
        if parent_name:
            g.add(list(range(base, base + 4)), 0.5, "REPLACE")
            pg = body.vertex_groups.get(parent_name) or body.vertex_groups.new(name=parent_name)
            pg.add(list(range(base, base + 4)), 0.5, "REPLACE")
        else:
            g.add(list(range(base, base + 4)), 1.0, "REPLACE")
    body.parent = arm
    mod = body.modifiers.new("Armature", "ARMATURE")
    mod.object = arm
    bpy.ops.export_scene.gltf(filepath=out_path, export_format="GLB", export_animations=False)
    print("wrote", out_path)


for style in ("mixamo", "rigify", "vrm"):
    build(BONES, os.path.join(out_dir, f"{style}_humanoid.glb"), style)
TAIL = [("tail_base", None, (0, 0, 0.5), (0, 0.2, 0.5)), ("tail_mid", "tail_base", (0, 0.2, 0.5), (0, 0.4, 0.5)),
        ("tail_end", "tail_mid", (0, 0.4, 0.5), (0, 0.6, 0.5)), ("tail_tip", "tail_end", (0, 0.6, 0.5), (0, 0.7, 0.5))]
build(TAIL, os.path.join(out_dir, "tail.glb"), None)
