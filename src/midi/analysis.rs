//! What the choreographer reads from a [`Score`] beyond its notes and beats: the bars, the energy
//! of each beat and bar, the bars that repeat earlier ones, the drum kinds, and the analysis JSON
//! of `pirouette analyze --json` (the definitions are in docs/design.md, *Analysis definitions*).
//!
//! Touch this when the choreographer needs a new musical feature. Everything here is computed
//! from the score's public accessors on demand (a score holds only what reading the file gives),
//! so a feature costs nothing to songs that do not ask for it.

use std::collections::HashMap;

use serde_json::{Value, json};

use super::tempo::TimeSignature;
use super::{DrumKind, Note, Score};

/// One bar of the beat grid: from a downbeat to the next (a bar cut short by a time signature
/// change ends at the change; the last bar lasts its full length).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bar {
    /// Bar number, counting from 1.
    pub number: usize,
    /// Index of its downbeat in [`Score::beats`].
    pub first_beat: usize,
    /// Number of grid beats in it.
    pub beat_count: usize,
    /// Its time signature.
    pub signature: TimeSignature,
    /// Start, ticks.
    pub start_ticks: f64,
    /// End, ticks.
    pub end_ticks: f64,
    /// Start (the downbeat), seconds.
    pub start_s: f64,
    /// End, seconds.
    pub end_s: f64,
}

/// How many drum notes of one kind a score holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DrumCount {
    /// The kind.
    pub kind: DrumKind,
    /// How many notes of that kind.
    pub notes: usize,
}

impl Score {
    /// How many drum notes of each kind, in [`DrumKind::ALL`] order (kinds with none included).
    pub fn drum_kind_counts(&self) -> Vec<DrumCount> {
        let mut counts: Vec<DrumCount> = DrumKind::ALL
            .iter()
            .map(|&kind| DrumCount { kind, notes: 0 })
            .collect();
        for kind in self.drum_notes().filter_map(Note::drum_kind) {
            if let Some(c) = counts.iter_mut().find(|c| c.kind == kind) {
                c.notes += 1;
            }
        }
        counts
    }

    /// Length of one grid beat of `signature`, ticks.
    fn beat_ticks(&self, signature: &TimeSignature) -> f64 {
        signature.beat_quarters() * self.tempo_map().ticks_per_quarter()
    }

    /// The bars: one per downbeat, numbered from 1. A bar ends at the next downbeat; the last one
    /// lasts its full length (`beats_per_bar` beats), which may reach past [`Score::end_time_s`].
    pub fn bars(&self) -> Vec<Bar> {
        let grid = self.beats();
        let downbeats: Vec<usize> = (0..grid.len()).filter(|&i| grid[i].is_downbeat()).collect();
        downbeats
            .iter()
            .enumerate()
            .map(|(n, &first)| {
                let beat = grid[first];
                let signature = self.time_signatures()[beat.signature];
                let (end_ticks, next_beat) = match downbeats.get(n + 1) {
                    Some(&next) => (grid[next].ticks, next),
                    None => (
                        beat.ticks
                            + f64::from(signature.beats_per_bar()) * self.beat_ticks(&signature),
                        grid.len(),
                    ),
                };
                Bar {
                    number: n + 1,
                    first_beat: first,
                    beat_count: next_beat - first,
                    signature,
                    start_ticks: beat.ticks,
                    end_ticks,
                    start_s: beat.time_s,
                    end_s: self.tempo_map().seconds_at(end_ticks),
                }
            })
            .collect()
    }

    /// Per-beat energy, one value per grid beat: `Σ velocity / 127` over the notes whose note-on
    /// falls in `[this beat, next beat)` (the last beat spans one beat length). A beat with a full
    /// four-note chord at velocity 127 scores 4.0; silence scores 0.
    pub fn beat_energy(&self) -> Vec<f32> {
        let (grid, notes) = (self.beats(), self.notes());
        let mut energy = vec![0.0f32; grid.len()];
        let mut note = 0;
        for (i, beat) in grid.iter().enumerate() {
            let stop = match grid.get(i + 1) {
                Some(next) => next.ticks,
                None => beat.ticks + self.beat_ticks(&self.time_signatures()[beat.signature]),
            };
            while note < notes.len() && (notes[note].start_ticks as f64) < beat.ticks {
                note += 1;
            }
            while note < notes.len() && (notes[note].start_ticks as f64) < stop {
                energy[i] += notes[note].velocity.unit();
                note += 1;
            }
        }
        energy
    }

