//! The analysis of a recording, put together from the stages beside this file, and its JSON
//! document with the keys `pirouette analyze --json` gives for MIDI where they apply.
//!
//! Touch this to add a fact to the result or the document. [`analyze_features`] is pure: the
//! same features always give the same analysis.

use serde_json::{Value, json};

use super::beats::BeatTracker;
use super::meter::{self, Meter};
use super::spectrum::{FRAMES_PER_S, Features};
pub use super::structure::DrumKind;
use super::{onsets, structure, tempo};

/// Frames quieter than this RMS (about −60 dBFS) count as silence.
const SILENCE_RMS: f32 = 1e-3;
/// The autocorrelation reaches this many periods of the slowest beat (the period choice looks
/// at two and three periods).
const ACF_SPAN_PERIODS: f64 = 3.5;
/// Beats are tracked from the first to the last frame whose activation is above this.
const ACTIVE_FLOOR: f32 = 0.05;
/// A tempo change is reported when the smoothed tempo moves by this fraction.
const TEMPO_CHANGE_FRACTION: f64 = 0.02;
/// Beats the tempo curve is smoothed over.
const TEMPO_SMOOTHING_BEATS: usize = 4;

/// An onset: when, and how strong (0–1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Onset {
    /// Seconds from the start.
    pub time_s: f64,
    /// 0–1, 1 for the strongest onsets of the recording.
    pub strength: f32,
}

/// A drum hit told from the spectrum.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DrumHit {
    /// Seconds from the start.
    pub time_s: f64,
    /// Kick, snare or hi-hat.
    pub kind: DrumKind,
    /// The onset's strength, 0–1.
    pub strength: f32,
}

/// A section found by novelty.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Section {
    /// Where it starts, seconds.
    pub start_s: f64,
    /// The beat it starts on.
    pub first_beat: usize,
}

/// A point of the tempo curve: from `time_s` on, beats come at `bpm`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TempoPoint {
    /// Seconds from the start.
    pub time_s: f64,
    /// Beats a minute at the counted level.
    pub bpm: f64,
}

/// Everything found in a recording.
#[derive(Clone, Debug, Default)]
pub struct RecordingAnalysis {
    /// The decoded length, seconds.
    pub duration_s: f64,
    /// The end of the last sound (the last frame above −60 dBFS), seconds.
    pub end_time_s: f64,
    /// The file's own sample rate.
    pub sample_rate_hz: u32,
    /// The file's channels.
    pub channels: usize,
    /// Beats, seconds.
    pub beats_s: Vec<f64>,
    /// The beats that start bars, seconds.
    pub downbeats_s: Vec<f64>,
    /// Beats in a bar (2, 3 or 4).
    pub beats_per_bar: usize,
    /// Whether beats divide in three (6/8, 9/8, 12/8: beats are dotted quarters).
    pub compound: bool,
    /// The tempo curve, a point where it moves by more than 2 %.
    pub tempo_changes: Vec<TempoPoint>,
    /// Onsets with their strength.
    pub onsets: Vec<Onset>,
    /// Mean loudness of each beat, 1 for the loudest.
    pub beat_energy: Vec<f32>,
    /// Sections, the first at the first beat.
    pub sections: Vec<Section>,
    /// Kick, snare and hi-hat hits.
    pub drum_hits: Vec<DrumHit>,
    /// What the reader or the analysis had to say (truncation, silence, no beat).
    pub warnings: Vec<String>,
}

impl RecordingAnalysis {
    /// Onset times, seconds.
    pub fn onsets_s(&self) -> Vec<f64> {
        self.onsets.iter().map(|o| o.time_s).collect()
    }

    /// The time signature, as numerator and denominator (2/4, 3/4, 4/4, 6/8, 9/8, 12/8).
    pub fn signature(&self) -> (u32, u32) {
        Meter {
            beats_per_bar: self.beats_per_bar,
            compound: self.compound,
            first_downbeat: 0,
        }
        .signature()
    }

    /// The analysis as one JSON document: the MIDI analysis's keys where they apply
    /// (`end_time_s`, `tempo_changes`, `time_signatures`, `beats_s`, `downbeats_s`, `onsets_s`),
    /// then what only a recording has.
    pub fn analysis_json(&self) -> Value {
        let (numerator, denominator) = self.signature();
        let first_s = self.beats_s.first().copied().unwrap_or(0.0);
        json!({
            "end_time_s": self.end_time_s,
            "tempo_changes": self.tempo_changes.iter()
                .map(|t| json!({ "time_s": t.time_s, "bpm": t.bpm }))
                .collect::<Vec<_>>(),
            "time_signatures": if self.beats_s.is_empty() { json!([]) } else {
                json!([{ "time_s": first_s, "numerator": numerator, "denominator": denominator }])
            },
            "beats_s": self.beats_s,
            "downbeats_s": self.downbeats_s,
            "onsets_s": self.onsets_s(),
            "duration_s": self.duration_s,
            "sample_rate_hz": self.sample_rate_hz,
            "channels": self.channels,
            "onset_strengths": self.onsets.iter().map(|o| o.strength).collect::<Vec<_>>(),
            "beat_energy": self.beat_energy,
            "sections_s": self.sections.iter().map(|s| s.start_s).collect::<Vec<_>>(),
            "drum_hits": self.drum_hits.iter()
                .map(|d| json!({ "time_s": d.time_s, "kind": d.kind.name(), "strength": d.strength }))
                .collect::<Vec<_>>(),
            "warnings": self.warnings,
        })
    }
}

