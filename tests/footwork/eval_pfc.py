#!/usr/bin/env python3
"""EDGE's PFC score (Stanford-TML/EDGE, eval/eval_pfc.py) run on Pirouette's JSON exports, and
the foot-skate ratio and foot travel of docs/design.md ("Metrics"), as references for
`pirouette score`.

`calc_physical_score` below is EDGE's function line for line, adapted only in its up axis (EDGE's
z, Pirouette's y) and in where the motions come from: Pirouette's JSON positions exports
(`pirouette export SONG.mid -o DANCE.json --fps 30`) instead of SMPL pickles, with EDGE's
foot_idx [7, 10, 8, 11] (SMPL's left ankle, left foot, right ankle, right foot) taken by name as
left_ankle, left_toe, right_ankle, right_toe, and the root (SMPL joint 0, the pelvis) as the
export's first joint. EDGE's random sampling of 1000 files is left out (it never applies here).

    python3 tests/footwork/eval_pfc.py DANCE.json...          # each file's PFC and EDGE's mean
    python3 tests/footwork/eval_pfc.py --fixtures DIR          # writes the synthetic motions and
                                                               # reference.json that tests/cli.rs
                                                               # checks `pirouette score` against
    python3 tests/footwork/eval_pfc.py --check BIN SONG DANCE.json [DANCE.bvh]
                                                               # `BIN score --json` of each dance
                                                               # against these references (CI)
"""
import argparse
import json
import os
import subprocess

import numpy as np

FEET = ["left_ankle", "left_toe", "right_ankle", "right_toe"]


def load(path):
    """A JSON positions export as EDGE's `full_pose` (frames × joints × 3) with the root first
    and then the four foot joints, so that EDGE's indices become 0 and 1, 2, 3, 4."""
    with open(path) as f:
        info = json.load(f)
    names = info["joints"]
    frames = np.array(info["frames"], dtype=np.float64)
    idx = [0] + [names.index(n) for n in FEET]
    return frames[:, idx, :]


def calc_physical_score(paths):
    scores = []
    names = []
    accelerations = []
    up_dir = 1  # y is up (EDGE: 2, z is up)
    flat_dirs = [i for i in range(3) if i != up_dir]
    DT = 1 / 30

    it = paths
    per_file = {}
    for pkl in it:
        joint3d = load(pkl)
        root_v = (joint3d[1:, 0, :] - joint3d[:-1, 0, :]) / DT  # root velocity (S-1, 3)
        root_a = (root_v[1:] - root_v[:-1]) / DT  # (S-2, 3) root accelerations
        # clamp the up-direction of root acceleration
        root_a[:, up_dir] = np.maximum(root_a[:, up_dir], 0)  # (S-2, 3)
        # l2 norm
        root_a = np.linalg.norm(root_a, axis=-1)  # (S-2,)
        scaling = root_a.max()
        root_a /= scaling

        foot_idx = [1, 2, 3, 4]  # EDGE's [7, 10, 8, 11] after load()
        feet = joint3d[:, foot_idx]  # foot positions (S, 4, 3)
        foot_v = np.linalg.norm(
            feet[2:, :, flat_dirs] - feet[1:-1, :, flat_dirs], axis=-1
        )  # (S-2, 4) horizontal velocity
        foot_mins = np.zeros((len(foot_v), 2))
        foot_mins[:, 0] = np.minimum(foot_v[:, 0], foot_v[:, 1])
        foot_mins[:, 1] = np.minimum(foot_v[:, 2], foot_v[:, 3])

        foot_loss = (
            foot_mins[:, 0] * foot_mins[:, 1] * root_a
        )  # min leftv * min rightv * root_a (S-2,)
        foot_loss = foot_loss.mean()
        scores.append(foot_loss)
        names.append(pkl)
        accelerations.append(foot_mins[:, 0].mean())
        per_file[os.path.basename(pkl)] = foot_loss * 10000

    out = np.mean(scores) * 10000
    return out, per_file


NEAR_FLOOR_M = 0.03
SKATE_SPEED_M_S = 0.05
CONTACTS = ["left_ankle", "left_heel", "left_toe", "left_toe_end",
            "right_ankle", "right_heel", "right_toe", "right_toe_end"]


def load_joints(path, wanted):
    """The frame rate and the positions (frames × joints × 3) of the joints of `wanted` that the
    JSON export at `path` has."""
    with open(path) as f:
        info = json.load(f)
    names = info["joints"]
    frames = np.array(info["frames"], dtype=np.float64)
    return info["fps"], frames[:, [names.index(n) for n in wanted if n in names], :]


def skate_ratio(path):
    """Of the (frame, foot joint) pairs within 3 cm of the floor, the share moving faster than
    5 cm/s horizontally to the next frame; None when none is near the floor."""
    fps, feet = load_joints(path, CONTACTS)
    near = feet[:-1, :, 1] <= NEAR_FLOOR_M
    speed = np.linalg.norm(feet[1:, :, [0, 2]] - feet[:-1, :, [0, 2]], axis=-1) * fps
    if not near.any():
        return None
    return float((speed[near] > SKATE_SPEED_M_S).mean())


def foot_travel(path):
    """The horizontal path length of both ankles, summed, per minute."""
    fps, ankles = load_joints(path, ["left_ankle", "right_ankle"])
    path_m = np.linalg.norm(ankles[1:, :, [0, 2]] - ankles[:-1, :, [0, 2]], axis=-1).sum()
    return float(path_m / ((len(ankles) - 1) / fps / 60))


