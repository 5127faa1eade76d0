//! What a recording adds beyond beats: energy per beat, sections found by novelty, and coarse
//! drum hits (kick, snare, hi-hat) from the band fluxes.
//!
//! Touch this to change how sections are cut or drums told apart. Sections: a checkerboard kernel
//! slid along the diagonal of the beats' self-similarity (chroma and loudness), whose peaks are
//! where the music before differs most from the music after (Foote's novelty), kept at least
//! eight bars apart and moved to the nearest downbeat. Drums: an onset whose rise is mostly below
//! 150 Hz is a kick, one broad in the mid and high bands a snare, and a peak of the band above
//! 5 kHz alone a hi-hat. Coarse: a bass note can pass for a kick, a strummed chord for a snare.

use super::onsets::EnvelopeOnset;
use super::spectrum::{FRAMES_PER_S, Features};

/// Beats each side of the novelty kernel.
const NOVELTY_HALF_BEATS: usize = 8;
/// Sections are at least this many bars long.
const MIN_SECTION_BARS: usize = 8;
/// A peak of the high band must reach this fraction of its typical peak to be a hi-hat.
const HI_HAT_FRACTION: f32 = 0.3;
/// A novelty peak must reach this fraction of the largest to start a section.
const NOVELTY_FRACTION: f64 = 0.35;

/// Mean RMS of each beat (from it to the next), scaled so the loudest beat is 1.
pub fn beat_energy(features: &Features, beats_s: &[f64]) -> Vec<f32> {
    let n = features.len();
    let mut energy: Vec<f32> = beats_s
        .iter()
        .enumerate()
        .map(|(i, &b)| {
            let lo = ((b * FRAMES_PER_S).round() as usize).min(n);
            let end_s = beats_s.get(i + 1).copied().unwrap_or(b + 0.5);
            let hi = ((end_s * FRAMES_PER_S).round() as usize).clamp(lo, n);
            if hi == lo {
                return 0.0;
            }
            features.rms[lo..hi].iter().sum::<f32>() / (hi - lo) as f32
        })
        .collect();
    let max = energy.iter().fold(0.0f32, |a, &b| a.max(b));
    if max > 0.0 {
        for e in &mut energy {
            *e /= max;
        }
    }
    energy
}

/// Beat indices where sections start (the first is always 0), from beat chroma and energy.
pub fn section_starts(
    features: &Features,
    beats_s: &[f64],
    energy: &[f32],
    downbeats: &[usize],
    beats_per_bar: usize,
) -> Vec<usize> {
    let n_beats = beats_s.len();
    let mut starts = vec![0];
    let k = NOVELTY_HALF_BEATS;
    if n_beats < 4 * k {
        return starts;
    }
    let n = features.len();
    let vectors: Vec<[f32; 13]> = (0..n_beats)
        .map(|i| {
            let lo = ((beats_s[i] * FRAMES_PER_S).round() as usize).min(n);
            let hi = beats_s
                .get(i + 1)
                .map_or(n, |&e| ((e * FRAMES_PER_S).round() as usize).min(n))
                .max(lo);
            let mut v = [0.0f32; 13];
            for c in &features.chroma[lo..hi] {
                for (s, x) in v.iter_mut().zip(c) {
                    *s += x;
                }
            }
            let floor = v[..12].iter().fold(f32::INFINITY, |a, &b| a.min(b));
            for x in &mut v[..12] {
                *x -= floor;
            }
            let norm = v[..12].iter().map(|x| x * x).sum::<f32>().sqrt().max(1e-9);
            for x in &mut v[..12] {
                *x /= norm;
            }
            v[12] = 2.0 * energy.get(i).copied().unwrap_or(0.0);
            v
        })
        .collect();
    let similarity = |a: usize, b: usize| -> f64 {
        let (x, y) = (&vectors[a], &vectors[b]);
        let chroma: f32 = x[..12].iter().zip(&y[..12]).map(|(p, q)| p * q).sum();
        f64::from(chroma - (x[12] - y[12]).abs())
    };
    let mut novelty = vec![0.0f64; n_beats];
    for (i, slot) in novelty.iter_mut().enumerate().take(n_beats - k).skip(k) {
        let mut sum = 0.0;
        for a in i - k..i + k {
            for b in i - k..i + k {
                let same_side = (a < i) == (b < i);
                let s = similarity(a, b);
                sum += if same_side { s } else { -s };
            }
        }
        *slot = sum / (4 * k * k) as f64;
    }
    let max = novelty.iter().fold(0.0f64, |a, &b| a.max(b));
    if max <= 0.0 {
        return starts;
    }
    let min_gap = MIN_SECTION_BARS * beats_per_bar.max(1);
    let mut peaks: Vec<usize> = (1..n_beats - 1)
        .filter(|&i| {
            novelty[i] >= NOVELTY_FRACTION * max
                && novelty[i] >= novelty[i - 1]
                && novelty[i] > novelty[i + 1]
        })
        .collect();
    peaks.sort_by(|&a, &b| novelty[b].total_cmp(&novelty[a]));
    let mut chosen: Vec<usize> = Vec::new();
    for p in peaks {
        let snapped = downbeats
            .iter()
            .copied()
            .min_by_key(|&d| d.abs_diff(p))
            .unwrap_or(p);
        if snapped >= min_gap
            && snapped + min_gap / 2 <= n_beats
            && chosen.iter().all(|&c| c.abs_diff(snapped) >= min_gap)
        {
            chosen.push(snapped);
        }
    }
    chosen.sort_unstable();
    starts.extend(chosen);
    starts
}

