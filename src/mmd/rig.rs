//! The rig a VMD is written for and read with: MMD bones (names, parents, rest positions), which
//! of our joints drives each, and how a pose of our skeleton becomes a pose of the rig and back.
//!
//! Touch this to change how a motion is retargeted between a model and MMD. Two rigs:
//!
//! * [`Rig::standard`]: MMD's standard bones ([`super::bones`]) placed on the character itself,
//!   in MMD's rest stance (the arms lowered [`ARM_DROP_DEG`] below horizontal, as MMD models
//!   stand, so the motion plays on MMD models as it does on ours). Bone lengths are the
//!   character's, so the rig's joints land exactly where ours do.
//! * [`Rig::from_pmx`]: a PMX model's own bones and rest pose; bones with standard names follow
//!   our joints, every other bone (hair, twist and D bones, 腰…) follows its parent.
//!
//! A driven bone's world rotation is its joint's world rotation times a rest alignment:
//! `W_bone = W_joint · A`. For the standard rig `A` is the inverse of the stance's world rotation
//! at that joint (exact for every child); for a PMX rig it is the shortest arc that turns the
//! rig's rest bone onto ours (from the bone to its first standard child). A bone's local rotation
//! is then `W_parent⁻¹ · W_bone`. A joint with no bone to follow it (our `spine2` on a model
//! without 上半身3) still turns the bones below it, whose world rotations are its children's, but
//! no longer moves them: the positions below it then stray by what its turn would have moved. The centre (センター) also carries the translation that puts the
//! rig's hips (下半身, else センター) where our hips are, scaled by the ratio of hip heights. The leg
//! IK bones are keyed where the ankles are, turned like them, so a player that solves IK anyway
//! finds the feet where FK put them.
//!
//! Everything here is in our frame (metres, right-handed); [`super::frame`] converts at the file.

use std::collections::HashMap;

use glam::{Quat, Vec3};

use super::bones::{self, Drive, RestAt, StandardBone};
use super::frame;
use super::pmx::PmxModel;
use crate::pose::Pose;
use crate::skeleton::limits::rotation_vector;
use crate::skeleton::{JointId, Skeleton};

/// How far below horizontal MMD models hold their upper arms at rest, degrees.
pub const ARM_DROP_DEG: f32 = 40.0;

/// What a rig bone does besides turning.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// Turns only.
    Plain,
    /// The centre: turns and carries the body's translation.
    Centre,
    /// A leg IK bone, keyed at the position and world rotation of the rig bone `ankle`.
    LegIk {
        /// Index of the ankle bone (足首).
        ankle: usize,
    },
}

/// One bone of a rig.
#[derive(Clone, Debug, PartialEq)]
pub struct RigBone {
    /// MMD's name.
    pub name: String,
    /// Parent bone.
    pub parent: Option<usize>,
    /// Rest position, our frame, metres.
    pub rest_m: Vec3,
    /// Our joint whose world rotation it follows.
    pub joint: Option<JointId>,
    /// Our joint it stands on at rest (where a standard bone's name says), if any.
    pub rest_joint: Option<JointId>,
    /// Rest alignment: `W_bone = W_joint · align`.
    pub align: Quat,
    /// What else it does.
    pub role: Role,
}

/// An IK chain of a rig, as MMD solves it.
#[derive(Clone, Debug, PartialEq)]
pub struct IkChain {
    /// The IK bone (its position is the goal).
    pub bone: usize,
    /// The bone brought to the goal.
    pub target: usize,
    /// Solver iterations.
    pub loops: u32,
    /// Largest turn of a link in one iteration, radians.
    pub limit_rad: f32,
    /// Links nearest the target first, each with Euler limits `(min, max)` (radians, our frame)
    /// where limited.
    pub links: Vec<(usize, Option<(Vec3, Vec3)>)>,
}

