//! Meter and downbeats from tracked beats: whether each beat divides in two or in three (a
//! compound meter counted in dotted quarters, as the MIDI analysis counts 6/8 and 9/8), how many
//! beats make a bar (2, 3 or 4), and which beat of the bar comes first.
//!
//! Touch this when bars are counted wrongly. Every beat gets a few beat-synchronous facts: its
//! chroma, how much the harmony changes at it, the bass onset at it and its accent. The bar length
//! is the one whose places in the bar explain most of each fact's variation (an F statistic per
//! fact, summed); the phase is the one that puts harmonic changes, then bass notes, on the first
//! beat.

use super::spectrum::{FRAMES_PER_S, Features};

/// The meter found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Meter {
    /// Beats in a bar: 2, 3 or 4.
    pub beats_per_bar: usize,
    /// Whether each beat divides in three (6/8, 9/8, 12/8).
    pub compound: bool,
    /// The index of the first beat that starts a bar (less than `beats_per_bar`).
    pub first_downbeat: usize,
}

impl Meter {
    /// The time signature that writes this meter: 2/4, 3/4, 4/4, or 6/8, 9/8, 12/8.
    pub fn signature(&self) -> (u32, u32) {
        let beats = self.beats_per_bar as u32;
        if self.compound {
            (3 * beats, 8)
        } else {
            (beats, 4)
        }
    }
}

/// The beat-synchronous facts of one beat (from it to the next).
#[derive(Clone, Debug)]
struct BeatFacts {
    chroma: [f32; 12],
    accent: f32,
    bass: f32,
    harmonic_change: f32,
}

fn window_max(values: &[f32], centre: f64, half: usize) -> f32 {
    if values.is_empty() {
        return 0.0;
    }
    let c = centre.round().max(0.0) as usize;
    let lo = c.saturating_sub(half).min(values.len() - 1);
    let hi = (c + half + 1).min(values.len());
    values[lo..hi.max(lo + 1)]
        .iter()
        .fold(0.0f32, |a, &b| a.max(b))
}

fn normalise(v: &mut [f32]) {
    let norm = v.iter().map(|x| x * x).sum::<f32>().sqrt();
    if norm > 1e-9 {
        for x in v {
            *x /= norm;
        }
    }
}

fn cosine(a: &[f32], b: &[f32]) -> f32 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The ratio of ternary to binary subdivision of the beats: above 1, the beats divide in three.
pub fn ternary_ratio(activation: &[f32], beats_s: &[f64]) -> f64 {
    let (mut thirds, mut halves) = (0.0f64, 0.0f64);
    for pair in beats_s.windows(2) {
        let a = pair[0] * FRAMES_PER_S;
        let len = (pair[1] - pair[0]) * FRAMES_PER_S;
        let at = |f: f64| f64::from(window_max(activation, a + f * len, 1));
        thirds += 0.5 * (at(1.0 / 3.0) + at(2.0 / 3.0));
        halves += at(0.5).max(0.5 * (at(0.25) + at(0.75)));
    }
    if halves <= 1e-9 {
        if thirds > 1e-9 { 10.0 } else { 1.0 }
    } else {
        thirds / halves
    }
}

fn beat_facts(features: &Features, activation: &[f32], beats_s: &[f64]) -> Vec<BeatFacts> {
    let n = features.len();
    let low_max = features.low_flux.iter().fold(1e-9f32, |a, &b| a.max(b));
    let mut facts: Vec<BeatFacts> = beats_s
        .iter()
        .enumerate()
        .map(|(i, &b)| {
            let start = b * FRAMES_PER_S;
            let end = beats_s
                .get(i + 1)
                .map_or(start + 50.0, |&next| next * FRAMES_PER_S);
            let mut chroma = [0.0f32; 12];
            let lo = (start.round() as usize).min(n);
            let hi = (end.round() as usize).clamp(lo, n);
            for c in &features.chroma[lo..hi] {
                for (sum, v) in chroma.iter_mut().zip(c) {
                    *sum += v;
                }
            }
            // Remove the chroma's floor so noise does not look like every pitch class.
            let floor = chroma.iter().fold(f32::INFINITY, |a, &b| a.min(b));
            for v in &mut chroma {
                *v -= floor;
            }
            normalise(&mut chroma);
            BeatFacts {
                chroma,
                accent: window_max(activation, start, 2),
                bass: window_max(&features.low_flux, start, 2) / low_max,
                harmonic_change: 0.0,
            }
        })
        .collect();
    for i in 1..facts.len() {
        // Harmony over the two beats before against the two from here.
        let mut before = [0.0f32; 12];
        let mut after = [0.0f32; 12];
        for j in i.saturating_sub(2)..i {
            for (s, v) in before.iter_mut().zip(&facts[j].chroma) {
                *s += v;
            }
        }
        for j in i..(i + 2).min(facts.len()) {
            for (s, v) in after.iter_mut().zip(&facts[j].chroma) {
                *s += v;
            }
        }
        normalise(&mut before);
        normalise(&mut after);
        facts[i].harmonic_change = 1.0 - cosine(&before, &after);
    }
    facts
}

