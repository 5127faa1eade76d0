//! Tests of the quaternion helpers that read rotations off positions: each against the
//! trigonometry or the glam function it stands for.

use super::*;

/// The trigonometry-free turn used to read twists off positions matches `from_axis_angle` of
/// `atan2(sin, cos)` for any angle (half turns included, where it falls back) and any scale of
/// `(sin, cos)`, as a rotation (up to the quaternion's sign).
#[test]
fn turn_by_matches_the_angle_it_stands_for() {
    let axis = Vec3::new(0.3, -0.5, 0.8).normalize();
    for k in -400..=400 {
        let angle = k as f32 / 400.0 * std::f32::consts::PI;
        for scale in [1e-5f32, 0.7, 3.0, 250.0] {
            let (sin, cos) = (scale * angle.sin(), scale * angle.cos());
            let r = (sin * sin + cos * cos).sqrt();
            let got = turn_by(axis, sin, cos, r);
            let want = Quat::from_axis_angle(axis, sin.atan2(cos));
            assert!(got.is_normalized(), "{angle}: {got}");
            assert!(
                got.dot(want).abs() > 1.0 - 1e-6,
                "angle {angle}, scale {scale}: {got} vs {want}"
            );
        }
    }
}

/// The swing arc built from an unnormalised rest bone turns that bone's direction onto the new
/// one, is a unit quaternion, and is the same rotation as glam's arc between the normalised
/// directions (opposite directions: some half turn that still lands on the target); a bone with
/// no direction gives none.
#[test]
fn arc_onto_turns_a_bone_of_any_length_onto_its_new_direction() {
    let dirs = [
        Vec3::X,
        Vec3::new(0.3, -0.8, 0.5),
        Vec3::new(-0.9, 0.1, 0.2),
        Vec3::new(1e-4, 1.0, -1e-4),
    ];
    for from_dir in dirs {
        for to in dirs
            .iter()
            .map(|d| d.normalize())
            .chain([-from_dir.normalize()])
        {
            for len in [1e-3f32, 0.08, 1.0, 40.0] {
                let from = from_dir.normalize() * len;
                let arc = arc_onto(from, to).unwrap();
                assert!(arc.is_normalized(), "{arc}");
                let landed = arc * from.normalize();
                assert!(landed.distance(to) < 1e-5, "{from} → {to}: {landed}");
                if from.normalize().dot(to) > -0.99 {
                    let glam = Quat::from_rotation_arc(from.normalize(), to);
                    assert!(arc.dot(glam).abs() > 1.0 - 1e-6, "{arc} vs {glam}");
                }
            }
        }
    }
    assert_eq!(arc_onto(Vec3::ZERO, Vec3::X), None);
    assert_eq!(arc_onto(Vec3::splat(f32::NAN), Vec3::X), None);
}

/// The Newton-step renormalisation brings products of unit quaternions (and anything within
/// 1e-3 of unit length) back to unit length to `f32` precision, without turning them.
#[test]
fn renormalize_restores_unit_length_without_turning() {
    let mut q = Quat::IDENTITY;
    for k in 0..2000 {
        let t = k as f32 * 0.37;
        let turn = Quat::from_scaled_axis(Vec3::new(t.sin(), (1.3 * t).cos(), 0.5) * 0.9);
        q = turn * q;
        let r = renormalize(q);
        assert!((r.length() - 1.0).abs() < 2e-7, "{k}: |r| = {}", r.length());
        assert!(
            (r - q.normalize()).length() < 1e-6,
            "{k}: {r} vs {}",
            q.normalize()
        );
        q = r;
    }
    for off in [-1e-3f32, -1e-5, 1e-5, 1e-3] {
        let r = renormalize(Quat::from_xyzw(0.5, -0.5, 0.5, 0.5) * (1.0 + off));
        assert!(
            (r.length() - 1.0).abs() < 2e-6,
            "{off}: |r| = {}",
            r.length()
        );
    }
}
