//! Frame features: the mono analysis stream cut into Hann-windowed frames (a hop of 240 samples at
//! 24 kHz: 100 frames a second; 1024 samples for the onset bands, which keeps onsets sharp in time,
//! 2048 for chroma, which needs the finer frequencies), and from each frame's spectra the few
//! numbers the later stages need — the onset envelope (SuperFlux: log-filtered spectral flux against a
//! frequency-max-filtered earlier frame), the same flux in a low, mid and high band (drum hits),
//! a chroma vector (harmonic change, sections) and the frame's loudness.
//!
//! Touch this to change the frame size, the filterbank or what is kept per frame. Frame `n` is
//! centred on `n / FRAMES_PER_S` seconds (the stream starts with half a frame of silence). The
//! per-frame step allocates nothing; what is kept is 17 numbers a frame (about 7 kB a second).

use std::sync::Arc;

use realfft::num_complex::Complex;
use realfft::{RealFftPlanner, RealToComplex};

use super::resample::ANALYSIS_RATE_HZ;

/// Samples in a frame: the chroma's, the longer one.
pub const FRAME_LEN: usize = 2048;
/// Samples in the onset bands' frame, centred on the same sample.
const FLUX_FRAME_LEN: usize = 1024;
/// Samples between frame centres.
pub const HOP: usize = 240;
/// Frames a second.
pub const FRAMES_PER_S: f64 = ANALYSIS_RATE_HZ as f64 / HOP as f64;
/// Log-spaced bands per octave of the onset filterbank.
const BANDS_PER_OCTAVE: f64 = 12.0;
/// Lowest and highest filterbank frequencies.
const FILTER_MIN_HZ: f64 = 30.0;
const FILTER_MAX_HZ: f64 = 11_000.0;
/// Frames back the flux compares with: where the Hann window has fallen to half its peak.
const FLUX_LAG_FRAMES: usize = 1;
/// Bands each side of the maximum filter on the earlier frame (SuperFlux's vibrato suppression).
const MAX_FILTER_BANDS: usize = 1;
/// Band edges of the drum fluxes: below `LOW_MAX_HZ` is kick, above `HIGH_MIN_HZ` hi-hat.
const LOW_MAX_HZ: f64 = 150.0;
const MID_MAX_HZ: f64 = 4_000.0;
const HIGH_MIN_HZ: f64 = 5_000.0;
/// Chroma comes from bins between these frequencies.
const CHROMA_MIN_HZ: f64 = 65.0;
const CHROMA_MAX_HZ: f64 = 2_100.0;

/// The per-frame features of a whole recording.
#[derive(Clone, Debug, Default)]
pub struct Features {
    /// SuperFlux over all bands: the onset envelope.
    pub flux: Vec<f32>,
    /// The flux below 150 Hz (kick drums, bass notes).
    pub low_flux: Vec<f32>,
    /// The flux from 150 Hz to 4 kHz (snares, most notes).
    pub mid_flux: Vec<f32>,
    /// The flux above 5 kHz (hi-hats, cymbals, noise).
    pub high_flux: Vec<f32>,
    /// RMS of the frame's samples (full scale = 1).
    pub rms: Vec<f32>,
    /// Chroma: log-compressed spectral magnitude folded onto the 12 pitch classes (C = 0).
    pub chroma: Vec<[f32; 12]>,
    /// Samples of the recording at the analysis rate.
    pub samples: u64,
}

impl Features {
    /// Frames held.
    pub fn len(&self) -> usize {
        self.flux.len()
    }

    /// Whether no frame is held.
    pub fn is_empty(&self) -> bool {
        self.flux.is_empty()
    }

    /// The recording's length in seconds.
    pub fn duration_s(&self) -> f64 {
        self.samples as f64 / f64::from(ANALYSIS_RATE_HZ)
    }
}

/// One triangular filter of the log filterbank: weights for bins `start..start + weights.len()`.
#[derive(Clone, Debug)]
struct Filter {
    start: usize,
    weights: Vec<f32>,
}

/// Which drum band a filterbank band belongs to.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Band {
    Low,
    Mid,
    High,
    None,
}

/// Streams samples in and features out, frame by frame.
pub struct FeatureExtractor {
    fft: Arc<dyn RealToComplex<f32>>,
    flux_fft: Arc<dyn RealToComplex<f32>>,
    window: Vec<f32>,
    flux_window: Vec<f32>,
    /// The last `FRAME_LEN` samples (a sliding buffer, refilled every hop).
    ring: Vec<f32>,
    /// Samples in `ring` since the last frame.
    since_frame: usize,
    frame: Vec<f32>,
    spectrum: Vec<Complex<f32>>,
    scratch: Vec<Complex<f32>>,
    magnitude: Vec<f32>,
    flux_frame: Vec<f32>,
    flux_spectrum: Vec<Complex<f32>>,
    flux_scratch: Vec<Complex<f32>>,
    flux_magnitude: Vec<f32>,
    filters: Vec<Filter>,
    bands: Vec<Band>,
    /// Log-filtered spectra of the last frames, newest last, already maximum-filtered.
    history: Vec<Vec<f32>>,
    log_bands: Vec<f32>,
    chroma_bins: Vec<(usize, u8)>,
    samples_in: u64,
    out: Features,
}

