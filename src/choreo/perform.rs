//! Performing a [`Timeline`] headlessly: [`Performer`] plays keyframes on a [`Body`] at a fixed
//! internal rate, with the target eased, the body grounded, and nothing allocated per step. The
//! export, the metrics and the tests drive it; the real-time engine steps the same code.
//!
//! Touch this to change how keyframes become motion. Each internal step (1 kHz by default):
//!
//! 1. keyframes whose `send_s` has passed set the target — their layered posture mix, computed
//!    once at construction — and their style restyles every joint's *own* dynamics
//!    ([`JointDynamics::styled`]; plants have per-joint parameters, so there is no global value),
//!    fitted to the tempo ([`PerformerSettings::tempo_fit`]: the response settles in about one
//!    keyframe interval);
//! 2. the target is eased by a first-order filter `τ ẏ = u − y` (time constant
//!    [`PerformerSettings::easing_s`]), integrated exactly; the elastic step is given the filter's
//!    mean over the step, which removes the acceleration jump a stepped target causes
//!    (docs/design.md, *Landing on the beat*);
//! 3. the body takes one exact elastic step (wind included), then grounding
//!    ([`crate::physics::ground`]) puts it on the floor;
//! 4. where the model has footwork and the timeline steps, the footing stands the body on the
//!    feet the floor plan places instead of grounding, each time the whole body is computed
//!    ([`feet`]): exports, the engine and the studio all see the stepping dancer.
//!
//! [`Interp::Linear`] is the paper's baseline instead: the keyframe poses linearly interpolated
//! (rotation vectors, per joint) between their landing times `time_s`, from the rest pose at time 0,
//! holding the last; no dynamics, no wind, same grounding.
//!
//! Time is quantised to the internal step: [`Performer::step_to`] stops at the step nearest the
//! time asked (within half a step, 0.5 ms at 1 kHz), so every frame rate samples the same motion.
//! Seeking backwards replays from time 0 (deterministic and exact; cost proportional to the time).
//!
//! Where the beat shows: a viewer (and the Beat Alignment Score) sees the beat where the body's
//! speed dips, and the dip comes where a new target takes over from the last — near `send_s`. So
//! the scheduler sends each target when the previous pose lands (a beat), one lead ahead of its own
//! landing, and the tempo fit makes the response's rise time 90 % of that lead: the pose arrives on
//! its beat still moving into it, and the dips fall on the beats (docs/performance.md has the
//! Beat Alignment Scores this rule gives against the ones it replaced).

use std::sync::Arc;

use glam::{DVec3, Quat, Vec3};

use super::floor::{FloorCursor, FloorPlan, Stage};
use super::timeline::Timeline;
use crate::model::file::Model;
use crate::physics::elastic::{JointDynamics, STIFFNESS_RANGE, Style};
use crate::physics::footing::{Placement, Stance};
use crate::physics::ground::{Ground, GroundSettings};
use crate::physics::wind::Wind;
use crate::physics::{Body, KinematicsScope};
use crate::pose::Pose;
use crate::pose::pool::UnknownPosture;
use crate::skeleton::limits::rotation_vector;

/// How keyframes become motion.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Interp {
    /// The elastic joint model: eased targets sent ahead, physical transitions (the default).
    #[default]
    Elastic,
    /// The baseline: keyframe poses linearly interpolated between landing times, no dynamics.
    Linear,
}

/// Time constant of the target's easing filter that the defaults use, seconds (see
/// [`PerformerSettings::easing_s`]).
pub const DEFAULT_EASING_S: f64 = 0.05;

/// Rise time, as a fraction of the keyframe interval, that the defaults fit the dynamics to (see
/// [`PerformerSettings::tempo_fit`]).
pub const DEFAULT_TEMPO_FIT: f64 = 0.9;

