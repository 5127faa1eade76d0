//! Legs and leg IK: a leg is the chain of joints from a hip-like joint down to a foot, with the
//! foot's contact joints below it; [`Leg::solve`] puts the foot at a target position and
//! orientation with analytic two-bone IK, within the joint limits.
//!
//! Touch this to change how legs are found or bent. A skeleton's legs come from its contact joints
//! ([`detect`]), or are named in data ([`LegSpec`]):
//!
//! * **The foot** is the nearest common ancestor of contacts that lie within two bones of it (the
//!   human's heel, toe and toe tip below its ankle; the dog's paw and toes below its paw; a
//!   centipede's single foot).
//! * **The hip** is found by walking up from the foot while each joint is its parent's only child;
//!   the walk stops below the joint where the body branches (the human's hips, the dog's pelvis or
//!   chest, a centipede's body segment). A leg needs two bones at least.
//! * **The two IK bones** are the first two below the hip (thigh and shin). Bones between the end
//!   of the shin and the foot (the dog's hock to paw) keep the foot's orientation, so they stand as
//!   they do at rest, turned with the foot. Joints below the foot (toes, heel) are held at rest, so
//!   a planted foot's contacts lie as flat as they do at rest.
//!
//! The solve, for a target foot position `P` and world rotation `R`:
//!
//! 1. the shin's end must reach `A = P − R·(end → foot at rest)`;
//! 2. the knee turns about its hinge axis `a` (or, without a hinge, the normal of the rest bend
//!    plane) by the angle `θ` that makes the hip–end distance `|A − H|`: with the thigh `t` and
//!    shin `s` rest offsets, `|t + R(a, θ) s|² = |A − H|²` is `M cos(θ − φ) = K`, solved in closed
//!    form and clamped to the hinge's bend range;
//! 3. the hip turns the bent chain's hip–end vector onto `A − H`, and its knee axis onto the *pole*
//!    plane normal: the knee axis as the pose carries it (the hip's parent's rotation) blended
//!    with the axis turned with the foot, weighted by how freely the hip and the ankle twist, so the
//!    knee points between where the pelvis faces and where the toes point;
//! 4. the joints from the shin's end to the foot take the foot's rotation `R`.
//!
//! Every local rotation is checked against its joint's limit and projected onto it when outside
//! (the foot then misses its target; [`LegReport`] says by how much). Nothing allocates after
//! [`Leg::new`]; a solve costs a few trigonometric calls and quaternion products.

use glam::{Mat3, Quat, Vec3};

use crate::skeleton::limits::LimitTest;
use crate::skeleton::{JointId, Skeleton};

/// Most joints one leg chain holds, from its hip to its foot.
pub const MAX_CHAIN: usize = 8;

/// How far apart (in bones, each way from their common ancestor) contacts may be and still
/// belong to one foot.
pub const FOOT_HOPS: usize = 2;

/// Where a leg is: the joint it hangs from and its foot.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LegSpec {
    /// What steps call it (`left`, `right_front`, or the foot joint's name when found).
    pub name: String,
    /// The hip-like joint at the top of the chain.
    pub hip: JointId,
    /// The foot joint: its world rotation is the foot's; contacts lie below it.
    pub foot: JointId,
}

/// Why a leg cannot be made from a spec.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LegError {
    /// The hip is not an ancestor of the foot.
    #[error("leg `{leg}`: `{hip}` is not above `{foot}`")]
    NotAbove {
        /// The leg.
        leg: String,
        /// The hip's name.
        hip: String,
        /// The foot's name.
        foot: String,
    },
    /// Fewer than two bones, or more than [`MAX_CHAIN`] joints, from hip to foot.
    #[error("leg `{leg}`: {bones} bones from hip to foot (2 to {max} wanted)", max = MAX_CHAIN - 1)]
    Length {
        /// The leg.
        leg: String,
        /// Bones found.
        bones: usize,
    },
}

