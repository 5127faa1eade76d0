//! Real-time guarantees of the elastic integrator (`physics::elastic`), as property tests over the
//! whole of the UI's parameter ranges (`INERTIA_RANGE`, `DAMPING_RANGE`, `STIFFNESS_RANGE`), every
//! step size the engine and export may use (1e-4 … 1/30 s) and wind torques in range:
//!
//! * the state stays finite, and bounded by energy: between target changes a joint's energy
//!   about its equilibrium never grows, and a change of target adds at most what the jump of the
//!   equilibrium can (so no parameter set or step size pumps energy in);
//! * with joint limits (the human's), every joint stays finite whatever the targets and torques;
//! * the soft limit: a joint pushed out of its range (0.2–3 rad) comes back to within
//!   [`LIMIT_RETURN_RAD`] (about a degree) of it within [`LIMIT_RETURN_TIME_CONSTANTS`] time
//!   constants of its soft limit (28 ms for the human's joints, so 0.28 s), where the joint's own
//!   spring alone would take 6 to 40 times as long;
//! * the NaN guard: a NaN or infinite target, torque or parameter resets that joint alone (to its
//!   target, or rest) with zero velocity, counts it, and leaves every other joint bit for bit as
//!   it would have been — also through wind, which couples the joints by their positions.
//!
//! Touch this when the integrator, the ranges, the soft limit or the guard change. The README's
//! command runs it optimised (`cargo test --release --test elastic_bounds`), 400 cases a property.

use glam::{DVec3, Vec3};
use proptest::prelude::*;

use pirouette::model::builtin;
use pirouette::physics::Body;
use pirouette::physics::elastic::{
    DAMPING_RANGE, ElasticModel, INERTIA_RANGE, JointDynamics, LIMIT_STIFFNESS_FACTOR,
    STIFFNESS_RANGE,
};
use pirouette::physics::wind::Wind;
use pirouette::pose::angle_between;
use pirouette::skeleton::limits::rotation_vector;
use pirouette::skeleton::{Joint, JointLimit, Skeleton};

/// The shortest and longest steps used: the engine's 1 kHz and below, export down to 30 fps.
const DT_RANGE_S: (f64, f64) = (1e-4, 1.0 / 30.0);

/// Largest wind torque on a joint tested, N·m (a gale on a willow reaches a few tens).
const MAX_TORQUE_NM: f32 = 200.0;

/// Largest target rotation tested, radians (extent 2 of a half-turn posture).
const MAX_TARGET_RAD: f32 = 2.0 * std::f32::consts::PI;

/// A value spread evenly in log scale over `(lo, hi)`.
fn log_range(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    (lo.ln()..=hi.ln()).prop_map(f64::exp)
}

/// Any parameters in the UI's ranges; damping also exactly 0 (undamped) now and then.
fn dynamics() -> impl Strategy<Value = JointDynamics> {
    (
        log_range(INERTIA_RANGE.0, INERTIA_RANGE.1),
        prop_oneof![Just(0.0), log_range(1e-3, DAMPING_RANGE.1)],
        log_range(STIFFNESS_RANGE.0, STIFFNESS_RANGE.1),
    )
        .prop_map(|(inertia, damping, stiffness)| JointDynamics {
            inertia,
            damping,
            stiffness,
        })
}

fn vec3(limit: f32) -> impl Strategy<Value = Vec3> {
    [-limit..=limit, -limit..=limit, -limit..=limit].prop_map(Vec3::from_array)
}

/// A rotation vector of any direction and a length up to `max_rad` (at most a half turn).
fn rotation(max_rad: f32) -> impl Strategy<Value = Vec3> {
    (vec3(1.0), 0.0..=max_rad).prop_map(|(axis, angle)| axis.normalize_or_zero() * angle)
}

/// A stretch of constant input: target, torque, number of steps.
fn segment() -> impl Strategy<Value = (Vec3, Vec3, usize)> {
    (vec3(MAX_TARGET_RAD), vec3(MAX_TORQUE_NM), 1usize..300)
}

/// How near its range (radians) a joint pushed out of it must come back within
/// [`LIMIT_RETURN_TIME_CONSTANTS`] time constants of its soft limit: about a degree. (After that
/// the joint moves as its own spring says; one with little damping may overshoot a target that
/// lies on a bound and press out again, and the soft limit brings it back as before.)
const LIMIT_RETURN_RAD: f64 = 0.02;

