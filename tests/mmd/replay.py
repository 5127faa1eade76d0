"""Plays Pirouette's VMD exports on a reference MMD skeleton, independently of Pirouette's code,
and checks that the skeleton's joints stay within 1 cm RMS (2 cm at most) of the joints Pirouette
exported (NAME.json), with at most 40 % of frames keyed (a stepping dancer keys more often than
one on the spot).

The skeleton is either the bones of a PMX model read by pypmxvmd (`--pmx FILE` for the dance
called `pmx`) or the bones of NAME.rig.json (MMD's standard bones built from the rest pose). The
VMD is read by mmd-bone-tools (raw quaternions and interpolation bytes); each bone's keys are
interpolated as MMD does: the curve on a key shapes the segment ending at it, a cubic Bézier from
(0, 0) to (1, 1) with control points byte/127, solved for time by bisection; rotations by slerp
the short way, each translation axis on its own curve; values held before the first key and after
the last. Forward kinematics in MMD's frame: p = p_parent + R_parent (rest - rest_parent + t),
R = R_parent q. The leg IK must be switched off in the file (it is checked), so FK is all.
Pirouette's joints (metres, right-handed, facing +Z) map into MMD's frame as (x, y, -z) / 0.08.

Usage: python tests/mmd/replay.py DIR [--pmx FILE]
"""

import glob
import json
import math
import os
import sys

from mmd_bone_tools import vmd as mbt_vmd

METRES_PER_UNIT = 0.08


def bezier_progress(x1, y1, x2, y2, t):
    x1, y1, x2, y2 = x1 / 127.0, y1 / 127.0, x2 / 127.0, y2 / 127.0

    def coord(a, b, s):
        r = 1.0 - s
        return 3 * r * r * s * a + 3 * r * s * s * b + s * s * s

    lo, hi = 0.0, 1.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if coord(x1, x2, mid) < t:
            lo = mid
        else:
            hi = mid
    return coord(y1, y2, 0.5 * (lo + hi))


def qmul(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    )


def qrot(q, v):
    x, y, z, w = q
    p = qmul(qmul(q, (v[0], v[1], v[2], 0.0)), (-x, -y, -z, w))
    return p[:3]


def slerp(a, b, u):
    dot = sum(p * q for p, q in zip(a, b))
    if dot < 0:
        b, dot = tuple(-v for v in b), -dot
    if dot > 0.9999995:
        out = tuple(p + (q - p) * u for p, q in zip(a, b))
    else:
        theta = math.acos(min(dot, 1.0))
        sa, sb = math.sin((1 - u) * theta), math.sin(u * theta)
        out = tuple((p * sa + q * sb) / math.sin(theta) for p, q in zip(a, b))
    n = math.sqrt(sum(v * v for v in out))
    return tuple(v / n for v in out)


def sample(keys, frame):
    """Rotation and translation of one bone at `frame` from its keys sorted by frame."""
    if not keys:
        return (0.0, 0.0, 0.0, 1.0), (0.0, 0.0, 0.0)
    if frame <= keys[0].frame:
        return keys[0].rotation, keys[0].position
    for a, b in zip(keys, keys[1:]):
        if a.frame <= frame < b.frame:
            t = (frame - a.frame) / (b.frame - a.frame)
            ip = b.interpolation
            curve = lambda c: bezier_progress(ip[c], ip[4 + c], ip[8 + c], ip[12 + c], t)
            position = tuple(
                pa + (pb - pa) * curve(c) for c, (pa, pb) in enumerate(zip(a.position, b.position))
            )
            return slerp(a.rotation, b.rotation, curve(3)), position
    return keys[-1].rotation, keys[-1].position


def skeleton_from_pmx(path, rig):
    import pmx_io

    model = pmx_io.read(path)
    joint_of = {b["name"]: b["joint"] for b in rig["bones"]}
    return [
        {
            "name": b.name_jp,
            "parent": b.parent_index,
            "position": tuple(b.position),
            "joint": joint_of.get(b.name_jp),
        }
        for b in model.bones
    ]