/// How a [`Performer`] plays.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PerformerSettings {
    /// Internal step rate, Hz (the integrator is exact, so this only sets the time resolution).
    pub rate_hz: f64,
    /// Time constant of the first-order filter that eases each new target, seconds (0: stepped
    /// targets). Easing raises the Beat Alignment Score and cuts RMS jerk (docs/design.md,
    /// *Landing on the beat*); longer delays the pose, shorter brings back the acceleration jump.
    pub easing_s: f64,
    /// Elastic dynamics or the linear baseline.
    pub interp: Interp,
    /// Grounding (`None`: the body hangs where its root is).
    pub ground: Option<GroundSettings>,
    /// Wind on the body (elastic only).
    pub wind: Wind,
    /// Stiffness from the tempo: `Some(ρ)` scales every joint's dynamics at each keyframe, in
    /// frequency with its damping ratio kept (`k·r²`, `c·r`, same `m`, `r` within ¼…4), so that
    /// the model's rise time becomes `ρ ×` the time the keyframe has: from its send time to its
    /// landing when it is sent ahead (as the scheduler does), else until the next landing — the
    /// response then settles in about one keyframe interval, still moving into the beat instead
    /// of parked early (docs/design.md, *Landing on the beat*). Per-joint ratios (a plant's stiff root, soft tips) and styles
    /// are kept. `None` plays the model's own dynamics.
    pub tempo_fit: Option<f64>,
    /// The floor a stepping dancer stays on (default 4 m × 4 m round the origin).
    pub stage: Stage,
}

impl Default for PerformerSettings {
    /// 1 kHz, targets eased over [`DEFAULT_EASING_S`], stiffness fitted to the tempo with
    /// [`DEFAULT_TEMPO_FIT`], elastic, grounded, no wind.
    ///
    /// ρ = 0.9 and 50 ms gave the best Beat Alignment Score over the test songs of 29 to 180 BPM
    /// (docs/performance.md has the figures and the values tried).
    fn default() -> Self {
        Self {
            rate_hz: 1000.0,
            easing_s: DEFAULT_EASING_S,
            interp: Interp::Elastic,
            ground: Some(GroundSettings::default()),
            wind: Wind::default(),
            tempo_fit: Some(DEFAULT_TEMPO_FIT),
            stage: Stage::default(),
        }
    }
}

/// One keyframe as a [`Performer`] holds it: when it lands and the pose it targets.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KeyframeTarget<'a> {
    /// Its landing time, seconds.
    pub time_s: f64,
    /// Its layered mix as one rotation vector per joint (radians).
    pub rotations: &'a [Vec3],
}

/// Why a timeline cannot be performed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PerformError {
    /// A keyframe names a posture the model's pool does not hold.
    #[error("keyframe at {time_s:.3} s: {source}")]
    UnknownPosture {
        /// The keyframe's landing time, seconds.
        time_s: f64,
        /// The unknown name, with a suggestion.
        source: UnknownPosture,
    },
    /// A step the model's footwork does not hold.
    #[error("step at {time_s:.3} s: unknown step `{name}` (the model's steps: {known})")]
    UnknownStep {
        /// The step's first beat, seconds.
        time_s: f64,
        /// The unknown name.
        name: String,
        /// The steps the model has.
        known: String,
    },
    /// A setting is out of range.
    #[error("performer setting {0}")]
    BadSetting(String),
}

/// One keyframe, ready to play: its mix already computed into rotations.
#[derive(Clone, Copy, Debug)]
struct Cue {
    time_s: f64,
    send_s: f64,
    style: Option<Style>,
    /// Frequency scale of every joint's dynamics while this cue holds (1: the model's own).
    frequency_scale: f64,
}

