use super::*;

/// The default curve is straight: progress equals time.
#[test]
fn linear_is_straight() {
    for i in 0..=20 {
        let t = f64::from(i) / 20.0;
        assert!((Bezier::LINEAR.progress(t) - t).abs() < 1e-9, "{t}");
    }
}

/// Progress starts at 0, ends at 1 and never falls for a curve with rising control points.
#[test]
fn ends_and_monotone() {
    let c = Bezier {
        x1: 127,
        y1: 0,
        x2: 0,
        y2: 127,
    };
    assert!(c.progress(0.0).abs() < 1e-9 && (c.progress(1.0) - 1.0).abs() < 1e-9);
    let mut last = 0.0;
    for i in 1..=100 {
        let p = c.progress(f64::from(i) / 100.0);
        assert!(p >= last - 1e-12);
        last = p;
    }
}

/// Fitting samples taken from a curve finds a curve with the same progress to a byte's rounding.
#[test]
fn fit_recovers_a_curve() {
    let truth = Bezier {
        x1: 90,
        y1: 10,
        x2: 40,
        y2: 120,
    };
    let samples: Vec<(f64, f64, f64)> = (1..30)
        .map(|i| {
            let t = f64::from(i) / 30.0;
            (t, truth.progress(t), 1.0)
        })
        .collect();
    let fitted = fit(&samples);
    let worst = samples
        .iter()
        .map(|&(t, u, _)| (fitted.progress(t) - u).abs())
        .fold(0.0, f64::max);
    assert!(worst < 0.01, "{fitted:?}: {worst}");
}

/// An ease-in-out (a smoothstep) is fitted far better than by the straight curve.
#[test]
fn fit_eases() {
    let samples: Vec<(f64, f64, f64)> = (1..20)
        .map(|i| {
            let t = f64::from(i) / 20.0;
            (t, t * t * (3.0 - 2.0 * t), 1.0)
        })
        .collect();
    let err = |c: Bezier| {
        samples
            .iter()
            .map(|&(t, u, _)| (c.progress(t) - u).abs())
            .fold(0.0, f64::max)
    };
    let fitted = fit(&samples);
    assert!(
        err(fitted) < 0.01 && err(Bezier::LINEAR) > 0.09,
        "{}",
        err(fitted)
    );
}
