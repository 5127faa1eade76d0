//! Stepping: a dance with footwork. [`Stepper`] runs the loop the performer will run once footwork
//! is part of it: the elastic model dances the keyframes (upper body, crouches), the floor plan
//! says where the feet and the body are, and the footing stands the body on its feet with leg IK.
//!
//! Touch this to change how the three meet. Each look at the dance (a frame of an export, a
//! picture):
//!
//! 1. the [`Performer`] steps to the time, ungrounded (footing replaces grounding);
//! 2. [`FloorPlan::at`] gives the stance at that time;
//! 3. [`Footing::place`] puts the root over the support, facing the plan's way, at the posed
//!    height within the legs' reach, and solves every leg;
//! 4. forward kinematics with the legs and the root from the placement, the rest elastic.
//!
//! Footwork keeps no state of its own between looks (the plan and the pose say everything), so it
//! can run at every internal step or only when a pose is read, and seeking needs nothing more.

use glam::{Quat, Vec3};

use super::floor::{FloorCursor, FloorPlan};
use super::perform::{PerformError, Performer, PerformerSettings};
use super::timeline::Timeline;
use crate::model::file::Model;
use crate::model::footwork::Footwork;
use crate::physics::footing::{Footing, FootingSettings, Placement, Stance};
use crate::pose::Pose;

/// A performer with footwork: a plain struct stepped by the caller, allocating nothing per look.
#[derive(Clone, Debug)]
pub struct Stepper {
    performer: Performer,
    plan: FloorPlan,
    cursor: FloorCursor,
    footing: Footing,
    stance: Stance,
    placement: Placement,
    positions: Vec<Vec3>,
    world: Vec<Quat>,
}

impl Stepper {
    /// Dances `timeline` on `model` with the feet of `plan` (laid for `footwork`'s legs).
    /// Grounding in `settings` is ignored: the footing stands the body instead.
    pub fn new(
        model: &Model,
        timeline: &Timeline,
        settings: PerformerSettings,
        footwork: &Footwork,
        plan: FloorPlan,
    ) -> Result<Self, PerformError> {
        let settings = PerformerSettings {
            ground: None,
            ..settings
        };
        let performer = Performer::new(model, timeline, settings)?;
        let skeleton = &model.skeleton;
        let footing = Footing::new(
            skeleton,
            footwork.solver_legs(skeleton),
            FootingSettings::default(),
        );
        let stance = Stance::rest(&footing);
        let placement = footing.placement(skeleton.len());
        let n = skeleton.len();
        let mut stepper = Self {
            performer,
            cursor: plan.cursor(),
            plan,
            footing,
            stance,
            placement,
            positions: vec![Vec3::ZERO; n],
            world: vec![Quat::IDENTITY; n],
        };
        stepper.place();
        Ok(stepper)
    }

    /// The performer underneath (its body is the elastic, unplaced one).
    pub fn performer(&self) -> &Performer {
        &self.performer
    }

    /// The floor plan.
    pub fn plan(&self) -> &FloorPlan {
        &self.plan
    }

    /// The footing.
    pub fn footing(&self) -> &Footing {
        &self.footing
    }

    /// The stance of the last look.
    pub fn stance(&self) -> &Stance {
        &self.stance
    }

    /// The placement of the last look.
    pub fn placement(&self) -> &Placement {
        &self.placement
    }

    /// Performed time, seconds.
    pub fn time_s(&self) -> f64 {
        self.performer.time_s()
    }

    /// Steps to `time_s` (forwards; see [`Performer::step_to`]) and places the body there.
    pub fn step_to(&mut self, time_s: f64) {
        self.performer.step_to(time_s);
        self.place();
    }

    /// The footwork part of a look at the performer's current time: the stance and the placement,
    /// without the final forward kinematics. What footwork costs when run at every step.
    pub fn place_only(&mut self) {
        let body = self.performer.body();
        self.plan
            .at(self.performer.time_s(), &mut self.cursor, &mut self.stance);
        self.footing.place(
            body.positions(),
            body.world_rotations(),
            &self.stance,
            &mut self.placement,
        );
    }

    /// Places the body at the performer's current time.
    pub fn place(&mut self) {
        self.place_only();
        let body = self.performer.body();
        let elastic = &body.elastic;
        self.footing.forward_kinematics(
            body.skeleton(),
            |i| elastic.rotation(i),
            &self.placement,
            &mut self.positions,
            &mut self.world,
        );
    }

    /// World joint positions of the placed body, metres.
    pub fn positions(&self) -> &[Vec3] {
        &self.positions
    }

    /// Writes the placed pose (root translation and rotation, every joint's rotation) into `pose`.
    pub fn write_pose(&self, pose: &mut Pose) {
        self.performer.write_pose(pose);
        self.footing
            .write_pose(self.performer.body().skeleton(), &self.placement, pose);
    }

    /// Samples the placed body from time 0 to `duration_s` at `fps`: `frames × joints` positions
    /// and the poses, frame `f` at `f / fps` seconds.
    pub fn record(&mut self, fps: f64, duration_s: f64) -> (Vec<Vec3>, Vec<Pose>) {
        let frames = (duration_s.max(0.0) * fps + 1e-9).floor() as usize + 1;
        let n = self.positions.len();
        let mut positions = Vec::with_capacity(frames * n);
        let mut poses = Vec::with_capacity(frames);
        self.performer.seek(0.0);
        let mut pose = Pose::rest(n);
        for f in 0..frames {
            self.step_to(f as f64 / fps);
            positions.extend_from_slice(&self.positions);
            self.write_pose(&mut pose);
            poses.push(pose.clone());
        }
        (positions, poses)
    }
}

/// Steps laid back to back on the beats, as a choreographer without music would: `names` in
/// turn from beat `first_beat` while they fit before beat `last_beat`, each repeat of a step
/// mirrored from the one before. For tests, examples and pictures until the auto-choreographer
/// picks steps.
pub fn lay_steps(
    footwork: &Footwork,
    names: &[&str],
    first_beat: usize,
    last_beat: usize,
) -> Vec<super::floor::StepCue> {
    let indices: Vec<usize> = names
        .iter()
        .filter_map(|n| footwork.step_index(n))
        .collect();
    let mut out = Vec::new();
    let mut beat = first_beat;
    let mut mirror = vec![false; footwork.steps.len()];
    let mut k = 0;
    while !indices.is_empty() {
        let step = indices[k % indices.len()];
        let beats = footwork.steps[step].beats.max(1) as usize;
        if beat + beats > last_beat {
            break;
        }
        out.push(super::floor::StepCue {
            step,
            beat,
            mirror: mirror[step],
        });
        mirror[step] = !mirror[step];
        beat += beats;
        k += 1;
    }
    out
}