/// Plays a timeline on a body; a plain struct stepped by the caller (no threads, no clock).
#[derive(Clone, Debug)]
pub struct Performer {
    settings: PerformerSettings,
    body: Body,
    /// The body and its grounding as constructed, for replays.
    start: Arc<Body>,
    start_ground: Option<Ground>,
    base_dynamics: Vec<JointDynamics>,
    style: Option<Style>,
    frequency_scale: f64,
    /// Keyframes in send order (the timeline's order). This, the rotations and the landing
    /// order are shared: clones of a performer, such as the engine's seek checkpoints, cost
    /// only their state.
    cues: Arc<[Cue]>,
    /// `cues.len() × joints` rotations, cue by cue.
    cue_rotations: Arc<[Vec3]>,
    /// Cue indices in landing order, and their landing times (for the linear baseline).
    by_time: Arc<[usize]>,
    times_s: Arc<[f64]>,
    next_cue: usize,
    target: Vec<Vec3>,
    eased: Vec<DVec3>,
    step_target: Vec<Vec3>,
    /// Live layers over the timeline (rotation vectors; see [`Performer::set_overlay`]).
    overlay: Vec<Vec3>,
    overlay_on: bool,
    /// `overlay ∘ target`, recomputed when either changes.
    composed: Vec<Vec3>,
    composed_dirty: bool,
    /// Live scales of every joint's stiffness and damping (1: as styled and fitted).
    live_stiffness_scale: f64,
    live_damping_scale: f64,
    /// A pose held instead of the dance (posing by drag), see [`Performer::hold_pose`].
    held: Vec<Vec3>,
    holding: bool,
    ground: Option<Ground>,
    /// Footwork, where the model steps and the timeline has steps (grounding is then off).
    feet: Option<feet::Feet>,
    steps: u64,
}

impl Performer {
    /// A performer of `timeline` on `model`, at rest on the floor at time 0. Every keyframe's mix
    /// is computed here, so playing allocates nothing.
    pub fn new(
        model: &Model,
        timeline: &Timeline,
        settings: PerformerSettings,
    ) -> Result<Self, PerformError> {
        if !(settings.rate_hz.is_finite() && settings.rate_hz > 0.0) {
            return Err(PerformError::BadSetting(format!(
                "rate_hz {} must be a positive number",
                settings.rate_hz
            )));
        }
        if !(settings.easing_s.is_finite() && settings.easing_s >= 0.0) {
            return Err(PerformError::BadSetting(format!(
                "easing_s {} must be a time ≥ 0",
                settings.easing_s
            )));
        }
        let skeleton = &model.skeleton;
        let n = skeleton.len();
        let mut sorted = timeline.clone();
        sorted.sort();
        let mut cues = Vec::with_capacity(sorted.keyframes.len());
        let mut cue_rotations = Vec::with_capacity(sorted.keyframes.len() * n);
        for k in &sorted.keyframes {
            let pose = model.pool.mix(skeleton, &k.layers).map_err(|source| {
                PerformError::UnknownPosture {
                    time_s: k.time_s,
                    source,
                }
            })?;
            cue_rotations.extend_from_slice(&pose.rotations);
            cues.push(Cue {
                time_s: k.time_s,
                send_s: k.send_s.min(k.time_s),
                style: k.style,
                frequency_scale: 1.0,
            });
        }
        let mut by_time: Vec<usize> = (0..cues.len()).collect();
        by_time.sort_by(|&a, &b| cues[a].time_s.total_cmp(&cues[b].time_s));
        let times_s: Arc<[f64]> = by_time.iter().map(|&i| cues[i].time_s).collect();
        if let Some(rho) = settings.tempo_fit {
            if !(rho.is_finite() && rho > 0.0) {
                return Err(PerformError::BadSetting(format!(
                    "tempo_fit {rho} must be a positive fraction of the keyframe interval"
                )));
            }
            fit_to_tempo(&mut cues, &by_time, &model.dynamics, rho);
        }

        let base_dynamics = model.joint_dynamics();
        let mut body = Body::new(skeleton.clone(), base_dynamics.clone());
        body.wind = settings.wind;
        let feet = feet::Feet::new(model, timeline, settings.stage)?;
        let ground = match feet {
            Some(_) => None,
            None => settings.ground.map(|g| Ground::new(skeleton, g)),
        };
        let mut performer = Self {
            settings,
            start: Arc::new(body.clone()),
            body,
            start_ground: ground.clone(),
            base_dynamics,
            style: None,
            frequency_scale: 1.0,
            cues: cues.into(),
            cue_rotations: cue_rotations.into(),
            by_time: by_time.into(),
            times_s,
            next_cue: 0,
            target: vec![Vec3::ZERO; n],
            eased: vec![DVec3::ZERO; n],
            step_target: vec![Vec3::ZERO; n],
            overlay: vec![Vec3::ZERO; n],
            overlay_on: false,
            composed: vec![Vec3::ZERO; n],
            composed_dirty: false,
            live_stiffness_scale: 1.0,
            live_damping_scale: 1.0,
            held: vec![Vec3::ZERO; n],
            holding: false,
            ground,
            feet,
            steps: 0,
        };
        // Time 0: the linear baseline is already at its first pose's share (a keyframe landing at
        // 0 is there exactly); then the body is put on the floor.
        if performer.settings.interp == Interp::Linear {
            performer.step_linear(0.0);
        }
        if let Some(g) = &mut performer.ground {
            g.apply(&mut performer.body, 0.0);
        }
        if let Some(f) = &mut performer.feet {
            f.place(&mut performer.body, 0.0);
            f.rewind();
        }
        performer.start = Arc::new(performer.body.clone());
        performer.start_ground.clone_from(&performer.ground);
        Ok(performer)
    }

