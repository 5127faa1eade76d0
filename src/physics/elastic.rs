//! The elastic joint model (paper §5): every joint an independent damped angular spring,
//! `m φ̈ + c φ̇ + k φ = τ_o` with `τ_o = k φ* + τ_ext`, integrated exactly over each step.
//!
//! Touch this to change how joints move between postures. `φ` is the joint's local rotation vector
//! relative to rest (radians), `φ*` the scheduled target, `τ_ext` wind or drag torques (N·m, in the
//! parent's frame). The three components of `φ` are decoupled (eq. 15: diagonal M, C, K) and each is
//! advanced with the closed-form solution of the linear ODE over the step, the input held constant
//! during the step. That scheme is unconditionally stable (for any `m > 0`, `c ≥ 0`, `k > 0`, `dt`)
//! and exact at step boundaries, so output does not depend on the frame rate. State is `f64`.
//!
//! Joint limits act as a stiff soft limit: while `φ` lies outside the joint's range, the joint feels
//! an extra spring `k_lim = LIMIT_STIFFNESS_FACTOR · k` (critically damped) towards the nearest
//! allowed rotation; targets themselves are projected onto the range.

use glam::{DVec3, Quat, Vec3};
use serde::{Deserialize, Serialize};

use crate::pose::Pose;
use crate::skeleton::limits::LimitTest;
use crate::skeleton::{JointDynamicsOverride, Skeleton};

/// Inertia the UI allows, kg·m².
pub const INERTIA_RANGE: (f64, f64) = (0.001, 10.0);
/// Damping the UI allows, N·m·s/rad.
pub const DAMPING_RANGE: (f64, f64) = (0.0, 500.0);
/// Stiffness the UI allows, N·m/rad.
pub const STIFFNESS_RANGE: (f64, f64) = (0.01, 10_000.0);
/// Soft-limit stiffness as a multiple of the joint's own stiffness.
pub const LIMIT_STIFFNESS_FACTOR: f64 = 40.0;

/// Elastic parameters of one joint. The derived figures:
/// natural frequency `ω₀ = √(k/m)` (rad/s), damping ratio `ζ = c / (2√(k·m))`.
///
/// Larger `m` looks clumsy, smaller brisk; smaller `c` crazier; larger `k` rigid (paper §5.2).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct JointDynamics {
    /// Rotational inertia `m`, kg·m² (> 0).
    pub inertia: f64,
    /// Damping `c`, N·m·s/rad (≥ 0).
    pub damping: f64,
    /// Stiffness `k`, N·m/rad (> 0).
    pub stiffness: f64,
}

impl Default for JointDynamics {
    /// Critically damped at 1.5 Hz with unit inertia: the response settles in about one beat at
    /// 90–120 BPM, still moving into the beat rather than parked early.
    fn default() -> Self {
        Self::from_frequency(1.0, 1.5, 1.0)
    }
}

/// The paper's §5.2 styles, as presets of the elastic parameters.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Style {
    /// Heavy: three times the inertia, same stiffness (slower, overshooting less).
    Clumsy,
    /// Light: a third of the inertia, quick and crisp.
    Brisk,
    /// Little damping: overshoots and wobbles.
    Crazy,
    /// Stiff and well damped.
    Rigid,
    /// Low stiffness: lazy, soft transitions.
    Soft,
}

impl Style {
    /// Every style, for menus.
    pub const ALL: [Style; 5] = [
        Self::Clumsy,
        Self::Brisk,
        Self::Crazy,
        Self::Rigid,
        Self::Soft,
    ];
}

impl JointDynamics {
    /// Parameters with inertia `m`, natural frequency `f_hz` and damping ratio `ζ`:
    /// `k = m (2π f)²`, `c = 2 ζ √(k m)`.
    pub fn from_frequency(inertia: f64, frequency_hz: f64, damping_ratio: f64) -> Self {
        let omega = std::f64::consts::TAU * frequency_hz;
        let stiffness = inertia * omega * omega;
        Self {
            inertia,
            damping: 2.0 * damping_ratio * (stiffness * inertia).sqrt(),
            stiffness,
        }
    }