/// How many time constants of the soft limit ([`soft_limit_time_constant_s`]) a joint pushed out
/// of its range is given to come back within [`LIMIT_RETURN_RAD`] of it.
const LIMIT_RETURN_TIME_CONSTANTS: f64 = 10.0;

/// The slowest time constant (seconds) of a joint outside its range: the joint's spring and the
/// soft limit together, `m s² + C s + K` with `K = k + k_lim`, `C = c + 2√(k_lim m)`,
/// `k_lim = LIMIT_STIFFNESS_FACTOR · k`; `1/λ` for its slower decay rate `λ` (the smaller real
/// root's magnitude, or `C/2m` when the roots are complex). For the human's joints (`m = 1`,
/// `c = 18.85`, `k = 88.83`) it is 28 ms.
fn soft_limit_time_constant_s(d: &JointDynamics) -> f64 {
    let k_lim = LIMIT_STIFFNESS_FACTOR * d.stiffness;
    let (m, c, k) = (
        d.inertia,
        d.damping + 2.0 * (k_lim * d.inertia).sqrt(),
        d.stiffness + k_lim,
    );
    let disc = c * c - 4.0 * k * m;
    let rate = if disc > 0.0 {
        // The smaller root, written so that it does not cancel: 2k / (c + √disc).
        2.0 * k / (c + disc.sqrt())
    } else {
        c / (2.0 * m)
    };
    1.0 / rate
}

/// Steps the return is simulated over at most (a joint whose soft limit is slow is stepped with a
/// longer step, at most 1/30 s, so the test stays quick).
const MAX_RETURN_STEPS: f64 = 200_000.0;

/// Joints pushed out of their range start at least this far outside it (radians), so that a soft
/// limit too weak to bring them back in time is caught.
const MIN_PUSH_RAD: f64 = 0.2;

/// A skeleton of one limited joint with `limit` about `bone_axis`, and a tip.
fn one_joint(limit: JointLimit, bone_axis: Vec3) -> Skeleton {
    let mut base = Joint::new("base", None, Vec3::ZERO);
    base.limit = Some(limit);
    Skeleton::new(
        "one joint",
        vec![base, Joint::new("tip", Some("base"), 0.3 * bone_axis)],
    )
    .unwrap()
}

