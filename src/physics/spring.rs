//! The massless spring model for posing by dragging (paper §4.1; `docs/design.md`, "Physics"):
//! what one frame of a drag does, from where the pins go to the relaxed positions.
//!
//! Touch this to change how a drag propagates through the body. Springs join every pair of joints
//! within [`SpringSettings::hops`] bones (the paper's "2, 4 and 6 neighbour joints"), their rest
//! length the distance when the interaction starts. For a spring `D = P_b − P_a`,
//! `ext = |D| − rest`, `ΔX = ext · D/|D|`; a free end moves `h·ΔX` towards the other (Hooke, k = 1).
//! Dragged and fixed joints are pinned. Each frame relaxes once, then repeats while a spring is
//! stretched beyond `(1 + d_max) · rest` (at most `N` more rounds, paper §4.1.3). Compression is
//! not limited: bending a joint shortens the 2- and 3-hop springs across it. A target the body
//! cannot follow within `d_max` this frame is not forced: the dragged joint stops on the line
//! towards it, as far as the body can follow. Before relaxing, each free joint is drawn
//! [`ANCHOR_PULL`] of the way back to where it stood when the interaction started (moved with the
//! dragged joints while nothing is fixed): the springs hold distances only, and without it a long
//! drag lets the body drift in the motions they leave free.
//!
//! With limits on, rounds end by projecting every joint onto its range: the first round of a
//! frame, every round after a projection that turned some joint by more than
//! [`LIMIT_TOLERANCE_RAD`], and the frame's last round (rounds in between, when the body is within
//! its ranges, skip the projection and the positions→rotations reading it needs).
//!
//! Solvers ([`SpringSolver`]): the paper's Jacobi sum reproduces its `h = 1` vibration with 1-hop
//! springs but diverges once 2- and 3-hop springs are added, so the default projects springs one
//! after another (Gauss–Seidel: both ends free move `h·ΔX` each, a lone free end `2h·ΔX`).
//!
//! The pieces: `graph` builds the springs and their reach, `stretch` measures them (the stop
//! test), `projection` holds the body within its joint limits, and `rotations` reads the
//! positions back as a pose.

mod graph;
pub mod handedness;
mod projection;
mod rigid;
mod rotations;
mod stretch;

use glam::Vec3;

use crate::pose::Pose;
use crate::skeleton::limits::rotation_vector;
use crate::skeleton::{JointId, Skeleton};
use graph::{build_springs, segment_inside_sphere, spring_reach};
use projection::LimitProjection;
use rotations::Rotations;
use stretch::StopTest;

pub use graph::Spring;
pub use projection::{LIMIT_TOLERANCE_RAD, MAX_LIMIT_CORRECTION_RAD, PROJECTION_SLACK_RAD};
pub use rigid::settle_rigid;
pub use stretch::{max_deviation, max_elongation};

/// Each frame relaxes until no spring is stretched beyond this share of `d_max` (or `N` more
/// rounds). A frame that ends right at `d_max` leaves the next one no room to follow, so over a
/// long drag the stretch creeps up until the dragged joint falls behind; the margin gives every
/// frame room. A looser goal runs fewer rounds, but the hand trails a target partly out of reach
/// further.
pub const RELAX_GOAL: f32 = 0.6;

/// Share of the way towards where it started (moved with the dragged joints while nothing is
/// fixed) that each free joint is drawn at the start of every frame, before relaxing.
///
/// The springs hold distances only, so some motions cost them nothing: the chest and head turning
/// about the spine, the body rolling about the line from a fixed joint to a dragged one. Relaxing
/// from the last frame lets those drift a little every frame, and over a long drag the body
/// wanders off. The pull returns them to how the body stood; where springs resist, relaxation
/// undoes it within the frame. A stronger pull keeps a body dragged far from its start creeping
/// back towards it, frame after frame.
pub const ANCHOR_PULL: f32 = 0.003;

/// A frame that moves no joint more than this (metres) counts as settled: 50 µm, a 50th of a
/// pixel for a body filling a 1080-pixel-high view.
pub const SETTLED_MOVE_M: f32 = 5e-5;