/// A rig: MMD bones driven by a skeleton's joints.
#[derive(Clone, Debug, PartialEq)]
pub struct Rig {
    /// The model name a VMD header carries.
    pub model_name: String,
    /// The bones; a parent may come after its child in a PMX rig, so walk [`Rig::order`].
    pub bones: Vec<RigBone>,
    /// Bones in evaluation order: parents first, IK bones and what hangs from them last.
    pub order: Vec<usize>,
    /// The IK chains.
    pub ik: Vec<IkChain>,
    /// The centre bone.
    pub centre: usize,
    /// Our joint the centre follows (the hips).
    pub hips: JointId,
    /// The rig's hips at rest (下半身, else the centre), our frame.
    pub hip_rest_m: Vec3,
    /// Rig hip height over ours: our translations are scaled by it.
    pub scale: f32,
}

/// A pose of a rig: per bone, local rotation and translation (from rest, in the parent's frame),
/// and world rotation and position (our frame, metres).
#[derive(Clone, Debug, PartialEq)]
pub struct RigPose {
    /// Local rotations.
    pub rotations: Vec<Quat>,
    /// Local translations, metres.
    pub translations: Vec<Vec3>,
    /// World rotations.
    pub world: Vec<Quat>,
    /// World positions, metres.
    pub positions: Vec<Vec3>,
}

impl RigPose {
    /// The rest pose of `rig`.
    pub fn rest(rig: &Rig) -> RigPose {
        let n = rig.bones.len();
        RigPose {
            rotations: vec![Quat::IDENTITY; n],
            translations: vec![Vec3::ZERO; n],
            world: vec![Quat::IDENTITY; n],
            positions: rig.bones.iter().map(|b| b.rest_m).collect(),
        }
    }
}

/// Why a skeleton cannot drive MMD bones.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RigError {
    /// Too few humanoid joints.
    #[error(
        "model `{model}` is not humanoid enough for MMD's bones: it has {found} of the human's joints ({names}); it needs the hips and at least 6"
    )]
    NotHumanoid {
        /// The model.
        model: String,
        /// How many matched.
        found: usize,
        /// Which.
        names: String,
    },
    /// A PMX model without a centre bone.
    #[error("PMX model `{model}` has no センター (centre) bone, so it is not a standard MMD model")]
    NoCentre {
        /// The PMX model's name.
        model: String,
    },
}

/// The built-in human's joint a joint of this name is: the human's own names as they are, other
/// rigs' names through [`crate::model::gltf_import::human_joint_for`].
pub fn human_joint(name: &str) -> Option<&'static str> {
    let own = bones::STANDARD.iter().find_map(|b| {
        let names = [drive_joint(b), rest_joint(b)];
        names.into_iter().flatten().find(|n| *n == name)
    });
    own.or_else(|| crate::model::gltf_import::human_joint_for(name))
}

fn drive_joint(b: &StandardBone) -> Option<&'static str> {
    match b.drive {
        Drive::Joint(j) | Drive::Centre(j) => Some(j),
        Drive::None | Drive::LegIk(_) => None,
    }
}

fn rest_joint(b: &StandardBone) -> Option<&'static str> {
    match b.rest {
        RestAt::Joint(j) => Some(j),
        RestAt::Origin | RestAt::Between(..) => None,
    }
}

/// Each human joint name the skeleton has, with the skeleton's joint (the first of that name).
fn human_joints(skeleton: &Skeleton) -> HashMap<&'static str, JointId> {
    let mut map = HashMap::new();
    for id in skeleton.ids() {
        if let Some(h) = human_joint(&skeleton.joint(id).name) {
            map.entry(h).or_insert(id);
        }
    }
    map
}

fn check_humanoid(
    skeleton: &Skeleton,
    joints: &HashMap<&'static str, JointId>,
) -> Result<JointId, RigError> {
    let hips = joints.get("hips").copied();
    match hips {
        Some(h) if joints.len() >= 7 => Ok(h),
        _ => {
            let mut names: Vec<&str> = joints.keys().copied().collect();
            names.sort_unstable();
            Err(RigError::NotHumanoid {
                model: skeleton.name().to_owned(),
                found: joints.len(),
                names: if names.is_empty() {
                    "none".to_owned()
                } else {
                    names.join(", ")
                },
            })
        }
    }
}