impl std::fmt::Debug for FeatureExtractor {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FeatureExtractor")
            .field("frames", &self.out.len())
            .field("bands", &self.filters.len())
            .finish_non_exhaustive()
    }
}

fn bin_hz(bin: usize, frame_len: usize) -> f64 {
    bin as f64 * f64::from(ANALYSIS_RATE_HZ) / frame_len as f64
}

fn hann(len: usize) -> Vec<f32> {
    (0..len)
        .map(|i| {
            let phase = 2.0 * std::f64::consts::PI * i as f64 / len as f64;
            (0.5 - 0.5 * phase.cos()) as f32
        })
        .collect()
}

/// Triangular filters on log-spaced centres, one per distinct FFT bin, each with unit area.
fn log_filterbank() -> Vec<Filter> {
    let bin_of =
        |hz: f64| (hz * FLUX_FRAME_LEN as f64 / f64::from(ANALYSIS_RATE_HZ)).round() as usize;
    let mut centres: Vec<usize> = Vec::new();
    let mut hz = FILTER_MIN_HZ;
    while hz <= FILTER_MAX_HZ {
        let bin = bin_of(hz);
        if centres.last() != Some(&bin) {
            centres.push(bin);
        }
        hz *= 2f64.powf(1.0 / BANDS_PER_OCTAVE);
    }
    centres
        .windows(3)
        .map(|w| {
            let (left, centre, right) = (w[0], w[1], w[2]);
            let mut weights: Vec<f32> = (left..=right)
                .map(|bin| {
                    if bin <= centre {
                        if centre == left {
                            1.0
                        } else {
                            (bin - left) as f32 / (centre - left) as f32
                        }
                    } else {
                        (right - bin) as f32 / (right - centre) as f32
                    }
                })
                .collect();
            // Trim the zero ends, then give the filter unit area.
            let first = weights.iter().position(|&w| w > 0.0).unwrap_or(0);
            let last = weights.iter().rposition(|&w| w > 0.0).unwrap_or(0);
            weights = weights[first..=last].to_vec();
            let area: f32 = weights.iter().sum();
            for w in &mut weights {
                *w /= area;
            }
            Filter {
                start: left + first,
                weights,
            }
        })
        .collect()
}

impl Default for FeatureExtractor {
    fn default() -> Self {
        Self::new()
    }
}

impl FeatureExtractor {
    /// An extractor at [`ANALYSIS_RATE_HZ`]; all buffers are allocated here.
    pub fn new() -> FeatureExtractor {
        let mut planner = RealFftPlanner::<f32>::new();
        let fft = planner.plan_fft_forward(FRAME_LEN);
        let flux_fft = planner.plan_fft_forward(FLUX_FRAME_LEN);
        let filters = log_filterbank();
        let bands = filters
            .iter()
            .map(|f| {
                let centre_hz = bin_hz(f.start + f.weights.len() / 2, FLUX_FRAME_LEN);
                if centre_hz < LOW_MAX_HZ {
                    Band::Low
                } else if centre_hz < MID_MAX_HZ {
                    Band::Mid
                } else if centre_hz >= HIGH_MIN_HZ {
                    Band::High
                } else {
                    Band::None
                }
            })
            .collect();
        let chroma_bins = (1..FRAME_LEN / 2)
            .filter(|&b| (CHROMA_MIN_HZ..CHROMA_MAX_HZ).contains(&bin_hz(b, FRAME_LEN)))
            .map(|b| {
                let midi = 69.0 + 12.0 * (bin_hz(b, FRAME_LEN) / 440.0).log2();
                (b, (midi.round() as i64).rem_euclid(12) as u8)
            })
            .collect();
        let n_bands = filters.len();
        FeatureExtractor {
            spectrum: fft.make_output_vec(),
            scratch: fft.make_scratch_vec(),
            frame: fft.make_input_vec(),
            fft,
            window: hann(FRAME_LEN),
            flux_spectrum: flux_fft.make_output_vec(),
            flux_scratch: flux_fft.make_scratch_vec(),
            flux_frame: flux_fft.make_input_vec(),
            flux_magnitude: vec![0.0; FLUX_FRAME_LEN / 2 + 1],
            flux_fft,
            flux_window: hann(FLUX_FRAME_LEN),
            // Half a frame of silence first, so frame 0 is centred on time 0.
            ring: vec![0.0; FRAME_LEN / 2],
            since_frame: HOP,
            magnitude: vec![0.0; FRAME_LEN / 2 + 1],
            history: vec![vec![0.0; n_bands]; FLUX_LAG_FRAMES],
            log_bands: vec![0.0; n_bands],
            filters,
            bands,
            chroma_bins,
            samples_in: 0,
            out: Features::default(),
        }
    }

