//! Tests of joint limits: projection onto hinges, cones and twist ranges, widening, and the fast
//! tests (`LimitTest`) answering and projecting as `JointLimit::project` does on every built-in
//! limit.

use super::*;
use crate::model::builtin;

/// [`LimitTest::contains_quat`] without its hinge shortcut: the swing angle `2 atan2(sin_half, m)`
/// always computed (the reference the shortcut must agree with).
fn contains_quat_with_arc_tangent(t: &LimitTest, mut q: Quat) -> bool {
    if q.w < 0.0 {
        q = -q;
    }
    let along = Vec3::new(q.x, q.y, q.z).dot(t.axis);
    let (sin_hi, cos_hi) = t.twist_hi;
    let (sin_lo, cos_lo) = t.twist_lo;
    if !(along * cos_hi <= q.w * sin_hi && along * cos_lo >= q.w * sin_lo) {
        return false;
    }
    let Some(hinge) = t.limit.hinge else {
        return q.w * q.w + along * along >= t.cos_half_swing_sq;
    };
    let v = Vec3::new(q.x, q.y, q.z);
    let m = (q.w * q.w + along * along).sqrt();
    let swing_v = (q.w * (v - along * t.axis) - along * v.cross(t.axis)) / m;
    let sin_half = swing_v.length();
    let (bend, off) = if sin_half < 1e-9 {
        (0.0, 0.0)
    } else {
        let angle = 2.0 * sin_half.atan2(m);
        let dir = swing_v / sin_half;
        let along_hinge = dir.dot(t.hinge_axis);
        (
            angle * along_hinge,
            angle * (dir - along_hinge * t.hinge_axis).length(),
        )
    };
    bend >= hinge.bend_min_rad && bend <= hinge.bend_max_rad && off <= t.limit.swing_max_rad
}

/// The hinge test's shortcut (bounds on the arc tangent) answers exactly as the arc tangent
/// does, for every hinge of every built-in model, its range opened by the spring model's
/// slack or not, over rotations inside, outside and within a hair of each bound.
#[test]
fn the_hinge_shortcut_answers_as_the_arc_tangent_does() {
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    let mut rnd = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 40) as f32 / (1u64 << 24) as f32
    };
    let (mut hinges, mut inside, mut outside) = (0, 0, 0);
    for name in builtin::names() {
        let s = builtin::load(name).unwrap().skeleton;
        for id in s.ids() {
            let Some(limit) = s.joint(id).limit.filter(|l| l.hinge.is_some()) else {
                continue;
            };
            let hinge = limit.hinge.unwrap();
            hinges += 1;
            let axis = s.bone_axis(id);
            for test in [
                LimitTest::new(limit, axis),
                LimitTest::new(limit.widened(1e-3), axis),
            ] {
                let h = test.hinge_axis;
                let across = axis.cross(h);
                let near = |bound: f32, r: f32| {
                    // Half the samples a hair from a bound, half across the range and past it.
                    if r < 0.5 {
                        bound + (r - 0.25) * 4e-4
                    } else {
                        bound + (r - 0.75) * 0.4
                    }
                };
                for _ in 0..20_000 {
                    let bend = if rnd() < 0.5 {
                        near(hinge.bend_min_rad, rnd())
                    } else {
                        near(hinge.bend_max_rad, rnd())
                    };
                    let off = near(limit.swing_max_rad, rnd()) * (rnd() * 2.0 - 1.0);
                    let twist = if rnd() < 0.5 {
                        near(limit.twist_min_rad, rnd())
                    } else {
                        rnd() * (limit.twist_max_rad - limit.twist_min_rad) + limit.twist_min_rad
                    };
                    let q = Quat::from_scaled_axis(bend * h + off * across + twist * axis);
                    let want = contains_quat_with_arc_tangent(&test, q);
                    assert_eq!(test.contains_quat(q), want, "{name} {id:?} {q:?}");
                    if want {
                        inside += 1;
                    } else {
                        outside += 1;
                    }
                }
            }
        }
    }
    assert!(hinges >= 6, "{hinges} hinges");
    assert!(
        inside > 10_000 && outside > 10_000,
        "{inside} inside, {outside} outside"
    );
}

/// Limits: a hinge lets the knee bend back but not forward, a cone caps the swing, and twist is
/// clamped about the bone.
#[test]
fn limits_project_onto_their_range() {
    let knee = JointLimit {
        swing_max_rad: 0.0,
        twist_min_rad: -0.1,
        twist_max_rad: 0.1,
        hinge: Some(Hinge {
            axis: Vec3::X,
            bend_min_rad: 0.0,
            bend_max_rad: 2.5,
        }),
    };
    let axis = -Vec3::Y;
    assert_eq!(
        knee.project(axis, Vec3::new(1.0, 0.0, 0.0)),
        Vec3::new(1.0, 0.0, 0.0)
    );
    assert!(knee.project(axis, Vec3::new(-1.0, 0.0, 0.0)).length() < 1e-6);
    assert!((knee.project(axis, Vec3::new(3.0, 0.0, 0.0)).x - 2.5).abs() < 1e-5);
    assert!(knee.project(axis, Vec3::new(0.0, 0.0, 0.5)).length() < 1e-6);
    let twisted = knee.project(axis, Vec3::new(0.0, -1.0, 0.0));
    assert!(
        (twisted - Vec3::new(0.0, -0.1, 0.0)).length() < 1e-5,
        "{twisted}"
    );
    let cone = JointLimit {
        swing_max_rad: 0.5,
        twist_min_rad: -3.2,
        twist_max_rad: 3.2,
        hinge: None,
    };
    assert!((cone.project(Vec3::Y, Vec3::new(1.0, 0.0, 0.0)).length() - 0.5).abs() < 1e-5);
}

