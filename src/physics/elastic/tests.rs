//! Tests of the elastic joint model: the exact step against the analytic response, frame-rate
//! independence, stability and energy, the derived figures and styles, the NaN guard, the soft
//! limit and bit-for-bit determinism. The whole parameter ranges are swept by the property tests
//! in `tests/elastic_bounds.rs`.

use super::*;

/// The analytic response of `m ẍ + c ẋ + k x = k·1` from rest at 0, by the textbook case formulas.
fn analytic_step(d: &JointDynamics, t: f64) -> f64 {
    let w0 = d.natural_frequency_rad_s();
    let zeta = d.damping_ratio();
    if (zeta - 1.0).abs() < 1e-12 {
        1.0 - (1.0 + w0 * t) * (-w0 * t).exp()
    } else if zeta < 1.0 {
        let wd = w0 * (1.0 - zeta * zeta).sqrt();
        1.0 - (-zeta * w0 * t).exp() * ((wd * t).cos() + zeta * w0 / wd * (wd * t).sin())
    } else {
        let r = (zeta * zeta - 1.0).sqrt();
        let (s1, s2) = (-w0 * (zeta - r), -w0 * (zeta + r));
        1.0 + (s2 * (s1 * t).exp() - s1 * (s2 * t).exp()) / (s1 - s2)
    }
}

fn single(d: JointDynamics) -> ElasticModel {
    ElasticModel::new(1, d)
}

/// The integrator matches the analytic step response (under-, critically and over-damped) to 1e-6.
#[test]
fn matches_analytic_step_response() {
    for zeta in [0.2, 0.7, 1.0, 1.5, 4.0] {
        let d = JointDynamics::from_frequency(0.8, 2.0, zeta);
        for dt in [1e-3, 1.0 / 240.0, 1.0 / 30.0] {
            let mut m = single(d);
            let target = [Vec3::new(1.0, -1.0, 0.5)];
            let steps = (3.0 / dt) as usize;
            for i in 1..=steps {
                m.step(dt, &target, None);
                let expect = analytic_step(&d, i as f64 * dt);
                let got = m.angle(0);
                assert!(
                    (got.x - expect).abs() < 1e-6,
                    "ζ {zeta} dt {dt} step {i}: {} vs {expect}",
                    got.x
                );
                assert!((got.y + expect).abs() < 1e-6);
                assert!((got.z - 0.5 * expect).abs() < 1e-6);
            }
        }
    }
}

/// Stepping at 1 kHz and at 240 Hz gives the same state at shared times (frame-rate independence).
#[test]
fn frame_rate_independent() {
    let d = JointDynamics::from_frequency(1.0, 1.5, 0.4);
    let targets = [[Vec3::new(0.8, 0.0, -0.3)], [Vec3::new(-0.5, 0.2, 0.0)]];
    let mut fast = single(d);
    let mut slow = single(d);
    // Targets switch every 0.125 s, a multiple of both step sizes.
    for segment in 0..16 {
        let target = &targets[segment % 2];
        for _ in 0..125 {
            fast.step(1e-3, target, None);
        }
        for _ in 0..30 {
            slow.step(1.0 / 240.0, target, None);
        }
        assert!(
            (fast.angle(0) - slow.angle(0)).length() < 1e-9,
            "segment {segment}"
        );
        assert!((fast.angular_velocity(0) - slow.angular_velocity(0)).length() < 1e-8);
    }
}

/// No blow-up for stiffness/inertia up to 1e4 with steps up to 1/30 s, at any damping the UI allows.
#[test]
fn stable_for_stiff_joints_and_long_steps() {
    for (m, k) in [(1.0, 1e4), (0.001, 10.0), (0.01, 100.0), (10.0, 1e4)] {
        for c in [0.0, 0.01, 1.0, 50.0, DAMPING_RANGE.1] {
            let d = JointDynamics {
                inertia: m,
                damping: c,
                stiffness: k,
            };
            for dt in [1e-3, 1.0 / 60.0, 1.0 / 30.0] {
                let mut e = single(d);
                e.set_state(0, DVec3::new(1.0, 0.0, 0.0), DVec3::new(0.0, 50.0, 0.0));
                let target = [Vec3::ZERO];
                let start = e.energy(&target);
                for _ in 0..3000 {
                    e.step(dt, &target, None);
                    assert!(
                        e.energy(&target) <= start * (1.0 + 1e-9) + 1e-12,
                        "m {m} c {c} k {k} dt {dt}"
                    );
                }
            }
        }
    }
}