    /// The settings in force.
    pub fn settings(&self) -> &PerformerSettings {
        &self.settings
    }

    /// The internal step, seconds.
    pub fn dt_s(&self) -> f64 {
        1.0 / self.settings.rate_hz
    }

    /// Performed time, seconds (a whole number of internal steps).
    pub fn time_s(&self) -> f64 {
        self.steps as f64 / self.settings.rate_hz
    }

    /// The body being danced.
    pub fn body(&self) -> &Body {
        &self.body
    }

    /// The grounding state, if grounding is on.
    pub fn ground(&self) -> Option<&Ground> {
        self.ground.as_ref()
    }

    /// World joint positions now, metres.
    pub fn positions(&self) -> &[Vec3] {
        self.body.positions()
    }

    /// The pose now (allocates; see [`Performer::write_pose`]).
    pub fn pose(&self) -> Pose {
        let mut pose = self.body.pose();
        if let Some(f) = &self.feet {
            f.write_pose(&self.body, &mut pose);
        }
        pose
    }

    /// Writes the pose now into `pose` (same joint count), allocating nothing. With footwork the
    /// root's translation and rotation and the legs' rotations are the placed ones.
    pub fn write_pose(&self, pose: &mut Pose) {
        self.body.elastic.write_pose(pose);
        pose.root_translation = self.body.root_translation;
        if let Some(f) = &self.feet {
            f.write_pose(&self.body, pose);
        }
    }

    /// The floor plan, when the dancer steps (footprints, the stage, where it travels).
    pub fn floor_plan(&self) -> Option<&FloorPlan> {
        self.feet.as_ref().map(feet::Feet::plan)
    }

    /// The footing that stands the body on its feet (its legs, in the stance's order), when the
    /// dancer steps.
    pub fn footing(&self) -> Option<&crate::physics::footing::Footing> {
        self.feet.as_ref().map(feet::Feet::footing)
    }

