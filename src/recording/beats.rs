//! The beat tracker: a hidden Markov model of a pointer moving through the beat (the "bar
//! pointer" state space of Krebs, Böck and Widmer 2015 at the beat level), decoded with Viterbi
//! over the whole recording.
//!
//! Touch this to change how beats follow the onset activation or how freely the tempo may
//! change. A state is (beat interval in frames, position within the beat); the position advances
//! one frame a frame and, at the end of a beat, the interval may change, with a probability that
//! falls off exponentially with the relative change. The first sixteenth of every beat is its
//! "beat region", which expects a strong activation; the rest expects a weak one. Each beat is put
//! at the activation's peak inside the decoded beat region, interpolated between frames. The
//! tempo range is the caller's (see `tempo.rs`): kept within a factor of about two, it also fixes
//! the metrical level. Memory: the back-pointers, two bytes per frame per interval.

use super::peaks::refine;
/// How strongly the interval resists changing from one beat to the next. Three times madmom's
/// default: an onset envelope, unlike a trained network's activation, often peaks as strongly off
/// the beat for a while (a syncopated riff), and a looser tempo lets the tracker slide there.
const TRANSITION_LAMBDA: f64 = 300.0;
/// One beat in this many frames of a beat is its beat region.
const OBSERVATION_LAMBDA: f64 = 16.0;
/// Frames each side an onset peak is widened by before decoding.
const SPREAD_FRAMES: usize = 2;
/// Activations are kept inside (EPSILON, 1 − EPSILON) so their logarithms are finite.
const EPSILON: f32 = 1e-4;

/// The tracker's state space for one tempo range, built once and reusable.
#[derive(Clone, Debug)]
pub struct BeatTracker {
    /// Beat intervals in frames, one per tempo, ascending.
    intervals: Vec<usize>,
    /// Where each interval's states start in the state vector.
    offsets: Vec<usize>,
    /// Frames at the start of each interval's beat that form its beat region.
    regions: Vec<usize>,
    /// `log_transition[from * n + to]`: log probability of the interval changing at a beat.
    log_transition: Vec<f64>,
    /// For each interval, the range of intervals it can be reached from (the others are less
    /// likely than 1e-12).
    sources: Vec<(usize, usize)>,
    states: usize,
}

impl BeatTracker {
    /// A tracker for beats between `min_bpm` and `max_bpm` at `fps` activation frames a second.
    pub fn new(min_bpm: f64, max_bpm: f64, fps: f64) -> BeatTracker {
        let min_interval = ((60.0 * fps / max_bpm).floor() as usize).max(2);
        let max_interval = ((60.0 * fps / min_bpm).ceil() as usize).max(min_interval);
        let intervals: Vec<usize> = (min_interval..=max_interval).collect();
        let mut offsets = Vec::with_capacity(intervals.len());
        let mut states = 0;
        for &interval in &intervals {
            offsets.push(states);
            states += interval;
        }
        let regions = intervals
            .iter()
            .map(|&i| ((i as f64 / OBSERVATION_LAMBDA).round() as usize).max(1))
            .collect();
        let n = intervals.len();
        let mut log_transition = vec![f64::NEG_INFINITY; n * n];
        for (from, &a) in intervals.iter().enumerate() {
            let weights: Vec<f64> = intervals
                .iter()
                .map(|&b| (-TRANSITION_LAMBDA * (b as f64 / a as f64 - 1.0).abs()).exp())
                .collect();
            let total: f64 = weights.iter().sum();
            for (to, w) in weights.iter().enumerate() {
                let p = w / total;
                if p > 1e-12 {
                    log_transition[from * n + to] = p.ln();
                }
            }
        }
        let sources = (0..n)
            .map(|to| {
                let reachable = |from: &usize| log_transition[from * n + to].is_finite();
                let lo = (0..n).find(reachable).unwrap_or(to);
                let hi = (0..n).rev().find(reachable).unwrap_or(to);
                (lo, hi + 1)
            })
            .collect();
        BeatTracker {
            sources,
            intervals,
            offsets,
            regions,
            log_transition,
            states,
        }
    }

    /// The beat intervals this tracker allows, in frames.
    pub fn intervals(&self) -> &[usize] {
        &self.intervals
    }