/// The energy norm `√(½ m |v|² + ½ k |φ − φ_eq|²)` of a joint about `equilibrium`.
fn energy_norm(d: &JointDynamics, phi: DVec3, v: DVec3, equilibrium: DVec3) -> f64 {
    (0.5 * d.inertia * v.length_squared()
        + 0.5 * d.stiffness * (phi - equilibrium).length_squared())
    .sqrt()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    /// Finite and energy-bounded for every parameter set and step size in range: energy about
    /// the equilibrium `φ* + τ/k` never grows within a segment of constant input, and a new
    /// segment adds at most `√(k/2)·|Δφ_eq|` to its norm.
    #[test]
    fn energy_is_bounded_for_every_parameter_and_step(
        d in dynamics(),
        dt_s in log_range(DT_RANGE_S.0, DT_RANGE_S.1),
        segments in proptest::collection::vec(segment(), 1..6),
    ) {
        let mut model = ElasticModel::new(1, d);
        let mut equilibrium = DVec3::ZERO;
        let mut norm = 0.0;
        for (target, torque, steps) in segments {
            let next = target.as_dvec3() + torque.as_dvec3() / d.stiffness;
            let allowed = norm + (0.5 * d.stiffness).sqrt() * (next - equilibrium).length();
            equilibrium = next;
            norm = energy_norm(&d, model.angle(0), model.angular_velocity(0), equilibrium);
            prop_assert!(norm <= allowed * (1.0 + 1e-9) + 1e-9, "jump: {norm} > {allowed}");
            for _ in 0..steps {
                model.step(dt_s, &[target], Some(&[torque]));
                let (phi, v) = (model.angle(0), model.angular_velocity(0));
                prop_assert!(phi.is_finite() && v.is_finite());
                let now = energy_norm(&d, phi, v, equilibrium);
                prop_assert!(now <= norm * (1.0 + 1e-9) + 1e-12, "grew: {now} > {norm} ({d:?}, dt {dt_s})");
                norm = now;
            }
            // Bounded: |φ − φ_eq| ≤ √(2E/k).
            let reach = norm * (2.0 / d.stiffness).sqrt();
            prop_assert!((model.angle(0) - equilibrium).length() <= reach * (1.0 + 1e-9) + 1e-9);
        }
        prop_assert_eq!(model.stats().nan_resets, 0);
    }

    /// With the human's joint limits on, any parameters, step and inputs in range keep every joint
    /// finite (however far the torques wind it).
    #[test]
    fn limited_joints_stay_finite(
        d in dynamics(),
        dt_s in log_range(DT_RANGE_S.0, DT_RANGE_S.1),
        target in vec3(MAX_TARGET_RAD),
        torque in vec3(MAX_TORQUE_NM),
        steps in 1usize..400,
    ) {
        let human = builtin::load("human").unwrap();
        let n = human.skeleton.len();
        let mut model = ElasticModel::for_skeleton(&human.skeleton, vec![d; n]);
        // Each joint its own mix of the inputs, so the limits meet targets in every direction.
        let targets: Vec<Vec3> = (0..n).map(|j| target * ((j % 7) as f32 / 3.0 - 1.0)).collect();
        let torques: Vec<Vec3> = (0..n).map(|j| Vec3::new(torque.y, torque.z, torque.x) * ((j % 5) as f32 / 2.0 - 1.0)).collect();
        for _ in 0..steps {
            model.step(dt_s, &targets, Some(&torques));
        }
        for j in 0..n {
            let (phi, v) = (model.angle(j), model.angular_velocity(j));
            prop_assert!(phi.is_finite() && v.is_finite(), "joint {j}");
        }
        prop_assert_eq!(model.stats().nan_resets, 0);
    }

    /// A joint pushed out of its range — any of the human's limits, any parameters and step in
    /// range, started at rest 0.2–3 rad outside, its target the nearest rotation its range allows
    /// (where it left the range) — is back within `LIMIT_RETURN_RAD` of its range within
    /// `LIMIT_RETURN_TIME_CONSTANTS` time constants of its soft limit. (A target whose pull runs
    /// along the outside of the range holds the joint out by about `1/(1 + 40)` of its distance
    /// instead, by design: the soft limit is a spring 40 times the joint's own.)
    #[test]
    fn a_joint_pushed_out_of_its_range_comes_back(
        d in dynamics(),
        dt_s in log_range(DT_RANGE_S.0, DT_RANGE_S.1),
        which in 0usize..1000,
        start in rotation(3.0),
    ) {
        let human = builtin::load("human").unwrap();
        let s = &human.skeleton;
        let limited: Vec<_> = s.ids().filter(|&j| s.joint(j).limit.is_some()).collect();
        let joint = limited[which % limited.len()];
        let (limit, axis) = (s.joint(joint).limit.unwrap(), s.bone_axis(joint));
        let outside = |r: Vec3| f64::from(angle_between(r, limit.project(axis, r)));
        prop_assume!(outside(start) >= MIN_PUSH_RAD);
        let target = limit.project(axis, start);
        let mut model = ElasticModel::for_skeleton(&one_joint(limit, axis), vec![d; 2]);
        model.set_state(0, start.as_dvec3(), DVec3::ZERO);
        let time_s = LIMIT_RETURN_TIME_CONSTANTS * soft_limit_time_constant_s(&d);
        let dt_s = dt_s.max(time_s / MAX_RETURN_STEPS).min(DT_RANGE_S.1);
        let targets = [target, Vec3::ZERO];
        let mut elapsed_s = 0.0;
        let mut off = outside(start);
        while off > LIMIT_RETURN_RAD && elapsed_s < time_s {
            model.step(dt_s, &targets, None);
            elapsed_s += dt_s;
            off = outside(rotation_vector(model.rotation(0)));
        }
        prop_assert!(
            off <= LIMIT_RETURN_RAD,
            "{} started {:.3} rad outside, still {off:.4} rad outside after {time_s:.3} s \
             ({d:?}, dt {dt_s})",
            s.joint(joint).name,
            outside(start)
        );
    }

    /// A NaN or infinite target or torque on one joint resets that joint (to its target when
    /// finite, else rest) with zero velocity and counts it; every other joint moves bit for bit as
    /// without it.
    #[test]
    fn a_bad_number_resets_its_joint_and_nothing_else(
        d in dynamics(),
        dt_s in log_range(DT_RANGE_S.0, DT_RANGE_S.1),
        targets in proptest::collection::vec(vec3(MAX_TARGET_RAD), 4),
        bad_joint in 0usize..4,
        bad in prop_oneof![Just(f32::NAN), Just(f32::INFINITY), Just(f32::NEG_INFINITY)],
        in_target in any::<bool>(),
        steps in 1usize..50,
    ) {
        let mut clean = ElasticModel::new(4, d);
        let mut poisoned = ElasticModel::new(4, d);
        let mut bad_targets = targets.clone();
        let mut torques = vec![Vec3::ZERO; 4];
        if in_target {
            bad_targets[bad_joint].y = bad;
        } else {
            torques[bad_joint].x = bad;
        }
        for _ in 0..steps {
            clean.step(dt_s, &targets, Some(&[Vec3::ZERO; 4]));
            poisoned.step(dt_s, &bad_targets, Some(&torques));
        }
        for j in (0..4).filter(|&j| j != bad_joint) {
            prop_assert_eq!(clean.angle(j).to_array().map(f64::to_bits), poisoned.angle(j).to_array().map(f64::to_bits));
            prop_assert_eq!(clean.angular_velocity(j), poisoned.angular_velocity(j));
        }
        let reset_to = if in_target { DVec3::ZERO } else { targets[bad_joint].as_dvec3() };
        prop_assert_eq!(poisoned.angle(bad_joint), reset_to);
        prop_assert_eq!(poisoned.angular_velocity(bad_joint), DVec3::ZERO);
        prop_assert_eq!(poisoned.stats().nan_resets, steps as u64);
        prop_assert_eq!(clean.stats().nan_resets, 0);
    }
}