/// How springs are relaxed in one round.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpringSolver {
    /// Springs projected one after another, each seeing the moves of those before it (default).
    GaussSeidel,
    /// The paper's scheme: every spring's move summed per joint, applied at once.
    Jacobi,
    /// Jacobi with each joint's sum divided by the number of springs acting on it.
    JacobiAveraged,
}

/// Settings of the spring model. Defaults are the paper's: 3 hops, `h = 0.5`, `d_max = 0.05`, `N = 10`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpringSettings {
    /// Springs join joints up to this many bones apart (1–3).
    pub hops: u8,
    /// Step coefficient `h` (0.5: above it the skeleton vibrates, below it stretches).
    pub step: f32,
    /// `d_max`: a spring stretched beyond `(1 + d_max) · rest` is relaxed again.
    pub max_elongation: f32,
    /// `N`: extra rounds per frame at most while springs are over `d_max`.
    pub elongation_rounds: u32,
    /// Relaxation scheme.
    pub solver: SpringSolver,
    /// Whether joint limits are projected after each round.
    pub limits: bool,
    /// Whether a target the body cannot follow within `d_max` this frame stops the dragged joint
    /// short (on the line towards it). Off, pins jump to their targets whatever the stretch.
    pub reach_limit: bool,
    /// A dragged joint moves at most this far in one frame, metres, so the springs can follow
    /// (a mouse flick takes a few frames to catch up).
    pub max_step_m: f32,
}

impl Default for SpringSettings {
    fn default() -> Self {
        Self {
            hops: 3,
            step: 0.5,
            max_elongation: 0.05,
            elongation_rounds: 10,
            solver: SpringSolver::GaussSeidel,
            limits: true,
            reach_limit: true,
            max_step_m: 0.02,
        }
    }
}

/// What one frame of dragging did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DragReport {
    /// Rounds of relaxation run this frame.
    pub rounds: u32,
    /// Fraction of the way from the pinned joints' old positions to their targets that the body
    /// could follow this frame (1 = all the way).
    pub reached_fraction: f32,
    /// Largest stretch `(length − rest) / rest` over all springs after the frame.
    pub max_elongation: f32,
    /// Largest distance any joint moved this frame, metres.
    pub max_move_m: f32,
}

/// The spring model of one skeleton during one interaction.
#[derive(Clone, Debug)]
pub struct SpringModel {
    settings: SpringSettings,
    springs: Vec<Spring>,
    positions: Vec<Vec3>,
    fixed: Vec<bool>,
    pinned: Vec<bool>,
    /// Joint positions when the interaction started: free joints are drawn a little towards
    /// them every frame ([`ANCHOR_PULL`]).
    start: Vec<Vec3>,
    // Scratch, sized once.
    saved: Vec<Vec3>,
    /// The least stretched candidate of an over-reaching frame.
    best: Vec<Vec3>,
    sums: Vec<Vec3>,
    counts: Vec<u32>,
    pin_targets: Vec<(JointId, Vec3, Vec3)>,
    /// Farthest two joints can be apart with no spring stretched beyond `d_max`: the shortest path
    /// between them in the spring graph, each spring `(1 + d_max) · rest` long. Row-major `n × n`.
    reach_m: Vec<f32>,
    /// The relaxation's stop test.
    stop: StopTest,
    /// The projection onto the joint limits.
    projection: LimitProjection,
    /// Rotations read off the positions, for the limit projection and the pose.
    rotations: Rotations,
    /// What a frame may not turn over ([`handedness`]).
    handedness: Vec<handedness::Witness>,
    /// Per joint, the spread whose facing a fixed joint keeps ([`handedness::fixed_spread_turned`]).
    spreads: Vec<Option<[JointId; 3]>>,
}

