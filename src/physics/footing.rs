//! Footing: a dancer stood on its feet. [`Footing::place`] takes the body as the elastic model posed
//! it and a [`Stance`] (where each foot is, where the body stands and faces, how much it dips or
//! rises) and gives the root's position and rotation and every leg's joint rotations, solved by
//! leg IK ([`super::legs`]); the upper body keeps its elastic rotations.
//!
//! Touch this to change how the body rides over its feet. The rules:
//!
//! * **Facing.** The root's world rotation is the stance's yaw times the root's own (elastic)
//!   rotation, so the whole dancer turns and its own sway and tilt ride on top.
//! * **Over the support.** The root stands where it stands at rest relative to the stance centre,
//!   turned with the yaw (the human's hips over the centre of its feet, the dog's pelvis behind it).
//! * **Height.** The root goes where the posed body stands on its lowest contact (so a crouch
//!   posture lowers it) plus the stance's lift, but never higher than lets every foot reach its
//!   target with the knee bent at least [`FootingSettings::knee_margin_rad`] (a soft knee, never
//!   locked straight). The heights meet in a soft minimum over [`FootingSettings::softness_m`], so
//!   the root's height is smooth as the limiting leg changes; the soft minimum is never above the
//!   true one, so a planted foot is always within reach.
//! * **Legs.** Each leg is solved for its foot's target from the hip's new place; the joints of
//!   the legs are the only rotations replaced.
//!
//! Without legs (a plant) the body is left where it stands. Nothing allocates after
//! [`Footing::new`]; a placement is a few square roots and exponentials and one solve per leg.

use glam::{Mat3, Quat, Vec2, Vec3};

use super::legs::{FootTarget, Leg, LegReport};
use crate::pose::Pose;
use crate::skeleton::limits::rotation_vector;
use crate::skeleton::{JointId, Skeleton};

/// How footing places a body. Defaults suit every built-in model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FootingSettings {
    /// Height of the floor, metres.
    pub floor_y_m: f32,
    /// Least knee bend a foot's reach allows, radians: a locked knee is where leg IK turns jumpy
    /// (a millimetre of height is degrees of knee), so the body stands with soft knees. 0.15 rad
    /// (9°) lowers the human's hips by 2.3 mm.
    pub knee_margin_rad: f32,
    /// Width of the soft minimum between the posed height and the legs' reach, metres.
    pub softness_m: f32,
}

impl Default for FootingSettings {
    /// Floor at `y = 0`, knees bent at least 0.15 rad, heights blended over 2 mm.
    fn default() -> Self {
        Self {
            floor_y_m: 0.0,
            knee_margin_rad: 0.15,
            softness_m: 0.002,
        }
    }
}

/// One foot's place in a [`Stance`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FootState {
    /// Where the foot joint goes and how it is turned.
    pub target: FootTarget,
    /// Whether the foot stands on the floor (a swing or a hop is not planted).
    pub planted: bool,
}

/// Where a dancer's feet and body are at one instant: what a floor plan gives the footing.
#[derive(Clone, Debug, PartialEq)]
pub struct Stance {
    /// The body's centre over the floor (`x`, `z`), metres: where the stance centre of the rest
    /// pose has moved to.
    pub centre: Vec2,
    /// Facing, radians about +Y (0: facing +Z; positive turns towards +X, the dancer's left).
    pub yaw_rad: f32,
    /// Height added to the posed body: a knee flex (negative) or a hop's rise (positive), metres.
    pub lift_m: f32,
    /// One per leg, in the footing's leg order.
    pub feet: Vec<FootState>,
}

impl Stance {
    /// The rest stance of `footing`: centred where the rest pose stands, facing +Z, feet at home.
    pub fn rest(footing: &Footing) -> Self {
        Self {
            centre: footing.rest_centre(),
            yaw_rad: 0.0,
            lift_m: 0.0,
            feet: footing
                .legs()
                .iter()
                .map(|l| FootState {
                    target: FootTarget {
                        position: l.home(),
                        rotation: Quat::IDENTITY,
                    },
                    planted: true,
                })
                .collect(),
        }
    }
}