    /// Natural frequency `√(k/m)`, rad/s.
    pub fn natural_frequency_rad_s(&self) -> f64 {
        (self.stiffness / self.inertia).sqrt()
    }

    /// Natural frequency `√(k/m) / 2π`, Hz.
    pub fn natural_frequency_hz(&self) -> f64 {
        self.natural_frequency_rad_s() / std::f64::consts::TAU
    }

    /// Damping ratio `c / (2√(k m))`: below 1 overshoots, 1 critical, above 1 sluggish.
    pub fn damping_ratio(&self) -> f64 {
        self.damping / (2.0 * (self.stiffness * self.inertia).sqrt())
    }

    /// These parameters restyled (relative to themselves) as one of the paper's styles.
    pub fn styled(&self, style: Style) -> Self {
        let (m, c, k) = (self.inertia, self.damping, self.stiffness);
        match style {
            Style::Clumsy => Self {
                inertia: 3.0 * m,
                damping: c * 3f64.sqrt(),
                stiffness: k,
            },
            Style::Brisk => Self {
                inertia: m / 3.0,
                damping: c / 3f64.sqrt(),
                stiffness: k,
            },
            Style::Crazy => Self {
                inertia: m,
                damping: c * 0.15,
                stiffness: k,
            },
            Style::Rigid => Self {
                inertia: m,
                damping: c * 2.0,
                stiffness: 4.0 * k,
            },
            Style::Soft => Self {
                inertia: m,
                damping: c * 0.5,
                stiffness: k * 0.25,
            },
        }
    }

    /// These parameters with a joint's overrides applied.
    pub fn with_override(&self, o: &JointDynamicsOverride) -> Self {
        Self {
            inertia: o.inertia.unwrap_or(self.inertia),
            damping: o.damping.unwrap_or(self.damping),
            stiffness: o.stiffness.unwrap_or(self.stiffness),
        }
    }

    /// Checks `m > 0`, `c ≥ 0`, `k > 0`, all finite.
    pub fn validate(&self) -> Result<(), String> {
        let ok = self.inertia.is_finite()
            && self.damping.is_finite()
            && self.stiffness.is_finite()
            && self.inertia > 0.0
            && self.damping >= 0.0
            && self.stiffness > 0.0;
        if ok {
            Ok(())
        } else {
            Err(format!(
                "dynamics need inertia > 0, damping >= 0, stiffness > 0 (got m = {}, c = {}, k = {})",
                self.inertia, self.damping, self.stiffness
            ))
        }
    }

    /// The parameters clamped into the UI's ranges.
    pub fn clamped(&self) -> Self {
        Self {
            inertia: self.inertia.clamp(INERTIA_RANGE.0, INERTIA_RANGE.1),
            damping: self.damping.clamp(DAMPING_RANGE.0, DAMPING_RANGE.1),
            stiffness: self.stiffness.clamp(STIFFNESS_RANGE.0, STIFFNESS_RANGE.1),
        }
    }

    /// 10–90 % rise time of the step response, seconds (computed by sampling the exact response).
    /// The scheduler sends targets this far ahead of their beat.
    pub fn rise_time_s(&self) -> f64 {
        let period = 1.0 / self.natural_frequency_hz().max(1e-6);
        let dt = period / 2000.0;
        let t = Transition::new(self, dt);
        // Response of x = φ − 1 starting at x = −1 (φ = 0), v = 0, towards φ = 1.
        let (mut x, mut v) = (-1.0f64, 0.0f64);
        let mut t10 = None;
        for i in 1..200_000 {
            (x, v) = t.apply(x, v);
            let phi = 1.0 + x;
            if t10.is_none() && phi >= 0.1 {
                t10 = Some(i as f64 * dt);
            }
            if phi >= 0.9 {
                return i as f64 * dt - t10.unwrap_or(0.0);
            }
        }
        f64::INFINITY
    }
}

/// The exact state transition of `m ẍ + c ẋ + k x = 0` over one step `dt`:
/// `x' = a11 x + a12 v`, `v' = a21 x + a22 v`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transition {
    a11: f64,
    a12: f64,
    a21: f64,
    a22: f64,
}