impl SpringModel {
    /// Starts an interaction on `skeleton` posed as `pose`: springs get their rest lengths from the
    /// pose's joint positions.
    pub fn new(skeleton: &Skeleton, pose: &Pose, settings: SpringSettings) -> Self {
        let n = skeleton.len();
        let positions = pose.positions(skeleton);
        let springs = build_springs(skeleton, &positions, settings.hops.clamp(1, 3) as usize);
        // Half the allowed stretch along the path leaves room for the springs across it.
        let reach_m = spring_reach(n, &springs, 0.5 * settings.max_elongation);
        let mut counts = vec![0u32; n];
        for s in &springs {
            counts[s.a.index()] += 1;
            counts[s.b.index()] += 1;
        }
        Self {
            settings,
            stop: StopTest::new(&springs),
            springs,
            positions: positions.clone(),
            fixed: vec![false; n],
            pinned: vec![false; n],
            start: positions.clone(),
            saved: positions.clone(),
            best: positions.clone(),
            sums: vec![Vec3::ZERO; n],
            counts,
            pin_targets: Vec::with_capacity(n),
            reach_m,
            projection: LimitProjection::new(skeleton),
            rotations: Rotations::new(skeleton, pose),
            // The paper's Jacobi schemes are kept to show how they behave, turned over or not.
            handedness: if settings.solver == SpringSolver::GaussSeidel {
                handedness::witnesses(skeleton, &positions)
            } else {
                Vec::new()
            },
            spreads: skeleton
                .ids()
                .map(|id| handedness::spread(skeleton, &positions, id))
                .collect(),
        }
    }

    /// The settings in force.
    pub fn settings(&self) -> &SpringSettings {
        &self.settings
    }

    /// All springs.
    pub fn springs(&self) -> &[Spring] {
        &self.springs
    }

    /// Current joint positions, metres.
    pub fn positions(&self) -> &[Vec3] {
        &self.positions
    }

    /// Fixes or frees a joint (paper §4.1.2): a fixed joint does not move while others are dragged.
    pub fn set_fixed(&mut self, joint: JointId, fixed: bool) {
        self.fixed[joint.index()] = fixed;
    }

    /// Whether a joint is fixed.
    pub fn is_fixed(&self, joint: JointId) -> bool {
        self.fixed[joint.index()]
    }

    /// The paper's elongation: the largest stretch `(length − rest) / rest` over all springs.
    pub fn max_elongation(&self) -> f32 {
        self.stop.largest(&self.springs, &self.positions)
    }

    /// The largest `|length − rest| / rest` over all springs, stretched or compressed.
    pub fn max_deviation(&self) -> f32 {
        max_deviation(&self.springs, &self.positions)
    }

    /// One frame of dragging `joint` towards `target` (world, metres).
    pub fn drag(&mut self, skeleton: &Skeleton, joint: JointId, target: Vec3) -> DragReport {
        self.drag_many(skeleton, &[(joint, target)])
    }