/// What [`Footing::place`] gives: the root's world position and rotation, and the legs' local
/// rotations.
#[derive(Clone, Debug, PartialEq)]
pub struct Placement {
    /// World position of the root joint, metres.
    pub root_position: Vec3,
    /// World rotation of the root joint (its local rotation: the root has no parent).
    pub root_rotation: Quat,
    /// Local rotations indexed by joint; only the legs' joints are written.
    pub locals: Vec<Quat>,
    /// How each leg's solve went, in the footing's leg order.
    pub reports: Vec<LegReport>,
}

/// Places one body on its feet; built once per skeleton.
#[derive(Clone, Debug)]
pub struct Footing {
    settings: FootingSettings,
    legs: Vec<Leg>,
    /// Each leg's reach with a soft knee, metres.
    reach_m: Vec<f32>,
    /// Each leg's shortest hip-to-shin-end span with a soft knee, metres.
    fold_m: Vec<f32>,
    /// Each leg's hip's rest offset from the root, metres.
    hip_rest: Vec<Vec3>,
    /// Each leg's hip's parent.
    hip_parents: Vec<usize>,
    /// Whether footing owns a joint's rotation (a leg joint).
    owned: Vec<bool>,
    contacts: Vec<JointId>,
    root_rest: Vec3,
    centre_rest: Vec2,
}

impl Footing {
    /// Footing for `skeleton` standing on `legs` (none: a plant, left where it stands).
    pub fn new(skeleton: &Skeleton, legs: Vec<Leg>, settings: FootingSettings) -> Self {
        let mut owned = vec![false; skeleton.len()];
        for leg in &legs {
            for j in leg.chain().iter().chain(leg.below()) {
                owned[j.index()] = true;
            }
        }
        let reach_m = legs
            .iter()
            .map(|l| l.reach_m(settings.knee_margin_rad))
            .collect();
        let fold_m = legs
            .iter()
            .map(|l| l.fold_m(settings.knee_margin_rad))
            .collect();
        let rest = skeleton.rest_positions();
        let hip_rest = legs
            .iter()
            .map(|l| rest[l.hip().index()] - rest[0])
            .collect();
        let hip_parents = legs
            .iter()
            .map(|l| skeleton.parent(l.hip()).map_or(0, JointId::index))
            .collect();
        let centre_rest = if legs.is_empty() {
            xz(skeleton.rest_positions()[0])
        } else {
            legs.iter().map(|l| xz(l.home())).sum::<Vec2>() / legs.len() as f32
        };
        Self {
            settings,
            legs,
            reach_m,
            fold_m,
            hip_rest,
            hip_parents,
            owned,
            contacts: skeleton.contacts().collect(),
            root_rest: skeleton.rest_positions()[0],
            centre_rest,
        }
    }

    /// The settings in force.
    pub fn settings(&self) -> &FootingSettings {
        &self.settings
    }

    /// The contact joints (every joint that may touch the floor).
    pub fn contacts(&self) -> &[JointId] {
        &self.contacts
    }

    /// The legs, in the order a [`Stance`] lists their feet.
    pub fn legs(&self) -> &[Leg] {
        &self.legs
    }

    /// The centre of the feet at rest (`x`, `z`), metres: the point [`Stance::centre`] moves.
    pub fn rest_centre(&self) -> Vec2 {
        self.centre_rest
    }

    /// Whether footing sets `joint`'s rotation (it belongs to a leg).
    pub fn owns(&self, joint: usize) -> bool {
        self.owned[joint]
    }

    /// A placement buffer for this footing's skeleton of `joint_count` joints.
    pub fn placement(&self, joint_count: usize) -> Placement {
        Placement {
            root_position: self.root_rest,
            root_rotation: Quat::IDENTITY,
            locals: vec![Quat::IDENTITY; joint_count],
            reports: vec![LegReport::default(); self.legs.len()],
        }
    }

