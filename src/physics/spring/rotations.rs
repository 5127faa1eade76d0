//! Reading local rotations off the spring model's joint positions (paper eq. 9–11): each bone
//! swung onto its new direction, then twisted to the least-squares fit of its children's spread,
//! or, above a hinge, by the least turn that brings the hinge's bend within its slack.
//!
//! Touch this to change how a dragged body's positions become a pose. The quaternion helpers at
//! the end replace trigonometry with half-angle formulas; each has a test against the
//! trigonometry it stands for (`rotations/tests.rs`).

use glam::{Quat, Vec3};

use crate::pose::Pose;
use crate::skeleton::{JointId, Skeleton};

/// Bends below this (radians, 2°) leave a hinge's parent its twist: the bend plane is noise.
const HINGE_MIN_BEND_RAD: f32 = 0.035;

/// The rotation state of one interaction: the pose it started from, and the world and local
/// rotations last read off the positions.
#[derive(Clone, Debug)]
pub(super) struct Rotations {
    /// The pose's local rotations when the interaction started (kept twists come from here).
    base: Vec<Quat>,
    /// World rotation of every joint, as last read (or turned by the limit projection).
    pub(super) world: Vec<Quat>,
    /// Local rotation of every joint, as last read (or turned by the limit projection).
    pub(super) local: Vec<Quat>,
    /// Per joint, the cosine of the bend under which its parent keeps its twist in
    /// [`twist_for_hinge`] (`max(swing_max, 2°)` for a hinge, unused otherwise).
    hinge_slack_cos: Vec<f32>,
    /// Per joint, the sum of its children's rest offsets turned by its local rotation when the
    /// interaction started (`base`), in its parent's frame (metres; zero for a leaf).
    base_child_dir: Vec<Vec3>,
}

impl Rotations {
    /// The rotation state of an interaction on `skeleton` starting from `pose`.
    pub(super) fn new(skeleton: &Skeleton, pose: &Pose) -> Self {
        let n = skeleton.len();
        Self {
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
        }
    }

    /// Reads local rotations off `positions` (eq. 9–11), top-down: each joint's swing turns its
    /// rest bone (under the parent's new rotation and its own old twist) onto the new bone
    /// direction; joints with two or more children also take the twist that best matches their
    /// spread; leaves keep their rotation. Without `leaves`, leaves are skipped, their world
    /// rotations left stale (the limit projection reads none).
    pub(super) fn read(&mut self, skeleton: &Skeleton, positions: &[Vec3], leaves: bool) {
        // Level by level, so one limb's chain of dependent products overlaps another's.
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
                self.swing_onto_children(skeleton, positions, children, i, parent_world, world)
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
        positions: &[Vec3],
        children: &[JointId],
        i: usize,
        parent_world: Quat,
        world: Quat,
    ) -> Option<Quat> {
        let (&first, _) = children.split_first()?;
        let p = positions[i];
        // The children's rest offsets summed, turned as the joint is: Σ world·o = world·Σ o, and
        // `world · Σ o = parent_world · (old_local · Σ o)`, the latter kept from the start, so
        // the turn does not wait for `world`.
        let mut rest_dir = parent_world * self.base_child_dir[i];
        let mut new_dir = Vec3::ZERO;
        for c in children {
            new_dir += positions[c.index()] - p;
        }
        if rest_dir.length_squared() < 1e-12 || new_dir.length_squared() < 1e-12 {
            rest_dir = world * skeleton.joint(first).rest_offset;
            new_dir = positions[first.index()] - p;
        }
        let v = new_dir.try_normalize()?;
        let world = arc_onto(rest_dir, v)? * world;
        Some(if children.len() >= 2 {
            twist_to_spread(skeleton, children, positions, p, v, world)
        } else {
            twist_for_hinge(
                skeleton,
                first,
                positions,
                v,
                world,
                self.hinge_slack_cos[first.index()],
            )
        })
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

/// `q` scaled back to unit length when it is already within rounding of it (a product of unit
/// quaternions): one Newton step for `1/|q|`, `q (3 − |q|²)/2`, exact to `O((|q|² − 1)²)`, with
/// no square root or division.
#[inline]
pub(super) fn renormalize(q: Quat) -> Quat {
    q * (1.5 - 0.5 * q.length_squared())
}

#[cfg(test)]
mod tests;
