//! The massless spring model for posing by dragging (paper §4.1), and the conversion of its
//! positions back to local rotations (eq. 9–11).
//!
//! Touch this to change how a drag propagates through the body. Springs join every pair of joints
//! within [`SpringSettings::hops`] bones (the paper's "2, 4 and 6 neighbour joints"), their rest
//! length the distance when the interaction starts. For a spring `D = P_b − P_a`,
//! `ext = |D| − rest`, `ΔX = ext · D/|D|`; a free end moves `h·ΔX` towards the other (Hooke, k = 1).
//! Dragged and fixed joints are pinned. Each frame relaxes once, then repeats while a spring is
//! stretched beyond `(1 + d_max) · rest` (at most `N` more rounds, §4.1.3). Compression is not
//! limited: bending a joint shortens the 2- and 3-hop springs across it. A target the body cannot follow within
//! `d_max` this frame is not forced: the dragged joint stops on the line towards it, as far as the
//! body can follow. Before relaxing, each free joint is drawn [`ANCHOR_PULL`] of the way back
//! to where it stood when the interaction started (moved with the dragged joints while nothing is
//! fixed): the springs hold distances only, and without it a long drag lets the body drift in the
//! motions they leave free.
//!
//! With limits on, rounds end by projecting every joint onto its range: the first round of a
//! frame, every round after a projection that turned some joint by more than
//! [`LIMIT_TOLERANCE_RAD`], and the frame's last round (rounds in between, when the body is within
//! its ranges, skip the projection and the positions→rotations reading it needs). A violating joint's
//! subtree turns back about the joint, except that a subtree holding a pin turns only about the
//! line to that pin (so the chain from a fixed joint to a dragged one is held too, without tearing
//! it from its pins). Positions become rotations by swinging each bone onto its new direction and
//! twisting to the least-squares fit of the children's spread, or, above a hinge, by the least
//! turn that puts the hinge's bend within its slack.
//!
//! Solvers ([`SpringSolver`]): the paper's Jacobi sum reproduces its `h = 1` vibration with 1-hop
//! springs but diverges once 2- and 3-hop springs are added, so the default projects springs one
//! after another (Gauss–Seidel: both ends free move `h·ΔX` each, a lone free end `2h·ΔX`).

use glam::{Quat, Vec3};

use crate::pose::Pose;
use crate::skeleton::limits::{LimitTest, rotation_vector};
use crate::skeleton::{JointId, Skeleton};

/// How far outside its range (radians) a joint may read while the spring model still counts the
/// pose as within limits.
pub const LIMIT_TOLERANCE_RAD: f32 = 0.01;

/// Bends below this (radians, 2°) leave a hinge's parent its twist: the bend plane is noise.
const HINGE_MIN_BEND_RAD: f32 = 0.035;

/// [`SpringModel`]'s `pin_below` for a joint with no pinned joint below it.
const NO_PIN: u32 = u32::MAX;
/// [`SpringModel`]'s `pin_below` for a joint with two or more pinned joints below it.
const MANY_PINS: u32 = u32::MAX - 1;

/// Each frame relaxes until no spring is stretched beyond this share of `d_max` (or `N` more
/// rounds): ending frames right at `d_max` lets the stretch of a long drag creep up until the body
/// can no longer follow; the margin gives every frame room. A looser `0.8` cuts the frames of a
/// hand circled near the edge of its limits from 2.4 rounds to 1.7 (a quarter of them spent 9–11
/// rounds shaving 0.04 % a round off a stretch of 3.4–3.7 %), but on a circle partly out of reach
/// the hand then trails the mouse by 4.6 cm on average instead of 2.1 cm: frames ending nearer
/// `d_max` leave the next one no room, and it stops.
pub const RELAX_GOAL: f32 = 0.6;

/// Share of the way towards where it started (moved with the dragged joints while nothing is
/// fixed) that each free joint is drawn at the start of every frame, before relaxing.
///
/// The springs hold distances only, so some motions cost them nothing: the chest and head turning
/// about the spine, the body rolling about the line from a fixed joint to a dragged one. Relaxing
/// from the last frame lets those drift a little every frame; over a long drag the body wanders
/// off (the right heel 53 cm after 10 000 frames of circling a hand with the hips fixed; 6 cm
/// with the pull). The pull returns them to how the body stood; where springs resist, relaxation
/// undoes it within the frame. Stronger pulls keep a body dragged far from its start creeping
/// (`0.01`: 0.1 mm a frame after 500 frames of a 10 cm drag).
pub const ANCHOR_PULL: f32 = 0.003;