    /// One frame of dragging several joints at once, each towards its target; fixed joints stay.
    pub fn drag_many(&mut self, skeleton: &Skeleton, pins: &[(JointId, Vec3)]) -> DragReport {
        self.saved.copy_from_slice(&self.positions);
        self.pinned.copy_from_slice(&self.fixed);
        self.pin_targets.clear();
        for &(joint, target) in pins {
            if !self.fixed[joint.index()] {
                self.pinned[joint.index()] = true;
                let from = self.positions[joint.index()];
                let step = (target - from).clamp_length_max(self.settings.max_step_m);
                self.pin_targets.push((joint, from, from + step));
            }
        }
        self.projection.find_pins(skeleton, &self.pinned);
        let mut reached = 1.0f32;
        if self.settings.reach_limit {
            reached = self.clamp_to_reach();
        }
        let d_max = self.settings.max_elongation;
        let (mut rounds, known) = self.relax_toward(skeleton, 1.0, RELAX_GOAL * d_max);
        // Measured once for both the over-reach test and the report, where nothing moves between
        // (or known from the relaxation's last stop test).
        let mut elongation = known.unwrap_or_else(|| self.max_elongation());
        let flipped = self.turned_over();
        let over_reached = self.settings.reach_limit && elongation > d_max;
        if !self.pin_targets.is_empty() && (over_reached || flipped) {
            // The body cannot follow this far this frame: try shorter steps along the same line,
            // then a step back, then holding the pins where they are. A frame never ends more
            // stretched than it began (above `d_max`): of the candidates, the first within
            // `max(d_max, stretch before)` is taken, else the least stretched one, so an
            // out-of-reach target stops the joint instead of tearing the body.
            // A frame that would turn a joint's frame over is refused the same way, whatever
            // the stretch: no candidate that does is taken.
            let before = self.stop.largest(&self.springs, &self.saved);
            let bound = if self.settings.reach_limit {
                d_max.max(before)
            } else {
                f32::INFINITY
            };
            let mut best_elongation = if flipped { f32::INFINITY } else { elongation };
            let mut best_reached = 1.0f32;
            self.best.copy_from_slice(&self.positions);
            let mut accepted = !flipped && best_elongation <= bound;
            let candidates = [0.5f32, 0.25, 0.125, -1.0, 0.0];
            for &fraction in &candidates {
                if accepted {
                    break;
                }
                self.positions.copy_from_slice(&self.saved);
                let (reached_here, (more_rounds, known)) = if fraction < 0.0 {
                    // Step back along the line, away from the target, and let the body catch up.
                    let back = self.settings.max_step_m / 8.0;
                    for k in 0..self.pin_targets.len() {
                        let (_, from, to) = self.pin_targets[k];
                        let away = (from - to).try_normalize().unwrap_or(Vec3::ZERO);
                        self.pin_targets[k].2 = from + away * back;
                    }
                    (0.0, self.relax_toward(skeleton, 1.0, 0.5 * d_max))
                } else {
                    (fraction, self.relax_toward(skeleton, fraction, 0.5 * d_max))
                };
                rounds += more_rounds;
                let e = known.unwrap_or_else(|| self.max_elongation());
                let turned_over = self.turned_over();
                if !turned_over && e <= bound {
                    accepted = true;
                    best_reached = reached_here;
                } else if !turned_over && e < best_elongation {
                    best_elongation = e;
                    best_reached = reached_here;
                    self.best.copy_from_slice(&self.positions);
                }
            }
            if !accepted {
                self.positions.copy_from_slice(&self.best);
                if best_elongation > before || best_elongation == f32::INFINITY {
                    // Every candidate stretched more than the frame began with, or turned a
                    // frame over: stay.
                    self.positions.copy_from_slice(&self.saved);
                    best_reached = 0.0;
                }
            }
            reached *= best_reached;
            elongation = self.max_elongation();
        }
        // One square root for the largest: it is monotonic, so this is the largest distance.
        let max_move_m = self
            .positions
            .iter()
            .zip(&self.saved)
            .map(|(a, b)| a.distance_squared(*b))
            .fold(0.0, f32::max)
            .sqrt();
        DragReport {
            rounds,
            reached_fraction: reached,
            max_elongation: elongation,
            max_move_m,
        }
    }

    /// Shortens every drag so that no pinned pair ends farther apart than the springs can span:
    /// the target moves along the line from where the joint is towards where it was asked to go,
    /// stopping at the first sphere `|p − P_other| = reach(other, joint)` it would leave. Returns the
    /// smallest fraction of the way any pin was allowed.
    fn clamp_to_reach(&mut self) -> f32 {
        let n = self.positions.len();
        let mut smallest = 1.0f32;
        for k in 0..self.pin_targets.len() {
            let (joint, from, to) = self.pin_targets[k];
            let j = joint.index();
            let mut allowed = 1.0f32;
            for other in 0..n {
                let anchor = if self.fixed[other] {
                    self.positions[other]
                } else if let Some(&(_, _, t)) =
                    self.pin_targets[..k].iter().find(|p| p.0.index() == other)
                {
                    t
                } else {
                    continue;
                };
                let reach = self.reach_m[other * n + j];
                allowed = allowed.min(segment_inside_sphere(from, to, anchor, reach));
            }
            if allowed < 1.0 {
                self.pin_targets[k].2 = from.lerp(to, allowed);
            }
            smallest = smallest.min(allowed);
        }
        smallest
    }

    /// Whether the current positions turn some joint's frame over ([`handedness::any_broken`]),
    /// or turn a fixed joint's spread round ([`handedness::fixed_spread_turned`]; Gauss–Seidel
    /// with limits on only).
    pub fn turned_over(&self) -> bool {
        let guarded = self.settings.solver == SpringSolver::GaussSeidel && self.settings.limits;
        handedness::any_broken(&self.handedness, &self.positions)
            || (guarded
                && self.fixed.iter().zip(&self.spreads).any(|(fixed, s)| {
                    *fixed
                        && s.is_some_and(|s| {
                            handedness::fixed_spread_turned(s, &self.positions, &self.start)
                        })
                }))
    }