/// A widened limit allows what lies less than its margin outside the original (in swing, twist
/// and a hinge's bend) and no more.
#[test]
fn widened_limits_open_every_range_by_the_margin() {
    let knee = JointLimit {
        swing_max_rad: 0.1,
        twist_min_rad: -0.1,
        twist_max_rad: 0.2,
        hinge: Some(Hinge {
            axis: Vec3::X,
            bend_min_rad: 0.0,
            bend_max_rad: 2.5,
        }),
    };
    let cone = JointLimit {
        swing_max_rad: 0.5,
        twist_min_rad: -0.3,
        twist_max_rad: 0.3,
        hinge: None,
    };
    let axis = -Vec3::Y;
    let margin = 0.01;
    let cases = [
        (knee, Vec3::new(-0.5 * margin, 0.0, 0.0)),
        (knee, Vec3::new(2.5 + 0.5 * margin, 0.0, 0.0)),
        (knee, Vec3::new(0.0, -0.2 - 0.5 * margin, 0.0)),
        (knee, Vec3::new(0.0, 0.0, 0.1 + 0.5 * margin)),
        (cone, Vec3::new(0.5 + 0.5 * margin, 0.0, 0.0)),
        (cone, Vec3::new(0.0, 0.3 + 0.5 * margin, 0.0)),
    ];
    for (limit, inside_margin) in cases {
        let strict = LimitTest::new(limit, axis);
        let loose = LimitTest::new(limit.widened(margin), axis);
        assert!(!strict.contains(inside_margin), "{inside_margin}");
        assert!(loose.contains(inside_margin), "{inside_margin}");
        let beyond = inside_margin * (1.0 + 3.0 * margin / inside_margin.length());
        assert!(!loose.contains(beyond), "{beyond}");
    }
}

/// Numbers spread evenly over `[-1, 1)`, the same from the same `seed` (a 64-bit LCG's top bits).
fn uniform_symmetric(mut seed: u64) -> impl FnMut() -> f32 {
    move || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 33) as f32 / (1u64 << 31) as f32) * 2.0 - 1.0
    }
}

/// The fast limit test agrees with projection on random rotations for every limited joint of the
/// human and the quadruped.
#[test]
fn fast_limit_test_agrees_with_projection() {
    let mut rand = uniform_symmetric(12345);
    for name in ["human", "quadruped"] {
        let model = builtin::load(name).unwrap();
        let s = &model.skeleton;
        for id in s.ids() {
            let Some(limit) = s.joint(id).limit else {
                continue;
            };
            let test = LimitTest::new(limit, s.bone_axis(id));
            let mut disagreements = 0;
            for _ in 0..2000 {
                let r = Vec3::new(rand(), rand(), rand()) * 2.5;
                let projected = limit.project(s.bone_axis(id), r);
                let exact = crate::pose::angle_between(projected, r) < 1e-4;
                if test.contains(r) != exact {
                    disagreements += 1;
                }
            }
            assert!(
                disagreements <= 2,
                "{name} {}: {disagreements} disagreements",
                s.joint(id).name
            );
        }
    }
}

/// The quaternion projection the spring model uses gives the rotation [`JointLimit::project`]
/// gives (to 1e-5 rad), and leaves alone what it leaves alone, for every limit of every built-in
/// model (and the same limits opened by the spring model's slack), over random rotations most of
/// which lie outside.
#[test]
fn quaternion_projection_is_the_rotation_vector_projection() {
    let mut rand = uniform_symmetric(0x2545_f491_4f6c_dd1d);
    let (mut limits, mut projected, mut left) = (0, 0, 0);
    for name in builtin::names() {
        let s = builtin::load(name).unwrap().skeleton;
        for id in s.ids() {
            let Some(limit) = s.joint(id).limit else {
                continue;
            };
            let axis = s.bone_axis(id);
            for limit in [limit, limit.widened(1e-3)] {
                limits += 1;
                let test = LimitTest::new(limit, axis);
                let mut disagreements = 0;
                for k in 0..2000 {
                    // Half the draws within 0.3 rad of rest, where most joints move.
                    let scale = if k % 2 == 0 { 0.3 } else { 3.0 };
                    let r = Vec3::new(rand(), rand(), rand()) * scale;
                    let exact = limit.project(axis, r);
                    match test.project_quat(Quat::from_scaled_axis(r)) {
                        None if exact == r => left += 1,
                        Some(q) if exact != r => {
                            projected += 1;
                            let off = rotation_vector(q.inverse() * Quat::from_scaled_axis(exact))
                                .length();
                            assert!(
                                off < 1e-5,
                                "{name} {} {r}: {off} rad from the projection",
                                s.joint(id).name
                            );
                        }
                        _ => disagreements += 1,
                    }
                }
                assert!(
                    disagreements <= 2,
                    "{name} {}: {disagreements} disagreements on what is allowed",
                    s.joint(id).name
                );
            }
        }
    }
    assert!(
        limits >= 40 && projected > 10_000 && left > 10_000,
        "{limits} {projected} {left}"
    );
}