    /// Stands the dancer on its feet even though the timeline has no steps (grounding gives way
    /// to the footing), so that live steps can be swapped in ([`Performer::swap_floor_plan`]).
    /// Puts the performance back at time 0 and allocates: call it before playing. False when the
    /// model has no footwork.
    pub fn stand_on_feet(&mut self, model: &Model) -> bool {
        if self.feet.is_none() {
            let Some(feet) = feet::Feet::standing(model, self.settings.stage) else {
                return false;
            };
            self.feet = Some(feet);
            self.start_ground = None;
        }
        self.rewind();
        if let Some(f) = &mut self.feet {
            f.place(&mut self.body, 0.0);
            f.rewind();
        }
        self.start = Arc::new(self.body.clone());
        true
    }

    /// Swaps in another floor plan (live steps) with a `cursor` made for it, from the next look
    /// on; the old plan and cursor come back in `plan` and `cursor`, to be dropped elsewhere.
    /// Seamless when the new plan agrees with the old one up to now. Allocates and frees nothing;
    /// false (nothing swapped) when the dancer does not step.
    pub fn swap_floor_plan(&mut self, plan: &mut Arc<FloorPlan>, cursor: &mut FloorCursor) -> bool {
        match &mut self.feet {
            Some(f) => {
                f.swap_plan(plan, cursor);
                true
            }
            None => false,
        }
    }

    /// Where the feet are now and how the body stands on them, when the dancer steps.
    pub fn stance(&self) -> Option<(&Stance, &Placement)> {
        self.feet.as_ref().map(|f| (f.stance(), f.placement()))
    }

    /// Number of keyframes.
    pub fn keyframe_count(&self) -> usize {
        self.cues.len()
    }

