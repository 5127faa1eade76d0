//! Unit tests of the metrics: the Beat Alignment Score and RMS jerk on synthetic motions.

use super::*;

const FPS: f64 = 60.0;

/// A point that glides between stops with a smooth `1 − cos` speed profile, stopping at each
/// of `stops_s`: `frames × 1` positions.
fn stop_and_go(stops_s: &[f64], seconds: f64) -> Vec<Vec3> {
    let frames = (seconds * FPS) as usize;
    let mut x = 0.0f64;
    let mut out = Vec::with_capacity(frames);
    for f in 0..frames {
        let t = f as f64 / FPS;
        let i = stops_s.partition_point(|&s| s <= t);
        let (a, b) = match (i.checked_sub(1).map(|k| stops_s[k]), stops_s.get(i)) {
            (Some(a), Some(&b)) => (a, b),
            _ => (0.0, 0.0),
        };
        let speed = if b > a {
            1.0 - (std::f64::consts::TAU * (t - a) / (b - a)).cos()
        } else {
            0.3
        };
        x += speed / FPS;
        out.push(Vec3::new(x as f32, 0.0, 0.0));
    }
    out
}

/// A motion that stops exactly on every beat scores ≈ 1 (Bailando's speed sample `i` lies
/// between frames `i` and `i + 1`, so a stop can read one frame early: `exp(−1/18) = 0.95`).
#[test]
fn stopping_on_the_beat_scores_one() {
    let beats: Vec<f64> = (0..20).map(|i| i as f64 * 0.5).collect();
    let motion = stop_and_go(&beats, 10.0);
    let score = beat_alignment_score(&motion, 1, FPS, &beats[1..19]).unwrap();
    assert!(score > 0.94, "{score}");
}

/// The same motion shifted by half a beat scores low.
#[test]
fn half_a_beat_off_scores_low() {
    let beats: Vec<f64> = (0..20).map(|i| i as f64 * 0.5).collect();
    let stops: Vec<f64> = beats.iter().map(|b| b + 0.25).collect();
    let motion = stop_and_go(&stops, 10.0);
    let score = beat_alignment_score(&motion, 1, FPS, &beats[2..19]).unwrap();
    assert!(score < 0.05, "{score}");
}

/// Jerk of a cubic `p = a t³` is `6a` everywhere; of a straight line, 0.
#[test]
fn jerk_of_a_cubic() {
    let a = Vec3::new(0.5, -0.2, 1.5);
    let motion: Vec<Vec3> = (0..120)
        .map(|f| {
            let t = f as f32 / FPS as f32;
            a * t * t * t
        })
        .collect();
    let expected = f64::from(6.0 * a.length());
    let got = rms_jerk(&motion, 1, FPS);
    assert!(
        (got - expected).abs() < 1e-2 * expected,
        "{got} vs {expected}"
    );
    let line: Vec<Vec3> = (0..60).map(|f| Vec3::splat(f as f32 * 0.25)).collect();
    assert_eq!(rms_jerk(&line, 1, FPS), 0.0);
}

/// The smoothing matches scipy's `gaussian_filter1d` and the minima its `argrelextrema`
/// (reference values computed with scipy 1.18).
#[test]
fn smoothing_matches_scipy() {
    // gaussian_filter1d([0, 0, 1, 0, 0, 0, 3], 1.0)
    let got = gaussian_smooth(&[0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 3.0], 1.0);
    let scipy = [
        0.058423, 0.242105, 0.399345, 0.255669, 0.22926, 0.89232, 1.922879,
    ];
    for (g, s) in got.iter().zip(scipy) {
        assert!((g - s).abs() < 1e-6, "{got:?}");
    }
    // gaussian_filter1d(sin(0.7 i) + 0.01 i for i in 0..40, 5.0)[:6]: the kernel is wider
    // than half the signal, so the reflection is exercised.
    let x: Vec<f64> = (0..40)
        .map(|i| (i as f64 * 0.7).sin() + i as f64 * 0.01)
        .collect();
    let got = gaussian_smooth(&x, 5.0);
    let scipy = [
        0.27688876, 0.26656516, 0.247503, 0.22255947, 0.19530124, 0.16931103,
    ];
    for (g, s) in got.iter().zip(scipy) {
        assert!((g - s).abs() < 1e-7, "{got:?}");
    }
    assert_eq!(local_minima(&[3.0, 1.0, 2.0, 2.0, 0.5, 0.5, 1.0]), vec![1]);
}
