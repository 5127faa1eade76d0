//! Unit tests of the recording stage on signals made here: click tracks and chords whose beats,
//! bars and onsets are known exactly, silence, and the resampler's timing.

use super::resample::{ANALYSIS_RATE_HZ, MonoStream};
use super::spectrum::{FRAMES_PER_S, FeatureExtractor, Features};
use super::*;

const RATE: f64 = ANALYSIS_RATE_HZ as f64;

/// A deterministic noise source in −1..1.
struct Noise(u64);

impl Noise {
    fn next(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((self.0 >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0
    }
}

/// Adds a click (a 30 ms burst of decaying noise) at `time_s`.
fn click(out: &mut [f32], time_s: f64, gain: f32, noise: &mut Noise) {
    let start = (time_s * RATE).round() as usize;
    for i in 0..(0.03 * RATE) as usize {
        if let Some(x) = out.get_mut(start + i) {
            *x += gain * noise.next() * (-(i as f32) / (0.004 * RATE as f32)).exp();
        }
    }
}

/// Adds a decaying tone of `frequency_hz` from `time_s` for `length_s`.
fn tone(out: &mut [f32], time_s: f64, length_s: f64, frequency_hz: f64, gain: f32) {
    let start = (time_s * RATE).round() as usize;
    for i in 0..(length_s * RATE) as usize {
        if let Some(x) = out.get_mut(start + i) {
            let t = i as f64 / RATE;
            let envelope = (-(t / 0.4)).exp() * (1.0 - (-(t / 0.002)).exp());
            *x += gain * (envelope * (2.0 * std::f64::consts::PI * frequency_hz * t).sin()) as f32;
        }
    }
}

/// The frame features of mono `samples` at the analysis rate.
fn features(samples: &[f32]) -> Features {
    let mut extractor = FeatureExtractor::new();
    for chunk in samples.chunks(1000) {
        extractor.push(chunk);
    }
    extractor.finish()
}

/// Beat times of a piece at `bpm` for `length_s`.
fn beat_times(bpm: f64, length_s: f64) -> Vec<f64> {
    let period = 60.0 / bpm;
    (0..)
        .map(|i| 0.5 + i as f64 * period)
        .take_while(|&t| t < length_s - 0.5)
        .collect()
}

/// A piece with a chord a bar (I, IV, V, vi in turn), a bass note on each downbeat, a click on
/// every beat and softer clicks between beats (`subdivision` a beat).
fn piece(bpm: f64, beats_per_bar: usize, subdivision: usize, length_s: f64) -> Vec<f32> {
    let mut out = vec![0.0f32; (length_s * RATE) as usize];
    let mut noise = Noise(7);
    let beats = beat_times(bpm, length_s);
    let period = 60.0 / bpm;
    let chords: [[f64; 3]; 4] = [
        [261.63, 329.63, 392.0],
        [349.23, 440.0, 523.25],
        [392.0, 493.88, 587.33],
        [440.0, 523.25, 659.25],
    ];
    for (i, &b) in beats.iter().enumerate() {
        click(&mut out, b, 0.5, &mut noise);
        for s in 1..subdivision {
            click(
                &mut out,
                b + period * s as f64 / subdivision as f64,
                0.2,
                &mut noise,
            );
        }
        if i % beats_per_bar == 0 {
            let chord = chords[(i / beats_per_bar) % 4];
            tone(
                &mut out,
                b,
                period * beats_per_bar as f64,
                chord[0] / 4.0,
                0.3,
            );
            for &f in &chord {
                tone(&mut out, b, period * beats_per_bar as f64, f, 0.1);
            }
        }
    }
    out
}

/// How many of `expected` have an estimate within `tolerance_s`.
fn matched(expected: &[f64], estimated: &[f64], tolerance_s: f64) -> usize {
    expected
        .iter()
        .filter(|&&e| estimated.iter().any(|&x| (x - e).abs() <= tolerance_s))
        .count()
}

/// A 4/4 piece at 120 BPM: every beat found within 20 ms, no extra beats, tempo 120 ± 1.
#[test]
fn tracks_a_steady_four_four_piece() {
    let analysis = analyze_features(&features(&piece(120.0, 4, 2, 30.0)));
    let truth = beat_times(120.0, 30.0);
    assert_eq!(matched(&truth, &analysis.beats_s, 0.02), truth.len());
    assert!(
        analysis.beats_s.len() <= truth.len() + 1,
        "{:?}",
        analysis.beats_s
    );
    assert!((analysis.tempo_changes[0].bpm - 120.0).abs() < 1.0);
    assert_eq!(analysis.beats_per_bar, 4);
    assert!(!analysis.compound);
    let downbeats: Vec<f64> = truth.iter().step_by(4).copied().collect();
    assert!(matched(&downbeats, &analysis.downbeats_s, 0.02) >= downbeats.len() - 1);
}

/// Three beats a bar with the chord changing on the first: a bar of 3, downbeats on the chords.
#[test]
fn finds_three_beats_a_bar() {
    let analysis = analyze_features(&features(&piece(100.0, 3, 2, 40.0)));
    assert_eq!(analysis.beats_per_bar, 3);
    let truth = beat_times(100.0, 40.0);
    let downbeats: Vec<f64> = truth.iter().step_by(3).copied().collect();
    assert!(matched(&downbeats, &analysis.downbeats_s, 0.03) >= downbeats.len() - 1);
    assert_eq!(analysis.signature(), (3, 4));
}

/// Beats divided in three, two a bar: a compound meter, written 6/8, counted in dotted quarters.
#[test]
fn hears_a_compound_meter() {
    let analysis = analyze_features(&features(&piece(80.0, 2, 3, 40.0)));
    assert!(analysis.compound);
    let truth = beat_times(80.0, 40.0);
    assert!(matched(&truth, &analysis.beats_s, 0.03) >= truth.len() - 1);
    assert_eq!(analysis.signature(), (6, 8));
}

/// Onsets land within 10 ms of every click, strongest first in strength.
#[test]
fn onsets_are_the_clicks() {
    let mut samples = vec![0.0f32; (6.0 * RATE) as usize];
    let mut noise = Noise(3);
    let times = [0.5, 0.9, 1.4, 1.65, 2.5, 3.1, 3.3, 4.0, 5.2];
    for (i, &t) in times.iter().enumerate() {
        click(&mut samples, t, if i == 4 { 0.8 } else { 0.3 }, &mut noise);
    }
    let analysis = analyze_features(&features(&samples));
    let found = analysis.onsets_s();
    assert_eq!(found.len(), times.len(), "{found:?}");
    assert_eq!(matched(&times, &found, 0.01), times.len());
    let strongest = analysis
        .onsets
        .iter()
        .max_by(|a, b| a.strength.total_cmp(&b.strength))
        .unwrap();
    assert!((strongest.time_s - 2.5).abs() < 0.01);
}

/// Silence gives no beat and no onset, a warning, and no panic.
#[test]
fn silence_is_a_warning() {
    let analysis = analyze_features(&features(&vec![0.0; (5.0 * RATE) as usize]));
    assert!(analysis.beats_s.is_empty());
    assert!(analysis.onsets.is_empty());
    assert!(analysis.warnings.iter().any(|w| w.contains("silent")));
    let empty = analyze_features(&features(&[]));
    assert!(empty.beats_s.is_empty());
}

/// The same samples give the same analysis, bit for bit.
#[test]
fn analysis_is_deterministic() {
    let samples = piece(132.0, 4, 2, 20.0);
    let a = analyze_features(&features(&samples));
    let b = analyze_features(&features(&samples));
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&a.beats_s), bits(&b.beats_s));
    assert_eq!(bits(&a.onsets_s()), bits(&b.onsets_s()));
    assert_eq!(a.analysis_json(), b.analysis_json());
}

