//! Onsets: the peaks of the onset envelope (SuperFlux, its bands below 150 Hz weighted down) that
//! stand out from their neighbourhood, each with a strength in 0–1.
//!
//! Touch this to change how sensitive onset detection is. A frame is an onset when it is the
//! maximum of the envelope from 30 ms before to 30 ms after, reaches an absolute threshold (the
//! flux is a difference of log magnitudes, so the threshold holds at any level well above the
//! noise floor), exceeds the mean of the 100 ms around it by a fraction of the envelope's typical
//! peak height, and comes at least 30 ms after the previous onset. Low bands weigh less because
//! a piano's dampers and pedal thump there without starting a note; kicks still show in the mid
//! bands. The thresholds were set on madmom's two annotated recordings (`tests/recording.rs`).
//! The strength is the peak's height over the 95th percentile of all peaks, at most 1.

use super::peaks::refine;

/// Frames each side a peak must be the maximum of.
const MAX_HALF_WIDTH: usize = 3;
/// Frames before and after whose mean a peak must exceed.
const AVG_HALF_WIDTH: usize = 10;
/// Onsets closer than this many frames to the previous one are merged into it.
const COMBINE_FRAMES: usize = 3;
/// The threshold over the local mean, as a fraction of the typical (95th-percentile) peak.
const THRESHOLD_FRACTION: f32 = 0.08;
/// The least envelope value an onset may have (summed rises of log10 magnitude).
const ABSOLUTE_THRESHOLD: f32 = 0.5;
/// The weight of the bands below 150 Hz in the onset envelope.
pub const LOW_BAND_WEIGHT: f32 = 0.3;

/// The onset envelope: the flux with its low bands weighted by [`LOW_BAND_WEIGHT`].
pub fn envelope(flux: &[f32], low_flux: &[f32]) -> Vec<f32> {
    flux.iter()
        .zip(low_flux)
        .map(|(&f, &low)| f - (1.0 - LOW_BAND_WEIGHT) * low)
        .collect()
}

/// An onset found in the envelope.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnvelopeOnset {
    /// Where, in frames (fractional: interpolated between frames).
    pub frame: f64,
    /// How strong, 0–1.
    pub strength: f32,
}

/// The onsets of `envelope`, in time order.
pub fn detect(envelope: &[f32]) -> Vec<EnvelopeOnset> {
    let n = envelope.len();
    let mut peaks: Vec<f32> = (1..n.saturating_sub(1))
        .filter(|&i| envelope[i] > envelope[i - 1] && envelope[i] >= envelope[i + 1])
        .map(|i| envelope[i])
        .collect();
    if peaks.is_empty() {
        return Vec::new();
    }
    let typical = {
        let k = ((peaks.len() as f64) * 0.95) as usize;
        let k = k.min(peaks.len() - 1);
        *peaks.select_nth_unstable_by(k, f32::total_cmp).1
    };
    if typical <= 0.0 {
        return Vec::new();
    }
    let threshold = THRESHOLD_FRACTION * typical;
    let floor = ABSOLUTE_THRESHOLD.max(threshold);
    let mut prefix = Vec::with_capacity(n + 1);
    prefix.push(0.0f64);
    for &v in envelope {
        prefix.push(prefix.last().copied().unwrap_or(0.0) + f64::from(v));
    }
    let mut out: Vec<EnvelopeOnset> = Vec::new();
    let mut last_frame: Option<usize> = None;
    for i in 0..n {
        let v = envelope[i];
        if v < floor {
            continue;
        }
        let lo = i.saturating_sub(MAX_HALF_WIDTH);
        let hi = (i + MAX_HALF_WIDTH + 1).min(n);
        if envelope[lo..hi].iter().any(|&w| w > v) {
            continue;
        }
        let alo = i.saturating_sub(AVG_HALF_WIDTH);
        let ahi = (i + AVG_HALF_WIDTH + 1).min(n);
        let mean = ((prefix[ahi] - prefix[alo]) / (ahi - alo) as f64) as f32;
        if v < mean + threshold {
            continue;
        }
        if last_frame.is_some_and(|last| i - last < COMBINE_FRAMES) {
            continue;
        }
        last_frame = Some(i);
        out.push(EnvelopeOnset {
            frame: i as f64 + refine(envelope, i),
            strength: (v / typical).min(1.0),
        });
    }
    out
}
