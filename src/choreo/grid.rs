//! The song's time as the scheduler sees it: the beat grid with each beat's bar, the beat an
//! event belongs to (a note played early belongs to the next beat), and the phrases.
//!
//! Touch this when the scheduler should place events on the beats differently. The beats and
//! bars themselves are the score's ([`crate::midi::Score::beats_s`], [`crate::midi::Score::bars`]).

use crate::midi::{Bar, Score};

/// A note in the last this-much of a beat belongs to the next beat (played early, not late).
pub const EARLY_FRACTION: f64 = 0.25;

/// A phrase: a stretch of bars between changes of repetition (see [`super::mapping`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Phrase {
    /// Index of its first bar in [`Score::bars`] (0-based).
    pub first_bar: usize,
    /// How many bars it spans.
    pub bars: usize,
    /// Whether its bars repeat earlier bars.
    pub repeated: bool,
}

/// The phrases of a score, in order; together they cover every bar.
pub fn phrases(score: &Score) -> Vec<Phrase> {
    phrases_of(&score.repeated_bars())
}

/// The phrases of bars whose repeats are `repeated` (as [`Score::repeated_bars`] gives them).
pub(super) fn phrases_of(repeated: &[Option<usize>]) -> Vec<Phrase> {
    let mut out: Vec<Phrase> = Vec::new();
    for (b, r) in repeated.iter().enumerate() {
        let continues = b > 0
            && match (repeated[b - 1], *r) {
                (None, None) => true,
                (Some(prev), Some(this)) => this == prev + 1,
                _ => false,
            };
        match out.last_mut() {
            Some(p) if continues => p.bars += 1,
            _ => out.push(Phrase {
                first_bar: b,
                bars: 1,
                repeated: r.is_some(),
            }),
        }
    }
    out
}

/// The beat grid as the scheduler uses it.
pub(super) struct Grid {
    /// Beat times, seconds.
    pub beats_s: Vec<f64>,
    /// The score's bars.
    pub bars: Vec<Bar>,
    /// Per beat, the index of its bar in `bars`.
    pub bar_of_beat: Vec<usize>,
}

impl Grid {
    /// The grid of `score`.
    pub fn new(score: &Score) -> Self {
        let beats_s = score.beats_s().to_vec();
        let bars = score.bars();
        let mut bar_of_beat = vec![0; beats_s.len()];
        for (b, bar) in bars.iter().enumerate() {
            let end = (bar.first_beat + bar.beat_count).min(beats_s.len());
            for slot in &mut bar_of_beat[bar.first_beat.min(end)..end] {
                *slot = b;
            }
        }
        Self {
            beats_s,
            bars,
            bar_of_beat,
        }
    }

    /// Length of beat `i`, seconds (the last beat lasts as long as the one before it).
    pub fn beat_len_s(&self, i: usize) -> f64 {
        match (self.beats_s.get(i), self.beats_s.get(i + 1)) {
            (Some(a), Some(b)) => b - a,
            _ if i > 0 && i < self.beats_s.len() => self.beats_s[i] - self.beats_s[i - 1],
            _ => 0.5,
        }
    }

    /// The beat an event at `time_s` belongs to: the one it falls in, or the next one when it falls
    /// in the last [`EARLY_FRACTION`] of a beat; `None` without beats or past the grid's end.
    pub fn slot_of(&self, time_s: f64) -> Option<usize> {
        let n = self.beats_s.len();
        if n == 0 {
            return None;
        }
        let after = self.beats_s.partition_point(|&b| b <= time_s);
        if after == 0 {
            return Some(0);
        }
        let floor = after - 1;
        if after < n {
            let next = self.beats_s[after];
            let early = next - EARLY_FRACTION * (next - self.beats_s[floor]);
            return Some(if time_s >= early { after } else { floor });
        }
        let end = self.beats_s[floor] + (1.0 - EARLY_FRACTION) * self.beat_len_s(floor);
        (time_s < end).then_some(floor)
    }
}