    /// Places the body: `positions` and `world` are its forward kinematics as the elastic model
    /// posed it (any root translation), `stance` where it stands. Writes `out`. Allocates nothing.
    pub fn place(&self, positions: &[Vec3], world: &[Quat], stance: &Stance, out: &mut Placement) {
        let s = self.settings;
        let turn = Quat::from_rotation_y(stance.yaw_rad);
        let posed_root = positions[0];
        if self.legs.is_empty() {
            out.root_rotation = (turn * world[0]).normalize();
            out.root_position = posed_root;
            return;
        }
        let offset = turn
            * Vec3::new(
                self.root_rest.x - self.centre_rest.x,
                0.0,
                self.root_rest.z - self.centre_rest.y,
            );
        let root_xz = Vec2::new(stance.centre.x + offset.x, stance.centre.y + offset.z);
        let softness = s.softness_m.max(1e-6);

        // Level the body as far as its feet need: the posed body turned about its root, first
        // so far that every foot is within the legs' spans, then, should a joint's limit still
        // keep a planted foot off its target, further.
        let margin = 2.0 * softness * ((self.legs.len() + 1) as f32).ln();
        let (start, full) = self.levelling(positions, world[0], turn, root_xz, stance, margin);
        let level0 = Quat::IDENTITY.slerp(full, start);
        let miss0 = self.place_level(positions, world, stance, turn, root_xz, level0, out);
        let goal = 0.5 * LIMIT_MISS_M;
        if miss0 <= LIMIT_MISS_M || start >= 1.0 {
            return;
        }
        let full = if start > 0.0 {
            full
        } else {
            self.hips_level(positions, world[0])
        };
        let at = |k: f32| Quat::IDENTITY.slerp(full, k);
        let miss1 = self.place_level(positions, world, stance, turn, root_xz, full, out);
        if miss1 > goal {
            // Levelling cannot bring every foot home: keep whichever misses less.
            if miss1 >= miss0 {
                self.place_level(positions, world, stance, turn, root_xz, level0, out);
            }
            return;
        }
        let k = illinois(start, miss0 - goal, 1.0, miss1 - goal, |k| {
            self.place_level(positions, world, stance, turn, root_xz, at(k), out) - goal
        });
        self.place_level(positions, world, stance, turn, root_xz, at(k), out);
    }

    /// [`Footing::place`] with the posed body turned by `level` about its root: writes `out` and
    /// returns the worst miss of a foot, metres.
    #[allow(clippy::too_many_arguments)]
    fn place_level(
        &self,
        positions: &[Vec3],
        world: &[Quat],
        stance: &Stance,
        turn: Quat,
        root_xz: Vec2,
        level: Quat,
        out: &mut Placement,
    ) -> f32 {
        let s = self.settings;
        let softness = s.softness_m.max(1e-6);
        let posed_root = positions[0];
        let body = turn * level;
        out.root_rotation = (body * world[0]).normalize();

        // The posed body's own height: its lowest contact on the floor (a soft lowest point that
        // is the lowest exactly when several contacts lie level, as a flat sole's do).
        let lowest = soft_lowest(
            self.contacts
                .iter()
                .map(|c| (level * (positions[c.index()] - posed_root)).y),
            softness,
        );
        let posed_y = s.floor_y_m - lowest + stance.lift_m;

        // Within every leg's soft reach and above its soft fold.
        let bounds = |i: usize| self.height_bounds(i, positions, body, root_xz, stance);
        let highest = soft_min(
            std::iter::once(posed_y).chain((0..self.legs.len()).map(|i| bounds(i).1)),
            softness,
        );
        // Reach comes first: a fold bound above a reach bound gives way to it.
        let (lowest_allowed, highest_allowed) = (0..self.legs.len())
            .map(bounds)
            .fold((f32::NEG_INFINITY, f32::INFINITY), |(lo, hi), (l, h)| {
                (lo.max(l), hi.min(h))
            });
        let root_y = highest.max(lowest_allowed.min(highest_allowed));
        let root = Vec3::new(root_xz.x, root_y, root_xz.y);
        out.root_position = root;

        let mut miss = 0.0f32;
        for (i, leg) in self.legs.iter().enumerate() {
            let hip = root + body * (positions[leg.hip().index()] - posed_root);
            let parent_world = body * world[self.hip_parents[i]];
            out.reports[i] = leg.solve(parent_world, hip, &stance.feet[i].target, &mut out.locals);
            miss = miss.max(out.reports[i].error_m);
        }
        miss
    }