/// World positions and rotations of `skeleton` in MMD's rest stance: each upper arm turned (the
/// shortest way) to point out and [`ARM_DROP_DEG`] below horizontal.
pub fn stance(skeleton: &Skeleton) -> (Pose, Vec<Vec3>, Vec<Quat>) {
    let joints = human_joints(skeleton);
    let mut pose = Pose::rest(skeleton.len());
    let drop = ARM_DROP_DEG.to_radians();
    for (name, side) in [("left_shoulder", 1.0f32), ("right_shoulder", -1.0)] {
        if let Some(&j) = joints.get(name) {
            // The world rest direction of the upper arm, in the parent's frame at rest (the
            // world's, since the stance turns nothing above the shoulder).
            let axis = skeleton.bone_axis(j);
            let want = Vec3::new(side * drop.cos(), -drop.sin(), 0.0);
            pose.rotations[j.index()] = rotation_vector(Quat::from_rotation_arc(axis, want));
        }
    }
    let mut positions = vec![Vec3::ZERO; skeleton.len()];
    let mut world = vec![Quat::IDENTITY; skeleton.len()];
    pose.forward_kinematics(skeleton, &mut positions, &mut world);
    (pose, positions, world)
}

impl Rig {
    /// MMD's standard bones on `skeleton` in MMD's rest stance (see the module docs). Bones whose
    /// joints the skeleton lacks are left out (their children hang from the nearest bone kept).
    pub fn standard(skeleton: &Skeleton) -> Result<Rig, RigError> {
        let joints = human_joints(skeleton);
        let hips = check_humanoid(skeleton, &joints)?;
        let (_, p0, w0) = stance(skeleton);
        let at = |name: &str| joints.get(name).map(|j| p0[j.index()]);
        let mut bones: Vec<RigBone> = Vec::new();
        let mut index_of: HashMap<&'static str, usize> = HashMap::new();
        // A left-out bone's name maps to the index of the bone its children hang from instead.
        let mut stand_in: HashMap<&'static str, Option<usize>> = HashMap::new();
        for b in bones::STANDARD {
            let parent = b.parent.and_then(|p| {
                index_of
                    .get(p)
                    .copied()
                    .or_else(|| stand_in.get(p).copied().flatten())
            });
            let rest = match b.rest {
                RestAt::Origin => Some(Vec3::ZERO),
                RestAt::Joint(j) => at(j),
                RestAt::Between(a, c) => at(a).zip(at(c)).map(|(a, c)| 0.5 * (a + c)),
            };
            let (joint, role) = match b.drive {
                Drive::None => (None, Some(Role::Plain)),
                Drive::Joint(j) => (joints.get(j).copied(), joints.get(j).map(|_| Role::Plain)),
                Drive::Centre(_) => (Some(hips), Some(Role::Centre)),
                Drive::LegIk(ankle) => {
                    (None, index_of.get(ankle).map(|&a| Role::LegIk { ankle: a }))
                }
            };
            match (rest, role) {
                (Some(rest_m), Some(role)) if b.parent.is_none() || parent.is_some() => {
                    let align = joint.map_or(Quat::IDENTITY, |j| w0[j.index()].inverse());
                    index_of.insert(b.name, bones.len());
                    bones.push(RigBone {
                        name: b.name.to_owned(),
                        parent,
                        rest_m,
                        joint,
                        rest_joint: rest_joint(b).and_then(|n| joints.get(n).copied()),
                        align,
                        role,
                    });
                }
                _ => {
                    stand_in.insert(b.name, parent);
                }
            }
        }
        let knee = (
            Vec3::new(0.5f32.to_radians(), 0.0, 0.0),
            Vec3::new(std::f32::consts::PI, 0.0, 0.0),
        );
        let mut ik = Vec::new();
        for side in ["左", "右"] {
            let find = |n: &str| index_of.get(format!("{side}{n}").as_str()).copied();
            if let (Some(bone), Some(target), Some(knee_b), Some(leg)) =
                (find("足ＩＫ"), find("足首"), find("ひざ"), find("足"))
            {
                ik.push(IkChain {
                    bone,
                    target,
                    loops: 40,
                    limit_rad: 2.0,
                    links: vec![(knee_b, Some(knee)), (leg, None)],
                });
            }
            if let (Some(bone), Some(target), Some(ankle)) =
                (find("つま先ＩＫ"), find("つま先"), find("足首"))
            {
                ik.push(IkChain {
                    bone,
                    target,
                    loops: 3,
                    limit_rad: 4.0,
                    links: vec![(ankle, None)],
                });
            }
        }
        let centre = index_of[bones::CENTRE];
        let hip_rest_m = bones[index_of.get("下半身").copied().unwrap_or(centre)].rest_m;
        Ok(Rig::finish(
            skeleton.name().to_owned(),
            bones,
            ik,
            centre,
            hips,
            hip_rest_m,
            1.0,
        ))
    }