/// Frame `n` is centred on `n / 100` s: a click at 1 s peaks the flux within a frame of 100.
#[test]
fn frames_are_centred_on_their_time() {
    let mut samples = vec![0.0f32; (3.0 * RATE) as usize];
    click(&mut samples, 1.0, 0.5, &mut Noise(1));
    let f = features(&samples);
    assert_eq!(f.len(), (3.0 * FRAMES_PER_S).ceil() as usize);
    let peak = (0..f.len())
        .max_by(|&a, &b| f.flux[a].total_cmp(&f.flux[b]))
        .unwrap();
    assert!(peak.abs_diff(100) <= 1, "peak at frame {peak}");
}

/// Resampling 44.1 kHz to the analysis rate keeps the length and the timing: an impulse at
/// 0.5 s comes out at 0.5 s (within a sample), and a 1 kHz tone keeps its frequency.
#[test]
fn resampling_keeps_time() {
    let source = 44_100u32;
    let n = source as usize * 2;
    let mut input = vec![0.0f32; n];
    input[source as usize / 2] = 1.0;
    let mut stream = MonoStream::new(source).unwrap();
    let mut out = Vec::new();
    for chunk in input.chunks(777) {
        stream.push(chunk, 1, &mut |s| out.extend_from_slice(s));
    }
    stream.finish(&mut |s| out.extend_from_slice(s));
    assert_eq!(out.len(), 2 * ANALYSIS_RATE_HZ as usize);
    let peak = (0..out.len())
        .max_by(|&a, &b| out[a].abs().total_cmp(&out[b].abs()))
        .unwrap();
    assert!(
        peak.abs_diff(ANALYSIS_RATE_HZ as usize / 2) <= 1,
        "peak at {peak}"
    );

    // A stereo 1 kHz tone: 2000 zero crossings a second after mixing to mono.
    let stereo: Vec<f32> = (0..n)
        .flat_map(|i| {
            let x = (2.0 * std::f64::consts::PI * 1000.0 * i as f64 / f64::from(source)).sin();
            [x as f32, x as f32]
        })
        .collect();
    let mut stream = MonoStream::new(source).unwrap();
    let mut out = Vec::new();
    stream.push(&stereo, 2, &mut |s| out.extend_from_slice(s));
    stream.finish(&mut |s| out.extend_from_slice(s));
    let middle = &out[ANALYSIS_RATE_HZ as usize / 2..3 * ANALYSIS_RATE_HZ as usize / 2];
    let crossings = middle
        .windows(2)
        .filter(|w| (w[0] < 0.0) != (w[1] < 0.0))
        .count();
    assert!(crossings.abs_diff(2000) <= 2, "{crossings} crossings");
}