    /// The lowest and highest root heights at which leg `i` reaches its target with a soft knee
    /// (neither locked straight nor folded shut, the hip above the end of the shin), the posed
    /// body turned by `body` about its root standing over `root_xz`. Out of reach across the floor,
    /// the highest is below the lowest by how far.
    fn height_bounds(
        &self,
        i: usize,
        positions: &[Vec3],
        body: Quat,
        root_xz: Vec2,
        stance: &Stance,
    ) -> (f32, f32) {
        let leg = &self.legs[i];
        let hip = body * (positions[leg.hip().index()] - positions[0]);
        let end = leg.end_target(&stance.feet[i].target);
        let across = Vec2::new(end.x - (root_xz.x + hip.x), end.z - (root_xz.y + hip.z)).length();
        let (reach, fold) = (self.reach_m[i], self.fold_m[i]);
        let base = end.y - hip.y;
        let rise = if across < reach {
            (reach * reach - across * across).sqrt()
        } else {
            reach - across
        };
        let drop = (fold * fold - across * across).max(0.0).sqrt();
        (base + drop, base + rise)
    }

    /// How far the body's heights leave room for every leg, turned by `body`: the lowest highest
    /// root height less the highest lowest, metres (negative: no height reaches every foot).
    fn room(&self, positions: &[Vec3], body: Quat, root_xz: Vec2, stance: &Stance) -> f32 {
        let (mut lo, mut hi) = (f32::NEG_INFINITY, f32::INFINITY);
        for i in 0..self.legs.len() {
            let (l, h) = self.height_bounds(i, positions, body, root_xz, stance);
            lo = lo.max(l);
            hi = hi.min(h);
        }
        hi - lo
    }

    /// How far to level the posed body for every foot to be within its leg's span: the least
    /// part `k` of the way to levelling the hips' tilt (see the module docs) that leaves
    /// `margin_m` of room (0 when the pose leaves it), and the levelling turn itself.
    fn levelling(
        &self,
        positions: &[Vec3],
        root_world: Quat,
        turn: Quat,
        root_xz: Vec2,
        stance: &Stance,
        margin_m: f32,
    ) -> (f32, Quat) {
        let room0 = self.room(positions, turn, root_xz, stance) - margin_m;
        if room0 >= 0.0 {
            return (0.0, Quat::IDENTITY);
        }
        let full = self.hips_level(positions, root_world);
        let room_at = |k: f32| {
            let level = Quat::IDENTITY.slerp(full, k);
            margin_m - self.room(positions, turn * level, root_xz, stance)
        };
        let room1 = room_at(1.0);
        if room1 >= 0.0 {
            // Levelling leaves too little room too: level fully only where that helps.
            let k = if room1 < -room0 { 1.0 } else { 0.0 };
            return (k, full);
        }
        (illinois(0.0, -room0, 1.0, room1, room_at), full)
    }

    /// The tilt that brings the posed hips back level: the rotation that best turns the hips'
    /// rest offsets from the root onto their posed ones, `root_world` (the posed root's rotation,
    /// lightly weighted) settling any turn the hips leave free (two hips turn freely about the
    /// line through them); the turn that takes that rotation's up axis back to up.
    fn hips_level(&self, positions: &[Vec3], root_world: Quat) -> Quat {
        let root = positions[0];
        let mut m = Mat3::ZERO;
        let mut spread = 0.0f32;
        for (leg, rest) in self.legs.iter().zip(&self.hip_rest) {
            let posed = positions[leg.hip().index()] - root;
            m += outer(posed, *rest);
            spread += rest.length_squared();
        }
        m += Mat3::from_quat(root_world) * (ROOT_HINT_WEIGHT * spread.max(1e-6));
        let up = fit_rotation(m).map_or(root_world * Vec3::Y, |r| r * Vec3::Y);
        Quat::from_rotation_arc(up.normalize(), Vec3::Y)
    }

    /// World positions and rotations of every joint of `skeleton` once placed: the root and the
    /// legs from `placement`, every other joint's local rotation from `elastic`. Allocates nothing.
    pub fn forward_kinematics(
        &self,
        skeleton: &Skeleton,
        elastic: impl Fn(usize) -> Quat,
        placement: &Placement,
        positions: &mut [Vec3],
        world: &mut [Quat],
    ) {
        let root_translation = placement.root_position - skeleton.joint(JointId(0)).rest_offset;
        skeleton.forward_kinematics_with(
            |i| {
                if i == 0 {
                    placement.root_rotation
                } else if self.owned[i] {
                    placement.locals[i]
                } else {
                    elastic(i)
                }
            },
            root_translation,
            positions,
            world,
        );
    }