/// How far outside its range (radians, in swing, twist or bend) a joint may read before a round's
/// limit projection turns it back. Joints resting on a bound — a straight knee or elbow, whose
/// hinge stops at zero bend — read a hair outside it after nearly every round (1e-8–1e-7 rad of
/// rounding), and projecting them costs inverse trigonometry for nothing visible; a twentieth of a
/// degree is a tenth of [`LIMIT_TOLERANCE_RAD`].
pub const PROJECTION_SLACK_RAD: f32 = 1e-3;

/// Largest turn (radians) the limit projection gives one joint in one round (at most 0.05, where
/// the series of `small_turn` hold to `f32` rounding; a compile-time assertion checks it).
pub const MAX_LIMIT_CORRECTION_RAD: f32 = 0.05;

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

/// One spring between two joints.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spring {
    /// One end.
    pub a: JointId,
    /// The other end.
    pub b: JointId,
    /// Rest length, metres.
    pub rest_m: f32,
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
    /// The pinned joints strictly below each joint, this frame: [`NO_PIN`], [`MANY_PINS`], or the
    /// index of the one.
    pin_below: Vec<u32>,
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
    /// Each joint's limit prepared for fast tests (`None` where the joint has none).
    limit_tests: Vec<Option<LimitTest>>,
    /// `1/rest²` of every spring, m⁻².
    inverse_rest_sq: Vec<f32>,
    /// The same limits opened by [`PROJECTION_SLACK_RAD`]: a joint these allow is left alone by
    /// the projection.
    limit_screens: Vec<Option<LimitTest>>,
    // Rotation state for the conversion back to rotations and for limits.
    /// The pose's local rotations when the interaction started (kept twists come from here).
    base: Vec<Quat>,
    world: Vec<Quat>,
    local: Vec<Quat>,
    /// Per joint, the cosine of the bend under which its parent keeps its twist in
    /// [`twist_for_hinge`] (`max(swing_max, 2°)` for a hinge, unused otherwise).
    hinge_slack_cos: Vec<f32>,
    /// Per joint, the sum of its children's rest offsets turned by its local rotation when the
    /// interaction started (`base`), in its parent's frame (metres; zero for a leaf).
    base_child_dir: Vec<Vec3>,
    /// Limit projections run since the interaction started (for tests of how often rounds skip
    /// them).
    projections: u64,
    /// Subtrees turned by the limit projection since the interaction started (a projection that
    /// turned none moved no joint).
    subtree_turns: u64,
    /// The spring [`elongation_within`](Self::elongation_within) last found stretched.
    last_stretched: usize,
}

