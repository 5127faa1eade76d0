//! Tests of the limit projection's series: each against the trigonometry it replaces.

use super::*;

/// The series the limit projection uses instead of trigonometry agree with libm to `f32`
/// rounding: the half-angle arc tangent over every tangent up to 1/8 and past it (where it falls
/// back to `atan2`, half turns included), the small turn over every angle it is given.
#[test]
fn the_projections_series_match_the_trigonometry_they_replace() {
    for k in 0..=4000 {
        let half = k as f32 / 4000.0 * std::f32::consts::FRAC_PI_2;
        for scale in [1e-6f32, 1.0, 40.0] {
            let (sin, cos) = (scale * half.sin(), scale * half.cos());
            let (got, want) = (half_angle(sin, cos), sin.atan2(cos));
            assert!(
                (got - want).abs() <= 2.0 * f32::EPSILON * want.max(1e-30),
                "atan2({sin}, {cos}): {got} vs {want}"
            );
        }
    }
    let axis = Vec3::new(-0.2, 0.9, 0.4).normalize();
    for k in -1000..=1000 {
        let angle = k as f32 / 1000.0 * MAX_LIMIT_CORRECTION_RAD;
        let (got, want) = (small_turn(axis, angle), Quat::from_axis_angle(axis, angle));
        assert!(
            (got - want).length() <= 2.0 * f32::EPSILON,
            "{angle}: {got} vs {want}"
        );
    }
}
