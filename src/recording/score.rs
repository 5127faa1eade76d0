//! A recording's analysis as a [`Score`], so that everything that reads a song from MIDI
//! (auto-choreography, mapping rules, the timeline, `score`'s beat alignment) reads a recording
//! the same way.
//!
//! Touch this when the choreographer should hear another fact of a recording. The score is
//! written as a small Standard MIDI File and read back by the MIDI reader, so it is a score like
//! any other: a tempo change at every tracked beat puts the beat grid on the tracked beats (to a
//! microsecond a beat), the time signature is the tracked meter (a short first bar holds a
//! pickup), and the notes stand for what was heard — an onset as a note whose velocity is its
//! strength, a drum hit as a General MIDI drum (kick 36, snare 38, closed hi-hat 42), and each
//! beat's loudness as one note on the beat, so a bar's energy follows the recording's.
//!
//! A recording without a beat to track (silence, a drone) gets a plain 4/4 grid at
//! [`FALLBACK_BPM`] and a warning, so the dance still moves gently.

use std::path::Path;

use midly::num::{u4, u7, u15, u24, u28};
use midly::{Header, MetaMessage, MidiMessage, Smf, Timing, TrackEvent, TrackEventKind};

use super::{DrumKind, RecordingAnalysis};
use crate::midi::{self, Score};

/// Ticks per quarter note of the score written.
const TICKS_PER_QUARTER: u16 = 480;

/// Tempo of the grid given to a recording with no beat tracked, beats a minute.
pub const FALLBACK_BPM: f64 = 100.0;

/// How long each note written lasts, seconds (the choreographer reads note-ons).
const NOTE_S: f64 = 0.05;

/// The key and channel an onset's note is written on.
const ONSET_KEY: u8 = 60;
/// The key and channel (2) each beat's loudness is written on.
const BEAT_KEY: u8 = 48;
const BEAT_CHANNEL: u8 = 1;
/// The channel (16) of the faint note that marks the recording's end.
const END_CHANNEL: u8 = 15;

