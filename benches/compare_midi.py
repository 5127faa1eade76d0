#!/usr/bin/env python3
"""Pirouette's MIDI analysis beside symusic (C++) and pretty_midi, on the same files, in one run.

Pinned versions (installed with pip when missing or different): symusic 0.6.0,
pretty_midi 0.2.11.post0 (with mido 1.3.3), numpy 2.4.6. Figures from other versions are not
comparable.

The work timed is the same on every side: from the file's path to its beat times in seconds
(strictly before the last note ends, as ours are defined), its sorted distinct note-on times
(onsets) in seconds and its note count:

- pirouette: `load_score` (read, parse, tempo map, beat grid, onsets), then the three results
  read, timed inside the release build of `examples/make_long_song.rs --time` (no process
  start-up in the figure);
- symusic: `Score(path, ttype="second")`, `get_beats()` cut at the last note's end, the distinct
  note starts, `note_num()`; and the same read in ticks then converted with `.to("second")`;
- pretty_midi: `PrettyMIDI(path)`, `get_beats()` cut at the last note's end, the distinct note
  starts, the note count.

Each side runs once to warm up, then RUNS times on the 30-minute benchmark song
(`target/bench/long.mid`, written by `examples/make_long_song.rs`); the table gives the median
and its ratio to ours. Before any timing, the beat, onset and note counts of every side must agree
on every file: the benchmark song, `tests/data/midi/*.mid` and `songs/*.mid` (ours from
`pirouette analyze --json`), except where a library reads a file differently by design
(`KNOWN_DIFFERENCES`, checked just as exactly); the script stops with the differing counts
otherwise.

Usage: `python3 benches/compare_midi.py [--runs 50] [--pretty-runs 5] [--path FILE]`, from the
crate root. Builds the example and the CLI with cargo. Timings are wall-clock on whatever else
the machine is doing: run it on a quiet machine, and compare figures from one run only.
"""

import argparse
import importlib
import importlib.metadata
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "target" / "release" / "examples" / "make_long_song"
CLI = ROOT / "target" / "release" / "pirouette"
DEFAULT_PATH = ROOT / "target" / "bench" / "long.mid"
# The versions every figure is taken with (pip distribution names).
PINS = {"symusic": "0.6.0", "pretty_midi": "0.2.11.post0", "mido": "1.3.3", "numpy": "2.4.6"}
# Where the files whose counts are checked live, besides the benchmark song.
CHECKED_DIRS = [ROOT / "tests" / "data" / "midi", ROOT / "songs"]


def installed_version(name):
    """The installed version of distribution `name`, or None."""
    try:
        return importlib.metadata.version(name)
    except importlib.metadata.PackageNotFoundError:
        return None


def ensure_modules():
    """Imports symusic, pretty_midi and numpy at the pinned versions, installing them if needed."""
    wrong = [f"{n}=={v}" for n, v in PINS.items() if installed_version(n) != v]
    if wrong:
        print(f"installing {' '.join(wrong)} with pip ...", file=sys.stderr)
        subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", *wrong], check=True)
        importlib.invalidate_caches()
    still = {n: installed_version(n) for n, v in PINS.items() if installed_version(n) != v}
    if still:
        sys.exit(f"wrong versions installed: {still}; pinned: {PINS}")
    return [importlib.import_module(n) for n in ("symusic", "pretty_midi", "numpy")]


def build(path):
    """Builds the example and the CLI in release mode and writes the long song to `path`."""
    subprocess.run(
        ["cargo", "build", "--quiet", "--release", "--example", "make_long_song", "--bin",
         "pirouette"],
        cwd=ROOT,
        check=True,
    )
    subprocess.run([str(EXAMPLE), str(path)], cwd=ROOT, check=True, stdout=subprocess.DEVNULL)


def time_median_ms(work, path, runs):
    """Runs `work(path)` once to warm up, then `runs` times; median wall time in ms and result."""
    result = work(path)
    samples = []
    for _ in range(runs):
        start = time.perf_counter()
        result = work(path)
        samples.append((time.perf_counter() - start) * 1e3)
    return statistics.median(samples), result


def sides(symusic, pretty_midi, np):
    """The competing analyses, each `path -> (beats, onsets, notes)`, by row name.

    Beats count as ours do: strictly before the end of the last note, less 1 µs for the rounding
    of another library's seconds (pretty_midi goes on to its end time, symusic to its last event).
    """

    def counts(beats, starts, ends, notes):
        if not starts:
            return 0, 0, notes
        last_end = np.concatenate(ends).max() - 1e-6
        beats = int(np.count_nonzero(np.asarray(beats) < last_end))
        return beats, len(np.unique(np.concatenate(starts))), notes

    def symusic_counts(score):
        tracks = [t.notes.numpy() for t in score.tracks if len(t.notes)]
        starts = [n["time"] for n in tracks]
        ends = [n["time"] + n["duration"] for n in tracks]
        return counts(score.get_beats(), starts, ends, score.note_num())

    def symusic_seconds(path):
        return symusic_counts(symusic.Score(path, ttype="second"))

    def symusic_ticks(path):
        return symusic_counts(symusic.Score(path).to("second"))

    def pretty(path):
        midi = pretty_midi.PrettyMIDI(path)
        notes = [n for i in midi.instruments for n in i.notes]
        starts = [np.array([n.start for n in notes])] if notes else []
        ends = [np.array([n.end for n in notes])] if notes else []
        return counts(midi.get_beats(), starts, ends, len(notes))

    return {
        "symusic Score(ttype=second)": symusic_seconds,
        "symusic Score (ticks) + to(second)": symusic_ticks,
        "pretty_midi PrettyMIDI": pretty,
    }