impl Transition {
    /// With `α = c/2m`, `ω₀² = k/m`, `s = α² − ω₀²` and `e = exp(−α dt)`:
    /// `C = e cos(ω_d dt)`, `S = e sin(ω_d dt)/ω_d` (under-damped, `ω_d = √−s`), or
    /// `C = e cosh(ω' dt)`, `S = e sinh(ω' dt)/ω'` (over-damped, `ω' = √s`), or `C = e`, `S = e dt`
    /// (critical); then `a11 = C + αS`, `a12 = S`, `a21 = −ω₀² S`, `a22 = C − αS`.
    pub fn new(d: &JointDynamics, dt_s: f64) -> Self {
        let alpha = d.damping / (2.0 * d.inertia);
        let w0_sq = d.stiffness / d.inertia;
        let s = alpha * alpha - w0_sq;
        let (c, sn) = if s * dt_s * dt_s < -1e-12 {
            let wd = (-s).sqrt();
            let e = (-alpha * dt_s).exp();
            (e * (wd * dt_s).cos(), e * (wd * dt_s).sin() / wd)
        } else if s * dt_s * dt_s > 1e-12 {
            let wp = s.sqrt();
            // e·cosh and e·sinh written so that nothing overflows for stiff, heavily damped joints.
            let ep = ((wp - alpha) * dt_s).exp();
            let em = (-(wp + alpha) * dt_s).exp();
            (0.5 * (ep + em), 0.5 * (ep - em) / wp)
        } else {
            let e = (-alpha * dt_s).exp();
            (e, e * dt_s)
        };
        Self {
            a11: c + alpha * sn,
            a12: sn,
            a21: -w0_sq * sn,
            a22: c - alpha * sn,
        }
    }

    /// Advances `(x, v)` by one step.
    #[inline]
    pub fn apply(&self, x: f64, v: f64) -> (f64, f64) {
        (self.a11 * x + self.a12 * v, self.a21 * x + self.a22 * v)
    }

    #[inline]
    fn apply3(&self, x: DVec3, v: DVec3) -> (DVec3, DVec3) {
        (self.a11 * x + self.a12 * v, self.a21 * x + self.a22 * v)
    }
}

/// The same rotation as the rotation vector `phi`, with its angle wrapped into `[−π, π]`.
fn principal_rotation(phi: DVec3) -> DVec3 {
    let angle = phi.length();
    if angle <= std::f64::consts::PI {
        return phi;
    }
    let wrapped = angle - std::f64::consts::TAU * (angle / std::f64::consts::TAU).round();
    phi * (wrapped / angle)
}

/// Rotation-vector components smaller than this (radians) are left out of a joint's `f32`
/// quaternion. A joint easing back to rest passes through ever tinier angles; in `f32`, their
/// squares and the forward-kinematics products of such quaternions underflow into subnormals,
/// which the CPU computes in microcode, far slower than normal numbers. 1e-12 rad moves a point a
/// metre away by 1e-12 m, five orders below what an `f32` position near a metre resolves
/// (6e-8 m); the `f64` state `φ` keeps every digit.
const TINY_RAD: f64 = 1e-12;

/// The `f32` quaternion of rotation vector `phi`, components under [`TINY_RAD`] dropped.
#[inline]
fn local_rotation(phi: DVec3) -> Quat {
    let keep = |c: f64| if c.abs() < TINY_RAD { 0.0 } else { c };
    Quat::from_scaled_axis(DVec3::new(keep(phi.x), keep(phi.y), keep(phi.z)).as_vec3())
}

/// The state `(φ, φ̇, quaternion)` a joint is reset to, at `angle` and at rest, when its state
/// went NaN or infinite: such a joint must not poison the pose (nor, through forward kinematics
/// and wind, other joints). The caller counts it in [`ElasticStats::nan_resets`]. Inlined, not
/// `#[cold]`: it sits in the step's inner loop, which an out-of-line call slows.
#[inline]
fn quarantined(angle: DVec3) -> (DVec3, DVec3, Quat) {
    (angle, DVec3::ZERO, local_rotation(angle))
}

/// What the integrator reports about its last steps.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ElasticStats {
    /// Joints reset because their state became NaN or infinite (a NaN or infinite target, torque
    /// or parameter): the joint goes back to its target (to rest if the target is not finite)
    /// with zero velocity, and each such joint-step counts once.
    pub nan_resets: u64,
    /// Joint-steps spent pressing against a limit.
    pub limit_steps: u64,
}