/// Finds the legs of a skeleton from its contact joints (see the module docs), each named after
/// its foot joint, in joint order. Plants (whose contact is the root) have none.
pub fn detect(skeleton: &Skeleton) -> Vec<LegSpec> {
    // Group contacts into feet: a contact joins a foot when their common ancestor lies within
    // FOOT_HOPS bones of it and of every contact already in the foot.
    let mut feet: Vec<(JointId, Vec<JointId>)> = Vec::new();
    for c in skeleton.contacts() {
        let joined = feet.iter_mut().find_map(|(foot, members)| {
            let lca = common_ancestor(skeleton, *foot, c);
            let near = skeleton.hops_between(lca, c) <= FOOT_HOPS
                && members
                    .iter()
                    .all(|m| skeleton.hops_between(lca, *m) <= FOOT_HOPS);
            near.then(|| {
                *foot = lca;
                members.push(c);
            })
        });
        if joined.is_none() {
            feet.push((c, vec![c]));
        }
    }
    let mut legs: Vec<LegSpec> = feet
        .into_iter()
        .filter_map(|(foot, _)| {
            let hip = hip_above(skeleton, foot);
            let bones = skeleton.depth(foot) - skeleton.depth(hip);
            (2..MAX_CHAIN).contains(&bones).then(|| LegSpec {
                name: skeleton.joint(foot).name.clone(),
                hip,
                foot,
            })
        })
        .collect();
    legs.sort_by_key(|l| l.foot);
    legs
}

/// The hip of a leg ending at `foot`: the highest joint above it reached through only children.
pub fn hip_above(skeleton: &Skeleton, foot: JointId) -> JointId {
    let mut j = foot;
    while let Some(p) = skeleton.parent(j) {
        if skeleton.children(p).len() != 1 || skeleton.parent(p).is_none() {
            break;
        }
        j = p;
    }
    j
}

fn common_ancestor(skeleton: &Skeleton, a: JointId, b: JointId) -> JointId {
    let (mut a, mut b) = (a, b);
    while a != b {
        if skeleton.depth(a) >= skeleton.depth(b) {
            a = skeleton.parent(a).expect("deeper joint has a parent");
        } else {
            b = skeleton.parent(b).expect("deeper joint has a parent");
        }
    }
    a
}

/// Where a foot should be: its foot joint's world position and world rotation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FootTarget {
    /// World position of the foot joint, metres.
    pub position: Vec3,
    /// World rotation of the foot joint (identity: as at rest, flat on the floor facing +Z).
    pub rotation: Quat,
}

/// How a solve went.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LegReport {
    /// Distance from the foot joint's solved position to its target, metres.
    pub error_m: f32,
    /// Whether a joint limit (or the knee's bend range) changed the solution.
    pub limited: bool,
}

/// One leg, ready to solve: its chain and rest geometry, computed once.
#[derive(Clone, Debug)]
pub struct Leg {
    name: String,
    chain: [JointId; MAX_CHAIN],
    len: usize,
    /// The foot's descendants, held at rest.
    below: Vec<JointId>,
    /// The contact joints at or below the foot, and their rest offsets from the foot joint.
    contacts: Vec<JointId>,
    contact_offsets: Vec<Vec3>,
    /// Rest offsets of every chain joint from its parent (index 0: the hip from its parent).
    offsets: [Vec3; MAX_CHAIN],
    /// Sum of the rest offsets from the end of the shin to the foot.
    end_to_foot: Vec3,
    /// Knee rotation axis in the hip's frame, its bend range, and which way it bends.
    knee_axis: Vec3,
    bend_min_rad: f32,
    bend_max_rad: f32,
    bend_sign: f32,
    /// `t·s∥`, and `M`, `φ` of `t·R(a, θ)s = c + M cos(θ − φ)`.
    shin_along: f32,
    amplitude: f32,
    phase_rad: f32,
    /// How much the pole follows the foot rather than the hip's parent (0…1).
    pole_foot_weight: f32,
    limits: [Option<LimitTest>; MAX_CHAIN],
    /// The foot joint's rest position and its height above its lowest contact at rest.
    home: Vec3,
    sole_height_m: f32,
}

