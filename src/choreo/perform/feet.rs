//! Footwork in a performance: the timeline's steps laid on its beat grid as a [`FloorPlan`], and
//! the body stood on its feet by the [`Footing`] each time the performer's pose is looked at.
//!
//! Touch this to change how the performer and footwork meet. The elastic model dances the
//! keyframes ungrounded (upper body, crouches); the floor plan says where each foot and the body
//! are at that instant; the footing puts the root over the support, facing the plan's way, at
//! the posed height within the legs' reach, and solves every leg. Footwork keeps no state between
//! looks (the plan and the pose say everything), so it runs only when the whole body's kinematics
//! are computed, and seeking needs nothing more than a fresh cursor.

use std::sync::Arc;

use glam::Vec3;

use super::PerformError;
use crate::choreo::floor::{FloorCursor, FloorPlan, FloorSettings, Stage, StepCue};
use crate::choreo::timeline::Timeline;
use crate::model::file::Model;
use crate::model::footwork::Footwork;
use crate::physics::Body;
use crate::physics::footing::{Footing, FootingSettings, Placement, Stance};
use crate::physics::legs::Leg;
use crate::pose::Pose;
use crate::skeleton::JointId;

/// A performance's footwork: its plan (shared by clones) and the state of the last look.
#[derive(Clone, Debug)]
pub(super) struct Feet {
    plan: Arc<FloorPlan>,
    footing: Arc<Footing>,
    cursor: FloorCursor,
    stance: Stance,
    placement: Placement,
}

impl Feet {
    /// The footwork of `timeline`'s steps on `model` within `stage`: `None` when the model has no
    /// footwork or the timeline no steps (the body is grounded as before).
    pub(super) fn new(
        model: &Model,
        timeline: &Timeline,
        stage: Stage,
    ) -> Result<Option<Self>, PerformError> {
        let Some((footwork, cues)) = stepping(model, timeline)? else {
            return Ok(None);
        };
        Ok(Some(Self::on_plan(
            model,
            footwork,
            &cues,
            &timeline.beats_s,
            &timeline.phrases_s,
            stage,
        )))
    }

    /// Feet standing where they are, with no steps planned yet (live steps come with
    /// [`Feet::swap_plan`]); `None` when the model has no footwork.
    pub(super) fn standing(model: &Model, stage: Stage) -> Option<Self> {
        let footwork = model.footwork.as_ref()?;
        Some(Self::on_plan(model, footwork, &[], &[], &[], stage))
    }

    /// Swaps `plan` and its `cursor` (made for it, any time before now) for the ones in force.
    /// Seamless when the new plan agrees with the old one up to now: footwork keeps no other
    /// state. Allocates and frees nothing (the old ones come back in `plan` and `cursor`).
    pub(super) fn swap_plan(&mut self, plan: &mut Arc<FloorPlan>, cursor: &mut FloorCursor) {
        std::mem::swap(&mut self.plan, plan);
        std::mem::swap(&mut self.cursor, cursor);
    }

    fn on_plan(
        model: &Model,
        footwork: &Footwork,
        cues: &[StepCue],
        beats_s: &[f64],
        phrases_s: &[f64],
        stage: Stage,
    ) -> Self {
        let skeleton = &model.skeleton;
        let legs = footwork.solver_legs(skeleton);
        let plan = lay(footwork, &legs, cues, beats_s, phrases_s, stage);
        let footing = Footing::new(skeleton, legs, FootingSettings::default());
        let stance = Stance::rest(&footing);
        let placement = footing.placement(skeleton.len());
        Self {
            cursor: plan.cursor(),
            plan: Arc::new(plan),
            footing: Arc::new(footing),
            stance,
            placement,
        }
    }

    /// The floor plan.
    pub(super) fn plan(&self) -> &FloorPlan {
        &self.plan
    }

    /// The footing.
    pub(super) fn footing(&self) -> &Footing {
        &self.footing
    }

    /// The stance of the last look.
    pub(super) fn stance(&self) -> &Stance {
        &self.stance
    }