/// The kind of a drum hit, told coarsely from the spectrum.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DrumKind {
    /// A rise mostly below 150 Hz.
    Kick,
    /// A rise broad across the mid and high bands.
    Snare,
    /// A rise mostly above 5 kHz.
    HiHat,
}

impl DrumKind {
    /// Lower-case name, as in mapping files (`kick`, `snare`, `hi_hat`).
    pub fn name(self) -> &'static str {
        match self {
            DrumKind::Kick => "kick",
            DrumKind::Snare => "snare",
            DrumKind::HiHat => "hi_hat",
        }
    }
}

/// The 90th percentile of the peaks of `values` (1 when it has none), for scaling a band.
fn typical_peak(values: &[f32]) -> f32 {
    let mut peaks: Vec<f32> = (1..values.len().saturating_sub(1))
        .filter(|&i| values[i] > values[i - 1] && values[i] >= values[i + 1] && values[i] > 0.0)
        .map(|i| values[i])
        .collect();
    if peaks.is_empty() {
        return 1.0;
    }
    let k = (peaks.len() * 9 / 10).min(peaks.len() - 1);
    peaks.select_nth_unstable_by(k, f32::total_cmp).1.max(1e-6)
}

/// Drum hits: at each onset, a kick where the rise is mostly low and a snare where it is broad
/// in the mid and high bands; and a hi-hat at each peak of the high band (hi-hats are often too
/// quiet to be onsets of the whole envelope) that is not a snare. Frames (fractional), kinds and
/// strengths 0–1, in time order.
pub fn drum_hits(features: &Features, onsets: &[EnvelopeOnset]) -> Vec<(f64, DrumKind, f32)> {
    // Each band is scaled by its typical value at onsets.
    let typical = |values: &[f32]| {
        let mut v: Vec<f32> = onsets
            .iter()
            .map(|o| at(values, o.frame))
            .filter(|&x| x > 0.0)
            .collect();
        if v.is_empty() {
            return typical_peak(values);
        }
        let k = (v.len() * 9 / 10).min(v.len() - 1);
        v.select_nth_unstable_by(k, f32::total_cmp).1.max(1e-6)
    };
    let (low_t, mid_t, high_t) = (
        typical(&features.low_flux),
        typical(&features.mid_flux),
        typical(&features.high_flux),
    );
    let band = |frame: f64| {
        (
            at(&features.low_flux, frame) / low_t,
            at(&features.mid_flux, frame) / mid_t,
            at(&features.high_flux, frame) / high_t,
        )
    };
    let mut hits = Vec::new();
    let mut snare_frames = Vec::new();
    for o in onsets {
        let (low, mid, high) = band(o.frame);
        if low > 0.5 && low > 1.5 * mid {
            hits.push((o.frame, DrumKind::Kick, o.strength));
        }
        if mid > 0.4 && high > 0.5 {
            hits.push((o.frame, DrumKind::Snare, o.strength));
            snare_frames.push(o.frame);
        }
    }
    let high = &features.high_flux;
    let n = high.len();
    for i in 1..n.saturating_sub(1) {
        let v = high[i];
        let lo = i.saturating_sub(3);
        let hi = (i + 4).min(n);
        if v / high_t < HI_HAT_FRACTION || high[lo..hi].iter().any(|&w| w > v) {
            continue;
        }
        let frame = i as f64;
        if snare_frames.iter().any(|&s| (s - frame).abs() <= 2.0) {
            continue;
        }
        hits.push((frame, DrumKind::HiHat, (v / high_t).min(1.0)));
    }
    hits.sort_by(|a, b| a.0.total_cmp(&b.0));
    hits
}

/// The largest value within a frame of `frame`.
fn at(values: &[f32], frame: f64) -> f32 {
    let i = frame.round().max(0.0) as usize;
    let lo = i.saturating_sub(1).min(values.len());
    let hi = (i + 2).min(values.len());
    values[lo..hi].iter().fold(0.0f32, |a, &b| a.max(b))
}