    /// Energy of every bar of [`Score::bars`]: the mean of [`Score::beat_energy`] over its beats.
    pub fn bar_energy(&self) -> Vec<f64> {
        let beats = self.beat_energy();
        self.bars()
            .iter()
            .map(|bar| {
                let end = (bar.first_beat + bar.beat_count).min(beats.len());
                let span = &beats[bar.first_beat.min(end)..end];
                if span.is_empty() {
                    0.0
                } else {
                    span.iter().map(|&e| f64::from(e)).sum::<f64>() / span.len() as f64
                }
            })
            .collect()
    }

    /// For each bar of [`Score::bars`], the index (into that list) of the first earlier bar whose
    /// notes it repeats exactly, or `None`. A bar's notes are the set of `(key, channel, onset)`
    /// with the onset's offset from the downbeat quantized to 1/48 of the bar's full length;
    /// velocities and durations do not count. Bars without notes repeat nothing.
    pub fn repeated_bars(&self) -> Vec<Option<usize>> {
        let notes = self.notes();
        let bars = self.bars();
        let mut seen: HashMap<Vec<(u8, u8, u32)>, usize> = HashMap::new();
        let mut note = 0;
        bars.iter()
            .enumerate()
            .map(|(b, bar)| {
                let length =
                    f64::from(bar.signature.beats_per_bar()) * self.beat_ticks(&bar.signature);
                while note < notes.len() && (notes[note].start_ticks as f64) < bar.start_ticks {
                    note += 1;
                }
                let mut pattern = Vec::new();
                while note < notes.len() && (notes[note].start_ticks as f64) < bar.end_ticks {
                    let n = &notes[note];
                    let offset = (n.start_ticks as f64 - bar.start_ticks) / length;
                    let slot = (offset * 48.0).round().max(0.0) as u32;
                    pattern.push((n.key.0, n.channel.0, slot));
                    note += 1;
                }
                if pattern.is_empty() {
                    return None;
                }
                pattern.sort_unstable();
                pattern.dedup();
                match seen.get(&pattern) {
                    Some(&first) => Some(first),
                    None => {
                        seen.insert(pattern, b);
                        None
                    }
                }
            })
            .collect()
    }

    /// The analysis in the reference format (docs/design.md, *Analysis definitions*): `format,
    /// ticks_per_beat, end_time_s, tempo_changes[{time_s, bpm}], time_signatures[{time_s,
    /// numerator, denominator}], beats_s, downbeats_s, onsets_s, notes, drum_notes` (the last two
    /// are counts). `ticks_per_beat` is an
    /// integer, except for SMPTE files whose nominal quarter (see [`Score::ticks_per_beat`]) is
    /// fractional; SMPTE files list one 120 BPM tempo.
    pub fn analysis_json(&self) -> Value {
        let tpq = self.ticks_per_beat();
        let ticks_per_beat = if tpq.fract() == 0.0 {
            json!(tpq as u64)
        } else {
            json!(tpq)
        };
        let tempo_changes: Vec<Value> = self
            .tempo_map()
            .changes()
            .iter()
            .map(|c| json!({ "time_s": c.time_s, "bpm": c.bpm() }))
            .collect();
        let time_signatures: Vec<Value> = self
            .time_signatures()
            .iter()
            .map(|s| {
                json!({
                    "time_s": self.signature_time_s(s),
                    "numerator": s.numerator,
                    "denominator": s.denominator,
                })
            })
            .collect();
        json!({
            "format": self.format().number(),
            "ticks_per_beat": ticks_per_beat,
            "end_time_s": self.end_time_s(),
            "tempo_changes": tempo_changes,
            "time_signatures": time_signatures,
            "beats_s": self.beats_s(),
            "downbeats_s": self.downbeats_s(),
            "onsets_s": self.onsets_s(),
            "notes": self.notes().len(),
            "drum_notes": self.drum_notes().count(),
        })
    }
}