def check(binary, song, dances):
    """`binary score --json` of each dance against the references computed from the first
    (a 30 fps JSON export; the others the same dance in other formats)."""
    reference = dances[0]
    _, per_file = calc_physical_score([reference])
    expected = {
        "pfc": per_file[os.path.basename(reference)],
        "foot_skate_ratio": skate_ratio(reference),
        "foot_travel_m_per_min": foot_travel(reference),
    }
    # The JSON export is read as written; a BVH export's positions come from its rotations,
    # rounded in the file, so its figures agree less closely.
    failed = False
    for dance in dances:
        out = subprocess.run([binary, "score", dance, song, "--json"], check=True,
                             capture_output=True, text=True).stdout
        got = json.loads(out)
        loose = not dance.endswith(".json")
        for key, want in expected.items():
            have = got[key]
            tolerance = (2e-2 if loose else 1e-4) * abs(want) + (1e-3 if loose else 1e-6)
            ok = have is not None and abs(have - want) <= tolerance
            failed |= not ok
            print(f"{os.path.basename(dance)}: {key} {have} (reference {want}){'' if ok else '  FAILED'}")
    if failed:
        raise SystemExit("pirouette score differs from the reference")


def write(path, names, frames):
    """A motion in Pirouette's JSON positions format (6 decimals, as its exporter writes)."""
    rows = ",\n".join(
        "[" + ",".join("[" + ",".join(f"{v:.6f}" for v in p) + "]" for p in frame) + "]"
        for frame in frames
    )
    with open(path, "w") as f:
        f.write('{"fps":30,"joints":' + json.dumps(names) + ',"frames":[\n' + rows + "\n]}\n")


def fixtures(directory):
    """Synthetic motions whose PFC is far from 0: both feet sliding while the root accelerates."""
    rng = np.random.default_rng(21)
    names = ["hips"] + FEET
    t = np.arange(150) / 30.0
    motions = {}
    # A root on a random walk with sliding, wobbling feet.
    root = np.cumsum(rng.normal(0, 0.01, (150, 3)), axis=0) + [0, 0.9, 0]
    feet = [root + [dx, -0.85 + 0.02 * np.sin(3 * t + k)[0], 0.05 * k] for k, dx in enumerate([0.1, 0.1, -0.1, -0.1])]
    feet = [f + rng.normal(0, 0.004, (150, 3)) for f in feet]
    motions["random_walk.json"] = np.stack([root] + feet, axis=1)
    # Jumping in place with the feet shuffling sideways.
    h = np.maximum(0, np.sin(2 * np.pi * 1.5 * t)) * 0.1
    root = np.stack([0.05 * np.sin(2 * t), 0.9 + h, 0.02 * t], axis=1)
    feet = []
    for k, dx in enumerate([0.1, 0.1, -0.1, -0.1]):
        shuffle = 0.04 * np.sin(2 * np.pi * 1.5 * t + (0.0 if dx > 0 else np.pi))
        feet.append(np.stack([dx + shuffle, h + 0.01 * k, 0.08 * (k % 2) + 0.02 * t], axis=1))
    motions["jumping_shuffle.json"] = np.stack([root] + feet, axis=1)
    # A circle: the root turns round at a steady speed, the feet follow it a little behind.
    a = 0.8 * t
    root = np.stack([0.5 * np.cos(a), np.full_like(t, 0.9), 0.5 * np.sin(a)], axis=1)
    feet = []
    for k, lag in enumerate([0.1, 0.15, 0.2, 0.25]):
        r = 0.5 + (0.1 if k < 2 else -0.1)
        feet.append(np.stack([r * np.cos(a - lag), np.full_like(t, 0.05 * (k % 2)), r * np.sin(a - lag)], axis=1))
    motions["circle.json"] = np.stack([root] + feet, axis=1)
    os.makedirs(directory, exist_ok=True)
    paths = []
    for name, frames in motions.items():
        path = os.path.join(directory, name)
        write(path, names, frames)
        paths.append(path)
    mean, per_file = calc_physical_score(paths)
    with open(os.path.join(directory, "reference.json"), "w") as f:
        reference = {
            name: {"pfc": pfc, "foot_skate_ratio": skate_ratio(os.path.join(directory, name)),
                   "foot_travel_m_per_min": foot_travel(os.path.join(directory, name))}
            for name, pfc in per_file.items()
        }
        json.dump({"source": "tests/footwork/eval_pfc.py", "mean_pfc": mean, "files": reference}, f,
                  indent=1)
        f.write("\n")
    return mean, per_file


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("dances", nargs="*", help="JSON positions exports at 30 fps")
    parser.add_argument("--fixtures", help="write the synthetic motions and reference.json here")
    parser.add_argument("--check", nargs=2, metavar=("BIN", "SONG"),
                        help="check BIN's `score --json` of the dances (the first a 30 fps JSON)")
    opt = parser.parse_args()
    if opt.check:
        check(opt.check[0], opt.check[1], opt.dances)
        return
    if opt.fixtures:
        mean, per_file = fixtures(opt.fixtures)
    else:
        if not opt.dances:
            parser.error("give JSON exports or --fixtures DIR")
        mean, per_file = calc_physical_score(opt.dances)
    for name, score in per_file.items():
        print(f"{name}: PFC {score:.6f}")
    print(f"mean PFC {mean:.6f}")


if __name__ == "__main__":
    main()
