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
//! body can follow.
//!
//! Solvers ([`SpringSolver`]): the paper's Jacobi sum reproduces its `h = 1` vibration with 1-hop
//! springs but diverges once 2- and 3-hop springs are added, so the default projects springs one
//! after another (Gauss–Seidel: both ends free move `h·ΔX` each, a lone free end `2h·ΔX`).

use glam::{Quat, Vec3};

use crate::pose::Pose;
use crate::skeleton::limits::rotation_vector;
use crate::skeleton::{JointId, Skeleton};

/// How far outside its range (radians) a joint may read while the spring model still counts the
/// pose as within limits.
pub const LIMIT_TOLERANCE_RAD: f32 = 0.01;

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
    // Scratch, sized once.
    saved: Vec<Vec3>,
    best: Vec<Vec3>,
    sums: Vec<Vec3>,
    counts: Vec<u32>,
    pin_targets: Vec<(JointId, Vec3, Vec3)>,
    // Rotation state for the conversion back to rotations and for limits.
    base: Pose,
    world: Vec<Quat>,
    local: Vec<Quat>,
}

impl SpringModel {
    /// Starts an interaction on `skeleton` posed as `pose`: springs get their rest lengths from the
    /// pose's joint positions.
    pub fn new(skeleton: &Skeleton, pose: &Pose, settings: SpringSettings) -> Self {
        let n = skeleton.len();
        let positions = skeleton.positions(pose);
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
        let mut counts = vec![0u32; n];
        for s in &springs {
            counts[s.a.index()] += 1;
            counts[s.b.index()] += 1;
        }
        Self {
            settings,
            springs,
            positions: positions.clone(),
            fixed: vec![false; n],
            pinned: vec![false; n],
            saved: positions.clone(),
            best: positions,
            sums: vec![Vec3::ZERO; n],
            counts,
            pin_targets: Vec::with_capacity(n),
            base: pose.clone(),
            world: vec![Quat::IDENTITY; n],
            local: vec![Quat::IDENTITY; n],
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
        max_elongation(&self.springs, &self.positions)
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
                self.pin_targets
                    .push((joint, self.positions[joint.index()], target));
            }
        }
        let d_max = self.settings.max_elongation;
        let start_elongation = max_elongation(&self.springs, &self.saved);
        let mut rounds = self.relax_toward(skeleton, 1.0);
        let mut reached = 1.0;
        if self.settings.reach_limit && !self.pin_targets.is_empty() && !self.feasible(skeleton, d_max * 1.0001) {
            // Out of reach this frame: find how far along the line the body can follow.
            let (mut lo, mut hi) = (0.0f32, 1.0f32);
            let mut best_found = false;
            for _ in 0..8 {
                let mid = 0.5 * (lo + hi);
                self.positions.copy_from_slice(&self.saved);
                rounds += self.relax_toward(skeleton, mid);
                if self.feasible(skeleton, d_max) {
                    lo = mid;
                    self.best.copy_from_slice(&self.positions);
                    best_found = true;
                } else {
                    hi = mid;
                }
            }
            if best_found {
                self.positions.copy_from_slice(&self.best);
                reached = lo;
            } else {
                // No step is safe yet: hold the pins and let the body relax towards them, unless
                // that too would stretch it further.
                self.positions.copy_from_slice(&self.saved);
                rounds += self.relax_toward(skeleton, 0.0);
                if !self.feasible(skeleton, start_elongation.max(d_max)) {
                    self.positions.copy_from_slice(&self.saved);
                }
                reached = 0.0;
            }
        }
        let max_move_m = self
            .positions
            .iter()
            .zip(&self.saved)
            .map(|(a, b)| a.distance(*b))
            .fold(0.0, f32::max);
        DragReport {
            rounds,
            reached_fraction: reached,
            max_elongation: self.max_elongation(),
            max_move_m,
        }
    }

    /// Whether the body holds together: no spring stretched beyond `max_stretch`, and (with limits
    /// on) no joint more than [`LIMIT_TOLERANCE_RAD`] outside its range — which happens when a pinned
    /// joint sits where its parent cannot turn to.
    fn feasible(&mut self, skeleton: &Skeleton, max_stretch: f32) -> bool {
        if self.max_elongation() > max_stretch {
            return false;
        }
        if !self.settings.limits {
            return true;
        }
        self.solve_rotations(skeleton);
        skeleton.ids().all(|id| match skeleton.joint(id).limit {
            Some(limit) => limit.allows(
                skeleton.bone_axis(id),
                rotation_vector(self.local[id.index()]),
                LIMIT_TOLERANCE_RAD,
            ),
            None => true,
        })
    }

    /// Places pins at `fraction` of the way to their targets and relaxes: one round, then more
    /// while a spring is over `d_max`, at most `N` more. Returns the rounds run.
    fn relax_toward(&mut self, skeleton: &Skeleton, fraction: f32) -> u32 {
        self.predict(fraction);
        for &(joint, from, to) in &self.pin_targets {
            self.positions[joint.index()] = from.lerp(to, fraction);
        }
        let mut rounds = 0;
        loop {
            let worst = self.round();
            if self.settings.limits {
                self.project_limits(skeleton);
            }
            rounds += 1;
            let worst = if self.settings.limits {
                self.max_elongation()
            } else {
                worst
            };
            if worst <= self.settings.max_elongation || rounds > self.settings.elongation_rounds {
                return rounds;
            }
        }
    }

    /// The first guess before relaxing: when nothing is fixed and every dragged joint moves by the
    /// same vector, the springs' equilibrium is the whole body moved by it, so free joints start
    /// there. Any other drag starts from where the body was (the springs carry it from the pins).
    fn predict(&mut self, fraction: f32) {
        let Some(&(_, from0, to0)) = self.pin_targets.first() else {
            return;
        };
        let shift = to0 - from0;
        let uniform = self
            .pin_targets
            .iter()
            .all(|&(_, from, to)| ((to - from) - shift).length() <= 1e-7);
        if !uniform || self.fixed.iter().any(|f| *f) {
            return;
        }
        for (p, pinned) in self.positions.iter_mut().zip(&self.pinned) {
            if !pinned {
                *p += shift * fraction;
            }
        }
    }

    /// One round over every spring; returns the largest relative elongation seen before moving.
    fn round(&mut self) -> f32 {
        let h = self.settings.step;
        let mut worst = 0.0f32;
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
                    worst = worst.max(ext / s.rest_m);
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
                    worst = worst.max(ext / s.rest_m);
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
        worst
    }

    /// Projects every joint's local rotation (read off the positions) onto its limit, turning the
    /// free joints of a violating joint's subtree back into range.
    fn project_limits(&mut self, skeleton: &Skeleton) {
        self.solve_rotations(skeleton);
        for id in skeleton.ids() {
            let i = id.index();
            let Some(limit) = skeleton.joint(id).limit else {
                continue;
            };
            let axis = skeleton.bone_axis(id);
            let r = rotation_vector(self.local[i]);
            let allowed = limit.project(axis, r);
            if allowed == r {
                continue;
            }
            let parent_world = skeleton
                .parent(id)
                .map_or(Quat::IDENTITY, |p| self.world[p.index()]);
            let new_local = Quat::from_scaled_axis(allowed);
            let new_world = parent_world * new_local;
            let correction = new_world * self.world[i].inverse();
            let pivot = self.positions[i];
            // Rotate the subtree (descendants follow parents-first, so a contiguous scan from `i`
            // over joints deeper than `i` until the depth falls back covers it).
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
            self.world[i] = new_world;
            self.local[i] = new_local;
        }
    }

    /// Reads local rotations off the current positions (eq. 9–11), top-down: each joint's swing
    /// turns its rest bone (under the parent's new rotation and its own old twist) onto the new bone
    /// direction; joints with two or more children also take the twist that best matches their
    /// spread; leaves keep their rotation.
    fn solve_rotations(&mut self, skeleton: &Skeleton) {
        for id in skeleton.ids() {
            let i = id.index();
            let parent_world = skeleton
                .parent(id)
                .map_or(Quat::IDENTITY, |p| self.world[p.index()]);
            let old_local = Quat::from_scaled_axis(self.base.rotations[i]);
            let mut world = parent_world * old_local;
            let children = skeleton.children(id);
            if !children.is_empty() {
                let p = self.positions[i];
                let mut rest_dir = Vec3::ZERO;
                let mut new_dir = Vec3::ZERO;
                for c in children {
                    rest_dir += world * skeleton.joint(*c).rest_offset;
                    new_dir += self.positions[c.index()] - p;
                }
                if rest_dir.length_squared() < 1e-12 || new_dir.length_squared() < 1e-12 {
                    let c = children[0];
                    rest_dir = world * skeleton.joint(c).rest_offset;
                    new_dir = self.positions[c.index()] - p;
                }
                if let (Some(u), Some(v)) = (rest_dir.try_normalize(), new_dir.try_normalize()) {
                    world = Quat::from_rotation_arc(u, v) * world;
                    if children.len() >= 2 {
                        world = twist_to_spread(skeleton, children, &self.positions, p, v, world);
                    }
                }
            }
            self.world[i] = world.normalize();
            self.local[i] = (parent_world.inverse() * self.world[i]).normalize();
        }
    }

    /// The pose the current positions describe: local rotations read off the positions, and the
    /// root translated to where the root joint is.
    pub fn to_pose(&mut self, skeleton: &Skeleton) -> Pose {
        self.solve_rotations(skeleton);
        Pose {
            root_translation: self.positions[0] - skeleton.joint(skeleton.root()).rest_offset,
            rotations: self.local.iter().map(|q| rotation_vector(*q)).collect(),
        }
    }
}

/// Turns `world` about the bone direction `axis` so that its children's spread best matches their
/// positions: the child farthest off the axis sets the angle (eq. 10–11).
fn twist_to_spread(
    skeleton: &Skeleton,
    children: &[JointId],
    positions: &[Vec3],
    origin: Vec3,
    axis: Vec3,
    world: Quat,
) -> Quat {
    let perp = |v: Vec3| v - axis * v.dot(axis);
    let mut best = None;
    let mut best_len = 1e-6;
    for c in children {
        let from = perp(world * skeleton.joint(*c).rest_offset);
        let to = perp(positions[c.index()] - origin);
        let len = from.length().min(to.length());
        if len > best_len {
            best_len = len;
            best = Some((from, to));
        }
    }
    let Some((from, to)) = best else {
        return world;
    };
    let angle = from.cross(to).dot(axis).atan2(from.dot(to));
    Quat::from_axis_angle(axis, angle) * world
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
        .map(|s| measure(positions[s.a.index()].distance(positions[s.b.index()]), s.rest_m))
        // NaN wins, so a diverged body never reads as relaxed.
        .fold(0.0, |worst, e| if e.is_nan() || e > worst { e } else { worst })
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
