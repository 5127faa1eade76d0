#!/usr/bin/env python3
"""Reads a BVH export back with an independent parser and checks it against the JSON export.

Pirouette's own BVH reader (`export::bvh::parse`) is tested against its writer in
`tests/export.rs`; a mistake made the same way in both would pass there. This check reads the file
with bvhio (a maintained Python BVH package, pinned in `requirements.txt` beside this file),
computes every joint's world position at every frame with bvhio's own forward kinematics, and
compares them with the joint positions of `pirouette export … -o DANCE.json` of the same dance.

Usage, from the crate root, after the release build:

    python3 -m venv target/bvhio-venv
    target/bvhio-venv/bin/pip install --quiet -r tests/bvh/requirements.txt
    for ext in bvh json; do
        target/release/pirouette export songs/waltz_34.mid --fps 15 -o target/waltz.$ext
    done
    target/bvhio-venv/bin/python tests/bvh/check_bvhio.py target/waltz.bvh target/waltz.json

It exits with status 1 and says which joint at which frame when the two differ by more than
`--tolerance-m` (1 mm by default), or when the files disagree on the joints, the frame count or the
frame rate. Touch it when the BVH writer's conventions change (units: centimetres in the BVH,
metres in the JSON).
"""

import argparse
import json
import math
import sys

import bvhio

CM_PER_M = 100.0


def bvh_positions(path):
    """Joint names in file order, frame time, and per frame every joint's world position (metres)."""
    container = bvhio.readAsBvh(path)
    root = bvhio.readAsHierarchy(path)
    joints = [joint for joint, _index, _depth in root.layout()]
    frames = []
    for frame in range(container.FrameCount):
        root.loadPose(frame, recursive=True)
        frames.append([tuple(c / CM_PER_M for c in joint.PositionWorld) for joint in joints])
    return [joint.Name for joint in joints], container.FrameTime, frames


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("bvh", help="a BVH export (centimetres)")
    parser.add_argument("json", help="the JSON export of the same dance (metres)")
    parser.add_argument("--tolerance-m", type=float, default=1e-3, help="largest distance allowed")
    args = parser.parse_args()

    with open(args.json) as f:
        ours = json.load(f)
    names, frame_time_s, frames = bvh_positions(args.bvh)

    problems = []
    if names != ours["joints"]:
        problems.append(f"joints differ: BVH {names}, JSON {ours['joints']}")
    if len(frames) != len(ours["frames"]):
        problems.append(f"{len(frames)} BVH frames, {len(ours['frames'])} JSON frames")
    if abs(frame_time_s * ours["fps"] - 1.0) > 1e-6:
        problems.append(f"BVH frame time {frame_time_s} s, JSON {ours['fps']} fps")
    if problems:
        for p in problems:
            print(f"{args.bvh}: {p}", file=sys.stderr)
        return 1

    worst = (0.0, 0, "")
    for f, (theirs, mine) in enumerate(zip(frames, ours["frames"])):
        for name, p, q in zip(names, theirs, mine):
            d = math.dist(p, q)
            if d > worst[0]:
                worst = (d, f, name)
    distance_m, frame, joint = worst
    summary = (
        f"{len(frames)} frames of {len(names)} joints: bvhio's positions at most "
        f"{distance_m * 1e3:.4f} mm from the JSON export's (worst: {joint} at frame {frame})"
    )
    if distance_m > args.tolerance_m:
        print(f"{args.bvh}: {summary}, over {args.tolerance_m * 1e3} mm", file=sys.stderr)
        return 1
    print(f"{args.bvh}: {summary}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