# Where another library reads a file differently by design: (file name, row) -> its counts, and
# why. Checked exactly like the others, so a change on either side still stops the script.
KNOWN_DIFFERENCES = {
    ("music21_test16.mid", "pretty_midi PrettyMIDI"): (
        (3, 2, 2),
        "pretty_midi drops the zero-length note (on and off at tick 240) that we and symusic keep",
    ),
}


def our_counts(path):
    """Beats, onsets and notes of `path` as `pirouette analyze --json` gives them."""
    out = subprocess.run(
        [str(CLI), "analyze", "--json", str(path)], cwd=ROOT, check=True, capture_output=True,
        text=True,
    )
    analysis = json.loads(out.stdout)
    return len(analysis["beats_s"]), len(analysis["onsets_s"]), analysis["notes"]


def check_counts(paths, others):
    """Stops the script unless every side gives our beat, onset and note counts on every file."""
    mismatches = []
    for path in paths:
        ours = our_counts(path)
        for name, work in others.items():
            theirs = tuple(work(str(path)))
            expected, _why = KNOWN_DIFFERENCES.get((path.name, name), (ours, None))
            if theirs != expected:
                mismatches.append(f"{path}: {name} {theirs} vs pirouette {ours}")
    if mismatches:
        sys.exit("beat/onset/note counts differ:\n  " + "\n  ".join(mismatches))
    print(f"beat, onset and note counts agree on {len(paths)} files "
          f"({', '.join(['pirouette', *others])})")
    for (name, row), (_, why) in KNOWN_DIFFERENCES.items():
        print(f"  except as expected: {name}, {row}: {why}")
    print()


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=50, help="timed runs per library")
    parser.add_argument("--pretty-runs", type=int, default=5, help="timed runs of pretty_midi")
    parser.add_argument("--path", type=Path, default=DEFAULT_PATH, help="MIDI file to time")
    parser.add_argument("--no-build", action="store_true", help="use the file and build as they are")
    args = parser.parse_args()

    symusic, pretty_midi, np = ensure_modules()
    if not args.no_build:
        build(args.path)
    path = str(args.path)
    others = sides(symusic, pretty_midi, np)
    checked = [args.path] + sorted(p for d in CHECKED_DIRS for p in d.glob("*.mid"))
    check_counts(checked, others)

    ours = subprocess.run(
        [str(EXAMPLE), "--time", str(args.runs), path],
        cwd=ROOT,
        check=True,
        capture_output=True,
        text=True,
    )
    ours = json.loads(ours.stdout)
    rows = [("pirouette load_score", ours["median_ms"], (ours["beats"], ours["onsets"], ours["notes"]))]
    for name, work in others.items():
        runs = args.pretty_runs if name.startswith("pretty_midi") else args.runs
        ms, counts = time_median_ms(work, path, runs)
        rows.append((name, ms, counts))
    for name, _, counts in rows[1:]:
        if tuple(counts) != rows[0][2]:
            sys.exit(f"{name} counted {counts} in the timed runs, pirouette {rows[0][2]}")

    base = ours["median_ms"]
    print(f"file: {path} ({ours['end_time_s']:.0f} s, {ours['notes']} notes)")
    print(f"median of {args.runs} runs ({args.pretty_runs} for pretty_midi): path -> beats, "
          f"distinct onsets, note count\n")
    print(f"{'':40} {'ms':>10} {'÷ pirouette':>12}  beats/onsets/notes")
    for name, ms, counts in rows:
        shown = "/".join(str(c) for c in counts)
        print(f"{name:40} {ms:10.3f} {ms / base:11.2f}×  {shown}")

    symusic_best = min(ms for name, ms, _ in rows if name.startswith("symusic"))
    pretty_ms = next(ms for name, ms, _ in rows if name.startswith("pretty_midi"))
    print()
    print(f"vs symusic (faster variant): {symusic_best / base:.2f}× "
          f"({'at least as fast' if base <= symusic_best else 'SLOWER'}; goal ≥ 1×)")
    print(f"vs pretty_midi: {pretty_ms / base:.0f}× "
          f"({'met' if pretty_ms / base >= 300 else 'NOT met'}; goal ≥ 300×)")


if __name__ == "__main__":
    main()