/// With no damping the energy stays bounded (the exact scheme conserves it to rounding).
#[test]
fn undamped_energy_is_conserved() {
    let d = JointDynamics {
        inertia: 0.5,
        damping: 0.0,
        stiffness: 200.0,
    };
    let mut e = single(d);
    let target = [Vec3::new(0.3, 0.0, 0.0)];
    let start = e.energy(&target);
    for _ in 0..100_000 {
        e.step(1e-3, &target, None);
    }
    let end = e.energy(&target);
    assert!((end - start).abs() / start < 1e-9, "{start} → {end}");
}

/// Damping ratio and natural frequency follow their formulas, and `from_frequency` inverts them.
#[test]
fn derived_figures() {
    let d = JointDynamics::from_frequency(2.0, 1.5, 0.3);
    assert!((d.natural_frequency_hz() - 1.5).abs() < 1e-12);
    assert!((d.damping_ratio() - 0.3).abs() < 1e-12);
    assert!((d.stiffness - 2.0 * (std::f64::consts::TAU * 1.5).powi(2)).abs() < 1e-9);
}

/// The rise time shrinks with stiffness and matches the critically damped closed form (≈ 3.36/ω₀).
#[test]
fn rise_time_of_critical_damping() {
    let d = JointDynamics::from_frequency(1.0, 1.5, 1.0);
    let expect = 3.3577 / d.natural_frequency_rad_s();
    assert!(
        (d.rise_time_s() - expect).abs() < 1e-3,
        "{} vs {expect}",
        d.rise_time_s()
    );
    let stiffer = JointDynamics::from_frequency(1.0, 3.0, 1.0);
    assert!(stiffer.rise_time_s() < d.rise_time_s());
}

/// The paper's styles change the parameters in the stated directions.
#[test]
fn styles_move_parameters_as_the_paper_says() {
    let d = JointDynamics::default();
    assert!(d.styled(Style::Clumsy).inertia > d.inertia);
    assert!(d.styled(Style::Brisk).inertia < d.inertia);
    assert!(d.styled(Style::Crazy).damping_ratio() < 0.5 * d.damping_ratio());
    assert!(d.styled(Style::Rigid).stiffness > d.stiffness);
    assert!(d.styled(Style::Soft).stiffness < d.stiffness);
    for s in Style::ALL {
        assert!(d.styled(s).validate().is_ok());
    }
}

/// A NaN torque resets the joint to its target and is counted, instead of spreading.
#[test]
fn nan_is_quarantined() {
    let mut e = ElasticModel::new(2, JointDynamics::default());
    let targets = [Vec3::new(0.1, 0.0, 0.0), Vec3::new(0.2, 0.0, 0.0)];
    e.step(1e-3, &targets, Some(&[Vec3::ZERO, Vec3::splat(f32::NAN)]));
    assert_eq!(e.stats().nan_resets, 1);
    assert!(e.angle(1).is_finite() && e.angle(0).is_finite());
    assert_eq!(e.angle(1), targets[1].as_dvec3());
}

/// The soft limit keeps a knee from settling beyond its range even when pushed there, and a target
/// outside the range is clamped onto it.
#[test]
fn soft_limit_holds_the_knee() {
    let model = crate::model::builtin::load("human").unwrap();
    let s = &model.skeleton;
    let knee = s.find("left_knee").unwrap().index();
    let mut e = ElasticModel::for_skeleton(s, model.joint_dynamics());
    // Ask the knee to bend forward (the wrong way) by 0.8 rad.
    let mut targets = vec![Vec3::ZERO; s.len()];
    targets[knee] = Vec3::new(-0.8, 0.0, 0.0);
    // And push it that way with a torque too.
    let mut tau = vec![Vec3::ZERO; s.len()];
    tau[knee] = Vec3::new(-20.0, 0.0, 0.0);
    for _ in 0..3000 {
        e.step(1e-3, &targets, Some(&tau));
    }
    let bent = e.angle(knee).x;
    assert!(bent > -0.02, "knee hyperextended to {bent}");
    e.set_limits_enabled(false);
    for _ in 0..3000 {
        e.step(1e-3, &targets, Some(&tau));
    }
    assert!(
        e.angle(knee).x < -0.8,
        "without limits the knee goes where it is pushed"
    );
}

/// The same inputs give bit-identical states.
#[test]
fn deterministic_bits() {
    let run = || {
        let mut e = ElasticModel::new(3, JointDynamics::default().styled(Style::Crazy));
        let t = [
            Vec3::new(0.3, -0.2, 0.1),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 0.5, 0.5),
        ];
        for i in 0..5000 {
            let tau = [Vec3::splat((i as f32 * 0.01).sin()); 3];
            e.step(1e-3, &t, Some(&tau));
        }
        (0..3)
            .map(|j| e.angle(j).to_array().map(f64::to_bits))
            .collect::<Vec<_>>()
    };
    assert_eq!(run(), run());
}
