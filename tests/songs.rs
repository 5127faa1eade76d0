//! The bundled songs in `songs/`: each reads with the MIDI analysis, has the meter, tempo and
//! texture its name promises, a plausible length and repeated bars; and the committed files are
//! exactly what `examples/compose_songs.rs` composes now (so the generator is the source).
//!
//! Touch this when a song is added to `songs/` or a song's promise changes. If the generator is
//! changed on purpose, regenerate with `cargo run --example compose_songs -- songs/`.

use std::path::{Path, PathBuf};

use pirouette::midi::{self, DrumKind, Format, Score};

#[allow(dead_code)] // the example's `main` and `write_all` are not used here
#[path = "../examples/compose_songs.rs"]
mod compose_songs;

fn songs_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("songs")
}

/// Every `songs/*.mid`, sorted.
fn song_paths() -> Vec<PathBuf> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(songs_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().and_then(|e| e.to_str()) == Some("mid"))
        .collect();
    paths.sort();
    paths
}

fn load(name: &str) -> Score {
    midi::load_score(&songs_dir().join(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Whether every time signature of `score` is `numerator/denominator`.
fn only_meter(score: &Score, numerator: u8, denominator: u8) -> bool {
    score
        .time_signatures()
        .iter()
        .all(|s| s.numerator == numerator && s.denominator == denominator)
}

/// The first tempo of `score`, in quarter notes per minute.
fn first_bpm(score: &Score) -> f64 {
    score.tempo_map().changes()[0].bpm()
}

/// Every bundled song loads cleanly as a multi-track format-1 file, lasts 20–120 s and repeats
/// at least one earlier bar exactly.
#[test]
fn every_song_loads_with_a_plausible_length_and_repeats() {
    let paths = song_paths();
    assert!(
        paths.len() >= 5,
        "expected at least five songs, found {paths:?}"
    );
    for path in paths {
        let score = midi::load_score(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let name = path.display();
        assert!(
            score.warnings().is_empty(),
            "{name}: {:?}",
            score.warnings()
        );
        assert_eq!(score.format(), Format::Parallel, "{name}");
        assert!(score.tracks().len() >= 4, "{name}: conductor and 3+ parts");
        let length = score.end_time_s();
        assert!((20.0..=120.0).contains(&length), "{name} lasts {length} s");
        let repeats = score.repeated_bars().iter().flatten().count();
        assert!(repeats >= 1, "{name} repeats no bar");
    }
}

/// `groove_44.mid` is 4/4 at about 110 BPM with kick, snare, hi-hat, cymbal and tom notes on
/// channel 10.
#[test]
fn groove_is_four_four_with_a_full_drum_kit() {
    let score = load("groove_44.mid");
    assert!(only_meter(&score, 4, 4));
    assert_eq!(score.tempo_map().changes().len(), 1);
    assert!((first_bpm(&score) - 110.0).abs() < 0.5);
    assert!(score.drum_notes().count() > 100);
    let counts = score.drum_kind_counts();
    for kind in [
        DrumKind::Kick,
        DrumKind::Snare,
        DrumKind::HiHat,
        DrumKind::Cymbal,
        DrumKind::Tom,
    ] {
        let n = counts
            .iter()
            .find(|c| c.kind == kind)
            .map_or(0, |c| c.notes);
        assert!(n > 0, "no {} notes", kind.name());
    }
}

/// `waltz_34.mid` is 3/4 at 90–100 BPM: three beats to a bar, one quarter note each.
#[test]
fn waltz_is_three_four() {
    let score = load("waltz_34.mid");
    assert!(only_meter(&score, 3, 4));
    let bpm = first_bpm(&score);
    assert!((90.0..=100.0).contains(&bpm), "{bpm} BPM");
    let beats = score.beats_s();
    let downbeats = score.downbeats_s();
    assert!((downbeats[1] - downbeats[0] - 3.0 * (beats[1] - beats[0])).abs() < 1e-9);
    assert!((beats[1] - beats[0] - 60.0 / bpm).abs() < 1e-9);
}

/// `jig_68.mid` is compound 6/8: two dotted-quarter beats to a bar at 100–120 per minute.
#[test]
fn jig_is_compound_six_eight() {
    let score = load("jig_68.mid");
    assert!(only_meter(&score, 6, 8));
    assert!(score.time_signatures()[0].is_compound());
    let beats = score.beats_s();
    let downbeats = score.downbeats_s();
    let beat_s = beats[1] - beats[0];
    let dotted_quarters_per_minute = 60.0 / beat_s;
    assert!(
        (100.0..=120.0).contains(&dotted_quarters_per_minute),
        "{dotted_quarters_per_minute}"
    );
    assert!((downbeats[1] - downbeats[0] - 2.0 * beat_s).abs() < 1e-9);
    assert!((beat_s - 1.5 * 60.0 / first_bpm(&score)).abs() < 1e-9);
}

/// `tempo_ramp.mid` is 4/4 and changes tempo many times: from about 84 BPM up to about 132
/// (accelerando), then down again at the end (ritardando).
#[test]
fn tempo_ramp_speeds_up_then_slows_down() {
    let score = load("tempo_ramp.mid");
    assert!(only_meter(&score, 4, 4));
    let bpms: Vec<f64> = score
        .tempo_map()
        .changes()
        .iter()
        .map(|c| c.bpm())
        .collect();
    assert!(bpms.len() > 10, "{} tempo changes", bpms.len());
    let fastest = bpms.iter().copied().fold(0.0, f64::max);
    let peak = bpms.iter().position(|&b| b == fastest).unwrap();
    assert!((bpms[0] - 84.0).abs() < 0.5, "starts at {}", bpms[0]);
    assert!((fastest - 132.0).abs() < 0.5, "peaks at {fastest}");
    assert!(
        bpms[..=peak].windows(2).all(|w| w[1] >= w[0]),
        "accelerando"
    );
    assert!(bpms[peak..].windows(2).all(|w| w[1] <= w[0]), "ritardando");
    assert!(*bpms.last().unwrap() < 80.0);
}

/// `calm_and_loud.mid` is 4/4 and its second half is far more energetic than its first.
#[test]
fn calm_then_loud() {
    let score = load("calm_and_loud.mid");
    assert!(only_meter(&score, 4, 4));
    let energy = score.beat_energy();
    let half = energy.len() / 2;
    let mean = |e: &[f32]| e.iter().sum::<f32>() / e.len() as f32;
    let (calm, loud) = (mean(&energy[..half]), mean(&energy[half..]));
    assert!(loud > 4.0 * calm, "calm {calm}, loud {loud}");
    assert!(
        score
            .drum_notes()
            .all(|n| n.start_s >= score.end_time_s() / 2.0 - 1.0)
    );
}

/// The composer is deterministic and the committed `songs/*.mid` are exactly its output.
#[test]
fn committed_songs_match_the_generator() {
    let first = compose_songs::compose_all();
    assert_eq!(
        first,
        compose_songs::compose_all(),
        "composing twice differs"
    );
    for (name, bytes) in &first {
        let committed = std::fs::read(songs_dir().join(name)).unwrap();
        assert!(
            committed == *bytes,
            "songs/{name} differs from the generator: run `cargo run --example compose_songs -- songs/`"
        );
    }
    let mut names: Vec<PathBuf> = first.iter().map(|(n, _)| songs_dir().join(n)).collect();
    names.sort();
    assert_eq!(
        names,
        song_paths(),
        "songs/ holds files the generator does not make"
    );
}

/// `songs/README.md` describes every song.
#[test]
fn readme_lists_every_song() {
    let readme = std::fs::read_to_string(songs_dir().join("README.md")).unwrap();
    for path in song_paths() {
        let name = path.file_name().unwrap().to_str().unwrap();
        assert!(
            readme.contains(name),
            "songs/README.md does not mention {name}"
        );
    }
}