    /// The placement of the last look.
    pub(super) fn placement(&self) -> &Placement {
        &self.placement
    }

    /// Back to the start of the plan (after a rewind).
    pub(super) fn rewind(&mut self) {
        self.cursor = self.plan.cursor();
    }

    /// Stands `body` (its whole kinematics current, as the elastic model posed it) on its feet at
    /// `time_s`: the placed positions and rotations replace the elastic ones. Allocates nothing.
    pub(super) fn place(&mut self, body: &mut Body, time_s: f64) {
        self.plan.at(time_s, &mut self.cursor, &mut self.stance);
        self.footing.place(
            body.positions(),
            body.world_rotations(),
            &self.stance,
            &mut self.placement,
        );
        let (footing, placement) = (&self.footing, &self.placement);
        body.override_kinematics(|skeleton, elastic, positions, world| {
            footing.forward_kinematics(
                skeleton,
                |i| elastic.rotation(i),
                placement,
                positions,
                world,
            );
            placement.root_position - skeleton.joint(JointId(0)).rest_offset
        });
        // Never through the floor: where a joint limit keeps a planted foot from lying flat (a
        // deep crouch), its toes would dig in; the body rises instead.
        let floor_y = self.footing.settings().floor_y_m;
        let lowest = self
            .footing
            .contacts()
            .iter()
            .map(|c| body.positions()[c.index()].y)
            .fold(f32::INFINITY, f32::min);
        if lowest < floor_y {
            let rise = floor_y - lowest;
            self.placement.root_position.y += rise;
            body.set_root_translation(body.root_translation + Vec3::new(0.0, rise, 0.0));
        }
    }

    /// Writes the placement (the root's translation and rotation, the legs) over the elastic pose
    /// in `pose`.
    pub(super) fn write_pose(&self, body: &Body, pose: &mut Pose) {
        self.footing
            .write_pose(body.skeleton(), &self.placement, pose);
    }
}

/// The floor plan a performer of `timeline` on `model` within `stage` dances (see
/// [`super::floor_plan_of`]).
pub(super) fn plan_of(
    model: &Model,
    timeline: &Timeline,
    stage: Stage,
) -> Result<Option<FloorPlan>, PerformError> {
    let Some((footwork, cues)) = stepping(model, timeline)? else {
        return Ok(None);
    };
    let legs = footwork.solver_legs(&model.skeleton);
    Ok(Some(lay(
        footwork,
        &legs,
        &cues,
        &timeline.beats_s,
        &timeline.phrases_s,
        stage,
    )))
}

/// The model's footwork and `timeline`'s steps as cues on its beat grid; `None` when the model
/// does not step or the timeline has no steps; an error naming a step the model lacks.
fn stepping<'m>(
    model: &'m Model,
    timeline: &Timeline,
) -> Result<Option<(&'m Footwork, Vec<StepCue>)>, PerformError> {
    let Some(footwork) = model.footwork.as_deref() else {
        return Ok(None);
    };
    if timeline.steps.is_empty() || timeline.beats_s.is_empty() {
        return Ok(None);
    }
    let mut cues = Vec::with_capacity(timeline.steps.len());
    for key in &timeline.steps {
        let step = footwork
            .step_index(&key.step)
            .ok_or_else(|| PerformError::UnknownStep {
                time_s: key.time_s,
                name: key.step.clone(),
                known: footwork
                    .steps
                    .iter()
                    .map(|s| s.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            })?;
        let beat = timeline.beat_index(key.time_s).expect("the grid has beats");
        cues.push(StepCue {
            step,
            beat,
            mirror: key.mirror,
        });
    }
    Ok(Some((footwork, cues)))
}

/// The floor plan of `cues` on `beats_s`, within `stage`.
fn lay(
    footwork: &Footwork,
    legs: &[Leg],
    cues: &[StepCue],
    beats_s: &[f64],
    phrases_s: &[f64],
    stage: Stage,
) -> FloorPlan {
    let settings = FloorSettings {
        stage,
        ..FloorSettings::default()
    };
    FloorPlan::new(footwork, legs, cues, beats_s, phrases_s, &settings)
}