    /// Beat times in seconds for `activation` (one value in 0–1 a frame, 1 = surely a beat).
    /// Beats are only placed between the first and the last frame above `floor`.
    pub fn track(&self, activation: &[f32], fps: f64, floor: f32) -> Vec<f64> {
        let Some(first) = activation.iter().position(|&a| a > floor) else {
            return Vec::new();
        };
        let last = activation.iter().rposition(|&a| a > floor).unwrap_or(first);
        let max_interval = *self.intervals.last().unwrap_or(&1);
        let start = first.saturating_sub(max_interval / 4);
        let end = (last + max_interval / 4 + 1).min(activation.len());
        let act = &activation[start..end];
        if act.len() < 2 {
            return Vec::new();
        }
        // Onset peaks are a frame or two wide, the beat region a few: widen the peaks so a beat
        // region on an onset is not charged for the silent frames beside it.
        let path = self.viterbi(&super::peaks::moving_max(act, SPREAD_FRAMES));
        let mut beats = Vec::new();
        let mut frame = 0;
        while frame < act.len() {
            let (k, position) = path[frame];
            if position < self.regions[k] {
                let mut run_end = frame;
                while run_end < act.len() && path[run_end].1 < self.regions[path[run_end].0] {
                    run_end += 1;
                    if run_end < act.len() && path[run_end].1 == 0 {
                        break;
                    }
                }
                // The beat is the onset peak the widened region covered.
                let lo = frame.saturating_sub(SPREAD_FRAMES);
                let hi = (run_end + SPREAD_FRAMES).min(act.len());
                let best = (lo..hi).fold(frame, |b, i| if act[i] > act[b] { i } else { b });
                beats.push((start + best) as f64 / fps + refine(act, best) / fps);
                frame = run_end;
            } else {
                frame += 1;
            }
        }
        beats
    }

    /// The most likely (interval index, position) of every frame.
    fn viterbi(&self, act: &[f32]) -> Vec<(usize, usize)> {
        let n = self.intervals.len();
        let mut delta = vec![0.0f64; self.states];
        let mut ends = vec![0.0f64; n];
        let mut back = vec![0u16; act.len() * n];
        let observe = |a: f32| {
            let a = f64::from(a.clamp(EPSILON, 1.0 - EPSILON));
            (a.ln(), ((1.0 - a) / (OBSERVATION_LAMBDA - 1.0)).ln())
        };
        let initial = -(self.states as f64).ln();
        let (b, o) = observe(act[0]);
        for (k, (&off, &interval)) in self.offsets.iter().zip(&self.intervals).enumerate() {
            for p in 0..interval {
                delta[off + p] = initial + if p < self.regions[k] { b } else { o };
            }
        }
        for (t, &a) in act.iter().enumerate().skip(1) {
            for (k, (&off, &interval)) in self.offsets.iter().zip(&self.intervals).enumerate() {
                ends[k] = delta[off + interval - 1];
            }
            let (b, o) = observe(a);
            let mut best_all = f64::NEG_INFINITY;
            for (k, (&off, &interval)) in self.offsets.iter().zip(&self.intervals).enumerate() {
                delta.copy_within(off..off + interval - 1, off + 1);
                let mut best = f64::NEG_INFINITY;
                let mut from_best = 0;
                let (lo, hi) = self.sources[k];
                for (from, &end) in ends.iter().enumerate().take(hi).skip(lo) {
                    let v = end + self.log_transition[from * n + k];
                    if v > best {
                        best = v;
                        from_best = from;
                    }
                }
                delta[off] = best;
                back[t * n + k] = from_best as u16;
                let region = self.regions[k];
                for (p, d) in delta[off..off + interval].iter_mut().enumerate() {
                    *d += if p < region { b } else { o };
                    best_all = best_all.max(*d);
                }
            }
            if best_all.is_finite() && best_all < -1e6 {
                for d in &mut delta {
                    *d -= best_all;
                }
            }
        }
        // The best final state, then back along the path.
        let mut state = 0;
        for (s, &d) in delta.iter().enumerate() {
            if d > delta[state] {
                state = s;
            }
        }
        let mut k = self.offsets.partition_point(|&off| off <= state) - 1;
        let mut position = state - self.offsets[k];
        let mut path = vec![(0usize, 0usize); act.len()];
        for t in (0..act.len()).rev() {
            path[t] = (k, position);
            if t == 0 {
                break;
            }
            if position > 0 {
                position -= 1;
            } else {
                k = usize::from(back[t * n + k]);
                position = self.intervals[k] - 1;
            }
        }
        path
    }
}