/// A NaN parameter set on one joint (as a broken slider might send) resets that joint every step
/// and leaves the others alone.
#[test]
fn a_nan_parameter_is_quarantined() {
    let d = JointDynamics::default();
    let mut model = ElasticModel::new(3, d);
    model.set_dynamics(
        1,
        JointDynamics {
            stiffness: f64::NAN,
            ..d
        },
    );
    let targets = [Vec3::splat(0.3); 3];
    for _ in 0..100 {
        model.step(1e-3, &targets, None);
    }
    assert_eq!(model.stats().nan_resets, 100);
    assert_eq!(model.angle(1), targets[1].as_dvec3());
    assert!(model.angle(0).is_finite() && model.angle(0) == model.angle(2));
}

/// Through a whole body in wind (which couples joints by their positions), a NaN target on one
/// arm joint stays in that joint: every joint and position stays finite, and the other arm
/// dances close to the clean run (the wind feels the reset elbow only a little).
#[test]
fn a_nan_target_does_not_spread_through_the_wind() {
    let human = builtin::load("human").unwrap();
    let skeleton = human.skeleton.clone();
    let n = skeleton.len();
    let dynamics = human.joint_dynamics();
    let wind = Wind::new(Vec3::X, 15.0, 0.5);
    let mut clean = Body::new(skeleton.clone(), dynamics.clone());
    let mut poisoned = Body::new(skeleton.clone(), dynamics);
    clean.wind = wind;
    poisoned.wind = wind;
    let bad = skeleton.find("left_elbow").unwrap().index();
    let mut targets = vec![Vec3::new(0.1, 0.0, 0.05); n];
    let clean_targets = targets.clone();
    targets[bad] = Vec3::new(f32::NAN, 0.0, 0.0);
    for _ in 0..2000 {
        clean.step(1e-3, &clean_targets);
        poisoned.step(1e-3, &targets);
    }
    assert!(poisoned.positions().iter().all(|p| p.is_finite()));
    assert!((0..n).all(|j| poisoned.elastic.angle(j).is_finite()));
    assert_eq!(poisoned.elastic.stats().nan_resets, 2000);
    let right_hand = skeleton.find("right_hand").unwrap().index();
    let drift = (poisoned.positions()[right_hand] - clean.positions()[right_hand]).length();
    assert!(drift < 0.05, "the right hand drifted {drift} m");
}
