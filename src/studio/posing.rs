//! Posing by dragging (the paper's §4.1 interaction): the pose being edited, the joints fixed in
//! place, the spring model of the drag in progress, the posture layers the pose was mixed from,
//! and undo/redo. Plain state, no UI: the viewport turns mouse moves into [`PoseEditor::drag_to`].
//!
//! Touch this to change what a drag or a fix does. A drag starts a [`SpringModel`] on the
//! current pose (springs within `hops` bones, fixed joints held), moves the grabbed joint towards
//! the cursor a frame at a time, and reads the positions back as rotations each frame; the pose
//! before the drag goes on the undo stack.

use glam::{Quat, Vec3};

use crate::physics::spring::{DragReport, SpringModel, SpringSettings};
use crate::pose::{Layer, Pose, PosturePool};
use crate::skeleton::{JointId, Skeleton};

/// Most poses kept for undo.
pub const UNDO_DEPTH: usize = 100;

/// A pose in the world: each joint's position (metres) and rotation, by joint index.
#[derive(Clone, Debug, PartialEq)]
pub struct WorldPose {
    /// World joint positions, metres.
    pub positions: Vec<Vec3>,
    /// World joint rotations.
    pub rotations: Vec<Quat>,
}

/// The pose being edited and how.
#[derive(Clone, Debug)]
pub struct PoseEditor {
    /// The pose.
    pub pose: Pose,
    /// The posture layers last applied (bottom first), with their extents.
    pub layers: Vec<Layer>,
    /// Whether the pose mirrors the layers left/right.
    pub mirrored: bool,
    /// Springs join joints up to this many bones apart (1–3).
    pub hops: u8,
    /// Whether joint limits hold while dragging (off: any rotation, for free posing).
    pub limits: bool,
    fixed: Vec<bool>,
    springs: Option<SpringModel>,
    dragging: Option<JointId>,
    last_report: Option<DragReport>,
    undo: Vec<Pose>,
    redo: Vec<Pose>,
}

impl PoseEditor {
    /// The rest pose of `skeleton`, its root fixed.
    pub fn new(skeleton: &Skeleton) -> Self {
        let mut fixed = vec![false; skeleton.len()];
        fixed[skeleton.root().index()] = true;
        Self {
            pose: Pose::rest(skeleton.len()),
            layers: Vec::new(),
            mirrored: false,
            hops: 3,
            limits: true,
            fixed,
            springs: None,
            dragging: None,
            last_report: None,
            undo: Vec::new(),
            redo: Vec::new(),
        }
    }

    /// Whether `joint` is fixed in place during drags.
    pub fn is_fixed(&self, joint: JointId) -> bool {
        self.fixed.get(joint.index()).copied().unwrap_or(false)
    }

