//! Joint limits: a swing cone (optionally a one-way hinge) and a twist range, measured against the
//! joint's rest bone direction.
//!
//! Touch this to add a kind of limit. A local rotation `q` is split as `q = swing · twist`, `twist`
//! about the bone axis `t` (see [`crate::skeleton::Skeleton::bone_axis`]) and `swing` about an axis
//! perpendicular to it; each part is clamped and the two recomposed. The spring model projects onto
//! the limits after each round; the elastic model pulls back with a stiff soft limit.

use glam::{Quat, Vec3};

/// A one-way hinge: the part of the swing about `axis` stays within `[bend_min_rad, bend_max_rad]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hinge {
    /// Unit hinge axis in the parent's frame (at rest, the world's). Knees bend about +X.
    pub axis: Vec3,
    /// Smallest bend about `axis`, radians.
    pub bend_min_rad: f32,
    /// Largest bend about `axis`, radians.
    pub bend_max_rad: f32,
}

/// Range of motion of one joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimit {
    /// Largest swing of the bone away from its rest direction, radians (the cone's half-angle). With
    /// a [`Hinge`], the largest swing *off* the hinge axis (the hinge's slack).
    pub swing_max_rad: f32,
    /// Smallest twist about the bone, radians.
    pub twist_min_rad: f32,
    /// Largest twist about the bone, radians.
    pub twist_max_rad: f32,
    /// Optional one-way hinge.
    pub hinge: Option<Hinge>,
}

impl JointLimit {
    /// Whether every number is finite.
    pub fn is_finite(&self) -> bool {
        let hinge_ok = self.hinge.is_none_or(|h| {
            h.axis.is_finite() && h.bend_min_rad.is_finite() && h.bend_max_rad.is_finite()
        });
        self.swing_max_rad.is_finite()
            && self.twist_min_rad.is_finite()
            && self.twist_max_rad.is_finite()
            && hinge_ok
    }

    /// The rotation vector nearest `rotation` (local, relative to rest) that the limit allows, with
    /// `bone_axis` the unit twist axis. Returns `rotation` unchanged when it is allowed.
    pub fn project(&self, bone_axis: Vec3, rotation: Vec3) -> Vec3 {
        let (swing, twist) = swing_twist(bone_axis, rotation);
        let twist_c = twist.clamp(self.twist_min_rad, self.twist_max_rad);
        let swing_c = match self.hinge {
            Some(h) => {
                // The hinge axis is made perpendicular to the bone, so the swing splits cleanly.
                let axis = (h.axis - bone_axis * h.axis.dot(bone_axis))
                    .try_normalize()
                    .unwrap_or(h.axis);
                let bend = swing.dot(axis);
                let off = swing - axis * bend;
                axis * bend.clamp(h.bend_min_rad, h.bend_max_rad)
                    + off.clamp_length_max(self.swing_max_rad)
            }
            None => swing.clamp_length_max(self.swing_max_rad),
        };
        if swing_c == swing && twist_c == twist {
            return rotation;
        }
        let q = Quat::from_scaled_axis(swing_c) * Quat::from_axis_angle(bone_axis, twist_c);
        rotation_vector(q)
    }

    /// Whether `rotation` lies within the limit (to `tolerance_rad`).
    pub fn allows(&self, bone_axis: Vec3, rotation: Vec3, tolerance_rad: f32) -> bool {
        let projected = self.project(bone_axis, rotation);
        rotation_vector(
            Quat::from_scaled_axis(projected).inverse() * Quat::from_scaled_axis(rotation),
        )
        .length()
            <= tolerance_rad
    }
}

/// Splits a local rotation (rotation vector) into a swing rotation vector perpendicular to `axis`
/// and a twist angle about `axis` (radians, in `(-π, π]`), so that `q = swing · twist`.
pub fn swing_twist(axis: Vec3, rotation: Vec3) -> (Vec3, f32) {
    let mut q = Quat::from_scaled_axis(rotation);
    if q.w < 0.0 {
        q = -q;
    }
    let v = Vec3::new(q.x, q.y, q.z);
    let along = v.dot(axis);
    let twist_angle = 2.0 * along.atan2(q.w);
    let twist = Quat::from_axis_angle(axis, twist_angle);
    let swing = q * twist.inverse();
    (rotation_vector(swing), wrap_angle(twist_angle))
}

/// The shortest rotation vector (angle in `[0, π]`) of a unit quaternion.
pub fn rotation_vector(q: Quat) -> Vec3 {
    let q = if q.w < 0.0 { -q } else { q };
    q.to_scaled_axis()
}

fn wrap_angle(a: f32) -> f32 {
    let tau = std::f32::consts::TAU;
    let mut a = a % tau;
    if a > std::f32::consts::PI {
        a -= tau;
    } else if a <= -std::f32::consts::PI {
        a += tau;
    }
    a
}