/// The score of `analysis` (the recording at `path`, which names it in warnings). Never fails:
/// the analysis's facts always make a valid file.
pub fn to_score(analysis: &RecordingAnalysis, path: &Path) -> Score {
    let mut warnings = analysis.warnings.clone();
    let end_s = analysis.end_time_s.max(analysis.duration_s).max(0.0);
    let (beats_s, first_downbeat, beats_per_bar, compound) = if analysis.beats_s.len() >= 2 {
        let first_downbeat = analysis
            .downbeats_s
            .first()
            .and_then(|&d| analysis.beats_s.iter().position(|&b| (b - d).abs() < 1e-3))
            .unwrap_or(0);
        (
            analysis.beats_s.clone(),
            first_downbeat,
            analysis.beats_per_bar.clamp(1, 4),
            analysis.compound,
        )
    } else {
        warnings.push(format!(
            "no beat to follow; dancing to a steady {FALLBACK_BPM} BPM"
        ));
        let period_s = 60.0 / FALLBACK_BPM;
        let count = ((end_s / period_s).ceil() as usize).max(2);
        (
            (0..count).map(|i| i as f64 * period_s).collect(),
            0,
            4,
            false,
        )
    };
    let mut grid = Grid::new(&beats_s, compound);
    // A first bar short by the beats before the first downbeat holds the pickup. In a compound
    // meter a bar of one beat cannot be written (3/8 counts eighths), so the silence before the
    // first beat takes one more ghost beat.
    let mut pickup = (grid.ghosts + first_downbeat) % beats_per_bar;
    if compound && pickup == 1 {
        grid.ghosts += 1;
        pickup = (grid.ghosts + first_downbeat) % beats_per_bar;
    }

    let mut meta = Vec::new();
    let numerator = |beats: usize| (if compound { 3 * beats } else { beats }) as u8;
    let denominator_log2 = if compound { 3 } else { 2 };
    if pickup > 0 {
        meta.push((0, signature(numerator(pickup), denominator_log2)));
    }
    meta.push((
        pickup as u64 * grid.beat_ticks,
        signature(numerator(beats_per_bar), denominator_log2),
    ));
    for (tick, us_per_quarter) in grid.tempos() {
        meta.push((
            tick,
            TrackEventKind::Meta(MetaMessage::Tempo(u24::new(us_per_quarter))),
        ));
    }

    let mut notes: Vec<(u64, u8, u8, u8)> = Vec::new(); // (tick, channel, key, velocity)
    let velocity = |unit: f32| (1.0 + 126.0 * unit.clamp(0.0, 1.0)).round() as u8;
    for onset in &analysis.onsets {
        notes.push((
            grid.ticks_at(onset.time_s),
            0,
            ONSET_KEY,
            velocity(onset.strength),
        ));
    }
    for hit in &analysis.drum_hits {
        let key = match hit.kind {
            DrumKind::Kick => 36,
            DrumKind::Snare => 38,
            DrumKind::HiHat => 42,
        };
        notes.push((grid.ticks_at(hit.time_s), 9, key, velocity(hit.strength)));
    }
    for (i, &energy) in analysis.beat_energy.iter().enumerate() {
        if let Some(&beat_s) = beats_s.get(i) {
            notes.push((
                grid.ticks_at(beat_s),
                BEAT_CHANNEL,
                BEAT_KEY,
                velocity(energy),
            ));
        }
    }
    notes.sort_unstable();

    let note_ticks = |tick: u64| grid.ticks_at(grid.seconds_at(tick) + NOTE_S).max(tick + 1);
    let mut events: Vec<(u64, u8, TrackEventKind<'static>)> = Vec::new(); // (tick, order, event)
    for (tick, kind) in meta {
        events.push((tick, 0, kind));
    }
    for &(tick, channel, key, vel) in &notes {
        let (channel, key) = (u4::new(channel), u7::new(key));
        let on = MidiMessage::NoteOn {
            key,
            vel: u7::new(vel.max(1)),
        };
        let off = MidiMessage::NoteOff {
            key,
            vel: u7::new(0),
        };
        events.push((
            tick,
            2,
            TrackEventKind::Midi {
                channel,
                message: on,
            },
        ));
        events.push((
            note_ticks(tick),
            1,
            TrackEventKind::Midi {
                channel,
                message: off,
            },
        ));
    }
    // The song lasts as long as the recording: a last, faint note ends where it ends.
    let last_tick = events.iter().map(|e| e.0).max().unwrap_or(0);
    let end_tick = grid.ticks_at(end_s).max(last_tick + 1);
    let (channel, key) = (u4::new(END_CHANNEL), u7::new(0));
    let on = MidiMessage::NoteOn {
        key,
        vel: u7::new(1),
    };
    let off = MidiMessage::NoteOff {
        key,
        vel: u7::new(0),
    };
    events.push((
        end_tick - 1,
        2,
        TrackEventKind::Midi {
            channel,
            message: on,
        },
    ));
    events.push((
        end_tick,
        1,
        TrackEventKind::Midi {
            channel,
            message: off,
        },
    ));
    events.push((end_tick, 3, TrackEventKind::Meta(MetaMessage::EndOfTrack)));
    events.sort_by_key(|e| (e.0, e.1));

    let mut track = Vec::with_capacity(events.len());
    let mut last = 0;
    for (tick, _, kind) in events {
        track.push(TrackEvent {
            delta: u28::new((tick - last) as u32),
            kind,
        });
        last = tick;
    }
    let smf = Smf {
        header: Header::new(
            midly::Format::SingleTrack,
            Timing::Metrical(u15::new(TICKS_PER_QUARTER)),
        ),
        tracks: vec![track],
    };
    let mut bytes = Vec::new();
    smf.write_std(&mut bytes)
        .expect("writing to memory does not fail");
    let mut score = midi::parse_score(&bytes, path)
        .expect("the score written from a recording's analysis reads back");
    score.add_warnings(warnings);
    score
}

/// A time signature meta event: `numerator` beats of 2^-`denominator_log2`.
fn signature(numerator: u8, denominator_log2: u8) -> TrackEventKind<'static> {
    TrackEventKind::Meta(MetaMessage::TimeSignature(
        numerator,
        denominator_log2,
        24,
        8,
    ))
}

