//! Poses (local rotation vectors plus a root translation) and posture pools: presets scaled by an
//! extent, layered into mixes, mirrored left/right, and stored in user pool files.
//!
//! Touch this when postures need a new operation. A rotation vector is `angle · axis` (radians) of a
//! joint's local rotation relative to rest, in its parent's frame; at rest every frame is the world's,
//! so mirroring across the character's sagittal plane (`x = 0`) maps `(x, y, z) ↦ (x, −y, −z)`.

pub mod pool;

use glam::{Quat, Vec3};

pub use pool::{Layer, Posture, PosturePool};

use crate::skeleton::limits::rotation_vector;
use crate::skeleton::{JointId, Skeleton};

/// A full pose of a skeleton: one local rotation vector per joint (radians) and the root's
/// translation from its rest position (metres).
#[derive(Clone, Debug, PartialEq)]
pub struct Pose {
    /// Root translation from rest, metres.
    pub root_translation: Vec3,
    /// Local rotation vector of every joint, relative to rest, indexed by [`JointId`].
    pub rotations: Vec<Vec3>,
}

impl Pose {
    /// The rest pose of a skeleton with `joint_count` joints.
    pub fn rest(joint_count: usize) -> Self {
        Self {
            root_translation: Vec3::ZERO,
            rotations: vec![Vec3::ZERO; joint_count],
        }
    }

    /// Forward kinematics: world positions and world rotations of every joint of `skeleton` in
    /// this pose.
    ///
    /// `W_i = W_parent · R_i` and `P_i = P_parent + W_parent · offset_i` (the root at
    /// `offset_root + root_translation`), with `R_i` this pose's local rotation of joint `i`.
    pub fn forward_kinematics(
        &self,
        skeleton: &Skeleton,
        positions: &mut [Vec3],
        world: &mut [Quat],
    ) {
        let local = |i: usize| Quat::from_scaled_axis(self.rotations[i]);
        skeleton.forward_kinematics_with(local, self.root_translation, positions, world);
    }

    /// World positions of every joint of `skeleton` in this pose (allocating convenience over
    /// [`Pose::forward_kinematics`]).
    pub fn positions(&self, skeleton: &Skeleton) -> Vec<Vec3> {
        let mut positions = vec![Vec3::ZERO; skeleton.len()];
        let mut world = vec![Quat::IDENTITY; skeleton.len()];
        self.forward_kinematics(skeleton, &mut positions, &mut world);
        positions
    }

    /// Largest angle between the two poses' rotations of any one joint, radians.
    pub fn max_angle_to(&self, other: &Pose) -> f32 {
        self.rotations
            .iter()
            .zip(&other.rotations)
            .map(|(a, b)| angle_between(*a, *b))
            .fold(0.0, f32::max)
    }

    /// Whether every number is finite.
    pub fn is_finite(&self) -> bool {
        self.root_translation.is_finite() && self.rotations.iter().all(|r| r.is_finite())
    }

    /// The pose reflected across the sagittal plane: left and right joints swap, rotations mirror.
    pub fn mirrored(&self, skeleton: &Skeleton) -> Pose {
        let mut rotations = vec![Vec3::ZERO; self.rotations.len()];
        for id in skeleton.ids() {
            rotations[mirror_joint(skeleton, id).index()] =
                mirror_rotation(self.rotations[id.index()]);
        }
        let t = self.root_translation;
        Pose {
            root_translation: Vec3::new(-t.x, t.y, t.z),
            rotations,
        }
    }
}

/// Angle between two rotations given as rotation vectors, radians in `[0, π]`.
pub fn angle_between(a: Vec3, b: Vec3) -> f32 {
    let d = Quat::from_scaled_axis(a).inverse() * Quat::from_scaled_axis(b);
    rotation_vector(d).length()
}

/// A rotation vector reflected across the plane `x = 0` (rotation vectors are axial: `(x, −y, −z)`).
pub fn mirror_rotation(r: Vec3) -> Vec3 {
    Vec3::new(r.x, -r.y, -r.z)
}

/// The joint on the other side of the body: the name with left/right swapped (`left_`/`right_`,
/// `Left`/`Right`, `l_`/`r_`, `.L`/`.R`, `_l`/`_r`, `_L`/`_R`), or the joint itself when it has no
/// side or no twin.
pub fn mirror_joint(skeleton: &Skeleton, id: JointId) -> JointId {
    mirror_name(&skeleton.joint(id).name)
        .and_then(|twin| skeleton.find(&twin))
        .unwrap_or(id)
}

/// The name with its side swapped, if it has a side.
pub fn mirror_name(name: &str) -> Option<String> {
    const SWAPS: [(&str, &str); 3] = [("left", "right"), ("Left", "Right"), ("LEFT", "RIGHT")];
    for (a, b) in SWAPS {
        if name.contains(a) {
            return Some(name.replace(a, b));
        }
        if name.contains(b) {
            return Some(name.replace(b, a));
        }
    }
    const PREFIXES: [(&str, &str); 2] = [("l_", "r_"), ("L_", "R_")];
    for (a, b) in PREFIXES {
        if let Some(rest) = name.strip_prefix(a) {
            return Some(format!("{b}{rest}"));
        }
        if let Some(rest) = name.strip_prefix(b) {
            return Some(format!("{a}{rest}"));
        }
    }
    const SUFFIXES: [(&str, &str); 3] = [(".L", ".R"), ("_L", "_R"), ("_l", "_r")];
    for (a, b) in SUFFIXES {
        if let Some(rest) = name.strip_suffix(a) {
            return Some(format!("{rest}{b}"));
        }
        if let Some(rest) = name.strip_suffix(b) {
            return Some(format!("{rest}{a}"));
        }
    }
    None
}

#[cfg(test)]
mod tests;