    /// The witnesses of handedness this interaction keeps.
    pub fn handedness(&self) -> &[handedness::Witness] {
        &self.handedness
    }

    /// Every limited joint whose rotation (read off the current positions) lies outside its range,
    /// with how far outside, radians.
    pub fn limit_violations(&mut self, skeleton: &Skeleton) -> Vec<(JointId, f32)> {
        self.rotations.read(skeleton, &self.positions, true);
        skeleton
            .ids()
            .filter_map(|id| {
                let limit = skeleton.joint(id).limit?;
                let r = rotation_vector(self.rotations.local[id.index()]);
                let allowed = limit.project(skeleton.bone_axis(id), r);
                let off = crate::pose::angle_between(r, allowed);
                (off > 0.0).then_some((id, off))
            })
            .collect()
    }

    /// Places pins at `fraction` of the way to their targets and relaxes: one round, then more
    /// while a spring is stretched over `goal` (`d_max`, or half of it when a frame over-reached,
    /// so the body regains room to follow), at most `N` more. With limits on, a round projects
    /// them when it is the frame's first or the last projection turned a joint by more than
    /// [`LIMIT_TOLERANCE_RAD`], and the frame ends projected (relaxing on if that projection turned
    /// a joint so far and stretched a spring over `goal`). Returns the rounds run, and
    /// [`max_elongation`](Self::max_elongation) of where the joints ended when the last stop test
    /// measured it (a full scan that found no spring over `goal`, with nothing moved since).
    fn relax_toward(
        &mut self,
        skeleton: &Skeleton,
        fraction: f32,
        goal: f32,
    ) -> (u32, Option<f32>) {
        self.predict(fraction);
        for &(joint, from, to) in &self.pin_targets {
            self.positions[joint.index()] = from.lerp(to, fraction);
        }
        let limits = self.settings.limits;
        let mut rounds = 0;
        // Whether the next round must project: the last projection turned a joint by more than
        // the tolerance (the first round of a frame always projects).
        let mut must_project = limits;
        loop {
            self.round();
            rounds += 1;
            let projected = must_project;
            if projected {
                must_project = self.project_limits(skeleton) > LIMIT_TOLERANCE_RAD;
            }
            // Measured after the round: the stretch seen while sweeping lags the moves it made.
            let last = rounds > self.settings.elongation_rounds;
            let mut known = None;
            if !last {
                match self.stop.within(&self.springs, &self.positions, goal) {
                    None => continue,
                    measured => known = measured,
                }
            }
            if limits && !projected {
                let turns = self.projection.subtree_turns;
                let turned_far = self.project_limits(skeleton) > LIMIT_TOLERANCE_RAD;
                if self.projection.subtree_turns != turns {
                    known = None;
                }
                if turned_far {
                    // The frame would end with a joint turned back this far: relax across it again.
                    must_project = true;
                    if !last {
                        match self.stop.within(&self.springs, &self.positions, goal) {
                            None => continue,
                            measured => known = measured,
                        }
                    }
                }
            }
            debug_assert!(known.is_none_or(|e| e.to_bits() == self.max_elongation().to_bits()));
            return (rounds, known);
        }
    }

    /// The first guess before relaxing: every free joint drawn [`ANCHOR_PULL`] of the way towards
    /// where it started; then, when nothing is fixed and every dragged joint moves by the same
    /// vector, the springs' equilibrium is the whole body moved by it, so free joints start there.
    /// Any other drag starts from where the body was (the springs carry it from the pins).
    fn predict(&mut self, fraction: f32) {
        let Some(&(_, from0, to0)) = self.pin_targets.first() else {
            return;
        };
        let any_fixed = self.fixed.iter().any(|f| *f);
        // Where the body started, moved as the dragged joints have moved on average since then
        // when nothing is fixed (a fixed joint holds the body where it was).
        let mut start_shift = Vec3::ZERO;
        if !any_fixed {
            for &(joint, from, to) in &self.pin_targets {
                start_shift += from.lerp(to, fraction) - self.start[joint.index()];
            }
            start_shift /= self.pin_targets.len() as f32;
        }
        for i in 0..self.positions.len() {
            if !self.pinned[i] {
                let p = self.positions[i];
                self.positions[i] = p + ANCHOR_PULL * (self.start[i] + start_shift - p);
            }
        }
        let shift = to0 - from0;
        let uniform = self
            .pin_targets
            .iter()
            .all(|&(_, from, to)| ((to - from) - shift).length() <= 1e-7);
        if !uniform || any_fixed {
            return;
        }
        for (p, pinned) in self.positions.iter_mut().zip(&self.pinned) {
            if !pinned {
                *p += shift * fraction;
            }
        }
    }

