#!/usr/bin/env python3
"""Pirouette's MIDI analysis beside symusic (C++) and pretty_midi, on the same file, in one run.

Each side loads the 30-minute benchmark song (`target/bench/long.mid`, written by
`examples/make_long_song.rs`) and extracts beats and note onsets in seconds, RUNS times; the table
gives the median of each and its ratio to ours:

- pirouette: `load_score` (read, parse, tempo map, beat grid, onsets), timed inside the release
  build of `examples/make_long_song.rs --time` (no process start-up in the figure), and the same
  plus building the `analyze --json` document;
- symusic: `Score(path)` in ticks, `.to("second")`, `get_beats()`, unique note starts; and
  `Score(path, ttype="second")` read straight into seconds;
- pretty_midi: `PrettyMIDI(path)`, `get_beats()`, `get_onsets()`.

Usage: `python3 benches/compare_midi.py [--runs 50] [--pretty-runs 5] [--path FILE]`, from the
crate root. Installs symusic and pretty_midi with pip when they are missing, and builds the example
with cargo. Timings are wall-clock on whatever else the machine is doing: run it on a quiet
machine, and compare figures from one run only.
"""

import argparse
import importlib
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "target" / "release" / "examples" / "make_long_song"
DEFAULT_PATH = ROOT / "target" / "bench" / "long.mid"


def ensure_modules():
    """Imports symusic, pretty_midi and numpy, installing them with pip if missing."""
    missing = []
    for name in ("symusic", "pretty_midi", "numpy"):
        try:
            importlib.import_module(name)
        except ImportError:
            missing.append(name)
    if missing:
        print(f"installing {' '.join(missing)} with pip ...", file=sys.stderr)
        subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", *missing], check=True)
    return [importlib.import_module(n) for n in ("symusic", "pretty_midi", "numpy")]


def build_and_make_song(path):
    """Builds the example in release mode and writes the long song to `path`."""
    subprocess.run(
        ["cargo", "build", "--quiet", "--release", "--example", "make_long_song"],
        cwd=ROOT,
        check=True,
    )
    subprocess.run([str(EXAMPLE), str(path)], cwd=ROOT, check=True, stdout=subprocess.DEVNULL)


def time_median_ms(work, runs):
    """Runs `work()` once to warm up, then `runs` times; median wall time in ms and its result."""
    result = work()
    samples = []
    for _ in range(runs):
        start = time.perf_counter()
        result = work()
        samples.append((time.perf_counter() - start) * 1e3)
    return statistics.median(samples), result


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=50, help="timed runs per library")
    parser.add_argument("--pretty-runs", type=int, default=5, help="timed runs of pretty_midi")
    parser.add_argument("--path", type=Path, default=DEFAULT_PATH, help="MIDI file to analyse")
    parser.add_argument("--no-build", action="store_true", help="use the file and build as they are")
    args = parser.parse_args()

    symusic, pretty_midi, np = ensure_modules()
    if not args.no_build:
        build_and_make_song(args.path)
    path = str(args.path)

    def symusic_ticks():
        score = symusic.Score(path)
        seconds = score.to("second")
        beats = seconds.get_beats()
        starts = [t.notes.numpy()["time"] for t in seconds.tracks if len(t.notes)]
        onsets = np.unique(np.concatenate(starts))
        return len(beats), len(onsets), score.note_num()

    def symusic_seconds():
        score = symusic.Score(path, ttype="second")
        beats = score.get_beats()
        starts = [t.notes.numpy()["time"] for t in score.tracks if len(t.notes)]
        onsets = np.unique(np.concatenate(starts))
        return len(beats), len(onsets), score.note_num()

    def pretty():
        midi = pretty_midi.PrettyMIDI(path)
        beats = midi.get_beats()
        onsets = midi.get_onsets()  # every note start, repeats kept
        return len(beats), len(np.unique(onsets)), len(onsets)

    ours = subprocess.run(
        [str(EXAMPLE), "--time", str(args.runs), path],
        cwd=ROOT,
        check=True,
        capture_output=True,
        text=True,
    )
    ours = json.loads(ours.stdout)
    rows = [
        ("pirouette load_score", ours["median_ms"], (ours["beats"], ours["onsets"], ours["notes"])),
        ("pirouette load_score + analysis_json", ours["json_median_ms"], None),
    ]
    ms, counts = time_median_ms(symusic_ticks, args.runs)
    rows.append(("symusic Score (ticks) + to(second)", ms, counts))
    ms, counts = time_median_ms(symusic_seconds, args.runs)
    rows.append(("symusic Score(ttype=second)", ms, counts))
    ms, counts = time_median_ms(pretty, args.pretty_runs)
    rows.append(("pretty_midi PrettyMIDI", ms, counts))

    base = ours["median_ms"]
    print(f"file: {path} ({ours['end_time_s']:.0f} s, {ours['notes']} notes)")
    print(f"median of {args.runs} runs ({args.pretty_runs} for pretty_midi), load + beats + onsets\n")
    print(f"{'':40} {'ms':>10} {'÷ pirouette':>12}  beats/onsets/notes")
    for name, ms, counts in rows:
        shown = "/".join(str(c) for c in counts) if counts else ""
        print(f"{name:40} {ms:10.3f} {ms / base:11.2f}×  {shown}")

    symusic_best = min(rows[2][1], rows[3][1])
    pretty_ms = rows[4][1]
    print()
    print(f"vs symusic (faster variant): {symusic_best / base:.2f}× "
          f"({'at least as fast' if base <= symusic_best else 'SLOWER'}; goal ≥ 1×)")
    print(f"vs pretty_midi: {pretty_ms / base:.0f}× "
          f"({'met' if pretty_ms / base >= 300 else 'NOT met'}; goal ≥ 300×)")


if __name__ == "__main__":
    main()
