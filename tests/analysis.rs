//! The MIDI analysis against the independent reference analyses (docs/design.md, *Analysis
//! definitions*; `tests/data/midi/reference/*.json`, `tests/data/midi/peer-midly/reference/*.json`),
//! damaged and hostile input, and `pirouette analyze --json` end to end.
//!
//! Touch this when a test file is added to `tests/data/midi/` (every file with a reference is
//! checked automatically) or the analysis gains a key. Never edit a reference to make a test pass.

use std::path::{Path, PathBuf};
use std::process::Command;

use pirouette::midi::{self, LoadScoreError};
use serde_json::Value;

/// Times must agree to this many seconds.
const TOLERANCE_S: f64 = 1e-6;

fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/midi")
}

/// Every `(midi file, reference json)` pair under `tests/data/midi` and `tests/data/midi/peer-midly`.
fn reference_pairs() -> Vec<(PathBuf, PathBuf)> {
    let mut pairs = Vec::new();
    for dir in [data_dir(), data_dir().join("peer-midly")] {
        let mut entries: Vec<PathBuf> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| matches!(p.extension().and_then(|e| e.to_str()), Some("mid" | "rmi")))
            .collect();
        entries.sort();
        for midi_path in entries {
            let stem = midi_path.file_stem().unwrap().to_str().unwrap().to_owned();
            let reference = dir.join("reference").join(format!("{stem}.json"));
            if reference.exists() {
                pairs.push((midi_path, reference));
            }
        }
    }
    pairs
}

/// Differences between `actual` and `expected`, as `key: what` lines (empty when they agree):
/// numbers within [`TOLERANCE_S`], integers and list lengths exactly, the same keys everywhere.
fn differences(actual: &Value, expected: &Value, at: &str, out: &mut Vec<String>) {
    match (actual, expected) {
        (Value::Object(a), Value::Object(e)) => {
            for key in e.keys().filter(|k| !a.contains_key(*k)) {
                out.push(format!("{at}.{key}: missing"));
            }
            for key in a.keys().filter(|k| !e.contains_key(*k)) {
                out.push(format!("{at}.{key}: not in the reference"));
            }
            for (key, e_value) in e {
                if let Some(a_value) = a.get(key) {
                    differences(a_value, e_value, &format!("{at}.{key}"), out);
                }
            }
        }
        (Value::Array(a), Value::Array(e)) => {
            if a.len() != e.len() {
                out.push(format!("{at}: {} items, reference {}", a.len(), e.len()));
            }
            for (i, (a_item, e_item)) in a.iter().zip(e).enumerate() {
                differences(a_item, e_item, &format!("{at}[{i}]"), out);
            }
        }
        (Value::Number(a), Value::Number(e)) => {
            if e.is_f64() || a.is_f64() {
                let (a, e) = (a.as_f64().unwrap(), e.as_f64().unwrap());
                if (a - e).abs() > TOLERANCE_S {
                    out.push(format!("{at}: {a}, reference {e}"));
                }
            } else if a != e {
                out.push(format!("{at}: {a}, reference {e}"));
            }
        }
        (a, e) if a == e => {}
        (a, e) => out.push(format!("{at}: {a}, reference {e}")),
    }
}

fn read_json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The reference files are all there (the copy of `shared/midi` is complete).
#[test]
fn every_reference_is_present() {
    let pairs = reference_pairs();
    assert_eq!(pairs.len(), 28, "{pairs:?}");
}

/// Every file with a reference analyses exactly as the reference says (times to 1e-6 s, counts
/// and list lengths exactly, every key).
#[test]
fn every_file_matches_its_reference() {
    let mut failures = Vec::new();
    for (midi_path, reference_path) in reference_pairs() {
        let score = match midi::load_score(&midi_path) {
            Ok(score) => score,
            Err(e) => {
                failures.push(format!("{e}"));
                continue;
            }
        };
        let mut diffs = Vec::new();
        differences(
            &score.analysis_json(),
            &read_json(&reference_path),
            "",
            &mut diffs,
        );
        if !diffs.is_empty() {
            let name = midi_path.file_name().unwrap().to_string_lossy();
            let shown: Vec<&String> = diffs.iter().take(8).collect();
            failures.push(format!("{name}: {} difference(s): {shown:?}", diffs.len()));
        }
    }
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

/// The damaged file (30 tracks declared, 3 present, the last cut short) reads partially and says
/// what it skipped; no panic, no hang.
#[test]
fn damaged_file_reads_partially() {
    let path = data_dir().join("peer-midly/PiDamaged.mid");
    match midi::load_score(&path) {
        Ok(score) => {
            assert!(!score.notes().is_empty());
            assert!(
                score.warnings().iter().any(|w| w.contains("cut short")),
                "{:?}",
                score.warnings()
            );
            assert!(score.end_time_s().is_finite());
        }
        Err(e) => assert!(e.to_string().contains("PiDamaged.mid"), "{e}"),
    }
}

fn error_for(bytes: &[u8], name: &str) -> LoadScoreError {
    match midi::parse_score(bytes, Path::new(name)) {
        Ok(_) => panic!("{name}: read without error"),
        Err(e) => e,
    }
}

/// An empty file, random bytes, a cut header, a header without its tracks and a missing file all
/// give one-line errors that start with the file's name.
#[test]
fn bad_input_errors_name_the_file() {
    let random: Vec<u8> = (0u32..4096)
        .map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8)
        .collect();
    let test01 = std::fs::read(data_dir().join("music21_test01.mid")).unwrap();
    let cases: Vec<(LoadScoreError, &str)> = vec![
        (
            error_for(&[], "songs/empty.mid"),
            "songs/empty.mid: not a MIDI file (the file is empty)",
        ),
        (
            error_for(&random, "noise.mid"),
            "noise.mid: not a MIDI file (no MThd header)",
        ),
        (
            error_for(&test01[..10], "cut.mid"),
            "cut.mid: truncated: the header needs 14 bytes",
        ),
        (
            error_for(&test01[..14], "bare.mid"),
            "bare.mid: truncated: the header declares 2 track(s)",
        ),
        (
            error_for(b"RIFF\x04\0\0\0WAVE", "sound.rmi"),
            "sound.rmi: not a MIDI file (a RIFF file, but not RMID",
        ),
    ];
    for (error, start) in &cases {
        let message = error.to_string();
        assert!(message.starts_with(start), "{message}");
        assert!(!message.contains('\n'), "{message}");
    }
    let missing = midi::load_score(Path::new("no/such/song.mid")).unwrap_err();
    assert!(
        missing
            .to_string()
            .starts_with("no/such/song.mid: cannot read: "),
        "{missing}"
    );
}

