"""Reads every VMD Pirouette wrote into a folder with two independent readers, pypmxvmd and
mmd-bone-tools, and checks each against the keys as the writer held them (NAME.keys.json, written
by examples/vmd_fixtures.rs): the same bone names, frame numbers, translations, rotations,
interpolation bytes and IK switches, in the same order. Names must fit 15 bytes of Shift-JIS.

Usage: python tests/mmd/check_vmd.py DIR
"""

import glob
import json
import math
import os
import struct
import sys

import pypmxvmd
from mmd_bone_tools import vmd as mbt_vmd


def f32(x):
    return struct.unpack("<f", struct.pack("<f", x))[0]


def quat_close(a, b, tol_rad):
    # a, b as (x, y, z, w), normalised here (f32 quaternions are off unit length by ~1e-7); a
    # quaternion and its negation are one rotation.
    norm = math.sqrt(sum(p * p for p in a) * sum(q * q for q in b))
    dot = abs(sum(p * q for p, q in zip(a, b))) / norm
    return 2.0 * math.acos(min(dot, 1.0)) < tol_rad


def euler_to_quat(euler):
    # pypmxvmd's own conversion back (its Euler angles are XYZ roll/pitch/yaw, degrees).
    w, x, y, z = pypmxvmd.VmdParser()._euler_to_quaternion(euler)
    return (x, y, z, w)


def euler_tolerance_rad(euler):
    # pypmxvmd hands rotations back as Euler angles, and near its gimbal lock (pitch ±90°, which
    # a dancer turned a quarter round meets) the split into roll and yaw magnifies the f32
    # quaternion's rounding (~1.2e-7) by 1 / cos(pitch): allow that, and 1e-5 rad elsewhere.
    cos_pitch = abs(math.cos(math.radians(euler[1])))
    return max(1e-5, 3e-7 / max(cos_pitch, 1e-4))


def check(vmd_path, keys):
    failures = []
    want = keys["bones"]

    def fail(msg):
        if len(failures) < 10:
            failures.append(msg)

    for k in want:
        if len(k["name"].encode("cp932")) > 15:
            fail(f"name {k['name']} is longer than 15 bytes of Shift-JIS")

    # mmd-bone-tools: raw values.
    m = mbt_vmd.load_vmd(vmd_path)
    if m.model_name != keys["model_name"]:
        fail(f"mmd-bone-tools: model name {m.model_name!r} != {keys['model_name']!r}")
    if len(m.bones) != len(want):
        fail(f"mmd-bone-tools: {len(m.bones)} bone keys, wrote {len(want)}")
    for i, (got, k) in enumerate(zip(m.bones, want)):
        if got.name != k["name"] or got.frame != k["frame"]:
            fail(f"mmd-bone-tools key {i}: {got.name}@{got.frame} != {k['name']}@{k['frame']}")
        if tuple(got.position) != tuple(f32(v) for v in k["translation"]):
            fail(f"mmd-bone-tools key {i} ({k['name']}): translation {got.position}")
        if tuple(got.rotation) != tuple(f32(v) for v in k["rotation"]):
            fail(f"mmd-bone-tools key {i} ({k['name']}): rotation {got.rotation}")
        if list(got.interpolation) != k["interpolation"]:
            fail(f"mmd-bone-tools key {i} ({k['name']}): interpolation bytes differ")
    ik_got = [
        (f.frame, f.visible, [(s.name, s.enabled) for s in f.states]) for f in (m.ik or [])
    ]
    ik_want = [(s["frame"], s["visible"], [tuple(b) for b in s["bones"]]) for s in keys["ik"]]
    if ik_got != ik_want:
        fail(f"mmd-bone-tools: IK switches {ik_got} != {ik_want}")

    # pypmxvmd: rotations as Euler degrees, interpolation as 16 control-point values.
    p = pypmxvmd.load_vmd(vmd_path)
    if p.header.model_name != keys["model_name"]:
        fail(f"pypmxvmd: model name {p.header.model_name!r} != {keys['model_name']!r}")
    if len(p.bone_frames) != len(want):
        fail(f"pypmxvmd: {len(p.bone_frames)} bone keys, wrote {len(want)}")
    for i, (got, k) in enumerate(zip(p.bone_frames, want)):
        if got.bone_name != k["name"] or got.frame_number != k["frame"]:
            fail(f"pypmxvmd key {i}: {got.bone_name}@{got.frame_number} != {k['name']}@{k['frame']}")
        if [float(v) for v in got.position] != [f32(v) for v in k["translation"]]:
            fail(f"pypmxvmd key {i} ({k['name']}): translation {got.position}")
        if not quat_close(euler_to_quat(got.rotation), [f32(v) for v in k["rotation"]],
                          euler_tolerance_rad(got.rotation)):
            fail(f"pypmxvmd key {i} ({k['name']}): rotation {got.rotation} (Euler degrees)")
        b = k["interpolation"]
        # Control points in pypmxvmd's order: X (x1 y1 x2 y2), Y, Z, rotation.
        expected = []
        for c in range(4):
            expected += [b[c], b[4 + c], b[8 + c], b[12 + c]]
        if list(got.interpolation) != expected:
            fail(f"pypmxvmd key {i} ({k['name']}): curves {got.interpolation} != {expected}")
        if got.physics_disabled:
            fail(f"pypmxvmd key {i} ({k['name']}): reads the physics switch as off")
    ik_got = [
        (f.frame_number, f.display, [(b.bone_name, b.ik_enabled) for b in f.ik_bones])
        for f in p.ik_frames
    ]
    if ik_got != ik_want:
        fail(f"pypmxvmd: IK switches {ik_got} != {ik_want}")
    return failures


def main():
    folder = sys.argv[1]
    files = sorted(glob.glob(os.path.join(folder, "*.keys.json")))
    if not files:
        sys.exit(f"{folder}: no *.keys.json files (run examples/vmd_fixtures first)")
    passed = failed = 0
    for keys_path in files:
        vmd_path = keys_path[: -len(".keys.json")] + ".vmd"
        with open(keys_path, encoding="utf-8") as f:
            keys = json.load(f)
        failures = check(vmd_path, keys)
        name = os.path.basename(vmd_path)
        if failures:
            failed += 1
            print(f"FAIL {name}:")
            for msg in failures:
                print(f"  {msg}")
        else:
            passed += 1
            print(f"ok   {name}: {len(keys['bones'])} keys read alike by pypmxvmd and mmd-bone-tools")
    print(f"{passed} passed, {failed} failed")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