    /// Takes the next samples of the mono stream.
    pub fn push(&mut self, samples: &[f32]) {
        self.samples_in += samples.len() as u64;
        for &x in samples {
            self.ring.push(x);
            if self.ring.len() >= FRAME_LEN && self.since_frame >= HOP {
                self.process_frame();
            }
            self.since_frame += 1;
        }
    }

    /// Pads the end with silence until every sample has been the centre of a frame's hop, and
    /// gives the features.
    pub fn finish(mut self) -> Features {
        let frames_due = self.samples_in.div_ceil(HOP as u64) as usize;
        while self.out.len() < frames_due {
            self.ring.push(0.0);
            if self.ring.len() >= FRAME_LEN && self.since_frame >= HOP {
                self.process_frame();
            }
            self.since_frame += 1;
        }
        self.out.samples = self.samples_in;
        self.out
    }

    fn process_frame(&mut self) {
        self.since_frame = 0;
        let start = self.ring.len() - FRAME_LEN;
        let samples = &self.ring[start..];
        let mut sum_sq = 0.0f32;
        for ((out, &x), &w) in self.frame.iter_mut().zip(samples).zip(&self.window) {
            *out = x * w;
            sum_sq += x * x;
        }
        self.out.rms.push((sum_sq / FRAME_LEN as f32).sqrt());
        let inner = &samples[(FRAME_LEN - FLUX_FRAME_LEN) / 2..(FRAME_LEN + FLUX_FRAME_LEN) / 2];
        for ((out, &x), &w) in self.flux_frame.iter_mut().zip(inner).zip(&self.flux_window) {
            *out = x * w;
        }
        // Keep the ring from growing: drop all but the frame's last `FRAME_LEN - HOP` samples.
        if self.ring.len() > 4 * FRAME_LEN {
            self.ring.drain(..start + HOP);
        }
        // The sizes are the planners' own, so the transforms cannot fail.
        let _ =
            self.fft
                .process_with_scratch(&mut self.frame, &mut self.spectrum, &mut self.scratch);
        for (m, c) in self.magnitude.iter_mut().zip(&self.spectrum) {
            *m = c.norm_sqr().sqrt();
        }
        let _ = self.flux_fft.process_with_scratch(
            &mut self.flux_frame,
            &mut self.flux_spectrum,
            &mut self.flux_scratch,
        );
        for (m, c) in self.flux_magnitude.iter_mut().zip(&self.flux_spectrum) {
            *m = c.norm_sqr().sqrt();
        }
        for (value, filter) in self.log_bands.iter_mut().zip(&self.filters) {
            let bins = &self.flux_magnitude[filter.start..filter.start + filter.weights.len()];
            let energy: f32 = bins.iter().zip(&filter.weights).map(|(m, w)| m * w).sum();
            *value = (1.0 + energy).ln() * std::f32::consts::LOG10_E;
        }
        let reference = &self.history[0];
        let (mut all, mut low, mut mid, mut high) = (0.0f32, 0.0f32, 0.0f32, 0.0f32);
        for ((value, &old), band) in self.log_bands.iter().zip(reference).zip(&self.bands) {
            let rise = (value - old).max(0.0);
            all += rise;
            match band {
                Band::Low => low += rise,
                Band::Mid => mid += rise,
                Band::High => high += rise,
                Band::None => {}
            }
        }
        self.out.flux.push(all);
        self.out.low_flux.push(low);
        self.out.mid_flux.push(mid);
        self.out.high_flux.push(high);

        // The newest spectrum, maximum-filtered across bands, becomes the reference
        // `FLUX_LAG_FRAMES` frames on.
        self.history.rotate_left(1);
        let newest = self.history.last_mut().expect("FLUX_LAG_FRAMES > 0");
        let n = self.log_bands.len();
        for (b, slot) in newest.iter_mut().enumerate() {
            let lo = b.saturating_sub(MAX_FILTER_BANDS);
            let hi = (b + MAX_FILTER_BANDS + 1).min(n);
            *slot = self.log_bands[lo..hi]
                .iter()
                .fold(f32::NEG_INFINITY, |a, &v| a.max(v));
        }

        let mut chroma = [0.0f32; 12];
        for &(bin, class) in &self.chroma_bins {
            chroma[usize::from(class)] += (1.0 + self.magnitude[bin]).ln();
        }
        self.out.chroma.push(chroma);
    }
}