/// The integrator for a whole skeleton: plain state stepped by the caller, no threads, no
/// allocation after construction.
#[derive(Clone, Debug)]
pub struct ElasticModel {
    dynamics: Vec<JointDynamics>,
    phi: Vec<DVec3>,
    velocity: Vec<DVec3>,
    limits: Vec<Option<LimitTest>>,
    /// Half of each limit's inner radius (radians): a target with every component within it lies
    /// inside the inner ball (`|φ*|² ≤ ¾ r²`), so the limit passes it unchanged, and no squares of
    /// the tiny components an eased target decays through are taken (subnormals are slow).
    target_box_rad: Vec<f32>,
    /// `φ` of every joint as a quaternion.
    local: Vec<Quat>,
    /// The last target each joint was given, and its projection onto the joint's limit. The
    /// projection is kept in `f64`, as the step uses it: a stored `Vec3` converted there is read
    /// back across two narrower stores, which the CPU cannot forward to the load.
    target_seen: Vec<Vec3>,
    target_allowed: Vec<DVec3>,
    limits_enabled: bool,
    cached_dt_s: f64,
    transitions: Vec<Transition>,
    limit_transitions: Vec<Transition>,
    /// `1/k` of every joint (refreshed with the transitions), rad/(N·m).
    inverse_stiffness: Vec<f64>,
    /// The stiffness external torques deflect each joint against (`None`: its own `k`), see
    /// [`ElasticModel::set_load_stiffness`].
    load_stiffness: Vec<Option<f64>>,
    /// `k / k_load` of every joint (refreshed with the transitions): what the torque is scaled by
    /// so that it moves the equilibrium by `τ / k_load`.
    torque_gain: Vec<f64>,
    stats: ElasticStats,
}

impl ElasticModel {
    /// `joint_count` joints at rest, all with the same parameters, no limits.
    pub fn new(joint_count: usize, dynamics: JointDynamics) -> Self {
        Self::with_dynamics(vec![dynamics; joint_count])
    }

    /// Joints at rest with their own parameters, no limits.
    pub fn with_dynamics(dynamics: Vec<JointDynamics>) -> Self {
        let n = dynamics.len();
        Self {
            dynamics,
            phi: vec![DVec3::ZERO; n],
            velocity: vec![DVec3::ZERO; n],
            limits: vec![None; n],
            target_box_rad: vec![0.0; n],
            local: vec![Quat::IDENTITY; n],
            target_seen: vec![Vec3::ZERO; n],
            target_allowed: vec![DVec3::ZERO; n],
            limits_enabled: false,
            cached_dt_s: f64::NAN,
            transitions: vec![Transition::new(&JointDynamics::default(), 0.0); n],
            limit_transitions: vec![Transition::new(&JointDynamics::default(), 0.0); n],
            inverse_stiffness: vec![1.0; n],
            load_stiffness: vec![None; n],
            torque_gain: vec![1.0; n],
            stats: ElasticStats::default(),
        }
    }

    /// An integrator for `skeleton` with the given per-joint parameters and the skeleton's joint
    /// limits (enabled if any joint has one).
    pub fn for_skeleton(skeleton: &Skeleton, dynamics: Vec<JointDynamics>) -> Self {
        assert_eq!(
            dynamics.len(),
            skeleton.len(),
            "one JointDynamics per joint"
        );
        let mut model = Self::with_dynamics(dynamics);
        model.limits = skeleton
            .ids()
            .map(|id| {
                skeleton
                    .joint(id)
                    .limit
                    .map(|l| LimitTest::new(l, skeleton.bone_axis(id)))
            })
            .collect();
        model.target_box_rad = model
            .limits
            .iter()
            .map(|l| l.map_or(0.0, |t| 0.5 * t.inner_radius_sq().sqrt()))
            .collect();
        model.limits_enabled = model.limits.iter().any(Option::is_some);
        model
    }

    /// Number of joints.
    pub fn len(&self) -> usize {
        self.phi.len()
    }

    /// Whether there are no joints.
    pub fn is_empty(&self) -> bool {
        self.phi.is_empty()
    }

