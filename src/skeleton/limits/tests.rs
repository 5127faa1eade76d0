//! Tests of `limits`.

use super::*;

/// [`LimitTest::contains_quat`] before its hinge test skipped the arc tangent: the swing angle
/// `2 atan2(sin_half, m)` always computed.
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
    for name in crate::model::builtin::names() {
        let s = crate::model::builtin::load(name).unwrap().skeleton;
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