/// The tempo curve of `beats_s`: smoothed inter-beat tempo, a point where it moves.
fn tempo_curve(beats_s: &[f64]) -> Vec<TempoPoint> {
    let intervals: Vec<f64> = beats_s.windows(2).map(|w| w[1] - w[0]).collect();
    let mut out: Vec<TempoPoint> = Vec::new();
    for (i, &b) in beats_s.iter().enumerate().take(intervals.len()) {
        let lo = i.saturating_sub(TEMPO_SMOOTHING_BEATS / 2);
        let hi = (i + TEMPO_SMOOTHING_BEATS / 2 + 1).min(intervals.len());
        let mut window: Vec<f64> = intervals[lo..hi].to_vec();
        window.sort_by(f64::total_cmp);
        let bpm = 60.0 / window[window.len() / 2];
        match out.last() {
            Some(last) if (bpm / last.bpm - 1.0).abs() < TEMPO_CHANGE_FRACTION => {}
            _ => out.push(TempoPoint {
                time_s: if out.is_empty() { 0.0 } else { b },
                bpm,
            }),
        }
    }
    out
}

/// Analyses a recording's frame features.
pub fn analyze_features(features: &Features) -> RecordingAnalysis {
    let mut warnings = Vec::new();
    let fps = FRAMES_PER_S;
    let duration_s = features.duration_s();
    let end_time_s = features
        .rms
        .iter()
        .rposition(|&r| r > SILENCE_RMS)
        .map_or(0.0, |i| ((i as f64 + 1.0) / fps).min(duration_s));
    if end_time_s == 0.0 {
        warnings.push("the recording is silent: no beat to follow".to_owned());
    }

    let envelope_onsets = onsets::detect(&onsets::envelope(&features.flux, &features.low_flux));
    let activation = tempo::activation(&tempo::beat_envelope(&features.flux, &features.low_flux));
    let max_lag = (60.0 * fps / tempo::MIN_BPM * ACF_SPAN_PERIODS) as usize;
    let acf = tempo::autocorrelation(&activation, max_lag);
    let candidates = tempo::period_candidates(&acf);

    let mut beats_s = Vec::new();
    if end_time_s > 0.0
        && let Some(best) = candidates.first()
    {
        let (min_bpm, max_bpm) = tempo::tracking_range(&activation, best.period_frames);
        let tracker = BeatTracker::new(min_bpm, max_bpm, fps);
        beats_s = tracker.track(&activation, fps, ACTIVE_FLOOR);
    }
    if beats_s.len() < 2 && end_time_s > 0.0 {
        warnings.push("no steady beat found".to_owned());
    }

    let meter = meter::detect(features, &activation, &beats_s);
    let downbeat_indices: Vec<usize> = (meter.first_downbeat..beats_s.len())
        .step_by(meter.beats_per_bar.max(1))
        .collect();
    let downbeats_s = downbeat_indices.iter().map(|&i| beats_s[i]).collect();
    let beat_energy = structure::beat_energy(features, &beats_s);
    let sections = structure::section_starts(
        features,
        &beats_s,
        &beat_energy,
        &downbeat_indices,
        meter.beats_per_bar,
    )
    .into_iter()
    .filter(|&i| i < beats_s.len())
    .map(|i| Section {
        start_s: beats_s[i],
        first_beat: i,
    })
    .collect();
    let drum_hits = structure::drum_hits(features, &envelope_onsets)
        .into_iter()
        .map(|(frame, kind, strength)| DrumHit {
            time_s: frame / fps,
            kind,
            strength,
        })
        .collect();
    RecordingAnalysis {
        duration_s,
        end_time_s,
        sample_rate_hz: 0,
        channels: 0,
        tempo_changes: tempo_curve(&beats_s),
        downbeats_s,
        beats_per_bar: meter.beats_per_bar,
        compound: meter.compound,
        onsets: envelope_onsets
            .iter()
            .map(|o| Onset {
                time_s: o.frame / fps,
                strength: o.strength,
            })
            .collect(),
        beat_energy,
        sections,
        drum_hits,
        beats_s,
        warnings,
    }
}