    /// Turns joint limits on or off.
    pub fn set_limits_enabled(&mut self, enabled: bool) {
        self.limits_enabled = enabled;
    }

    /// Whether joint limits are honoured.
    pub fn limits_enabled(&self) -> bool {
        self.limits_enabled
    }

    /// One joint's parameters.
    pub fn dynamics(&self, joint: usize) -> JointDynamics {
        self.dynamics[joint]
    }

    /// Sets one joint's parameters (takes effect at the next step).
    pub fn set_dynamics(&mut self, joint: usize, dynamics: JointDynamics) {
        self.dynamics[joint] = dynamics;
        self.cached_dt_s = f64::NAN;
    }

    /// Sets the stiffness external torques deflect `joint` against, N·m/rad (`None`: its own).
    /// A response retimed for the music (a style, the tempo fit) changes `k` to change how fast
    /// the joint reaches its targets, not how far the wind bends it: the performer keeps the
    /// plant's own `k` here, so the lean in a wind is the same dancing as at rest.
    pub fn set_load_stiffness(&mut self, joint: usize, stiffness: Option<f64>) {
        self.load_stiffness[joint] = stiffness;
        self.cached_dt_s = f64::NAN;
    }

    /// Sets every joint's parameters.
    pub fn set_all_dynamics(&mut self, dynamics: JointDynamics) {
        self.dynamics.fill(dynamics);
        self.cached_dt_s = f64::NAN;
    }

    /// Current rotation vector of a joint, radians.
    pub fn angle(&self, joint: usize) -> DVec3 {
        self.phi[joint]
    }

    /// Current angular velocity of a joint, rad/s.
    pub fn angular_velocity(&self, joint: usize) -> DVec3 {
        self.velocity[joint]
    }

    /// Sets a joint's state directly (a drag, a seek, a reset).
    pub fn set_state(&mut self, joint: usize, angle: DVec3, velocity: DVec3) {
        self.phi[joint] = angle;
        self.velocity[joint] = velocity;
        self.local[joint] = local_rotation(angle);
    }

    /// Puts every joint at `pose` with zero velocity.
    pub fn reset_to(&mut self, pose: &Pose) {
        for (i, r) in pose.rotations.iter().enumerate() {
            self.set_state(i, r.as_dvec3(), DVec3::ZERO);
        }
    }

    /// Counters since construction.
    pub fn stats(&self) -> ElasticStats {
        self.stats
    }

    /// Total mechanical energy `Σ ½ m |φ̇|² + ½ k |φ − φ_eq|²` for a constant equilibrium.
    pub fn energy(&self, targets: &[Vec3]) -> f64 {
        (0..self.len())
            .map(|i| {
                let d = &self.dynamics[i];
                let x = self.phi[i] - targets[i].as_dvec3();
                0.5 * d.inertia * self.velocity[i].length_squared()
                    + 0.5 * d.stiffness * x.length_squared()
            })
            .sum()
    }

    fn refresh_transitions(&mut self, dt_s: f64) {
        if self.cached_dt_s == dt_s {
            return;
        }
        for (i, d) in self.dynamics.iter().enumerate() {
            self.transitions[i] = Transition::new(d, dt_s);
            self.inverse_stiffness[i] = 1.0 / d.stiffness;
            self.torque_gain[i] = self.load_stiffness[i].map_or(1.0, |k| d.stiffness / k);
            let k_lim = LIMIT_STIFFNESS_FACTOR * d.stiffness;
            let stiff = JointDynamics {
                inertia: d.inertia,
                damping: d.damping + 2.0 * (k_lim * d.inertia).sqrt(),
                stiffness: d.stiffness + k_lim,
            };
            self.limit_transitions[i] = Transition::new(&stiff, dt_s);
        }
        self.cached_dt_s = dt_s;
    }