impl Leg {
    /// A leg of `skeleton` as `spec` names it.
    pub fn new(skeleton: &Skeleton, spec: &LegSpec) -> Result<Self, LegError> {
        let mut path = Vec::new();
        let mut at = Some(spec.foot);
        while let Some(j) = at {
            path.push(j);
            if j == spec.hip {
                break;
            }
            at = skeleton.parent(j);
        }
        if path.last() != Some(&spec.hip) {
            return Err(LegError::NotAbove {
                leg: spec.name.clone(),
                hip: skeleton.joint(spec.hip).name.clone(),
                foot: skeleton.joint(spec.foot).name.clone(),
            });
        }
        path.reverse();
        if path.len() < 3 || path.len() > MAX_CHAIN {
            return Err(LegError::Length {
                leg: spec.name.clone(),
                bones: path.len() - 1,
            });
        }
        let mut chain = [spec.hip; MAX_CHAIN];
        let mut offsets = [Vec3::ZERO; MAX_CHAIN];
        let mut limits = [None; MAX_CHAIN];
        for (k, &j) in path.iter().enumerate() {
            chain[k] = j;
            offsets[k] = skeleton.joint(j).rest_offset;
            limits[k] = skeleton
                .joint(j)
                .limit
                .map(|l| LimitTest::new(l, skeleton.bone_axis(j)));
        }
        let thigh = offsets[1];
        let shin = offsets[2];
        let end_to_foot: Vec3 = offsets[3..path.len()].iter().sum();

        // The knee's axis: its hinge, else the normal of the plane the rest leg bends in.
        let knee_limit = skeleton.joint(path[1]).limit;
        let (knee_axis, bend_min_rad, bend_max_rad) = match knee_limit.and_then(|l| l.hinge) {
            Some(h) => (h.axis.normalize(), h.bend_min_rad, h.bend_max_rad),
            None => {
                let n = thigh.cross(shin);
                let axis = n
                    .try_normalize()
                    .unwrap_or_else(|| thigh.any_orthonormal_vector());
                (axis, -std::f32::consts::PI, std::f32::consts::PI)
            }
        };
        let shin_para = knee_axis * shin.dot(knee_axis);
        let shin_perp = shin - shin_para;
        let p = thigh.dot(shin_perp);
        let q = thigh.dot(knee_axis.cross(shin_perp));
        let amplitude = (p * p + q * q).sqrt();
        let phase_rad = q.atan2(p);
        let bend_sign = if knee_limit.and_then(|l| l.hinge).is_some() {
            if bend_max_rad + bend_min_rad >= 0.0 {
                1.0
            } else {
                -1.0
            }
        } else if phase_rad > 0.0 {
            -1.0
        } else {
            1.0
        };

        let twist_range = |k: usize| {
            skeleton
                .joint(path[k])
                .limit
                .map_or(std::f32::consts::PI, |l| {
                    0.5 * (l.twist_max_rad - l.twist_min_rad).max(0.0)
                })
        };
        let (hip_twist, foot_twist) = (twist_range(0), twist_range(2));
        let pole_foot_weight = if hip_twist + foot_twist > 0.0 {
            hip_twist / (hip_twist + foot_twist)
        } else {
            0.5
        };

        let below = descendants(skeleton, spec.foot);
        let rest = skeleton.rest_positions();
        let home = rest[spec.foot.index()];
        let contacts: Vec<JointId> = std::iter::once(spec.foot)
            .chain(below.iter().copied())
            .filter(|&j| skeleton.joint(j).contact)
            .collect();
        let contact_offsets: Vec<Vec3> = contacts.iter().map(|c| rest[c.index()] - home).collect();
        let sole_height_m = -contact_offsets
            .iter()
            .map(|o| o.y)
            .fold(f32::INFINITY, f32::min)
            .min(0.0);

        Ok(Self {
            name: spec.name.clone(),
            chain,
            len: path.len(),
            below,
            contacts,
            contact_offsets,
            offsets,
            end_to_foot,
            knee_axis,
            bend_min_rad,
            bend_max_rad,
            bend_sign,
            shin_along: thigh.dot(shin_para),
            amplitude,
            phase_rad,
            pole_foot_weight,
            limits,
            home,
            sole_height_m,
        })
    }

    /// Every leg [`detect`] finds.
    pub fn detect_all(skeleton: &Skeleton) -> Vec<Leg> {
        detect(skeleton)
            .iter()
            .filter_map(|spec| Leg::new(skeleton, spec).ok())
            .collect()
    }

    /// What steps call it.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The chain from the hip to the foot.
    pub fn chain(&self) -> &[JointId] {
        &self.chain[..self.len]
    }

    /// The hip-like joint at the top.
    pub fn hip(&self) -> JointId {
        self.chain[0]
    }

    /// The foot joint.
    pub fn foot(&self) -> JointId {
        self.chain[self.len - 1]
    }

    /// The joints below the foot (held at rest while the leg is solved).
    pub fn below(&self) -> &[JointId] {
        &self.below
    }

    /// The contact joints at or below the foot.
    pub fn contacts(&self) -> &[JointId] {
        &self.contacts
    }

    /// The contacts' rest offsets from the foot joint (world axes at rest), metres.
    pub fn contact_offsets(&self) -> &[Vec3] {
        &self.contact_offsets
    }

    /// The foot joint's rest position, metres.
    pub fn home(&self) -> Vec3 {
        self.home
    }