/// Standard scores of `values` (0 where they do not vary).
fn z_scores(values: impl Iterator<Item = f32>) -> Vec<f64> {
    let v: Vec<f64> = values.map(f64::from).collect();
    let n = v.len().max(1) as f64;
    let mean = v.iter().sum::<f64>() / n;
    let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n).sqrt();
    v.iter()
        .map(|x| if sd > 1e-9 { (x - mean) / sd } else { 0.0 })
        .collect()
}

/// The downbeat evidence of each beat: harmonic change first, bass onsets second, in standard
/// scores. (Accents are left out: a backbeat's snare is often the loudest onset of a bar.)
fn downbeat_evidence(harmony: &[f64], bass: &[f64]) -> Vec<f64> {
    harmony.iter().zip(bass).map(|(h, b)| h + 0.5 * b).collect()
}

/// The best phase for `beats_per_bar` and its contrast: the mean evidence on that phase's beats
/// minus the mean on the others.
fn best_phase(evidence: &[f64], beats_per_bar: usize) -> (usize, f64) {
    let mut sums = vec![0.0f64; beats_per_bar];
    let mut counts = vec![0usize; beats_per_bar];
    for (i, e) in evidence.iter().enumerate() {
        sums[i % beats_per_bar] += e;
        counts[i % beats_per_bar] += 1;
    }
    let total: f64 = sums.iter().sum();
    let all: usize = counts.iter().sum();
    let mut best = (0, f64::NEG_INFINITY);
    for p in 0..beats_per_bar {
        if counts[p] == 0 || all == counts[p] {
            continue;
        }
        let on = sums[p] / counts[p] as f64;
        let off = (total - sums[p]) / (all - counts[p]) as f64;
        if on - off > best.1 {
            best = (p, on - off);
        }
    }
    if best.1.is_finite() { best } else { (0, 0.0) }
}

/// How much of the evidence's variance the beat's place in a bar of `beats_per_bar` explains, as
/// the F statistic of a one-way analysis of variance (groups: the places in the bar), so that
/// longer bars, which always explain a little more, gain only when they explain it well.
fn grouping_f(evidence: &[f64], beats_per_bar: usize) -> f64 {
    let n = evidence.len();
    if n <= beats_per_bar + 1 {
        return 0.0;
    }
    let mean = evidence.iter().sum::<f64>() / n as f64;
    let mut sums = vec![0.0f64; beats_per_bar];
    let mut counts = vec![0usize; beats_per_bar];
    for (i, e) in evidence.iter().enumerate() {
        sums[i % beats_per_bar] += e;
        counts[i % beats_per_bar] += 1;
    }
    let between: f64 = (0..beats_per_bar)
        .filter(|&p| counts[p] > 0)
        .map(|p| counts[p] as f64 * (sums[p] / counts[p] as f64 - mean).powi(2))
        .sum();
    let total: f64 = evidence.iter().map(|e| (e - mean).powi(2)).sum();
    let within = (total - between).max(1e-12);
    (between / (beats_per_bar - 1) as f64) / (within / (n - beats_per_bar) as f64)
}

/// The meter of `beats_s` (seconds) over the recording's features and activation.
pub fn detect(features: &Features, activation: &[f32], beats_s: &[f64]) -> Meter {
    let compound = ternary_ratio(activation, beats_s) > 1.0;
    if beats_s.len() < 4 {
        return Meter {
            beats_per_bar: if compound { 2 } else { 4 },
            compound,
            first_downbeat: 0,
        };
    }
    let facts = beat_facts(features, activation, beats_s);
    let harmony = z_scores(facts.iter().map(|f| f.harmonic_change));
    let bass = z_scores(facts.iter().map(|f| f.bass));
    let accent = z_scores(facts.iter().map(|f| f.accent));
    let evidence = downbeat_evidence(&harmony, &bass);
    let mut best = (4usize, 0usize, f64::NEG_INFINITY);
    for beats_per_bar in [2usize, 3, 4] {
        // How strongly each cue follows a bar of this length, whatever its phase.
        let score = grouping_f(&harmony, beats_per_bar)
            + grouping_f(&bass, beats_per_bar)
            + grouping_f(&accent, beats_per_bar);
        let (phase, _) = best_phase(&evidence, beats_per_bar);
        if score > best.2 {
            best = (beats_per_bar, phase, score);
        }
    }
    Meter {
        beats_per_bar: best.0,
        compound,
        first_downbeat: best.1,
    }
}