    /// The bones of a PMX model, those with standard names driven by `skeleton`'s joints (see the
    /// module docs).
    pub fn from_pmx(pmx: &PmxModel, skeleton: &Skeleton) -> Result<Rig, RigError> {
        let joints = human_joints(skeleton);
        let hips = check_humanoid(skeleton, &joints)?;
        let standard: Vec<Option<&'static StandardBone>> =
            pmx.bones.iter().map(|b| bones::find(&b.name)).collect();
        let index_of = |name: &str| {
            standard
                .iter()
                .position(|s| s.is_some_and(|s| s.name == name))
        };
        let Some(centre) = index_of(bones::CENTRE) else {
            return Err(RigError::NoCentre {
                model: pmx.name.clone(),
            });
        };
        let rest: Vec<Vec3> = pmx
            .bones
            .iter()
            .map(|b| frame::position_from_mmd(b.position))
            .collect();
        let n = pmx.bones.len();
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); n];
        for (i, b) in pmx.bones.iter().enumerate() {
            if let Some(p) = b.parent.filter(|&p| p != i) {
                children[p].push(i);
            }
        }
        // A standard descendant whose rest joint we have: the bone's direction for the alignment.
        let pointer = |i: usize| -> Option<(usize, JointId)> {
            let mut stack: Vec<usize> = children[i].iter().rev().copied().collect();
            let mut best: Option<(usize, usize, JointId)> = None;
            while let Some(c) = stack.pop() {
                if let Some(s) = standard[c]
                    && let Some(&j) = rest_joint(s).and_then(|name| joints.get(name))
                {
                    let rank = bones::STANDARD
                        .iter()
                        .position(|b| b.name == s.name)
                        .unwrap_or(usize::MAX);
                    if best.is_none_or(|(r, _, _)| rank < r) {
                        best = Some((rank, c, j));
                    }
                    continue;
                }
                stack.extend(children[c].iter().rev());
            }
            best.map(|(_, c, j)| (c, j))
        };
        let our_rest = skeleton.rest_positions();
        let mut rig_bones = Vec::with_capacity(n);
        for (i, b) in pmx.bones.iter().enumerate() {
            let s = standard[i];
            let joint = match s.map(|s| s.drive) {
                Some(Drive::Joint(j)) => joints.get(j).copied(),
                Some(Drive::Centre(_)) => Some(hips),
                _ => None,
            };
            let role = match s.map(|s| s.drive) {
                Some(Drive::Centre(_)) => Role::Centre,
                Some(Drive::LegIk(ankle)) => match index_of(ankle) {
                    Some(a) => Role::LegIk { ankle: a },
                    None => Role::Plain,
                },
                _ => Role::Plain,
            };
            let align = match (joint, pointer(i)) {
                (Some(j), Some((c, cj))) => {
                    let ours = our_rest[cj.index()] - our_rest[j.index()];
                    let theirs = rest[c] - rest[i];
                    match (theirs.try_normalize(), ours.try_normalize()) {
                        (Some(from), Some(to)) => Quat::from_rotation_arc(from, to),
                        _ => Quat::IDENTITY,
                    }
                }
                _ => Quat::IDENTITY,
            };
            rig_bones.push(RigBone {
                name: b.name.clone(),
                parent: b.parent.filter(|&p| p != i),
                rest_m: rest[i],
                joint,
                rest_joint: s.and_then(rest_joint).and_then(|n| joints.get(n).copied()),
                align,
                role,
            });
        }
        let ik = pmx
            .bones
            .iter()
            .enumerate()
            .filter_map(|(i, b)| {
                let chain = b.ik.as_ref()?;
                Some(IkChain {
                    bone: i,
                    target: chain.target,
                    loops: chain.loops,
                    limit_rad: chain.limit_rad,
                    links: chain
                        .links
                        .iter()
                        .map(|l| {
                            // MMD's Euler limits in our frame: X turns the other way, Y too.
                            let limit = l.limit.map(|(lo, hi)| {
                                (Vec3::new(-hi.x, -hi.y, lo.z), Vec3::new(-lo.x, -lo.y, hi.z))
                            });
                            (l.bone, limit)
                        })
                        .collect(),
                })
            })
            .collect();
        let hip_rest_m = index_of("下半身").map_or(rest[centre], |i| rest[i]);
        let ours_hip = our_rest[hips.index()].y;
        let scale = if ours_hip > 1e-3 && hip_rest_m.y > 1e-3 {
            hip_rest_m.y / ours_hip
        } else {
            1.0
        };
        Ok(Rig::finish(
            pmx.name.clone(),
            rig_bones,
            ik,
            centre,
            hips,
            hip_rest_m,
            scale,
        ))
    }

    fn finish(
        model_name: String,
        bones: Vec<RigBone>,
        ik: Vec<IkChain>,
        centre: usize,
        hips: JointId,
        hip_rest_m: Vec3,
        scale: f32,
    ) -> Rig {
        let n = bones.len();
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); n];
        let mut roots = Vec::new();
        for (i, b) in bones.iter().enumerate() {
            match b.parent {
                Some(p) if p < n => children[p].push(i),
                _ => roots.push(i),
            }
        }
        let is_ik = |i: usize| matches!(bones[i].role, Role::LegIk { .. });
        let mut order = Vec::with_capacity(n);
        let mut deferred = Vec::new();
        let mut seen = vec![false; n];
        let mut stack: Vec<usize> = roots.iter().rev().copied().collect();
        while let Some(i) = stack.pop() {
            if seen[i] {
                continue;
            }
            seen[i] = true;
            if is_ik(i) {
                deferred.push(i);
                continue;
            }
            order.push(i);
            stack.extend(children[i].iter().rev());
        }
        while let Some(i) = deferred.pop() {
            order.push(i);
            let mut sub: Vec<usize> = children[i].iter().rev().copied().collect();
            while let Some(c) = sub.pop() {
                if !seen[c] {
                    seen[c] = true;
                    order.push(c);
                    sub.extend(children[c].iter().rev());
                }
            }
        }
        // Bones on a parent cycle (a broken file) are evaluated last, from the origin.
        order.extend((0..n).filter(|&i| !seen[i]));
        Rig {
            model_name,
            bones,
            order,
            ik,
            centre,
            hips,
            hip_rest_m,
            scale,
        }
    }

    /// Index of the bone of this name.
    pub fn find(&self, name: &str) -> Option<usize> {
        let key = bones::key(name);
        self.bones.iter().position(|b| bones::key(&b.name) == key)
    }

    /// The bones a VMD keys for this rig: those that follow a joint, and the IK bones.
    pub fn keyed(&self, i: usize) -> bool {
        self.bones[i].joint.is_some() || matches!(self.bones[i].role, Role::LegIk { .. })
    }

    /// Whether the bone moves by translation too.
    pub fn translates(&self, i: usize) -> bool {
        !matches!(self.bones[i].role, Role::Plain)
    }

    /// The rig's pose for our skeleton's world rotations and positions (one frame of a dance),
    /// written into `out`.
    pub fn retarget(&self, world: &[Quat], positions: &[Vec3], out: &mut RigPose) {
        let hip_goal = positions[self.hips.index()] * self.scale;
        for &i in &self.order {
            let b = &self.bones[i];
            let (wp, pp, rp) = self.parent_state(i, out);
            let w = match (b.joint, b.role) {
                (_, Role::LegIk { ankle }) => out.world[ankle],
                (Some(j), _) => (world[j.index()] * b.align).normalize(),
                (None, _) => wp,
            };
            let offset = b.rest_m - rp;
            let position = match b.role {
                Role::Plain => pp + wp * offset,
                Role::Centre => hip_goal - w * (self.hip_rest_m - b.rest_m),
                Role::LegIk { ankle } => out.positions[ankle],
            };
            out.rotations[i] = (wp.inverse() * w).normalize();
            out.translations[i] = match b.role {
                Role::Plain => Vec3::ZERO,
                _ => wp.inverse() * (position - pp) - offset,
            };
            out.world[i] = w;
            out.positions[i] = position;
        }
    }

    /// World rotations and positions of every bone from the local rotations and translations in
    /// `pose` (forward kinematics, as MMD plays a motion before any IK).
    pub fn forward_kinematics(&self, pose: &mut RigPose) {
        for &i in &self.order {
            let (wp, pp, rp) = self.parent_state(i, pose);
            let offset = self.bones[i].rest_m - rp + pose.translations[i];
            pose.positions[i] = pp + wp * offset;
            pose.world[i] = (wp * pose.rotations[i]).normalize();
        }
    }

    /// World rotation, position and rest position of bone `i`'s parent (the origin for a root).
    fn parent_state(&self, i: usize, pose: &RigPose) -> (Quat, Vec3, Vec3) {
        match self.bones[i].parent {
            Some(p) => (pose.world[p], pose.positions[p], self.bones[p].rest_m),
            None => (Quat::IDENTITY, Vec3::ZERO, Vec3::ZERO),
        }
    }

    /// Our skeleton's pose for a rig pose whose world rotations and positions are set: each joint
    /// turned as the first bone that follows it (`W_joint = W_bone · A⁻¹`), joints no bone
    /// follows keeping their rest relative to their parent, and the root moved so that the hips
    /// stand where the rig's do.
    pub fn to_pose(&self, pose: &RigPose, skeleton: &Skeleton) -> Pose {
        let n = skeleton.len();
        let mut driver: Vec<Option<usize>> = vec![None; n];
        for (i, b) in self.bones.iter().enumerate() {
            if let Some(j) = b.joint
                && driver[j.index()].is_none()
            {
                driver[j.index()] = Some(i);
            }
        }
        let mut world = vec![Quat::IDENTITY; n];
        let mut out = Pose::rest(n);
        for id in skeleton.ids() {
            let j = id.index();
            let parent = skeleton
                .parent(id)
                .map_or(Quat::IDENTITY, |p| world[p.index()]);
            world[j] = match driver[j] {
                Some(b) => (pose.world[b] * self.bones[b].align.inverse()).normalize(),
                None => parent,
            };
            out.rotations[j] = rotation_vector(parent.inverse() * world[j]);
        }
        let c = &self.bones[self.centre];
        let hips_m = (pose.positions[self.centre]
            + pose.world[self.centre] * (self.hip_rest_m - c.rest_m))
            / self.scale;
        let at_rest_translation = out.positions(skeleton)[self.hips.index()];
        out.root_translation = hips_m - at_rest_translation;
        out
    }
}