    /// Advances every joint by `dt_s` towards `targets` (rotation vectors), with optional external
    /// torques (N·m, each in its joint's parent frame). Allocates nothing.
    pub fn step(&mut self, dt_s: f64, targets: &[Vec3], external_torque: Option<&[Vec3]>) {
        assert!(targets.len() >= self.len(), "one target per joint");
        self.refresh_transitions(dt_s);
        let n = self.len();
        let targets = &targets[..n];
        let torques = external_torque.map(|t| &t[..n]);
        let phis = &mut self.phi[..n];
        let velocities = &mut self.velocity[..n];
        let locals = &mut self.local[..n];
        let limits = &self.limits[..n];
        let seen = &mut self.target_seen[..n];
        let allowed_targets = &mut self.target_allowed[..n];
        let boxes = &self.target_box_rad[..n];
        let transitions = &self.transitions[..n];
        let limit_transitions = &self.limit_transitions[..n];
        let inverse_stiffness = &self.inverse_stiffness[..n];
        let torque_gain = &self.torque_gain[..n];
        let dynamics = &self.dynamics[..n];
        for i in 0..n {
            let target = targets[i];
            if !target.is_finite() {
                // Before the limit projection, which could turn it into a finite but meaningless
                // rotation.
                (phis[i], velocities[i], locals[i]) = quarantined(DVec3::ZERO);
                self.stats.nan_resets += 1;
                continue;
            }
            let limit = if self.limits_enabled {
                limits[i].as_ref()
            } else {
                None
            };
            let target = match limit {
                Some(test) => {
                    // Targets change far less often than steps: project each one once.
                    if target != seen[i] {
                        seen[i] = target;
                        allowed_targets[i] = if target.abs().max_element() <= boxes[i] {
                            target
                        } else {
                            test.project(target)
                        }
                        .as_dvec3();
                    }
                    allowed_targets[i]
                }
                None => target.as_dvec3(),
            };
            // Equilibrium of the step: φ_eq = (k φ* + τ) / k = φ* + τ · (1/k).
            let tau = torques.map_or(DVec3::ZERO, |t| t[i].as_dvec3() * torque_gain[i]);
            let mut equilibrium = target;
            if torques.is_some() {
                equilibrium += tau * inverse_stiffness[i];
            }
            let mut transition = transitions[i];
            let phi_now = phis[i];
            if let Some(test) = limit
                && phi_now.length_squared() > f64::from(test.inner_radius_sq())
                && !test.contains_quat(locals[i])
            {
                // The limit sees rotations as quaternions, so it answers with a rotation vector
                // of at most half a turn; a joint wound further (pushed by a strong torque) is
                // pulled by the difference only, not kicked back across whole turns.
                let principal = principal_rotation(phi_now);
                let phi32 = principal.as_vec3();
                let allowed = test.project(phi32);
                if allowed != phi32 {
                    // Soft limit: an extra spring towards the nearest allowed rotation for this step.
                    let d = dynamics[i];
                    let k_lim = LIMIT_STIFFNESS_FACTOR * d.stiffness;
                    let anchor = phi_now + (allowed.as_dvec3() - principal);
                    let drive = d.stiffness * target + tau;
                    equilibrium = (drive + k_lim * anchor) / (d.stiffness + k_lim);
                    transition = limit_transitions[i];
                    self.stats.limit_steps += 1;
                }
            }
            let (x, v) = transition.apply3(phi_now - equilibrium, velocities[i]);
            let phi = x + equilibrium;
            if phi.is_finite() && v.is_finite() {
                phis[i] = phi;
                velocities[i] = v;
                locals[i] = local_rotation(phi);
            } else {
                (phis[i], velocities[i], locals[i]) = quarantined(target);
                self.stats.nan_resets += 1;
            }
        }
    }

    /// Local rotation of a joint as a quaternion (kept in step with the state, so forward
    /// kinematics and the limit test share one conversion per joint and step).
    #[inline]
    pub fn rotation(&self, joint: usize) -> Quat {
        self.local[joint]
    }

    /// The current pose (allocates; see [`ElasticModel::write_pose`] for the real-time path).
    pub fn pose(&self, _skeleton: &Skeleton) -> Pose {
        let mut pose = Pose::rest(self.len());
        self.write_pose(&mut pose);
        pose
    }

    /// Writes the current rotations into `pose` (same joint count), allocating nothing.
    pub fn write_pose(&self, pose: &mut Pose) {
        for (out, phi) in pose.rotations.iter_mut().zip(&self.phi) {
            *out = phi.as_vec3();
        }
    }
}

#[cfg(test)]
mod tests;
