//! Tempo: the onset envelope turned into a beat activation, its autocorrelation, and the choice
//! of the beat period (the metrical level the beats are counted at) and the tempo range that
//! bound the tracker.
//!
//! Touch this when the tracker counts at the wrong level (twice or half the notated tempo), or to
//! change the tempo prior. The activation is the flux above its local mean, divided by its local
//! maximum, so quiet and loud passages weigh alike. The period is the autocorrelation peak that
//! best combines its own strength, the strength of the levels it groups into and a log-normal
//! prior over tempo.

use super::peaks::moving_max;
use super::spectrum::FRAMES_PER_S;

/// Half-width of the moving mean taken off the flux, in frames.
const MEAN_HALF_WIDTH: usize = 10;
/// Half-width of the moving maximum that scales the activation, in frames.
const MAX_HALF_WIDTH: usize = 300;
/// The slowest and fastest beat the period is chosen from.
pub const MIN_BPM: f64 = 40.0;
/// See [`MIN_BPM`].
pub const MAX_BPM: f64 = 240.0;
/// Centre and width (in octaves) of the log-normal tempo prior.
const PRIOR_BPM: f64 = 120.0;
const PRIOR_OCTAVES: f64 = 0.7;

/// The extra weight of the bands below 150 Hz in the beat envelope: bass notes and kicks mark
/// the beat more often than chords and melody do (an off-beat chord over a bass on the beat).
const BASS_EMPHASIS: f32 = 1.5;

/// The envelope the beats follow: the flux with the low bands' rise counted `1 + BASS_EMPHASIS`
/// times.
pub fn beat_envelope(flux: &[f32], low_flux: &[f32]) -> Vec<f32> {
    flux.iter()
        .zip(low_flux)
        .map(|(&f, &low)| f + BASS_EMPHASIS * low)
        .collect()
}

/// The beat activation of an onset envelope: values in 0–1, one a frame.
pub fn activation(flux: &[f32]) -> Vec<f32> {
    let n = flux.len();
    let mut prefix = Vec::with_capacity(n + 1);
    prefix.push(0.0f64);
    for &f in flux {
        prefix.push(prefix.last().copied().unwrap_or(0.0) + f64::from(f));
    }
    let above: Vec<f32> = (0..n)
        .map(|i| {
            let lo = i.saturating_sub(MEAN_HALF_WIDTH);
            let hi = (i + MEAN_HALF_WIDTH + 1).min(n);
            let mean = (prefix[hi] - prefix[lo]) / (hi - lo) as f64;
            (f64::from(flux[i]) - mean).max(0.0) as f32
        })
        .collect();
    let local_max = moving_max(&above, MAX_HALF_WIDTH);
    let global_max = above.iter().fold(0.0f32, |a, &b| a.max(b));
    let floor = (global_max * 0.05).max(1e-6);
    above
        .iter()
        .zip(&local_max)
        .map(|(&a, &m)| (a / m.max(floor)).min(1.0))
        .collect()
}

/// The autocorrelation of `values` (mean removed) for lags `0..max_lag`, normalised so lag 0 is 1.
pub fn autocorrelation(values: &[f32], max_lag: usize) -> Vec<f64> {
    let n = values.len();
    let mean = values.iter().map(|&v| f64::from(v)).sum::<f64>() / n.max(1) as f64;
    let centred: Vec<f64> = values.iter().map(|&v| f64::from(v) - mean).collect();
    let mut acf: Vec<f64> = (0..max_lag.min(n))
        .map(|lag| {
            centred[lag..]
                .iter()
                .zip(&centred)
                .map(|(a, b)| a * b)
                .sum::<f64>()
                / (n - lag) as f64
        })
        .collect();
    let zero = acf.first().copied().unwrap_or(0.0);
    if zero > 0.0 {
        for v in &mut acf {
            *v /= zero;
        }
    }
    acf
}

/// The autocorrelation at a fractional lag, interpolated linearly (0 beyond the ends).
pub(crate) fn acf_at(acf: &[f64], lag: f64) -> f64 {
    if lag < 0.0 {
        return 0.0;
    }
    let i = lag.floor() as usize;
    if i + 1 >= acf.len() {
        return 0.0;
    }
    let t = lag - i as f64;
    acf[i] * (1.0 - t) + acf[i + 1] * t
}

/// The strongest autocorrelation within ±4 % of `lag` (peaks move a little with tempo changes).
pub(crate) fn acf_peak_near(acf: &[f64], lag: f64) -> f64 {
    let lo = (lag * 0.96).floor().max(1.0) as usize;
    let hi = ((lag * 1.04).ceil() as usize).min(acf.len().saturating_sub(1));
    (lo..=hi).map(|i| acf[i]).fold(0.0, f64::max)
}