    /// Keyframe `i` (in the timeline's send order) as the performer plays it.
    pub fn keyframe(&self, i: usize) -> KeyframeTarget<'_> {
        KeyframeTarget {
            time_s: self.cues[i].time_s,
            rotations: self.cue(i),
        }
    }

    fn cue(&self, i: usize) -> &[Vec3] {
        let n = self.target.len();
        &self.cue_rotations[i * n..(i + 1) * n]
    }

    /// Advances one internal step. Allocates nothing.
    pub fn step(&mut self) {
        let dt_s = self.dt_s();
        let t0 = self.time_s();
        let t1 = (self.steps + 1) as f64 / self.settings.rate_hz;
        match self.settings.interp {
            Interp::Elastic => self.step_elastic(t0, dt_s),
            Interp::Linear => self.step_linear(t1),
        }
        if self.holding {
            for (j, r) in self.held.iter().enumerate() {
                self.body.elastic.set_state(j, r.as_dvec3(), DVec3::ZERO);
            }
            self.body.refresh_kinematics();
        }
        self.steps += 1;
        if let Some(g) = &mut self.ground {
            g.apply(&mut self.body, dt_s);
        }
        let time_s = self.time_s();
        if let Some(f) = &mut self.feet
            && self.body.kinematics_scope() == KinematicsScope::Full
        {
            f.place(&mut self.body, time_s);
        }
    }

    fn step_elastic(&mut self, t0: f64, dt_s: f64) {
        // Targets sent within half a step count as sent (send times need not sit on the grid).
        let half = 0.5 * dt_s;
        while self.next_cue < self.cues.len() && self.cues[self.next_cue].send_s <= t0 + half {
            let i = self.next_cue;
            let n = self.target.len();
            self.target
                .copy_from_slice(&self.cue_rotations[i * n..(i + 1) * n]);
            let (style, scale) = (self.cues[i].style, self.cues[i].frequency_scale);
            if (style, scale) != (self.style, self.frequency_scale) {
                self.style = style;
                self.frequency_scale = scale;
                self.apply_dynamics();
            }
            self.next_cue += 1;
            self.composed_dirty = true;
        }
        if self.overlay_on && self.composed_dirty {
            compose(&self.overlay, &self.target, &mut self.composed);
            self.composed_dirty = false;
        }
        let target = if self.overlay_on {
            &self.composed
        } else {
            &self.target
        };
        // Exact first-order filter over the step; the elastic step gets its mean.
        let tau = self.settings.easing_s;
        if tau > 0.0 {
            let decay = (-dt_s / tau).exp();
            let mean_factor = tau / dt_s * (1.0 - decay);
            for j in 0..target.len() {
                let u = target[j].as_dvec3();
                let y0 = self.eased[j];
                self.step_target[j] = (u + (y0 - u) * mean_factor).as_vec3();
                self.eased[j] = u + (y0 - u) * decay;
            }
        } else {
            self.step_target.copy_from_slice(target);
        }
        self.body.step(dt_s, &self.step_target);
    }

    fn step_linear(&mut self, t_s: f64) {
        let n = self.target.len();
        let after = self.times_s.partition_point(|&t| t <= t_s);
        let (t_a, a, t_b, b) = if after == 0 {
            match self.by_time.first() {
                None => (0.0, None, 1.0, None),
                Some(&first) => (0.0, None, self.cues[first].time_s, Some(first)),
            }
        } else if after == self.by_time.len() {
            let last = self.by_time[after - 1];
            (t_s, Some(last), t_s + 1.0, Some(last))
        } else {
            let (ia, ib) = (self.by_time[after - 1], self.by_time[after]);
            (
                self.cues[ia].time_s,
                Some(ia),
                self.cues[ib].time_s,
                Some(ib),
            )
        };
        let span = t_b - t_a;
        let alpha = if span > 0.0 {
            ((t_s - t_a) / span).clamp(0.0, 1.0) as f32
        } else {
            1.0
        };
        for j in 0..n {
            let ra = a.map_or(Vec3::ZERO, |i| self.cue_rotations[i * n + j]);
            let rb = b.map_or(Vec3::ZERO, |i| self.cue_rotations[i * n + j]);
            let r = if alpha == 0.0 {
                ra
            } else {
                ra * (1.0 - alpha) + rb * alpha
            };
            self.body.elastic.set_state(j, r.as_dvec3(), DVec3::ZERO);
        }
        self.body.refresh_kinematics();
    }

    /// Steps forward to the internal step nearest `time_s` (never backwards: see
    /// [`Performer::seek`]). Allocates nothing.
    pub fn step_to(&mut self, time_s: f64) {
        let goal = self.step_index(time_s);
        if self.steps >= goal {
            return;
        }
        // Between looks only the feet's kinematics matter (grounding); the whole body once at the end.
        self.body.set_kinematics_scope(KinematicsScope::Contacts);
        while self.steps < goal {
            self.step();
        }
        self.body.set_kinematics_scope(KinematicsScope::Full);
        self.body.update_kinematics();
        let time_s = self.time_s();
        if let Some(f) = &mut self.feet {
            f.place(&mut self.body, time_s);
        }
    }

    /// Puts the performance at `time_s`, forwards or backwards. Equivalent to replaying from time 0
    /// (going back replays; going forward just steps), so it is deterministic.
    pub fn seek(&mut self, time_s: f64) {
        if self.step_index(time_s) < self.steps {
            self.rewind();
        }
        self.step_to(time_s);
    }

    /// Back to time 0: the body at rest on the floor, no keyframe sent.
    pub fn rewind(&mut self) {
        self.body.clone_from(&self.start);
        self.style = None;
        self.frequency_scale = 1.0;
        if (self.live_stiffness_scale, self.live_damping_scale) != (1.0, 1.0) {
            self.apply_dynamics();
        }
        self.composed_dirty = true;
        self.next_cue = 0;
        self.target.fill(Vec3::ZERO);
        self.eased.fill(DVec3::ZERO);
        self.steps = 0;
        self.ground.clone_from(&self.start_ground);
        if let Some(f) = &mut self.feet {
            f.rewind();
        }
    }

    /// Live layers over the timeline: `overlay` holds a rotation vector per joint (zero: none),
    /// applied on top of the timeline's target (`q(overlay) · q(target)` per joint) from the next
    /// step, eased like any new target. `None` removes them. Allocates nothing.
    pub fn set_overlay(&mut self, overlay: Option<&[Vec3]>) {
        match overlay {
            Some(o) => {
                self.overlay.copy_from_slice(o);
                self.overlay_on = true;
            }
            None => self.overlay_on = false,
        }
        self.composed_dirty = true;
    }

    /// Scales every joint's stiffness `k` and damping `c` live (a performer's mod wheel and
    /// CC 74), on top of the style and tempo fit; clamped into the UI's ranges. Allocates nothing.
    pub fn set_live_dynamics(&mut self, stiffness_scale: f64, damping_scale: f64) {
        let k = if stiffness_scale.is_finite() {
            stiffness_scale.clamp(0.01, 100.0)
        } else {
            1.0
        };
        let c = if damping_scale.is_finite() {
            damping_scale.clamp(0.01, 100.0)
        } else {
            1.0
        };
        if (k, c) != (self.live_stiffness_scale, self.live_damping_scale) {
            self.live_stiffness_scale = k;
            self.live_damping_scale = c;
            self.apply_dynamics();
        }
    }

    /// Holds the body at `pose` (its rotations; posing by drag) from the next step on, time and
    /// timeline running on underneath; `None` lets the dance take over again from the held pose,
    /// springing back elastically. Allocates nothing (`pose` has the model's joint count).
    pub fn hold_pose(&mut self, pose: Option<&Pose>) {
        match pose {
            Some(p) => {
                self.held.copy_from_slice(&p.rotations);
                self.holding = true;
            }
            None => self.holding = false,
        }
    }

    /// Whether a pose is held ([`Performer::hold_pose`]).
    pub fn is_holding(&self) -> bool {
        self.holding
    }

    /// The wind from now on (live pitch bend, the studio's wind panel).
    pub fn set_wind(&mut self, wind: Wind) {
        self.body.wind = wind;
    }

    /// Every joint's dynamics from its base, the current style, tempo fit and live scales.
    fn apply_dynamics(&mut self) {
        let (style, scale) = (self.style, self.frequency_scale);
        let (ks, cs) = (self.live_stiffness_scale, self.live_damping_scale);
        for (j, base) in self.base_dynamics.iter().enumerate() {
            let d = style.map_or(*base, |s| base.styled(s));
            let mut d = scale_frequency(&d, scale);
            if (ks, cs) != (1.0, 1.0) {
                d = JointDynamics {
                    inertia: d.inertia,
                    damping: d.damping * cs,
                    stiffness: d.stiffness * ks,
                }
                .clamped();
            }
            self.body.elastic.set_dynamics(j, d);
            // The wind bends the plant as its own stiffness says (with the live scale, a stiffer
            // body), whatever the style and the tempo fit make of its response.
            let load = (base.stiffness * ks).clamp(STIFFNESS_RANGE.0, STIFFNESS_RANGE.1);
            let load = (load != d.stiffness).then_some(load);
            self.body.elastic.set_load_stiffness(j, load);
        }
    }

    fn step_index(&self, time_s: f64) -> u64 {
        let steps = (time_s * self.settings.rate_hz).round();
        if steps.is_finite() && steps > 0.0 {
            steps as u64
        } else {
            0
        }
    }
}