/// The moving maximum equals the maximum over each window, computed the slow way.
#[test]
fn moving_max_is_the_window_maximum() {
    let mut noise = Noise(11);
    let values: Vec<f32> = (0..500).map(|_| noise.next()).collect();
    let fast = peaks::moving_max(&values, 7);
    for (i, &m) in fast.iter().enumerate() {
        let lo = i.saturating_sub(7);
        let hi = (i + 8).min(values.len());
        let slow = values[lo..hi]
            .iter()
            .fold(f32::NEG_INFINITY, |a, &b| a.max(b));
        assert_eq!(m, slow);
    }
}

/// Only the extensions of the formats read are taken as recordings.
#[test]
fn recordings_are_told_by_extension() {
    for name in ["a.wav", "b.FLAC", "c.ogg", "d.mp3", "e.oga"] {
        assert!(is_recording_path(Path::new(name)), "{name}");
    }
    for name in ["a.mid", "b.rmi", "c", "d.wav.txt"] {
        assert!(!is_recording_path(Path::new(name)), "{name}");
    }
}

/// A low thump is a kick and a bright tick a hi-hat, each told from the band it rises in.
#[test]
fn drum_hits_tell_kick_from_hi_hat() {
    let mut samples = vec![0.0f32; (8.0 * RATE) as usize];
    let mut noise = Noise(5);
    let kicks: Vec<f64> = (0..8).map(|i| 0.5 + i as f64 * 0.9).collect();
    let hats: Vec<f64> = kicks.iter().map(|k| k + 0.45).collect();
    for &k in &kicks {
        tone(&mut samples, k, 0.25, 55.0, 0.8);
    }
    for &h in &hats {
        // Noise differenced twice: its energy lies above 5 kHz.
        let start = (h * RATE) as usize;
        let burst: Vec<f32> = (0..(0.04 * RATE) as usize + 2)
            .map(|i| noise.next() * (-(i as f32) / (0.008 * RATE as f32)).exp())
            .collect();
        for i in 2..burst.len() {
            samples[start + i] += 0.3 * (burst[i] - 2.0 * burst[i - 1] + burst[i - 2]);
        }
    }
    let analysis = analyze_features(&features(&samples));
    let of = |kind: DrumKind| -> Vec<f64> {
        analysis
            .drum_hits
            .iter()
            .filter(|d| d.kind == kind)
            .map(|d| d.time_s)
            .collect()
    };
    assert!(
        matched(&kicks, &of(DrumKind::Kick), 0.03) >= 7,
        "{:?}",
        of(DrumKind::Kick)
    );
    assert!(
        matched(&hats, &of(DrumKind::HiHat), 0.03) >= 7,
        "{:?}",
        of(DrumKind::HiHat)
    );
    assert_eq!(matched(&hats, &of(DrumKind::Kick), 0.03), 0);
}

/// A quiet first half and a loud second half with other chords: a section starts near the
/// middle, and the loud beats have about four times the energy.
#[test]
fn sections_split_at_the_change() {
    let quiet = piece(120.0, 4, 2, 32.0);
    let mut loud = piece(120.0, 4, 2, 32.0);
    for (i, x) in loud.iter_mut().enumerate() {
        let t = i as f64 / RATE;
        *x = *x * 4.0 + 0.1 * (2.0 * std::f64::consts::PI * 155.56 * t).sin() as f32;
    }
    let mut samples = quiet;
    samples.extend_from_slice(&loud);
    let analysis = analyze_features(&features(&samples));
    let starts: Vec<f64> = analysis.sections.iter().map(|s| s.start_s).collect();
    assert!(starts.iter().any(|&s| (s - 32.0).abs() < 2.5), "{starts:?}");
    let n = analysis.beat_energy.len();
    let first: f32 = analysis.beat_energy[2..n / 2 - 2].iter().sum::<f32>() / (n / 2 - 4) as f32;
    let second: f32 =
        analysis.beat_energy[n / 2 + 2..n - 2].iter().sum::<f32>() / (n / 2 - 4) as f32;
    assert!(second > 3.0 * first, "{first} {second}");
}