    /// One round over every spring.
    fn round(&mut self) {
        let h = self.settings.step;
        match self.settings.solver {
            SpringSolver::GaussSeidel => {
                for s in &self.springs {
                    let (a, b) = (s.a.index(), s.b.index());
                    let (free_a, free_b) = (!self.pinned[a], !self.pinned[b]);
                    if !free_a && !free_b {
                        continue;
                    }
                    let d = self.positions[b] - self.positions[a];
                    let len = d.length();
                    if len < 1e-9 {
                        continue;
                    }
                    let ext = len - s.rest_m;
                    let dx = d * (ext / len);
                    match (free_a, free_b) {
                        (true, true) => {
                            self.positions[a] += h * dx;
                            self.positions[b] -= h * dx;
                        }
                        (true, false) => self.positions[a] += 2.0 * h * dx,
                        (false, true) => self.positions[b] -= 2.0 * h * dx,
                        (false, false) => {}
                    }
                }
            }
            SpringSolver::Jacobi | SpringSolver::JacobiAveraged => {
                self.sums.fill(Vec3::ZERO);
                for s in &self.springs {
                    let (a, b) = (s.a.index(), s.b.index());
                    let d = self.positions[b] - self.positions[a];
                    let len = d.length();
                    if len < 1e-9 {
                        continue;
                    }
                    let ext = len - s.rest_m;
                    let dx = d * (ext / len);
                    self.sums[a] += h * dx;
                    self.sums[b] -= h * dx;
                }
                let averaged = self.settings.solver == SpringSolver::JacobiAveraged;
                for i in 0..self.positions.len() {
                    if !self.pinned[i] {
                        let div = if averaged {
                            self.counts[i].max(1) as f32
                        } else {
                            1.0
                        };
                        self.positions[i] += self.sums[i] / div;
                    }
                }
            }
        }
    }

    /// Projects the joints onto their limits ([`LimitProjection::project`]); returns the largest
    /// turn given to one joint, radians.
    fn project_limits(&mut self, skeleton: &Skeleton) -> f32 {
        self.projection.project(
            skeleton,
            &mut self.rotations,
            &mut self.positions,
            &self.pinned,
        )
    }

    /// The pose the current positions describe: local rotations read off the positions, and the
    /// root translated to where the root joint is.
    /// With limits on, every rotation is projected onto its joint's range.
    pub fn to_pose(&mut self, skeleton: &Skeleton) -> Pose {
        self.rotations.read(skeleton, &self.positions, true);
        let rotations = skeleton
            .ids()
            .map(|id| {
                let r = rotation_vector(self.rotations.local[id.index()]);
                match skeleton.joint(id).limit {
                    Some(limit) if self.settings.limits => limit.project(skeleton.bone_axis(id), r),
                    _ => r,
                }
            })
            .collect();
        Pose {
            root_translation: self.positions[0] - skeleton.joint(skeleton.root()).rest_offset,
            rotations,
        }
    }
}

/// Solves a drag as if the mouse rested on the targets: frames of the spring model until no spring
/// is more than `d_max` off and nothing moves more than [`SETTLED_MOVE_M`] in a frame, or
/// `max_frames`. Returns the frames run and the last report.
pub fn settle(
    model: &mut SpringModel,
    skeleton: &Skeleton,
    pins: &[(JointId, Vec3)],
    max_frames: u32,
) -> (u32, DragReport) {
    let mut report = model.drag_many(skeleton, pins);
    let mut frames = 1;
    while frames < max_frames
        && (report.max_elongation > model.settings.max_elongation
            || report.max_move_m > SETTLED_MOVE_M)
    {
        report = model.drag_many(skeleton, pins);
        frames += 1;
    }
    (frames, report)
}

#[cfg(test)]
mod tests;