/// Where the tracked beats sit in ticks: `ghosts` evenly spaced beats from time 0 to the first
/// tracked beat (none where it comes at once), then one beat length a tracked beat.
struct Grid<'a> {
    beats_s: &'a [f64],
    ghosts: usize,
    beat_ticks: u64,
    beat_quarters: f64,
}

impl<'a> Grid<'a> {
    fn new(beats_s: &'a [f64], compound: bool) -> Self {
        let beat_quarters = if compound { 1.5 } else { 1.0 };
        let first_period_s = (beats_s[1] - beats_s[0]).max(1e-3);
        let ghosts = if beats_s[0] < 0.02 {
            0
        } else {
            ((beats_s[0] / first_period_s).round() as usize).max(1)
        };
        Grid {
            beats_s,
            ghosts,
            beat_ticks: (f64::from(TICKS_PER_QUARTER) * beat_quarters) as u64,
            beat_quarters,
        }
    }

    /// The tick of grid point `i` (ghosts first, then the tracked beats).
    fn tick_of(&self, i: usize) -> u64 {
        i as u64 * self.beat_ticks
    }

    /// The time of grid point `i`, seconds.
    fn time_of(&self, i: usize) -> f64 {
        if self.ghosts == 0 && i == 0 {
            0.0 // a first beat within 20 ms of the start is put on it
        } else if i < self.ghosts {
            self.beats_s[0] * i as f64 / self.ghosts as f64
        } else {
            self.beats_s[i - self.ghosts]
        }
    }

    fn points(&self) -> usize {
        self.ghosts + self.beats_s.len()
    }

    /// A tempo change at every grid point, `(tick, microseconds a quarter)`, each lasting until
    /// the next point; the last interval's tempo goes on to the end.
    fn tempos(&self) -> Vec<(u64, u32)> {
        (0..self.points() - 1)
            .map(|i| {
                let period_s = (self.time_of(i + 1) - self.time_of(i)).max(1e-4);
                let us = (period_s / self.beat_quarters * 1e6).round();
                (
                    self.tick_of(i),
                    us.clamp(1.0, f64::from(0xFF_FFFFu32)) as u32,
                )
            })
            .collect()
    }

    /// The grid point at or before `time_s` (0 before the grid).
    fn point_before(&self, time_s: f64) -> usize {
        if self.ghosts > 0 && time_s < self.beats_s[0] {
            return ((time_s / self.beats_s[0] * self.ghosts as f64)
                .floor()
                .max(0.0) as usize)
                .min(self.ghosts - 1);
        }
        let k = self.beats_s.partition_point(|&b| b <= time_s);
        (self.ghosts + k).saturating_sub(1).min(self.points() - 2)
    }

    /// The tick of `time_s`, between the grid points around it (past the last, at its tempo).
    fn ticks_at(&self, time_s: f64) -> u64 {
        let time_s = time_s.max(0.0);
        let i = self.point_before(time_s);
        let (t0, t1) = (self.time_of(i), self.time_of(i + 1));
        let fraction = (time_s - t0) / (t1 - t0).max(1e-9);
        (self.tick_of(i) as f64 + fraction * self.beat_ticks as f64)
            .round()
            .max(0.0) as u64
    }

    /// The time of `tick` (the inverse of [`Grid::ticks_at`]).
    fn seconds_at(&self, tick: u64) -> f64 {
        let i = ((tick / self.beat_ticks) as usize).min(self.points() - 2);
        let fraction = (tick as f64 - self.tick_of(i) as f64) / self.beat_ticks as f64;
        let (t0, t1) = (self.time_of(i), self.time_of(i + 1));
        t0 + fraction * (t1 - t0)
    }
}

#[cfg(test)]
mod tests;
