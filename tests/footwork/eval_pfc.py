#!/usr/bin/env python3
"""EDGE's PFC score (Stanford-TML/EDGE, eval/eval_pfc.py) run on Pirouette's JSON exports.

`calc_physical_score` below is EDGE's function line for line, adapted only in its up axis (EDGE's
z, Pirouette's y) and in where the motions come from: Pirouette's JSON positions exports
(`pirouette export SONG.mid -o DANCE.json --fps 30`) instead of SMPL pickles, with EDGE's
foot_idx [7, 10, 8, 11] (SMPL's left ankle, left foot, right ankle, right foot) taken by name as
left_ankle, left_toe, right_ankle, right_toe, and the root (SMPL joint 0, the pelvis) as the
export's first joint. EDGE's random sampling of 1000 files is left out (it never applies here).

    python3 tests/footwork/eval_pfc.py DANCE.json...          # each file's PFC and EDGE's mean
    python3 tests/footwork/eval_pfc.py --fixtures DIR          # writes the synthetic motions and
                                                               # reference.json that
                                                               # src/choreo/footmetrics/tests.rs
                                                               # checks the Rust PFC against
"""
import argparse
import json
import os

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
        json.dump({"source": "tests/footwork/eval_pfc.py", "mean": mean, "files": per_file}, f, indent=1)
        f.write("\n")
    return mean, per_file


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("dances", nargs="*", help="JSON positions exports at 30 fps")
    parser.add_argument("--fixtures", help="write the synthetic motions and reference.json here")
    opt = parser.parse_args()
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