/// The floor plan a [`Performer`] of `timeline` on `model` with `settings` dances (its stage),
/// without making the performer: `None` when the model does not step or the timeline has no
/// steps. For a view that draws the footprints of a dance the engine performs.
pub fn floor_plan_of(
    model: &Model,
    timeline: &Timeline,
    settings: &PerformerSettings,
) -> Result<Option<FloorPlan>, PerformError> {
    feet::plan_of(model, timeline, settings.stage)
}

/// `out[j] = q(overlay[j]) · q(base[j])` as rotation vectors (`overlay[j] = 0`: `base[j]`).
fn compose(overlay: &[Vec3], base: &[Vec3], out: &mut [Vec3]) {
    for j in 0..out.len() {
        out[j] = if overlay[j] == Vec3::ZERO {
            base[j]
        } else if base[j] == Vec3::ZERO {
            overlay[j]
        } else {
            rotation_vector(Quat::from_scaled_axis(overlay[j]) * Quat::from_scaled_axis(base[j]))
        };
    }
}

/// The dynamics `d` made `scale` times faster with the same damping ratio: `k·s²`, `c·s`, same
/// `m` (so `ω₀·s`, same `ζ`), clamped into the UI's ranges.
pub fn scale_frequency(d: &JointDynamics, scale: f64) -> JointDynamics {
    if scale == 1.0 {
        return *d;
    }
    JointDynamics {
        inertia: d.inertia,
        damping: d.damping * scale,
        stiffness: d.stiffness * scale * scale,
    }
    .clamped()
}