    /// Writes the placement into `pose` (the elastic pose): the root's rotation and translation
    /// and the legs' rotations, as rotation vectors.
    pub fn write_pose(&self, skeleton: &Skeleton, placement: &Placement, pose: &mut Pose) {
        pose.root_translation = placement.root_position - skeleton.joint(JointId(0)).rest_offset;
        pose.rotations[0] = rotation_vector(placement.root_rotation);
        for (j, owned) in self.owned.iter().enumerate() {
            if *owned {
                pose.rotations[j] = rotation_vector(placement.locals[j]);
            }
        }
    }
}

/// Most regula falsi steps [`Footing::place`] takes to find how far to level the body.
const LEVEL_ITERATIONS: usize = 12;

/// A planted foot a joint's limit keeps further than this from its target levels the body
/// further, metres.
const LIMIT_MISS_M: f32 = 5e-4;

/// The `x` in `[a, b]` where `f` crosses zero, by Illinois regula falsi: `f(a) = fa > 0` and
/// `f(b) = fb ≤ 0` (the end where `f` is not above zero is returned, so the answer keeps
/// `f ≤ 0` where `f` is continuous).
fn illinois(a: f32, fa: f32, b: f32, fb: f32, mut f: impl FnMut(f32) -> f32) -> f32 {
    let (mut a, mut fa, mut b, mut fb) = (a, fa, b, fb);
    let mut side = 0i8;
    for _ in 0..LEVEL_ITERATIONS {
        let x = if fa != fb {
            (a * fb - b * fa) / (fb - fa)
        } else {
            0.5 * (a + b)
        };
        let fx = f(x);
        if fx <= 0.0 {
            (b, fb) = (x, fx);
            if side == 1 {
                fa *= 0.5;
            }
            side = 1;
        } else {
            (a, fa) = (x, fx);
            if side == -1 {
                fb *= 0.5;
            }
            side = -1;
        }
        if fb > -1e-5 || b - a < 1e-5 {
            break;
        }
    }
    b
}

/// Weight of the posed root's rotation against the hips' spread when fitting the hips' turn.
const ROOT_HINT_WEIGHT: f32 = 1e-3;

/// `a bᵀ`.
fn outer(a: Vec3, b: Vec3) -> Mat3 {
    Mat3::from_cols(a * b.x, a * b.y, a * b.z)
}

/// The rotation nearest `m` (its orthogonal polar factor, by Newton's iteration), or `None` when
/// `m` is singular or a reflection.
fn fit_rotation(m: Mat3) -> Option<Quat> {
    if m.determinant() <= 1e-12 {
        return None;
    }
    let mut x = m;
    for _ in 0..POLAR_ITERATIONS {
        let next = (x + x.inverse().transpose()) * 0.5;
        let done = (next - x).abs_diff_eq(Mat3::ZERO, 1e-6);
        x = next;
        if done {
            break;
        }
    }
    x.is_finite().then(|| Quat::from_mat3(&x).normalize())
}

/// Most Newton steps [`fit_rotation`] takes.
const POLAR_ITERATIONS: usize = 12;

/// `min − σ ln Σ exp(−(x − min)/σ)`: smooth, never above the minimum, at most `σ ln n` below it.
fn soft_min(values: impl Iterator<Item = f32> + Clone, softness: f32) -> f32 {
    let m = values.clone().fold(f32::INFINITY, f32::min);
    if !m.is_finite() {
        return m;
    }
    let sum: f32 = values.map(|v| (-(v - m) / softness).exp()).sum();
    m - softness * sum.ln()
}

/// The mean of `values` weighted by `exp(−(x − min)/σ)`: the minimum when one value is clearly
/// lowest or several are level with it, and smooth as the lowest changes (as grounding does).
fn soft_lowest(values: impl Iterator<Item = f32> + Clone, softness: f32) -> f32 {
    let m = values.clone().fold(f32::INFINITY, f32::min);
    if !m.is_finite() {
        return m;
    }
    let (mut sum_w, mut sum_wy) = (0.0f32, 0.0f32);
    for v in values {
        let w = (-(v - m) / softness).exp();
        sum_w += w;
        sum_wy += w * (v - m);
    }
    m + sum_wy / sum_w
}

fn xz(v: Vec3) -> Vec2 {
    Vec2::new(v.x, v.z)
}

#[cfg(test)]
mod tests;