/// Frames in a window of the local tempo estimate, and between windows.
const LOCAL_WINDOW_FRAMES: usize = 800;
const LOCAL_HOP_FRAMES: usize = 200;
/// How far (as a log ratio) a local tempo may stray from the chosen period before it weighs less.
const LOCAL_SPREAD: f64 = 0.5;
/// The tracker's range reaches this factor beyond the local tempi found.
const RANGE_MARGIN: f64 = 1.15;
/// The tracker's range never reaches further than this factor from the chosen period, so it
/// cannot slide to another metrical level.
const RANGE_LIMIT: f64 = 1.6;

/// The tempo range (slowest, fastest beat a minute) for the tracker: the local tempi at the
/// chosen period's level, from windows of 8 s, with a margin; narrow for a steady piece, as wide
/// as the piece's tempo changes otherwise (but never a metrical level away).
pub fn tracking_range(activation: &[f32], period_frames: f64) -> (f64, f64) {
    let min_lag = (period_frames / RANGE_LIMIT).floor().max(2.0) as usize;
    let max_lag = (period_frames * RANGE_LIMIT).ceil() as usize;
    let mut local: Vec<f64> = Vec::new();
    let mut start = 0;
    while start + LOCAL_WINDOW_FRAMES.min(activation.len()) <= activation.len() {
        let window = &activation[start..(start + LOCAL_WINDOW_FRAMES).min(activation.len())];
        if window.len() > 3 * max_lag && window.iter().any(|&a| a > 0.1) {
            let acf = autocorrelation(window, max_lag + 2);
            let best = (min_lag..=max_lag.min(acf.len() - 2))
                .filter(|&l| acf[l] > acf[l - 1] && acf[l] >= acf[l + 1] && acf[l] > 0.1)
                .max_by(|&a, &b| {
                    // Among the peaks, the one nearest the global period in log terms wins ties.
                    let score = |l: usize| {
                        let octaves = (l as f64 / period_frames).ln() / LOCAL_SPREAD;
                        acf[l] * (-0.5 * octaves * octaves).exp()
                    };
                    score(a).total_cmp(&score(b))
                });
            if let Some(lag) = best {
                local.push(lag as f64 + super::peaks::refine_f64(&acf, lag));
            }
        }
        if start + LOCAL_WINDOW_FRAMES >= activation.len() {
            break;
        }
        start += LOCAL_HOP_FRAMES;
    }
    let bpm = |frames: f64| 60.0 * FRAMES_PER_S / frames;
    let (mut fastest, mut slowest) = (period_frames, period_frames);
    if !local.is_empty() {
        local.sort_by(f64::total_cmp);
        let at = |q: f64| local[((local.len() - 1) as f64 * q).round() as usize];
        fastest = fastest.min(at(0.1));
        slowest = slowest.max(at(0.9));
    }
    let lo = (slowest * RANGE_MARGIN).min(period_frames * RANGE_LIMIT);
    let hi = (fastest / RANGE_MARGIN).max(period_frames / RANGE_LIMIT);
    (bpm(lo), bpm(hi))
}

/// The prior weight of a beat at `bpm`.
pub fn tempo_prior(bpm: f64) -> f64 {
    let octaves = (bpm / PRIOR_BPM).log2() / PRIOR_OCTAVES;
    (-0.5 * octaves * octaves).exp()
}

/// A beat period the autocorrelation supports, with what it was chosen on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PeriodCandidate {
    /// The period in frames (fractional: refined on the autocorrelation peak).
    pub period_frames: f64,
    /// The autocorrelation at the period.
    pub strength: f64,
    /// The score the choice maximises.
    pub score: f64,
}

impl PeriodCandidate {
    /// Beats a minute.
    pub fn bpm(&self) -> f64 {
        60.0 * FRAMES_PER_S / self.period_frames
    }
}

/// The local maxima of the autocorrelation between [`MAX_BPM`] and [`MIN_BPM`], scored, best
/// first.
pub fn period_candidates(acf: &[f64]) -> Vec<PeriodCandidate> {
    let min_lag = (60.0 * FRAMES_PER_S / MAX_BPM).floor() as usize;
    let max_lag =
        ((60.0 * FRAMES_PER_S / MIN_BPM).ceil() as usize).min(acf.len().saturating_sub(2));
    let mut out = Vec::new();
    for lag in min_lag.max(1)..=max_lag {
        if acf[lag] > acf[lag - 1] && acf[lag] >= acf[lag + 1] && acf[lag] > 0.0 {
            let period = lag as f64 + super::peaks::refine_f64(acf, lag);
            let strength = acf_at(acf, period);
            // A beat that groups into bars: its double and triple are strong too.
            let grouping = acf_peak_near(acf, 2.0 * period).max(acf_peak_near(acf, 3.0 * period));
            let bpm = 60.0 * FRAMES_PER_S / period;
            let score = (strength + 0.5 * grouping) * tempo_prior(bpm);
            out.push(PeriodCandidate {
                period_frames: period,
                strength,
                score,
            });
        }
    }
    out.sort_by(|a, b| b.score.total_cmp(&a.score));
    out
}