/// Largest factor [`PerformerSettings::tempo_fit`] speeds up or slows down a model.
pub const MAX_TEMPO_FIT_SCALE: f64 = 4.0;

/// Sets each cue's frequency scale so that `rise_s` becomes `rho ×` its keyframe interval: the
/// time from its landing to the next later landing (the last cue keeps the interval before it).
/// `by_time` lists the cues in landing order.
fn fit_to_tempo(cues: &mut [Cue], by_time: &[usize], model: &JointDynamics, rho: f64) {
    // Rise time of the model's default dynamics under each style (index 0: no style).
    let mut rise_s = [0.0f64; 6];
    rise_s[0] = model.rise_time_s();
    for (k, style) in Style::ALL.iter().enumerate() {
        rise_s[k + 1] = model.styled(*style).rise_time_s();
    }
    if rise_s.iter().any(|r| !r.is_finite() || *r <= 0.0) {
        return;
    }
    let mut last_interval = None;
    for (p, &i) in by_time.iter().enumerate() {
        let slot = cues[i].style.map_or(0, |s| {
            1 + Style::ALL.iter().position(|x| *x == s).unwrap_or(0)
        });
        let rise = rise_s[slot];
        let rho = rho * style_rise_fraction(cues[i].style);
        let t = cues[i].time_s;
        // The time a response has: from sending to landing when the target is sent ahead (the
        // scheduler sends at the previous landing), else until the next landing.
        let lead = t - cues[i].send_s;
        let interval = if lead > MIN_FIT_INTERVAL_S {
            Some(lead)
        } else {
            by_time[p + 1..]
                .iter()
                .map(|&j| cues[j].time_s - t)
                .find(|d| *d > MIN_FIT_INTERVAL_S)
                .or(last_interval)
        };
        if let Some(interval) = interval {
            cues[i].frequency_scale =
                (rise / (rho * interval)).clamp(1.0 / MAX_TEMPO_FIT_SCALE, MAX_TEMPO_FIT_SCALE);
            last_interval = Some(interval);
        }
    }
}

/// How a style bends the tempo fit. The fit sets every response's timing from the music (so the
/// body's speed dips stay on the beats, whatever the style); a style keeps its character through
/// its damping ratio (crazy overshoots) and through when, within the interval, it arrives: heavy
/// and soft styles take a little longer (still moving into the beat), brisk and rigid ones arrive
/// early and hold. Multiplies [`PerformerSettings::tempo_fit`].
pub fn style_rise_fraction(style: Option<Style>) -> f64 {
    match style {
        None => 1.0,
        Some(Style::Clumsy) => 1.1,
        Some(Style::Soft) => 1.05,
        Some(Style::Crazy) => 0.9,
        Some(Style::Brisk) => 0.75,
        Some(Style::Rigid) => 0.7,
    }
}

/// Landings closer than this (seconds) count as one for the tempo fit.
const MIN_FIT_INTERVAL_S: f64 = 0.05;

mod feet;
#[cfg(test)]
mod tests;