    /// Height of the foot joint above its lowest contact at rest, metres (the human's ankle: 8 cm).
    pub fn sole_height_m(&self) -> f32 {
        self.sole_height_m
    }

    /// Height of the foot joint above the lowest of its contacts when the foot is turned by
    /// `rotation`: where the foot joint goes for the foot's lowest point to touch the floor.
    pub fn sole_height_at(&self, rotation: Quat) -> f32 {
        let lowest = self
            .contact_offsets
            .iter()
            .map(|o| (rotation * *o).y)
            .fold(0.0f32, f32::min);
        -lowest
    }

    /// Where the end of the shin must be for the foot to meet `target`.
    pub fn end_target(&self, target: &FootTarget) -> Vec3 {
        target.position - target.rotation * self.end_to_foot
    }

    /// Distance from the hip to the end of the shin with the knee bent by `bend_rad` about its axis.
    pub fn span_at(&self, bend_rad: f32) -> f32 {
        let (t, s) = (self.offsets[1], self.offsets[2]);
        (t + Quat::from_axis_angle(self.knee_axis, bend_rad) * s).length()
    }

    /// The knee's bend where the leg is straightest (the most the chain can span), radians.
    pub fn straight_bend_rad(&self) -> f32 {
        self.phase_rad.clamp(self.bend_min_rad, self.bend_max_rad)
    }

    /// The most the hip can be from the end of the shin with the knee bent at least `margin_rad`
    /// from straight (a soft knee), metres.
    pub fn reach_m(&self, margin_rad: f32) -> f32 {
        let bend = (self.straight_bend_rad() + self.bend_sign * margin_rad)
            .clamp(self.bend_min_rad, self.bend_max_rad);
        self.span_at(bend)
    }

    /// The least the hip can be from the end of the shin with the knee bent at least `margin_rad`
    /// short of its fullest bend (so a folded leg is never locked either), metres.
    pub fn fold_m(&self, margin_rad: f32) -> f32 {
        let fullest = if self.bend_sign > 0.0 {
            self.bend_max_rad - margin_rad
        } else {
            self.bend_min_rad + margin_rad
        };
        let fullest = fullest.clamp(self.bend_min_rad, self.bend_max_rad);
        // The chain is shortest folded back on itself, half a turn from straight, if it can get
        // there; else at its fullest bend.
        let folded = self.phase_rad + self.bend_sign * std::f32::consts::PI;
        let between = (folded - self.straight_bend_rad()) * (folded - fullest) <= 0.0;
        let at = if between { folded } else { fullest };
        self.span_at(at)
    }

    /// Solves the leg for `target`: writes the local rotations of the chain and of the joints
    /// below the foot into `locals` (indexed by joint; other entries are left as they are).
    /// `parent_world` is the world rotation of the hip's parent and `hip_position` the hip's world
    /// position. Allocates nothing.
    ///
    /// Bones between the shin's end and the foot (the dog's hock to paw) first stand as the foot
    /// turns them; where a joint's limit stops one (a hock folded to its stop), they keep the
    /// tilt the limit allowed and the two-bone solve runs again for where that puts the shin's
    /// end, until the foot meets its target ([`END_PASSES`] at most; the report then says
    /// `limited`).
    pub fn solve(
        &self,
        parent_world: Quat,
        hip_position: Vec3,
        target: &FootTarget,
        locals: &mut [Quat],
    ) -> LegReport {
        let mut between = target.rotation;
        let mut report = LegReport::default();
        for pass in 0..END_PASSES {
            let (reached, tilted) =
                self.solve_through(parent_world, hip_position, target, between, locals);
            report = LegReport {
                limited: reached.limited || pass > 0,
                ..reached
            };
            if !tilted || report.error_m < END_TOLERANCE_M {
                break;
            }
            // The bones below the shin keep the tilt their limit allowed, and the shin's end
            // goes where that puts it.
            between = self.between_as_solved(parent_world, locals);
        }
        for j in &self.below {
            locals[j.index()] = Quat::IDENTITY;
        }
        report
    }

    /// The world rotation of the last bone between the shin's end and the foot, as solved.
    fn between_as_solved(&self, parent_world: Quat, locals: &[Quat]) -> Quat {
        let mut world = parent_world;
        for k in 0..self.len - 1 {
            world *= locals[self.chain[k].index()];
        }
        world.normalize()
    }

