//! VMD's interpolation curves: a cubic Bézier from `(0, 0)` to `(1, 1)` through two control points
//! whose coordinates are bytes `0..=127` (`/ 127`). The horizontal axis is time across a segment
//! between two keys, the vertical axis the progress from the first key's value to the second's.
//!
//! Touch this to fit curves differently. [`Bezier::progress`] is how players evaluate a curve
//! (solve `x(s) = t` for the curve parameter `s`, then read `y(s)`); [`fit`] finds the curve
//! whose progress best matches sampled progress: for fixed `x1, x2` the progress is linear in
//! `y1, y2`, so those come from weighted least squares, and `x1, x2` from a coarse grid refined by
//! halving steps.

/// One interpolation curve, control points in bytes `0..=127`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Bezier {
    /// First control point, time.
    pub x1: u8,
    /// First control point, progress.
    pub y1: u8,
    /// Second control point, time.
    pub x2: u8,
    /// Second control point, progress.
    pub y2: u8,
}

/// The largest control-point coordinate (1.0 on the curve's axes).
pub const MAX: u8 = 127;

impl Bezier {
    /// The straight curve MMD writes by default: progress equal to time.
    pub const LINEAR: Bezier = Bezier {
        x1: 20,
        y1: 20,
        x2: 107,
        y2: 107,
    };

    /// Progress at time `t` in `[0, 1]` across the segment.
    pub fn progress(self, t: f64) -> f64 {
        let s = solve_s(f64::from(self.x1) / 127.0, f64::from(self.x2) / 127.0, t);
        cubic(f64::from(self.y1) / 127.0, f64::from(self.y2) / 127.0, s)
    }
}

/// `3(1−s)²s·a + 3(1−s)s²·b + s³`: one coordinate of the curve at parameter `s`.
fn cubic(a: f64, b: f64, s: f64) -> f64 {
    let r = 1.0 - s;
    3.0 * r * r * s * a + 3.0 * r * s * s * b + s * s * s
}

/// The parameter `s` where the curve's time coordinate is `t` (it rises monotonically, since both
/// control points' times lie in `[0, 1]`): Newton's method from `s = t`, kept inside a bisection
/// bracket.
fn solve_s(x1: f64, x2: f64, t: f64) -> f64 {
    let t = t.clamp(0.0, 1.0);
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    let mut s = t;
    for _ in 0..40 {
        let x = cubic(x1, x2, s) - t;
        if x.abs() < 1e-12 {
            break;
        }
        if x > 0.0 {
            hi = s;
        } else {
            lo = s;
        }
        let r = 1.0 - s;
        let dx = 3.0 * r * r * x1 + 6.0 * r * s * (x2 - x1) + 3.0 * s * s * (1.0 - x2);
        let next = s - x / dx;
        s = if dx > 1e-9 && next > lo && next < hi {
            next
        } else {
            0.5 * (lo + hi)
        };
    }
    s
}

/// The curve whose progress best fits `samples` (`(t, progress, weight)`, `t` in `(0, 1)`), in
/// weighted least squares. Progress outside `[0, 1]` is reached as nearly as the curve allows.
pub fn fit(samples: &[(f64, f64, f64)]) -> Bezier {
    if samples.is_empty() {
        return Bezier::LINEAR;
    }
    let mut best = (f64::INFINITY, Bezier::LINEAR);
    let consider = |x1: u8, x2: u8, best: &mut (f64, Bezier)| {
        let (error, curve) = fit_y(samples, x1, x2);
        if error < best.0 {
            *best = (error, curve);
        }
    };
    for x1 in (0..=MAX).step_by(16) {
        for x2 in (0..=MAX).step_by(16).chain([MAX]) {
            consider(x1, x2, &mut best);
        }
    }
    consider(Bezier::LINEAR.x1, Bezier::LINEAR.x2, &mut best);
    let mut step = 8i16;
    while step >= 1 {
        let mut improved = true;
        while improved {
            improved = false;
            let centre = best.1;
            for (d1, d2) in [(step, 0), (-step, 0), (0, step), (0, -step)] {
                let x1 = (i16::from(centre.x1) + d1).clamp(0, i16::from(MAX)) as u8;
                let x2 = (i16::from(centre.x2) + d2).clamp(0, i16::from(MAX)) as u8;
                let before = best.0;
                consider(x1, x2, &mut best);
                improved |= best.0 < before - 1e-15;
            }
        }
        step /= 2;
    }
    best.1
}

/// For control-point times `x1, x2`: the progress coordinates by weighted least squares (clamped
/// to the byte range), and the weighted squared error they leave.
fn fit_y(samples: &[(f64, f64, f64)], x1: u8, x2: u8) -> (f64, Bezier) {
    let (fx1, fx2) = (f64::from(x1) / 127.0, f64::from(x2) / 127.0);
    // progress(s) = a(s)·y1 + b(s)·y2 + s³ with a = 3(1−s)²s, b = 3(1−s)s².
    let basis: Vec<(f64, f64, f64, f64, f64)> = samples
        .iter()
        .map(|&(t, u, w)| {
            let s = solve_s(fx1, fx2, t);
            let r = 1.0 - s;
            (3.0 * r * r * s, 3.0 * r * s * s, u - s * s * s, w, s)
        })
        .collect();
    let (mut aa, mut ab, mut bb, mut au, mut bu) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for &(a, b, u, w, _) in &basis {
        aa += w * a * a;
        ab += w * a * b;
        bb += w * b * b;
        au += w * a * u;
        bu += w * b * u;
    }
    let det = aa * bb - ab * ab;
    let (mut y1, mut y2) = if det.abs() > 1e-12 {
        ((au * bb - bu * ab) / det, (bu * aa - au * ab) / det)
    } else {
        (fx1, fx2)
    };
    // Clamp one coordinate and solve the other again, at most once each way.
    if !(0.0..=1.0).contains(&y1) {
        y1 = y1.clamp(0.0, 1.0);
        if bb > 1e-12 {
            y2 = (bu - ab * y1) / bb;
        }
    }
    if !(0.0..=1.0).contains(&y2) {
        y2 = y2.clamp(0.0, 1.0);
        if aa > 1e-12 {
            y1 = ((au - ab * y2) / aa).clamp(0.0, 1.0);
        }
    }
    let curve = Bezier {
        x1,
        y1: (y1 * 127.0).round() as u8,
        x2,
        y2: (y2 * 127.0).round() as u8,
    };
    let (qy1, qy2) = (f64::from(curve.y1) / 127.0, f64::from(curve.y2) / 127.0);
    let error = basis
        .iter()
        .map(|&(a, b, u, w, _)| {
            let d = a * qy1 + b * qy2 - u;
            w * d * d
        })
        .sum();
    (error, curve)
}

#[cfg(test)]
mod tests;
