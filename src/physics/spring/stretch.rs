//! How stretched the springs are: the paper's elongation, and the relaxation's stop test, which
//! asks whether any spring is longer than a bound without taking a square root per spring.
//!
//! Touch this to change what counts as stretched or how a frame decides it has relaxed enough.
//! The stop test and the elongation it reports agree bit for bit (the relaxation relies on it to
//! skip measuring a frame twice; a debug assertion checks it).

use glam::Vec3;

use super::graph::Spring;

/// The stop test of one interaction: each spring's `1/rest²`, and which spring it last found
/// stretched.
#[derive(Clone, Debug)]
pub(super) struct StopTest {
    /// `1/rest²` of every spring, m⁻².
    inverse_rest_sq: Vec<f32>,
    /// The spring [`StopTest::within`] last found stretched.
    last_stretched: usize,
}

impl StopTest {
    /// The stop test of `springs`.
    pub(super) fn new(springs: &[Spring]) -> Self {
        Self {
            inverse_rest_sq: springs
                .iter()
                .map(|s| 1.0 / (s.rest_m * s.rest_m))
                .collect(),
            last_stretched: 0,
        }
    }

    /// [`max_elongation`] of `springs` at `positions`, from the squared lengths scaled by
    /// `1/rest²` (a multiplication per spring; one square root for the largest).
    pub(super) fn largest(&self, springs: &[Spring], positions: &[Vec3]) -> f32 {
        match largest_ratio_sq(springs, &self.inverse_rest_sq, positions, f32::INFINITY) {
            Ok(ratio_sq) => (ratio_sq.sqrt() - 1.0).max(0.0),
            Err(_) => f32::NAN,
        }
    }

    /// `None` when a spring is longer than `(1 + stretch) · rest` (or NaN long: its `|D|²/rest²`
    /// above `(1 + stretch)²`), found without a square root and stopping at the first group of
    /// four ([`largest_ratio_sq`]); else, the scan having seen every spring,
    /// [`StopTest::largest`], bit for bit (the same squared ratios, one square root for the
    /// largest), so the frame need not measure it again. The spring found stretched last time is
    /// tried first: in a frame that relaxes round after round it is usually still the one.
    pub(super) fn within(
        &mut self,
        springs: &[Spring],
        positions: &[Vec3],
        stretch: f32,
    ) -> Option<f32> {
        let scale_sq = (1.0 + stretch) * (1.0 + stretch);
        if let Some(s) = springs.get(self.last_stretched) {
            let scale = self.inverse_rest_sq[self.last_stretched];
            if above(ratio_sq(positions, s, scale), scale_sq) {
                return None;
            }
        }
        match largest_ratio_sq(springs, &self.inverse_rest_sq, positions, scale_sq) {
            Ok(ratio_sq) => Some((ratio_sq.sqrt() - 1.0).max(0.0)),
            Err(k) => {
                self.last_stretched = k;
                None
            }
        }
    }
}

/// A spring's `|D|² / rest²` at `positions`, `scale` its `1/rest²`.
#[inline]
fn ratio_sq(positions: &[Vec3], s: &Spring, scale: f32) -> f32 {
    positions[s.a.index()].distance_squared(positions[s.b.index()]) * scale
}

/// Whether `ratio` is above `limit` or NaN (a body torn to NaN is never within a stretch).
#[inline]
fn above(ratio: f32, limit: f32) -> bool {
    ratio > limit || ratio.is_nan()
}

/// The largest `|D|² / rest²` over `springs` at `positions` (`inverse_rest_sq` their `1/rest²`),
/// or `Err(k)` with the first spring `k` whose ratio is above `limit_sq` or NaN. Springs go four
/// at a time, a running largest for each of the four and one test of all four, so the scan needs
/// no square root and branches once a group.
fn largest_ratio_sq(
    springs: &[Spring],
    inverse_rest_sq: &[f32],
    positions: &[Vec3],
    limit_sq: f32,
) -> Result<f32, usize> {
    let ratio = |s: &Spring, scale: f32| ratio_sq(positions, s, scale);
    let over = |r: f32| above(r, limit_sq);
    let mut largest = [0.0f32; 4];
    let fours = springs.chunks_exact(4);
    let scales = inverse_rest_sq.chunks_exact(4);
    let (rest, rest_scales) = (fours.remainder(), scales.remainder());
    for (group, (four, four_scales)) in fours.zip(scales).enumerate() {
        let r: [f32; 4] = std::array::from_fn(|k| ratio(&four[k], four_scales[k]));
        if over(r[0]) | over(r[1]) | over(r[2]) | over(r[3]) {
            let k = r.iter().position(|&r| over(r)).unwrap_or(0);
            return Err(4 * group + k);
        }
        for k in 0..4 {
            largest[k] = largest[k].max(r[k]);
        }
    }
    for (k, (s, &scale)) in rest.iter().zip(rest_scales).enumerate() {
        let r = ratio(s, scale);
        if over(r) {
            return Err(springs.len() - rest.len() + k);
        }
        largest[0] = largest[0].max(r);
    }
    Ok(largest[0].max(largest[1]).max(largest[2].max(largest[3])))
}

/// The paper's elongation: the largest stretch `(length − rest) / rest` of `springs` at
/// `positions`, 0 when none is stretched (compression is how joints bend, so it is not counted);
/// NaN if any length is NaN.
pub fn max_elongation(springs: &[Spring], positions: &[Vec3]) -> f32 {
    max_over(springs, positions, |len, rest| (len - rest) / rest)
}

/// The largest `|length − rest| / rest` of `springs` at `positions`, stretched or compressed
/// (NaN if any length is NaN).
pub fn max_deviation(springs: &[Spring], positions: &[Vec3]) -> f32 {
    max_over(springs, positions, |len, rest| (len - rest).abs() / rest)
}

/// The largest `measure(length, rest)` over `springs` at `positions`; NaN wins.
fn max_over(springs: &[Spring], positions: &[Vec3], measure: impl Fn(f32, f32) -> f32) -> f32 {
    springs
        .iter()
        .map(|s| {
            measure(
                positions[s.a.index()].distance(positions[s.b.index()]),
                s.rest_m,
            )
        })
        // NaN wins, so a diverged body never reads as relaxed.
        .fold(
            0.0,
            |worst, e| if e.is_nan() || e > worst { e } else { worst },
        )
}