    /// The fixed joints.
    pub fn fixed(&self) -> impl Iterator<Item = JointId> + '_ {
        self.fixed
            .iter()
            .enumerate()
            .filter(|(_, f)| **f)
            .map(|(i, _)| JointId(i as u16))
    }

    /// Fixes `joint` or lets it go.
    pub fn toggle_fixed(&mut self, joint: JointId) {
        if let Some(f) = self.fixed.get_mut(joint.index()) {
            *f = !*f;
        }
    }

    /// The joint being dragged.
    pub fn dragging(&self) -> Option<JointId> {
        self.dragging
    }

    /// What the last frame of dragging did.
    pub fn last_report(&self) -> Option<DragReport> {
        self.last_report
    }

    /// Starts dragging `joint` (the pose before goes on the undo stack).
    pub fn begin_drag(&mut self, skeleton: &Skeleton, joint: JointId) {
        self.push_undo();
        let settings = SpringSettings {
            hops: self.hops.clamp(1, 3),
            limits: self.limits,
            ..SpringSettings::default()
        };
        let mut springs = SpringModel::new(skeleton, &self.pose, settings);
        for id in skeleton.ids() {
            if self.is_fixed(id) && id != joint {
                springs.set_fixed(id, true);
            }
        }
        self.springs = Some(springs);
        self.dragging = Some(joint);
    }

    /// One frame of the drag: the grabbed joint moves towards `target` (world, metres) as far
    /// as the springs can follow, and the pose is read back. Call every frame while the button
    /// is down, even when the mouse rests, so the body catches up.
    pub fn drag_to(&mut self, skeleton: &Skeleton, target: Vec3) -> Option<DragReport> {
        let joint = self.dragging?;
        let springs = self.springs.as_mut()?;
        let from = springs.positions()[joint.index()];
        let mut report = springs.drag(skeleton, joint, target);
        // Springs across 2–3 bones can lock a straight chain pulled sideways (an arm hanging
        // at rest, raised out): the body cannot follow a step within `d_max`, so the grabbed
        // joint is stopped short every frame. Then this drag goes on with springs along the
        // bones only, rebuilt on the pose reached, which bend the chain instead.
        if report.reached_fraction == 0.0
            && from.distance(target) > 1e-3
            && springs.settings().hops > 1
        {
            let settings = SpringSettings {
                hops: 1,
                ..*springs.settings()
            };
            let mut fresh = SpringModel::new(skeleton, &self.pose, settings);
            for (i, &fixed) in self.fixed.iter().enumerate() {
                if fixed && i != joint.index() {
                    fresh.set_fixed(JointId(i as u16), true);
                }
            }
            report = fresh.drag(skeleton, joint, target);
            *springs = fresh;
        }
        self.pose = springs.to_pose(skeleton);
        self.last_report = Some(report);
        Some(report)
    }

    /// Ends the drag.
    pub fn end_drag(&mut self) {
        self.springs = None;
        self.dragging = None;
    }

    /// World positions and rotations of the pose.
    pub fn world(&self, skeleton: &Skeleton) -> WorldPose {
        let n = skeleton.len();
        let mut world = WorldPose {
            positions: vec![Vec3::ZERO; n],
            rotations: vec![Quat::IDENTITY; n],
        };
        self.pose
            .forward_kinematics(skeleton, &mut world.positions, &mut world.rotations);
        world
    }

    /// The pose becomes the mix of `layers` (mirrored if [`PoseEditor::mirrored`]), the root where
    /// it was.
    pub fn apply_layers(
        &mut self,
        skeleton: &Skeleton,
        pool: &PosturePool,
        layers: Vec<Layer>,
    ) -> Result<(), crate::pose::pool::UnknownPosture> {
        let mut pose = pool.mix(skeleton, &layers)?;
        if self.mirrored {
            pose = pose.mirrored(skeleton);
        }
        pose.root_translation = self.pose.root_translation;
        self.push_undo();
        self.pose = pose;
        self.layers = layers;
        Ok(())
    }

    /// Mirrors the pose left/right.
    pub fn mirror(&mut self, skeleton: &Skeleton) {
        self.push_undo();
        let t = self.pose.root_translation;
        self.pose = self.pose.mirrored(skeleton);
        self.pose.root_translation = t;
        self.mirrored = !self.mirrored;
    }

    /// Back to the rest pose.
    pub fn reset(&mut self) {
        self.push_undo();
        self.pose = Pose::rest(self.pose.rotations.len());
        self.layers.clear();
        self.mirrored = false;
    }

    /// Puts `pose` in (the pose the dancer has, when posing starts from the dance).
    pub fn set_pose(&mut self, pose: Pose) {
        self.push_undo();
        self.pose = pose;
    }

    /// Whether there is something to undo.
    pub fn can_undo(&self) -> bool {
        !self.undo.is_empty()
    }

    /// Whether there is something to redo.
    pub fn can_redo(&self) -> bool {
        !self.redo.is_empty()
    }

    /// Undoes the last edit.
    pub fn undo(&mut self) -> bool {
        match self.undo.pop() {
            Some(p) => {
                self.redo.push(std::mem::replace(&mut self.pose, p));
                true
            }
            None => false,
        }
    }

    /// Redoes the last undone edit.
    pub fn redo(&mut self) -> bool {
        match self.redo.pop() {
            Some(p) => {
                self.undo.push(std::mem::replace(&mut self.pose, p));
                true
            }
            None => false,
        }
    }

    fn push_undo(&mut self) {
        if self.undo.len() == UNDO_DEPTH {
            self.undo.remove(0);
        }
        self.undo.push(self.pose.clone());
        self.redo.clear();
    }
}

/// Where the ray `origin + t·dir` meets the plane through `point` facing `normal` (none if the
/// ray runs along the plane or away from it).
pub fn ray_plane(origin: Vec3, dir: Vec3, point: Vec3, normal: Vec3) -> Option<Vec3> {
    let denom = dir.dot(normal);
    if denom.abs() < 1e-6 {
        return None;
    }
    let t = (point - origin).dot(normal) / denom;
    (t >= 0.0).then(|| origin + t * dir)
}

#[cfg(test)]
mod tests;