    /// One two-bone solve with the bones between the shin's end and the foot turned by `between`
    /// (world) within their limits and the foot by its target's rotation. Returns the report and
    /// whether a bone between the shin's end and the foot was stopped by its limit.
    fn solve_through(
        &self,
        parent_world: Quat,
        hip_position: Vec3,
        target: &FootTarget,
        between: Quat,
        locals: &mut [Quat],
    ) -> (LegReport, bool) {
        let mut limited = false;
        let mut tilted = false;
        let (t, s, a) = (self.offsets[1], self.offsets[2], self.knee_axis);
        let end = target.position - between * self.end_to_foot;
        let reach = end - hip_position;
        let distance = reach.length();
        let u = if distance > 1e-6 {
            reach / distance
        } else {
            (parent_world * (t + s)).normalize_or(Vec3::NEG_Y)
        };

        // The knee: M cos(θ − φ) = K, the root on the side the knee bends, within its range.
        let k =
            0.5 * (distance * distance - t.length_squared() - s.length_squared()) - self.shin_along;
        let cos = if self.amplitude > 1e-9 {
            (k / self.amplitude).clamp(-1.0, 1.0)
        } else {
            1.0
        };
        let mut bend = self.phase_rad + self.bend_sign * cos.acos();
        if bend < self.bend_min_rad || bend > self.bend_max_rad {
            bend = bend.clamp(self.bend_min_rad, self.bend_max_rad);
            limited = true;
        }
        let mut q_knee = Quat::from_axis_angle(a, bend);
        let span = t + q_knee * s;

        // The hip: the chain's hip–end vector onto u, the knee axis onto the pole plane's normal.
        let pose_axis = parent_world * a;
        let foot_axis = target.rotation * a;
        let w = self.pole_foot_weight;
        let pole = perpendicular(pose_axis * (1.0 - w) + foot_axis * w, u)
            .or_else(|| perpendicular(pose_axis, u))
            .unwrap_or_else(|| u.any_orthonormal_vector());
        let span_dir = span.normalize_or(Vec3::NEG_Y);
        let axis_local =
            perpendicular(a, span_dir).unwrap_or_else(|| span_dir.any_orthonormal_vector());
        let world_frame = Mat3::from_cols(u, pole, u.cross(pole));
        let local_frame = Mat3::from_cols(span_dir, axis_local, span_dir.cross(axis_local));
        let hip_world = Quat::from_mat3(&(world_frame * local_frame.transpose())).normalize();
        let mut q_hip = parent_world.conjugate() * hip_world;
        if let Some(l) = &self.limits[0]
            && let Some(p) = l.project_quat(q_hip)
        {
            q_hip = p;
            limited = true;
        }
        if let Some(l) = &self.limits[1]
            && let Some(p) = l.project_quat(q_knee)
        {
            q_knee = p;
            limited = true;
        }
        locals[self.chain[0].index()] = q_hip;
        locals[self.chain[1].index()] = q_knee;

        // The shin's end and the bones down to the foot take the foot's rotation.
        let mut world = parent_world * q_hip;
        let mut position = hip_position + world * t;
        world *= q_knee;
        for k in 2..self.len {
            position += world * self.offsets[k];
            let aim = if k + 1 < self.len {
                between
            } else {
                target.rotation
            };
            let mut q = world.conjugate() * aim;
            if let Some(l) = &self.limits[k]
                && let Some(p) = l.project_quat(q)
            {
                q = p;
                limited = true;
                tilted |= k + 1 < self.len;
            }
            locals[self.chain[k].index()] = q;
            world *= q;
        }
        let report = LegReport {
            error_m: (position - target.position).length(),
            limited,
        };
        (report, tilted)
    }
}

/// Most two-bone solves [`Leg::solve`] runs for one target, tilting the bones below the shin.
pub const END_PASSES: usize = 6;

/// A foot this near its target needs no further pass, metres.
const END_TOLERANCE_M: f32 = 1e-4;

/// `v` made perpendicular to the unit `u` and normalised, unless it is (nearly) along `u`.
fn perpendicular(v: Vec3, u: Vec3) -> Option<Vec3> {
    (v - u * v.dot(u)).try_normalize().filter(|p| p.is_finite())
}

/// Every descendant of `joint`, parents first.
fn descendants(skeleton: &Skeleton, joint: JointId) -> Vec<JointId> {
    let mut out = Vec::new();
    let mut stack: Vec<JointId> = skeleton.children(joint).iter().rev().copied().collect();
    while let Some(j) = stack.pop() {
        out.push(j);
        stack.extend(skeleton.children(j).iter().rev());
    }
    out.sort();
    out
}

#[cfg(test)]
mod tests;