impl SpringModel {
    /// Starts an interaction on `skeleton` posed as `pose`: springs get their rest lengths from the
    /// pose's joint positions.
    pub fn new(skeleton: &Skeleton, pose: &Pose, settings: SpringSettings) -> Self {
        let n = skeleton.len();
        let positions = pose.positions(skeleton);
        let max_hops = settings.hops.clamp(1, 3) as usize;
        let mut springs = Vec::new();
        for a in skeleton.ids() {
            for b in skeleton.ids().skip(a.index() + 1) {
                if skeleton.hops_between(a, b) <= max_hops {
                    let rest_m = positions[a.index()].distance(positions[b.index()]);
                    if rest_m > 1e-6 {
                        springs.push(Spring { a, b, rest_m });
                    }
                }
            }
        }
        let springs = schedule_independent(n, springs);
        // Half the allowed stretch along the path leaves room for the springs across it.
        let reach_m = spring_reach(n, &springs, 0.5 * settings.max_elongation);
        let mut counts = vec![0u32; n];
        for s in &springs {
            counts[s.a.index()] += 1;
            counts[s.b.index()] += 1;
        }
        let inverse_rest_sq = springs
            .iter()
            .map(|s| 1.0 / (s.rest_m * s.rest_m))
            .collect();
        Self {
            settings,
            springs,
            positions: positions.clone(),
            fixed: vec![false; n],
            pinned: vec![false; n],
            pin_below: vec![NO_PIN; n],
            start: positions.clone(),
            saved: positions.clone(),
            best: positions.clone(),
            sums: vec![Vec3::ZERO; n],
            counts,
            pin_targets: Vec::with_capacity(n),
            reach_m,
            limit_tests: skeleton
                .ids()
                .map(|id| {
                    skeleton
                        .joint(id)
                        .limit
                        .map(|l| LimitTest::new(l, skeleton.bone_axis(id)))
                })
                .collect(),
            inverse_rest_sq,
            limit_screens: skeleton
                .ids()
                .map(|id| {
                    skeleton.joint(id).limit.map(|l| {
                        LimitTest::new(l.widened(PROJECTION_SLACK_RAD), skeleton.bone_axis(id))
                    })
                })
                .collect(),
            base: pose
                .rotations
                .iter()
                .map(|r| Quat::from_scaled_axis(*r))
                .collect(),
            world: vec![Quat::IDENTITY; n],
            local: vec![Quat::IDENTITY; n],
            hinge_slack_cos: skeleton
                .ids()
                .map(|id| {
                    let slack = skeleton
                        .joint(id)
                        .limit
                        .map_or(0.0, |l| l.swing_max_rad.max(HINGE_MIN_BEND_RAD));
                    slack.min(std::f32::consts::PI).cos()
                })
                .collect(),
            base_child_dir: skeleton
                .ids()
                .map(|id| {
                    let sum: Vec3 = skeleton
                        .children(id)
                        .iter()
                        .map(|c| skeleton.joint(*c).rest_offset)
                        .sum();
                    Quat::from_scaled_axis(pose.rotations[id.index()]) * sum
                })
                .collect(),
            projections: 0,
            subtree_turns: 0,
            last_stretched: 0,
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
        self.max_elongation_at(&self.positions)
    }

    /// [`max_elongation`] of these springs at `positions`, from the squared lengths scaled by
    /// `1/rest²` (a multiplication per spring; one square root for the largest).
    fn max_elongation_at(&self, positions: &[Vec3]) -> f32 {
        match largest_ratio_sq(
            &self.springs,
            &self.inverse_rest_sq,
            positions,
            f32::INFINITY,
        ) {
            Ok(ratio_sq) => (ratio_sq.sqrt() - 1.0).max(0.0),
            Err(_) => f32::NAN,
        }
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
        self.pin_below.fill(NO_PIN);
        for id in skeleton.ids().skip(1).rev() {
            let i = id.index();
            let here = match (self.pinned[i], self.pin_below[i]) {
                (false, below) => below,
                (true, NO_PIN) => i as u32,
                (true, _) => MANY_PINS,
            };
            if here != NO_PIN {
                let p = skeleton.parent(id).expect("non-root has a parent").index();
                self.pin_below[p] = if self.pin_below[p] == NO_PIN {
                    here
                } else {
                    MANY_PINS
                };
            }
        }
        let mut reached = 1.0f32;
        if self.settings.reach_limit {
            reached = self.clamp_to_reach();
        }
        let d_max = self.settings.max_elongation;
        let (mut rounds, known) = self.relax_toward(skeleton, 1.0, RELAX_GOAL * d_max);
        // Measured once for both the over-reach test and the report, where nothing moves between
        // (or known from the relaxation's last stop test).
        let mut elongation = known.unwrap_or_else(|| self.max_elongation());
        if self.settings.reach_limit && !self.pin_targets.is_empty() && elongation > d_max {
            // The body cannot follow this far this frame: try shorter steps along the same line,
            // then a step back, then holding the pins where they are. A frame never ends more
            // stretched than it began (above `d_max`): of the candidates, the first within
            // `max(d_max, stretch before)` is taken, else the least stretched one, so an
            // out-of-reach target stops the joint instead of tearing the body.
            let before = self.max_elongation_at(&self.saved);
            let bound = d_max.max(before);
            let mut best_elongation = elongation;
            let mut best_reached = 1.0f32;
            self.best.copy_from_slice(&self.positions);
            let mut accepted = best_elongation <= bound;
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
                if e <= bound {
                    accepted = true;
                    best_reached = reached_here;
                } else if e < best_elongation {
                    best_elongation = e;
                    best_reached = reached_here;
                    self.best.copy_from_slice(&self.positions);
                }
            }
            if !accepted {
                self.positions.copy_from_slice(&self.best);
                if best_elongation > before {
                    // Every candidate stretched more than the frame began with: stay.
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

    /// Every limited joint whose rotation (read off the current positions) lies outside its range,
    /// with how far outside, radians.
    pub fn limit_violations(&mut self, skeleton: &Skeleton) -> Vec<(JointId, f32)> {
        self.solve_rotations(skeleton, true);
        skeleton
            .ids()
            .filter_map(|id| {
                let limit = skeleton.joint(id).limit?;
                let r = rotation_vector(self.local[id.index()]);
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
                match self.elongation_within(goal) {
                    None => continue,
                    measured => known = measured,
                }
            }
            if limits && !projected {
                let turns = self.subtree_turns;
                let turned_far = self.project_limits(skeleton) > LIMIT_TOLERANCE_RAD;
                if self.subtree_turns != turns {
                    known = None;
                }
                if turned_far {
                    // The frame would end with a joint turned back this far: relax across it again.
                    must_project = true;
                    if !last {
                        match self.elongation_within(goal) {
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

    /// The relaxation's stop test: `None` when a spring is longer than `(1 + stretch) · rest` (or
    /// NaN long: its `|D|²/rest²` above `(1 + stretch)²`), found without a square root and stopping
    /// at the first group of four ([`largest_ratio_sq`]); else, the scan having seen every spring,
    /// [`max_elongation`](Self::max_elongation), bit for bit (the same squared ratios, one square
    /// root for the largest), so the frame need not measure it again. The spring
    /// found stretched last time is tried first: in a frame that relaxes round after round it is
    /// usually still the one.
    fn elongation_within(&mut self, stretch: f32) -> Option<f32> {
        let scale_sq = (1.0 + stretch) * (1.0 + stretch);
        if let Some(s) = self.springs.get(self.last_stretched) {
            let scale = self.inverse_rest_sq[self.last_stretched];
            if above(ratio_sq(&self.positions, s, scale), scale_sq) {
                return None;
            }
        }
        match largest_ratio_sq(
            &self.springs,
            &self.inverse_rest_sq,
            &self.positions,
            scale_sq,
        ) {
            Ok(ratio_sq) => Some((ratio_sq.sqrt() - 1.0).max(0.0)),
            Err(k) => {
                self.last_stretched = k;
                None
            }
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

    /// Projects every joint's local rotation (read off the positions) onto its limit, turning the
    /// free joints of a violating joint's subtree back into range. A subtree holding one pinned
    /// joint turns only about the line from the joint to that pin, which keeps the pin where it is
    /// (and every distance inside the subtree): on the chain from a fixed joint to a dragged one
    /// this is the swivel the springs leave free (an elbow about the shoulder–hand line, the chest
    /// about the line to the hand), the very motion that drifts over a long drag. A subtree with
    /// two or more pins is left alone. Leaves are skipped: a leaf's rotation is not read off the
    /// positions (it keeps the pose's), and turning it would move no joint. Returns the largest
    /// turn given to one joint, radians.
    fn project_limits(&mut self, skeleton: &Skeleton) -> f32 {
        self.projections += 1;
        self.solve_rotations(skeleton, false);
        let mut largest_rad = 0.0f32;
        for id in skeleton.ids() {
            let i = id.index();
            let Some(test) = &self.limit_tests[i] else {
                continue;
            };
            if skeleton.children(id).is_empty() {
                continue;
            }
            let below = self.pin_below[i];
            if below == MANY_PINS {
                continue;
            }
            // Most joints are inside their range (or within the slack of it): the quaternion
            // test needs no trigonometry.
            if self.limit_screens[i]
                .as_ref()
                .is_some_and(|screen| screen.contains_quat(self.local[i]))
            {
                continue;
            }
            let Some(allowed) = test.project_quat(self.local[i]) else {
                continue;
            };
            let parent_world = skeleton
                .parent(id)
                .map_or(Quat::IDENTITY, |p| self.world[p.index()]);
            let pivot = self.positions[i];
            // The whole turn, as a world rotation about the joint, the shorter way round.
            let mut full = (parent_world * allowed) * self.world[i].inverse();
            if full.w < 0.0 {
                full = -full;
            }
            let v = Vec3::new(full.x, full.y, full.z);
            let sin_half = v.length();
            if sin_half < 1e-8 {
                continue;
            }
            let dir = v / sin_half;
            let angle = 2.0 * half_angle(sin_half, full.w);
            let (axis, angle) = if below == NO_PIN {
                (dir, angle)
            } else {
                let Some(line) = (self.positions[below as usize] - pivot).try_normalize() else {
                    continue;
                };
                (line, angle * dir.dot(line))
            };
            // A bounded turn per round: a big correction at once would stretch the springs past
            // what the next round can undo; over rounds and frames the joint comes into range.
            let angle = angle.clamp(-MAX_LIMIT_CORRECTION_RAD, MAX_LIMIT_CORRECTION_RAD);
            largest_rad = largest_rad.max(angle.abs());
            let correction = small_turn(axis, angle);
            self.turn_subtree(skeleton, id, correction);
            self.local[i] = renormalize(parent_world.inverse() * self.world[i]);
        }
        largest_rad
    }

    /// Turns the subtree of `id` by the world rotation `correction` about the joint: its free
    /// descendants move, and the rotations of the joint and its descendants turn with them.
    fn turn_subtree(&mut self, skeleton: &Skeleton, id: JointId, correction: Quat) {
        self.subtree_turns += 1;
        let i = id.index();
        let pivot = self.positions[i];
        // Descendants follow parents-first, so a contiguous scan from `i` over joints deeper than
        // `i` until the depth falls back covers the subtree.
        let depth = skeleton.depth(id);
        for j in i + 1..skeleton.len() {
            if skeleton.depth(JointId(j as u16)) <= depth {
                break;
            }
            if !self.pinned[j] {
                self.positions[j] = pivot + correction * (self.positions[j] - pivot);
            }
            self.world[j] = correction * self.world[j];
        }
        self.world[i] = renormalize(correction * self.world[i]);
    }

    /// Reads local rotations off the current positions (eq. 9–11), top-down: each joint's swing
    /// turns its rest bone (under the parent's new rotation and its own old twist) onto the new bone
    /// direction; joints with two or more children also take the twist that best matches their
    /// spread; leaves keep their rotation. Without `leaves`, leaves are skipped, their world
    /// rotations left stale (the limit projection reads none).
    fn solve_rotations(&mut self, skeleton: &Skeleton, leaves: bool) {
        // Level by level, so the limbs' chains of dependent products overlap (1.84 → 1.25 µs).
        for id in skeleton.ids_by_depth() {
            let i = id.index();
            let children = skeleton.children(id);
            if !leaves && children.is_empty() {
                continue;
            }
            let parent_world = skeleton
                .parent(id)
                .map_or(Quat::IDENTITY, |p| self.world[p.index()]);
            let old_local = self.base[i];
            let world = parent_world * old_local;
            if let Some(world) =
                self.swing_onto_children(skeleton, children, i, parent_world, world)
            {
                self.world[i] = renormalize(world);
                self.local[i] = renormalize(parent_world.inverse() * self.world[i]);
            } else {
                // A leaf keeps its rotation.
                self.world[i] = renormalize(world);
                self.local[i] = old_local;
            }
        }
    }

    /// Joint `i`'s world rotation `world` (its parent's new one, `parent_world`, with its old
    /// local rotation) swung so that its rest bone points where its `children` now are, and
    /// twisted to match them; `None` for a leaf, or where the bone has no direction.
    #[inline]
    fn swing_onto_children(
        &self,
        skeleton: &Skeleton,
        children: &[JointId],
        i: usize,
        parent_world: Quat,
        world: Quat,
    ) -> Option<Quat> {
        let (&first, _) = children.split_first()?;
        let p = self.positions[i];
        // The children's rest offsets summed, turned as the joint is: Σ world·o = world·Σ o, and
        // `world · Σ o = parent_world · (old_local · Σ o)`, the latter kept from the start, so
        // the turn does not wait for `world`.
        let mut rest_dir = parent_world * self.base_child_dir[i];
        let mut new_dir = Vec3::ZERO;
        for c in children {
            new_dir += self.positions[c.index()] - p;
        }
        if rest_dir.length_squared() < 1e-12 || new_dir.length_squared() < 1e-12 {
            rest_dir = world * skeleton.joint(first).rest_offset;
            new_dir = self.positions[first.index()] - p;
        }
        let v = new_dir.try_normalize()?;
        let world = arc_onto(rest_dir, v)? * world;
        Some(if children.len() >= 2 {
            twist_to_spread(skeleton, children, &self.positions, p, v, world)
        } else {
            twist_for_hinge(
                skeleton,
                first,
                &self.positions,
                v,
                world,
                self.hinge_slack_cos[first.index()],
            )
        })
    }

    /// The pose the current positions describe: local rotations read off the positions, and the
    /// root translated to where the root joint is.
    /// With limits on, every rotation is projected onto its joint's range.
    pub fn to_pose(&mut self, skeleton: &Skeleton) -> Pose {
        self.solve_rotations(skeleton, true);
        let rotations = skeleton
            .ids()
            .map(|id| {
                let r = rotation_vector(self.local[id.index()]);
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

/// A joint with one child has no spread to read its twist from; when that child is a hinge (a
/// knee under a thigh, an elbow under an upper arm), the child's bend must lie near the hinge's
/// plane, so the joint turns about its bone `axis` by the smallest angle that brings the bend
/// within the hinge's slack (`swing_max_rad` off the plane) on the side its range allows (two-way
/// hinges either side). A bend within the slack needs no turn, so a nearly straight child (whose
/// bend plane is noise) leaves the twist as it was; a bend far beyond it turns the hinge axis
/// nearly onto the bend's. `slack_cos` is the cosine of that threshold (`max(slack, 2°)`), so
/// the common case, a bend within it, costs no trigonometry.
fn twist_for_hinge(
    skeleton: &Skeleton,
    child: JointId,
    positions: &[Vec3],
    axis: Vec3,
    world: Quat,
    slack_cos: f32,
) -> Quat {
    let Some(limit) = skeleton.joint(child).limit else {
        return world;
    };
    let Some(hinge) = limit.hinge else {
        return world;
    };
    let grandchildren = skeleton.children(child);
    if grandchildren.is_empty() {
        return world;
    }
    let origin = positions[child.index()];
    let bone: Vec3 = grandchildren
        .iter()
        .map(|g| positions[g.index()] - origin)
        .sum();
    // The child's bone where it would point unbent, under this joint's rotation.
    let unbent = world * skeleton.bone_axis(child);
    // Within the slack (or bent less than 2°), any bend plane is allowed: the bend angle is at
    // most the threshold `T` exactly when `unbent · bone ≥ cos T · |bone|` (`unbent` is unit).
    let cos_bend_len = unbent.dot(bone);
    if cos_bend_len >= slack_cos * bone.length() {
        return world;
    }
    let normal = unbent.cross(bone);
    let sin_bend = normal.length();
    let bend = sin_bend.atan2(cos_bend_len);
    if bend <= limit.swing_max_rad.max(HINGE_MIN_BEND_RAD) {
        return world;
    }
    let target = normal / sin_bend;
    let current = world * hinge.axis;
    let Some(current) = (current - axis * current.dot(axis)).try_normalize() else {
        return world;
    };
    let mut angle = current.cross(target).dot(axis).atan2(current.dot(target));
    let flip = if hinge.bend_max_rad <= 0.0 {
        true
    } else if hinge.bend_min_rad >= 0.0 {
        false
    } else {
        angle.abs() > std::f32::consts::FRAC_PI_2
    };
    if flip {
        angle -= std::f32::consts::PI.copysign(angle);
    }
    // The bend may lie this far off the hinge axis: its off-plane part stays within the slack.
    let spare = (limit.swing_max_rad / bend).min(1.0).asin();
    let turn = angle - angle.clamp(-spare, spare);
    Quat::from_axis_angle(axis, turn) * world
}

/// Turns `world` about the bone direction `axis` so that its children's spread best matches their
/// positions (eq. 10–11): the turn that minimises the squared distances between the children's
/// offsets off the axis and where they are, `atan2(Σ from × to · axis, Σ from · to)`. Every child
/// counts by its distance off the axis, so the reading moves smoothly as the body deforms (taking
/// the child farthest off the axis alone jumps when two are nearly as far, as a chest's
/// clavicles or a pelvis's hips are).
fn twist_to_spread(
    skeleton: &Skeleton,
    children: &[JointId],
    positions: &[Vec3],
    origin: Vec3,
    axis: Vec3,
    world: Quat,
) -> Quat {
    let perp = |v: Vec3| v - axis * v.dot(axis);
    let (mut sin, mut cos) = (0.0f32, 0.0f32);
    for c in children {
        let from = perp(world * skeleton.joint(*c).rest_offset);
        let to = perp(positions[c.index()] - origin);
        sin += from.cross(to).dot(axis);
        cos += from.dot(to);
    }
    let r_sq = sin * sin + cos * cos;
    if r_sq < 1e-12 {
        return world;
    }
    turn_by(axis, sin, cos, r_sq.sqrt()) * world
}

/// The turn about the unit `axis` by the angle `θ = atan2(sin, cos)`, `r = √(sin² + cos²)`,
/// without trigonometry: `(cos θ/2, sin θ/2 · axis)` is `(r + cos, sin · axis)` normalised (the
/// half-angle formulas), away from a half turn, where that vanishes.
#[inline]
fn turn_by(axis: Vec3, sin: f32, cos: f32, r: f32) -> Quat {
    let w = r + cos;
    if w <= 1e-4 * r {
        return Quat::from_axis_angle(axis, sin.atan2(cos));
    }
    let v = axis * sin;
    Quat::from_xyzw(v.x, v.y, v.z, w).normalize()
}

/// The shortest turn taking the direction of `from` (any length above zero) onto the unit `to`:
/// `(from × to, |from| + from · to)` normalised (the half-way quaternion, without normalising
/// `from` first; within a quarter turn by its length squared, `2 |from| w`, known without the
/// quaternion's dot product); opposite directions take glam's half turn about a perpendicular.
/// `None` when `from` has no direction (zero or not finite).
#[inline]
fn arc_onto(from: Vec3, to: Vec3) -> Option<Quat> {
    let len = from.length();
    if !(len > 0.0 && len.is_finite()) {
        return None;
    }
    let w = len + from.dot(to);
    if w <= 1e-6 * len {
        return Some(Quat::from_rotation_arc(from / len, to));
    }
    let c = from.cross(to);
    if w < len {
        // More than a quarter turn: `w` has lost digits to cancellation.
        return Some(Quat::from_xyzw(c.x, c.y, c.z, w).normalize());
    }
    // |(from × to, w)|² = |from|² − (from·to)² + (|from| + from·to)² = 2 |from| w (unit `to`),
    // with no cancellation within a quarter turn (every swing a round reads).
    let scale = (2.0 * len * w).sqrt().recip();
    let c = c * scale;
    Some(Quat::from_xyzw(c.x, c.y, c.z, w * scale))
}

/// `atan2(sin, cos)` for `sin, cos ≥ 0` (a half-angle of the shorter turn): a series where the
/// tangent `τ` is at most 1/8 (nearly every turn the limit projection gives), truncated past
/// `τ⁷/7`, so the first term left out, `τ⁹/9`, is at most 7e-9 of the angle, below `f32` rounding;
/// else `atan2`.
#[inline]
fn half_angle(sin: f32, cos: f32) -> f32 {
    if sin > 0.125 * cos {
        return sin.atan2(cos);
    }
    let t = sin / cos;
    let t2 = t * t;
    t * (1.0 - t2 * (1.0 / 3.0 - t2 * (1.0 / 5.0 - t2 * (1.0 / 7.0))))
}

// `small_turn`'s series are exact to `f32` rounding for half-angles up to 0.025 rad.
const _: () = assert!(MAX_LIMIT_CORRECTION_RAD <= 0.05);

/// The turn by `angle` (radians, `|angle| ≤ 0.05`) about the unit `axis`, its half-angle `x`'s
/// sine and cosine by the series `x − x³/6` and `1 − x²/2`: the first terms left out, `x⁵/120`
/// and `x⁴/24`, are below 9e-11 and 2e-8 (half an `f32` ulp of 1 is 6e-8).
#[inline]
fn small_turn(axis: Vec3, angle: f32) -> Quat {
    let x = 0.5 * angle;
    let x2 = x * x;
    let sin = x * (1.0 - x2 * (1.0 / 6.0));
    let cos = 1.0 - 0.5 * x2;
    let v = axis * sin;
    Quat::from_xyzw(v.x, v.y, v.z, cos)
}

/// `q` scaled back to unit length when it is already within rounding of it (a product of unit
/// quaternions): one Newton step for `1/|q|`, `q (3 − |q|²)/2`, exact to `O((|q|² − 1)²)`, with
/// no square root or division.
#[inline]
fn renormalize(q: Quat) -> Quat {
    q * (1.5 - 0.5 * q.length_squared())
}

/// A spring's `|D|² / rest²` at `positions`, `scale` its `1/rest²`.
#[inline]
fn ratio_sq(positions: &[Vec3], s: &Spring, scale: f32) -> f32 {
    positions[s.a.index()].distance_squared(positions[s.b.index()]) * scale
}

/// Whether `ratio` is above `limit` or NaN (a body torn to NaN is never within a stretch).
#[inline]
fn above(ratio: f32, limit: f32) -> bool {
    ratio > limit || ratio.is_nan()
}

/// The largest `|D|² / rest²` over `springs` at `positions` (`inverse_rest_sq` their `1/rest²`),
/// or `Err(k)` with the first spring `k` whose ratio is above `limit_sq` or NaN. Springs go four
/// at a time, a running largest for each of the four and one test of all four, so the scan needs
/// no square root and branches once a group.
fn largest_ratio_sq(
    springs: &[Spring],
    inverse_rest_sq: &[f32],
    positions: &[Vec3],
    limit_sq: f32,
) -> Result<f32, usize> {
    let ratio = |s: &Spring, scale: f32| ratio_sq(positions, s, scale);
    let over = |r: f32| above(r, limit_sq);
    let mut largest = [0.0f32; 4];
    let fours = springs.chunks_exact(4);
    let scales = inverse_rest_sq.chunks_exact(4);
    let (rest, rest_scales) = (fours.remainder(), scales.remainder());
    for (group, (four, four_scales)) in fours.zip(scales).enumerate() {
        let r: [f32; 4] = std::array::from_fn(|k| ratio(&four[k], four_scales[k]));
        if over(r[0]) | over(r[1]) | over(r[2]) | over(r[3]) {
            let k = r.iter().position(|&r| over(r)).unwrap_or(0);
            return Err(4 * group + k);
        }
        for k in 0..4 {
            largest[k] = largest[k].max(r[k]);
        }
    }
    for (k, (s, &scale)) in rest.iter().zip(rest_scales).enumerate() {
        let r = ratio(s, scale);
        if over(r) {
            return Err(springs.len() - rest.len() + k);
        }
        largest[0] = largest[0].max(r);
    }
    Ok(largest[0].max(largest[1]).max(largest[2].max(largest[3])))
}

/// `springs` reordered so that springs sharing no joint come side by side, with the same
/// arithmetic: a Gauss–Seidel round's result depends only on the order in which each joint's
/// springs act on it, so every two springs that share a joint keep their order, and the rest are
/// grouped by their depth in that order (a spring's level is one more than the latest level among
/// the springs before it at either end). Springs of one level share no joint, so the CPU overlaps
/// their square roots and divisions instead of waiting for each spring's move before the next
/// (built joint by joint, each joint's springs formed one chain through its position). Rounds
/// give bit-identical positions to the joint-by-joint order (a test checks it).
fn schedule_independent(n: usize, springs: Vec<Spring>) -> Vec<Spring> {
    let mut joint_level = vec![0u32; n];
    let mut levelled: Vec<(u32, Spring)> = springs
        .into_iter()
        .map(|s| {
            let (a, b) = (s.a.index(), s.b.index());
            let level = joint_level[a].max(joint_level[b]) + 1;
            joint_level[a] = level;
            joint_level[b] = level;
            (level, s)
        })
        .collect();
    // Stable: within a level the springs keep the order they were built in.
    levelled.sort_by_key(|&(level, _)| level);
    levelled.into_iter().map(|(_, s)| s).collect()
}

/// All-pairs shortest paths (Floyd–Warshall) over the springs, each `(1 + d_max) · rest` long.
fn spring_reach(n: usize, springs: &[Spring], d_max: f32) -> Vec<f32> {
    let mut d = vec![f32::INFINITY; n * n];
    for i in 0..n {
        d[i * n + i] = 0.0;
    }
    for s in springs {
        let (a, b) = (s.a.index(), s.b.index());
        let len = (1.0 + d_max) * s.rest_m;
        d[a * n + b] = d[a * n + b].min(len);
        d[b * n + a] = d[b * n + a].min(len);
    }
    for k in 0..n {
        for i in 0..n {
            let dik = d[i * n + k];
            if dik.is_infinite() {
                continue;
            }
            for j in 0..n {
                let via = dik + d[k * n + j];
                if via < d[i * n + j] {
                    d[i * n + j] = via;
                }
            }
        }
    }
    d
}

/// The largest `s ∈ [0, 1]` with `from + s·(to − from)` inside the sphere of `radius` around
/// `centre` for all of `[0, s]` (0 when `from` is already outside and moving further out).
fn segment_inside_sphere(from: Vec3, to: Vec3, centre: Vec3, radius: f32) -> f32 {
    if to.distance(centre) <= radius {
        return 1.0;
    }
    let d = to - from;
    let f = from - centre;
    let a = d.dot(d);
    if a < 1e-12 {
        return 1.0;
    }
    let b = 2.0 * f.dot(d);
    let c = f.dot(f) - radius * radius;
    if c > 0.0 {
        // Already outside: allow only moves that come back in.
        return if b < 0.0 { 1.0 } else { 0.0 };
    }
    let disc = (b * b - 4.0 * a * c).max(0.0);
    ((-b + disc.sqrt()) / (2.0 * a)).clamp(0.0, 1.0)
}

/// The paper's elongation: the largest stretch `(length − rest) / rest` of `springs` at
/// `positions`, 0 when none is stretched (compression is how joints bend, so it is not counted);
/// NaN if any length is NaN.
pub fn max_elongation(springs: &[Spring], positions: &[Vec3]) -> f32 {
    max_over(springs, positions, |len, rest| (len - rest) / rest)
}

/// The largest `|length − rest| / rest` of `springs` at `positions`, stretched or compressed
/// (NaN if any length is NaN).
pub fn max_deviation(springs: &[Spring], positions: &[Vec3]) -> f32 {
    max_over(springs, positions, |len, rest| (len - rest).abs() / rest)
}

fn max_over(springs: &[Spring], positions: &[Vec3], measure: impl Fn(f32, f32) -> f32) -> f32 {
    springs
        .iter()
        .map(|s| {
            measure(
                positions[s.a.index()].distance(positions[s.b.index()]),
                s.rest_m,
            )
        })
        // NaN wins, so a diverged body never reads as relaxed.
        .fold(
            0.0,
            |worst, e| if e.is_nan() || e > worst { e } else { worst },
        )
}

/// A frame that moves no joint more than this (metres) counts as settled: 50 µm, a 50th of a
/// pixel for a body filling a 1080-pixel-high view.
pub const SETTLED_MOVE_M: f32 = 5e-5;

/// Solves a drag as if the mouse rested on the targets: frames of the spring model until no spring
/// is more than `d_max` off and nothing moves more than [`SETTLED_MOVE_M`] in a frame, or
/// `max_frames`.
/// Returns the frames run and the last report.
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
