//! Wind (paper §6): a gusty air flow that pushes every bone; the torque on a joint is the moment of
//! the push on its subtree, and the elastic model pulls the body back to its target.
//!
//! Touch this to change how wind feels. The flow speed at a point `p` and time `t` is
//! `v(p, t) = strength · (1 + gustiness · g(t − (p·dir)/GUST_SPEED_M_S)) · dir`, with `g` a smooth,
//! deterministic sum of three incommensurate sines in `[−1, 1]`, so gusts travel along the wind.
//! The push on the bone ending at joint `i` is aerodynamic drag, `F_i = ½ ρ C_d A_i |v| v`
//! (`ρ = 1.2 kg/m³`, `C_d = 1`, `A_i = 2 r_i · bone length`), and the torque on joint `j` is
//! `τ_j = Σ_{i ∈ subtree(j), i ≠ j} (P_i − P_j) × F_i`, turned into `j`'s parent frame.

use glam::{Quat, Vec3};

use crate::skeleton::{JointId, Skeleton};

/// Speed at which gusts travel along the wind, m/s.
pub const GUST_SPEED_M_S: f32 = 6.0;
const AIR_DENSITY_KG_M3: f32 = 1.2;
const DRAG_COEFFICIENT: f32 = 1.0;

/// A wind field.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wind {
    /// Direction the air flows towards (normalised when used).
    pub direction: Vec3,
    /// Mean flow speed, m/s.
    pub strength_m_s: f32,
    /// Gust depth, `0…1`: the speed swings between `(1 − gustiness)` and `(1 + gustiness)` of the mean.
    pub gustiness: f32,
    /// Phase seed for the gusts (same seed, same gusts).
    pub seed: u32,
    /// When it starts and stops blowing, seconds of the body's time (`0` and `∞`: always). Out of
    /// that span the air is still and the body sways back as its damping says.
    pub from_s: f32,
    /// See [`Wind::from_s`].
    pub until_s: f32,
}

impl Default for Wind {
    fn default() -> Self {
        Self {
            direction: Vec3::X,
            strength_m_s: 0.0,
            gustiness: 0.5,
            seed: 0,
            from_s: 0.0,
            until_s: f32::INFINITY,
        }
    }
}

impl Wind {
    /// A wind of `strength_m_s` towards `direction` with `gustiness`.
    pub fn new(direction: Vec3, strength_m_s: f32, gustiness: f32) -> Self {
        Self {
            direction,
            strength_m_s,
            gustiness,
            seed: 0,
            from_s: 0.0,
            until_s: f32::INFINITY,
        }
    }

    /// The same wind, blowing only from `from_s` until `until_s` (seconds).
    pub fn between(self, from_s: f32, until_s: f32) -> Self {
        Self {
            from_s,
            until_s,
            ..self
        }
    }

    /// Whether the wind pushes at all.
    pub fn is_calm(&self) -> bool {
        self.strength_m_s == 0.0 || self.until_s <= self.from_s
    }

    /// Whether it blows at time `t_s`.
    pub fn blows_at(&self, t_s: f32) -> bool {
        !self.is_calm() && t_s >= self.from_s && t_s < self.until_s
    }

    /// The gust factor `g ∈ [−1, 1]` at (retarded) time `t_s`.
    pub fn gust(&self, t_s: f32) -> f32 {
        let phase = self.seed as f32 * 0.618_034;
        let a = (std::f32::consts::TAU * 0.23 * t_s + phase).sin();
        let b = (std::f32::consts::TAU * 0.61 * t_s + 2.0 * phase + 1.3).sin();
        let c = (std::f32::consts::TAU * 1.37 * t_s + 3.0 * phase + 2.1).sin();
        (0.5 * a + 0.3 * b + 0.2 * c).clamp(-1.0, 1.0)
    }

    /// Air velocity at `point` and time `t_s`, m/s.
    pub fn velocity_at(&self, point: Vec3, t_s: f32) -> Vec3 {
        let dir = self.direction.try_normalize().unwrap_or(Vec3::X);
        let retarded = t_s - point.dot(dir) / GUST_SPEED_M_S;
        let speed =
            self.strength_m_s * (1.0 + self.gustiness.clamp(0.0, 1.0) * self.gust(retarded));
        dir * speed.max(0.0)
    }

    /// Writes the wind torque on every joint (N·m, in each joint's parent frame) into `torques`,
    /// given FK `positions` and `world` rotations. `scratch` holds per joint the bone's own push
    /// `(F, m × F)` and the sums over strict descendants. Allocates nothing.
    pub fn torques(
        &self,
        skeleton: &Skeleton,
        positions: &[Vec3],
        world: &[Quat],
        t_s: f32,
        scratch: &mut [WindScratch],
        torques: &mut [Vec3],
    ) {
        let n = skeleton.len();
        for i in 0..n {
            let id = JointId(i as u16);
            scratch[i] = WindScratch::default();
            if let Some(p) = skeleton.parent(id) {
                // The push on the bone parent → i, applied at its middle.
                let mid = 0.5 * (positions[i] + positions[p.index()]);
                let v = self.velocity_at(mid, t_s);
                let length = positions[i].distance(positions[p.index()]);
                let area = 2.0 * skeleton.joint(id).radius_m * length;
                let force = 0.5 * AIR_DENSITY_KG_M3 * DRAG_COEFFICIENT * area * v.length() * v;
                scratch[i].own_force = force;
                scratch[i].own_moment = mid.cross(force);
            }
        }
        // Leaves up: a joint's descendants' pushes, about the origin.
        for i in (1..n).rev() {
            let p = skeleton
                .parent(JointId(i as u16))
                .expect("non-root has a parent")
                .index();
            let s = scratch[i];
            scratch[p].force += s.own_force + s.force;
            scratch[p].moment += s.own_moment + s.moment;
        }
        for i in 0..n {
            let id = JointId(i as u16);
            let s = scratch[i];
            // Moment about P_i: Σ (m_k − P_i) × F_k = Σ m_k × F_k − P_i × Σ F_k.
            let tau_world = s.moment - positions[i].cross(s.force);
            let parent_world = skeleton
                .parent(id)
                .map_or(Quat::IDENTITY, |p| world[p.index()]);
            torques[i] = parent_world.inverse() * tau_world;
        }
    }
}

/// Per-joint scratch for [`Wind::torques`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WindScratch {
    own_force: Vec3,
    own_moment: Vec3,
    force: Vec3,
    moment: Vec3,
}
