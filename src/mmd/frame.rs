//! MMD's coordinate frame, unit and frame rate, and the conversions to and from ours.
//!
//! Touch this only if MMD's conventions were misread. MMD is left-handed with Y up and a model
//! facing −Z (towards the default camera), its left hand at +X; we are right-handed with Y up,
//! facing +Z, the left at +X. Mirroring Z maps one onto the other: points `(x, y, z) ↦ (x, y, −z)`,
//! and a rotation `R ↦ S R S` with `S = diag(1, 1, −1)`, which on a quaternion is
//! `(x, y, z, w) ↦ (−x, −y, z, w)` (the axis is a pseudovector). Both maps are their own inverse.

use glam::{Quat, Vec3};

/// Metres in one MMD unit: MMD models are about 20 units tall, a 1.6 m figure.
pub const METRES_PER_UNIT: f32 = 0.08;

/// MMD's frames per second: VMD frame numbers count thirtieths of a second.
pub const FPS: f64 = 30.0;

/// A point in our frame (metres) in MMD's frame (units).
pub fn position_to_mmd(p_m: Vec3) -> Vec3 {
    Vec3::new(p_m.x, p_m.y, -p_m.z) / METRES_PER_UNIT
}

/// A point in MMD's frame (units) in ours (metres).
pub fn position_from_mmd(p_units: Vec3) -> Vec3 {
    Vec3::new(p_units.x, p_units.y, -p_units.z) * METRES_PER_UNIT
}

/// A rotation in our frame as MMD's frame writes it.
pub fn rotation_to_mmd(q: Quat) -> Quat {
    Quat::from_xyzw(-q.x, -q.y, q.z, q.w)
}

/// A rotation in MMD's frame in ours.
pub fn rotation_from_mmd(q: Quat) -> Quat {
    Quat::from_xyzw(-q.x, -q.y, q.z, q.w)
}
