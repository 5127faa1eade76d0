//! What the renderer draws: a [`Scene`] borrows every joint's world position and rotation and the
//! floor's height; [`PosedJoints`] owns them for callers holding a [`Pose`] rather than a running
//! body; [`FloorMark`]s lie on the floor (footprints, the stage's edges).
//!
//! Touch this to hand the renderer something new to draw each frame (and then the passes that
//! read it, in `passes/`).

use glam::{Quat, Vec2, Vec3};

use crate::pose::Pose;
use crate::skeleton::Skeleton;

/// The pose to draw: world joint positions and rotations (as [`crate::physics::Body`] gives them).
#[derive(Clone, Copy, Debug)]
pub struct Scene<'a> {
    /// World position of every joint, metres.
    pub positions: &'a [Vec3],
    /// World rotation of every joint (identity at rest).
    pub rotations: &'a [Quat],
    /// Height of the physics floor, metres (the drawn floor lies a sole's thickness below it).
    pub floor_y_m: f32,
}

/// World positions and rotations of every joint for one pose (what a [`Scene`] borrows), for
/// callers holding a [`Pose`] rather than a running body.
#[derive(Clone, Debug, PartialEq)]
pub struct PosedJoints {
    /// World joint positions, metres.
    pub positions: Vec<Vec3>,
    /// World joint rotations.
    pub rotations: Vec<Quat>,
}

impl PosedJoints {
    /// Forward kinematics of `pose`.
    pub fn new(skeleton: &Skeleton, pose: &Pose) -> Self {
        let n = skeleton.len();
        let mut out = Self {
            positions: vec![Vec3::ZERO; n],
            rotations: vec![Quat::IDENTITY; n],
        };
        pose.forward_kinematics(skeleton, &mut out.positions, &mut out.rotations);
        out
    }

    /// The rest pose.
    pub fn rest(skeleton: &Skeleton) -> Self {
        Self::new(skeleton, &Pose::rest(skeleton.len()))
    }

    /// A scene of these joints over a floor at `floor_y_m`.
    pub fn scene(&self, floor_y_m: f32) -> Scene<'_> {
        Scene {
            positions: &self.positions,
            rotations: &self.rotations,
            floor_y_m,
        }
    }
}

/// What a [`FloorMark`] looks like.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MarkShape {
    /// A sole: rounded, wider towards the toes (+ along) than at the heel.
    Foot,
    /// A rectangle (a stretch of a line).
    Bar,
}

/// A flat mark lying on the floor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FloorMark {
    /// Its centre on the floor (`x`, `z`), metres.
    pub centre_xz: Vec2,
    /// Its turn about +Y, radians: at 0 its length runs along +Z.
    pub yaw_rad: f32,
    /// Half its width (across) and half its length (along), metres.
    pub half_size_m: Vec2,
    /// Its shape.
    pub shape: MarkShape,
    /// Its colour, linear RGB.
    pub rgb: [f32; 3],
    /// How opaque it is, 0…1.
    pub alpha: f32,
}
