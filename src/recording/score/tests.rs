//! Unit tests of a recording's analysis written as a score: the grid lands on the tracked beats,
//! bars on the tracked downbeats, notes on what was heard.

use std::path::Path;

use super::*;
use crate::recording::{DrumHit, Onset};

/// A 3/4 analysis: beats with a drifting tempo starting 0.4 s in, the first downbeat on the
/// second beat (a one-beat pickup), loud second half.
fn waltz() -> RecordingAnalysis {
    let mut beats_s = Vec::new();
    let mut t = 0.4;
    for i in 0..40 {
        beats_s.push(t);
        t += 0.5 + 0.1 * (i as f64 / 40.0) + 0.01 * ((i * 7) % 3) as f64;
    }
    let downbeats_s = beats_s.iter().skip(1).step_by(3).copied().collect();
    let beat_energy = (0..40).map(|i| if i < 20 { 0.2 } else { 0.9 }).collect();
    RecordingAnalysis {
        duration_s: t + 0.5,
        end_time_s: t,
        beats_s: beats_s.clone(),
        downbeats_s,
        beats_per_bar: 3,
        onsets: beats_s
            .iter()
            .map(|&b| Onset {
                time_s: b + 0.01,
                strength: 0.5,
            })
            .collect(),
        drum_hits: beats_s
            .iter()
            .step_by(3)
            .map(|&b| DrumHit {
                time_s: b,
                kind: DrumKind::Kick,
                strength: 0.8,
            })
            .collect(),
        beat_energy,
        ..RecordingAnalysis::default()
    }
}

/// Every tracked beat is a beat of the score, to a millisecond, after the ghost beat that fills
/// the silence before the first.
#[test]
fn the_grid_is_the_tracked_beats() {
    let analysis = waltz();
    let score = to_score(&analysis, Path::new("waltz.wav"));
    let beats = score.beats_s();
    assert!(
        (beats[0]).abs() < 1e-9,
        "a ghost beat at the start: {beats:?}"
    );
    for (i, &b) in analysis.beats_s.iter().enumerate() {
        assert!(
            (beats[i + 1] - b).abs() < 1e-3,
            "beat {i}: {} vs {b}",
            beats[i + 1]
        );
    }
}

/// Bars start on the tracked downbeats (the pickup bar aside), in 3/4.
#[test]
fn bars_start_on_the_tracked_downbeats() {
    let analysis = waltz();
    let score = to_score(&analysis, Path::new("waltz.wav"));
    let bars = score.bars();
    let starts: Vec<f64> = bars.iter().skip(1).map(|b| b.start_s).collect();
    for (i, &d) in analysis.downbeats_s.iter().enumerate() {
        assert!(
            (starts[i] - d).abs() < 1e-3,
            "bar {}: {} vs {d}",
            i + 2,
            starts[i]
        );
    }
    assert!(
        bars.iter()
            .skip(1)
            .all(|b| b.signature.beats_per_bar() == 3)
    );
}

/// The second half, louder in the recording, is louder in the score's bar energy.
#[test]
fn bar_energy_follows_the_recordings_loudness() {
    let score = to_score(&waltz(), Path::new("waltz.wav"));
    let energy = score.bar_energy();
    let half = energy.len() / 2;
    let quiet = energy[1..half - 1].iter().sum::<f64>() / (half - 2) as f64;
    let loud =
        energy[half + 1..energy.len() - 1].iter().sum::<f64>() / (energy.len() - half - 2) as f64;
    assert!(loud > 1.5 * quiet, "quiet {quiet}, loud {loud}");
}

/// Drum hits become General MIDI drums at their times.
#[test]
fn drum_hits_are_drum_notes() {
    let analysis = waltz();
    let score = to_score(&analysis, Path::new("waltz.wav"));
    let kicks: Vec<f64> = score
        .drum_notes()
        .filter(|n| n.drum_kind() == Some(midi::DrumKind::Kick))
        .map(|n| n.start_s)
        .collect();
    assert_eq!(kicks.len(), analysis.drum_hits.len());
    for (k, h) in kicks.iter().zip(&analysis.drum_hits) {
        assert!((k - h.time_s).abs() < 2e-3, "{k} vs {}", h.time_s);
    }
}

/// A compound meter keeps its beats as dotted quarters: 6/8 with two beats a bar.
#[test]
fn compound_meters_count_dotted_quarters() {
    let mut analysis = waltz();
    analysis.beats_per_bar = 2;
    analysis.compound = true;
    analysis.downbeats_s = analysis.beats_s.iter().step_by(2).copied().collect();
    let score = to_score(&analysis, Path::new("jig.wav"));
    let last = score.time_signatures().last().unwrap();
    assert_eq!((last.numerator, last.denominator), (6, 8));
    let beats = score.beats_s();
    let first = beats
        .iter()
        .position(|&b| (b - analysis.beats_s[0]).abs() < 1e-3)
        .expect("the first tracked beat is a beat");
    assert!(
        beats[..first].iter().all(|&b| b < analysis.beats_s[0]),
        "ghosts first"
    );
    for (i, &b) in analysis.beats_s.iter().enumerate() {
        assert!((beats[first + i] - b).abs() < 1e-3, "beat {i}");
    }
    let bars = score.bars();
    for (bar, &d) in bars.iter().skip(1).zip(&analysis.downbeats_s) {
        assert!(
            (bar.start_s - d).abs() < 1e-3,
            "bar at {} vs {d}",
            bar.start_s
        );
    }
}

/// No beat tracked: a steady grid at the fallback tempo over the recording, and a warning.
#[test]
fn silence_gets_a_steady_grid_and_a_warning() {
    let analysis = RecordingAnalysis {
        duration_s: 12.0,
        ..RecordingAnalysis::default()
    };
    let score = to_score(&analysis, Path::new("quiet.wav"));
    let period_s = 60.0 / FALLBACK_BPM;
    assert!(score.beats_s().len() >= 19, "{}", score.beats_s().len());
    for pair in score.beats_s().windows(2) {
        assert!((pair[1] - pair[0] - period_s).abs() < 1e-3);
    }
    assert!(score.end_time_s() >= 11.9);
    assert!(
        score.warnings().iter().any(|w| w.contains("no beat")),
        "{:?}",
        score.warnings()
    );
}