/// Every prefix of a real file, and the file with any one byte changed, reads or fails cleanly.
#[test]
fn cut_and_corrupted_files_never_panic() {
    for name in [
        "music21_test01.mid",
        "music21_test14.mid",
        "peer-midly/SysExTest.mid",
    ] {
        let bytes = std::fs::read(data_dir().join(name)).unwrap();
        for len in 0..=bytes.len() {
            if let Err(e) = midi::parse_score(&bytes[..len], Path::new(name)) {
                assert!(e.to_string().starts_with(name), "{e}");
            }
        }
        for i in 0..bytes.len() {
            for value in [0x00, 0x7F, 0x80, 0xFF] {
                let mut corrupt = bytes.clone();
                corrupt[i] = value;
                let _ = midi::parse_score(&corrupt, Path::new(name));
            }
        }
    }
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(200))]

    /// Random bytes behind a valid header and track chunk read or fail cleanly, never panic.
    #[test]
    fn random_tracks_never_panic(body in proptest::collection::vec(proptest::prelude::any::<u8>(), 0..600), tpb in 1u16..1000) {
        let mut bytes = b"MThd\0\0\0\x06\0\x01\0\x02".to_vec();
        bytes.extend(tpb.to_be_bytes());
        bytes.extend(b"MTrk");
        bytes.extend((body.len() as u32 + 7).to_be_bytes());
        bytes.extend(&body);
        if let Ok(score) = midi::parse_score(&bytes, Path::new("fuzz.mid")) {
            let json = score.analysis_json();
            proptest::prop_assert!(json["end_time_s"].as_f64().unwrap().is_finite());
            let _ = (score.bars(), score.beat_energy(), score.repeated_bars());
        }
    }
}

/// `pirouette analyze FILE --json` prints one JSON document equal to the reference.
#[test]
fn analyze_command_prints_the_reference_json() {
    let output = Command::new(env!("CARGO_BIN_EXE_pirouette"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["analyze", "tests/data/midi/music21_test01.mid", "--json"])
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let stdout = String::from_utf8(output.stdout).unwrap();
    assert_eq!(stdout.lines().count(), 1, "{stdout}");
    let actual: Value = serde_json::from_str(&stdout).unwrap();
    let mut diffs = Vec::new();
    differences(
        &actual,
        &read_json(&data_dir().join("reference/music21_test01.json")),
        "",
        &mut diffs,
    );
    assert!(diffs.is_empty(), "{diffs:?}");
}

/// `pirouette analyze` prints a readable summary, and a one-line error naming a missing file.
#[test]
fn analyze_command_summarises_and_fails_cleanly() {
    let run = |song: &str| {
        Command::new(env!("CARGO_BIN_EXE_pirouette"))
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .args(["analyze", song])
            .output()
            .unwrap()
    };
    let output = run("tests/data/midi/peer-midly/CrabRave.mid");
    assert!(output.status.success());
    let summary = String::from_utf8(output.stdout).unwrap();
    for part in [
        "format:",
        "126.0 BPM",
        "4/4",
        "224 in 56 bars",
        "6793",
        "drum notes:    1580",
        "kick 140",
        "repeated bars:",
    ] {
        assert!(summary.contains(part), "{part} missing from:\n{summary}");
    }
    let output = run("tests/data/midi/missing.mid");
    assert_eq!(output.status.code(), Some(1));
    let stderr = String::from_utf8(output.stderr).unwrap();
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(
        stderr.starts_with("error: tests/data/midi/missing.mid: cannot read: "),
        "{stderr}"
    );
}