def replay(bones, motion):
    """World positions of every bone at every frame, MMD units."""
    by_name = {}
    for k in motion.bones:
        by_name.setdefault(k.name, []).append(k)
    for keys in by_name.values():
        keys.sort(key=lambda k: k.frame)
    last = max(k.frame for k in motion.bones)
    order, seen = [], set()

    def visit(i):
        if i in seen:
            return
        p = bones[i]["parent"]
        if p >= 0:
            visit(p)
        seen.add(i)
        order.append(i)

    for i in range(len(bones)):
        visit(i)
    frames = []
    for f in range(last + 1):
        world = [None] * len(bones)
        pos = [None] * len(bones)
        for i in order:
            b = bones[i]
            q, t = sample(by_name.get(b["name"], []), f)
            p = b["parent"]
            if p < 0:
                pos[i] = tuple(r + d for r, d in zip(b["position"], t))
                world[i] = q
            else:
                offset = tuple(r - rp + d for r, rp, d in zip(b["position"], bones[p]["position"], t))
                pos[i] = tuple(a + c for a, c in zip(pos[p], qrot(world[p], offset)))
                world[i] = qmul(world[p], q)
        frames.append(pos)
    return frames


def check(name, bones, vmd_path, joints_path):
    motion = mbt_vmd.load_vmd(vmd_path)
    for switch in motion.ik or []:
        for s in switch.states:
            if s.enabled:
                return [f"IK bone {s.name} is switched on at frame {switch.frame}"]
    if not motion.ik:
        return ["the file has no IK switch: the leg IK is not turned off"]
    with open(joints_path, encoding="utf-8") as f:
        ours = json.load(f)
    index = {n: i for i, n in enumerate(ours["joints"])}
    frames = replay(bones, motion)
    pairs = [(i, index[b["joint"]]) for i, b in enumerate(bones) if b.get("joint") in index]
    total, count, worst, where = 0.0, 0, 0.0, None
    for f, ours_frame in enumerate(ours["frames"]):
        got = frames[min(f, len(frames) - 1)]
        for b, j in pairs:
            x, y, z = ours_frame[j]
            want = (x / METRES_PER_UNIT, y / METRES_PER_UNIT, -z / METRES_PER_UNIT)
            d = math.dist(got[b], want) * METRES_PER_UNIT
            total += d * d
            count += 1
            if d > worst:
                worst, where = d, (f, bones[b]["name"])
    rms = math.sqrt(total / max(count, 1))
    keyed_bones = len({k.name for k in motion.bones})
    fraction = len(motion.bones) / max(len(ours["frames"]) * keyed_bones, 1)
    print(
        f"{name}: {len(pairs)} joints over {len(ours['frames'])} frames: {1000 * rms:.2f} mm RMS, "
        f"{1000 * worst:.2f} mm at most (frame {where[0]}, {where[1]}); "
        f"{len(motion.bones)} keys on {keyed_bones} bones = {100 * fraction:.1f} % of frames"
    )
    failures = []
    if rms > 0.01:
        failures.append(f"RMS {1000 * rms:.2f} mm > 10 mm")
    if worst > 0.02:
        failures.append(f"largest distance {1000 * worst:.2f} mm > 20 mm")
    if fraction > 0.40:
        failures.append(f"{100 * fraction:.1f} % of frames keyed > 40 %")
    if len(pairs) < 20:
        failures.append(f"only {len(pairs)} bones compared")
    return failures


def main():
    folder = sys.argv[1]
    pmx = sys.argv[3] if len(sys.argv) > 3 and sys.argv[2] == "--pmx" else None
    passed = failed = 0
    runs = []
    for rig_path in sorted(glob.glob(os.path.join(folder, "*.rig.json"))):
        name = os.path.basename(rig_path)[: -len(".rig.json")]
        with open(rig_path, encoding="utf-8") as f:
            rig = json.load(f)
        runs.append((name, rig["bones"]))
    if pmx:
        with open(os.path.join(folder, "human_groove.rig.json"), encoding="utf-8") as f:
            rig = json.load(f)
        runs.append(("pmx", skeleton_from_pmx(pmx, rig)))
    for name, bones in runs:
        vmd_path = os.path.join(folder, f"{name}.vmd")
        if not os.path.exists(vmd_path):
            continue
        failures = check(name, bones, vmd_path, os.path.join(folder, f"{name}.json"))
        if failures:
            failed += 1
            print(f"FAIL {name}: " + "; ".join(failures))
        else:
            passed += 1
    print(f"{passed} passed, {failed} failed")
    sys.exit(1 if failed or not passed else 0)


if __name__ == "__main__":
    main()
