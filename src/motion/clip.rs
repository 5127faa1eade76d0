//! A motion as poses of one of our models, frame by frame: BVH joints mapped onto the model's by
//! name (exact, else through the common rigs' names), or a VMD replayed on MMD's standard rig
//! placed on the model.
//!
//! Touch this to read another motion format. A BVH joint's world rotation becomes the model
//! joint's, aligned by the shortest arc from the model's rest bone to the BVH's (from the joint to
//! its first mapped child), so a T-posed BVH drives an arms-down model sensibly; a BVH written
//! from the same model aligns by the identity and comes back exactly. Model joints no BVH joint
//! maps to keep their rest relative to their parent. The root's translation follows the BVH's,
//! scaled by the ratio of hip heights: the first frame stands where the model stands at rest.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use glam::{DQuat, DVec3, Quat};

use crate::export::bvh::{self, Bvh, BvhError, Channel};
use crate::mmd::frame;
use crate::mmd::replay::Replay;
use crate::mmd::rig::{Rig, RigError, RigPose, human_joint};
use crate::mmd::vmd::{Vmd, VmdError};
use crate::pose::Pose;
use crate::skeleton::limits::rotation_vector;
use crate::skeleton::{JointId, Skeleton};

/// A motion on a model.
#[derive(Clone, Debug)]
pub struct Clip {
    /// The file it came from.
    pub path: PathBuf,
    /// Frames per second.
    pub fps: f64,
    /// The model's pose at every frame.
    pub poses: Vec<Pose>,
    /// Source joint (or bone) names matched, with the model joint each drives.
    pub matched: Vec<(String, String)>,
    /// Source joints (or keyed bones) that match nothing on the model.
    pub unknown: Vec<String>,
}

impl Clip {
    /// Duration from the first frame to the last, seconds.
    pub fn duration_s(&self) -> f64 {
        self.poses.len().saturating_sub(1) as f64 / self.fps
    }
}

/// Why a motion could not be read onto a model: every message names the file.
#[derive(Debug, thiserror::Error)]
pub enum MotionError {
    /// A bad BVH file.
    #[error(transparent)]
    Bvh(#[from] BvhError),
    /// A bad VMD file.
    #[error(transparent)]
    Vmd(#[from] VmdError),
    /// The model cannot carry MMD's bones.
    #[error("{}: {source}", path.display())]
    Rig {
        /// The motion file.
        path: PathBuf,
        /// Why.
        source: RigError,
    },
    /// Nothing in the motion matches the model.
    #[error("{}: none of its {what} ({names}) matches a joint of model `{model}`", path.display())]
    NoMatch {
        /// The file.
        path: PathBuf,
        /// `joints` or `keyed bones`.
        what: &'static str,
        /// The first few names.
        names: String,
        /// The model.
        model: String,
    },
    /// Neither `.bvh` nor `.vmd`.
    #[error("{}: unknown motion format; give a `.bvh` or a `.vmd` file", path.display())]
    Format {
        /// The file.
        path: PathBuf,
    },
    /// A motion with no frames.
    #[error("{}: the motion has no frames", path.display())]
    Empty {
        /// The file.
        path: PathBuf,
    },
}

/// Reads the motion at `path` (`.bvh` or `.vmd`) onto `skeleton`.
pub fn load(path: &Path, skeleton: &Skeleton) -> Result<Clip, MotionError> {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("bvh") => from_bvh(&bvh::load(path)?, path, skeleton),
        Some("vmd") => from_vmd(
            &Vmd::load(path)?,
            path,
            &standard_rig(path, skeleton)?,
            skeleton,
        ),
        _ => Err(MotionError::Format {
            path: path.to_owned(),
        }),
    }
}

/// MMD's standard rig on `skeleton`, its error naming the motion file.
pub fn standard_rig(path: &Path, skeleton: &Skeleton) -> Result<Rig, MotionError> {
    Rig::standard(skeleton).map_err(|source| MotionError::Rig {
        path: path.to_owned(),
        source,
    })
}

fn first_names(names: impl Iterator<Item = String>) -> String {
    let names: Vec<String> = names.collect();
    let mut shown = names.iter().take(6).cloned().collect::<Vec<_>>().join(", ");
    if names.len() > 6 {
        shown.push_str(&format!(", … {} in all", names.len()));
    }
    if shown.is_empty() {
        shown = "none".to_owned();
    }
    shown
}

/// A VMD replayed on `rig` (IK solved where the file leaves it on), frame 0 to its last key, as
/// poses of `skeleton` (the skeleton the rig was made for).
pub fn from_vmd(
    vmd: &Vmd,
    path: &Path,
    rig: &Rig,
    skeleton: &Skeleton,
) -> Result<Clip, MotionError> {
    let replay = Replay::new(vmd, rig);
    let driven_keyed: Vec<usize> = (0..rig.bones.len())
        .filter(|&b| rig.bones[b].joint.is_some() && replay.has_keys(b))
        .collect();
    if driven_keyed.is_empty() {
        return Err(MotionError::NoMatch {
            path: path.to_owned(),
            what: "keyed bones",
            names: first_names(vmd.bone_names().into_iter().map(str::to_owned)),
            model: skeleton.name().to_owned(),
        });
    }
    let frames = vmd.last_frame() as usize + 1;
    let mut pose = RigPose::rest(rig);
    let mut poses = Vec::with_capacity(frames);
    for f in 0..frames {
        replay.pose_at(f as f64, &mut pose);
        poses.push(rig.to_pose(&pose, skeleton));
    }
    let matched = driven_keyed
        .iter()
        .map(|&b| {
            let joint = rig.bones[b].joint.expect("driven bones have a joint");
            (
                rig.bones[b].name.clone(),
                skeleton.joint(joint).name.clone(),
            )
        })
        .collect();
    Ok(Clip {
        path: path.to_owned(),
        fps: frame::FPS,
        poses,
        matched,
        unknown: replay.unknown.clone(),
    })
}

/// Each BVH joint's world rotation and position at every frame (file units, the file's frame).
fn bvh_world(bvh: &Bvh) -> Vec<Vec<(DQuat, DVec3)>> {
    let n = bvh.joints.len();
    (0..bvh.frame_count())
        .map(|f| {
            let values = &bvh.motion[f * bvh.channel_count..(f + 1) * bvh.channel_count];
            let mut world: Vec<(DQuat, DVec3)> = Vec::with_capacity(n);
            for joint in &bvh.joints {
                let mut rotation = DQuat::IDENTITY;
                let mut translation = joint.offset;
                let mut position = None::<DVec3>;
                for (c, channel) in joint.channels.iter().enumerate() {
                    let v = values[joint.first_channel + c];
                    let p = position.get_or_insert(DVec3::ZERO);
                    match channel {
                        Channel::Xposition => p.x = v,
                        Channel::Yposition => p.y = v,
                        Channel::Zposition => p.z = v,
                        Channel::Xrotation => rotation *= DQuat::from_rotation_x(v.to_radians()),
                        Channel::Yrotation => rotation *= DQuat::from_rotation_y(v.to_radians()),
                        Channel::Zrotation => rotation *= DQuat::from_rotation_z(v.to_radians()),
                    }
                }
                if let Some(p) = position.filter(|_| {
                    joint.channels.iter().any(|c| {
                        matches!(
                            c,
                            Channel::Xposition | Channel::Yposition | Channel::Zposition
                        )
                    })
                }) {
                    translation = p;
                }
                world.push(match joint.parent {
                    None => (rotation, translation),
                    Some(p) => {
                        let (pr, pp) = world[p];
                        (pr * rotation, pp + pr * translation)
                    }
                });
            }
            world
        })
        .collect()
}

/// A BVH mapped onto `skeleton` (see the module docs).
pub fn from_bvh(bvh: &Bvh, path: &Path, skeleton: &Skeleton) -> Result<Clip, MotionError> {
    let n = skeleton.len();
    // Model joint for each BVH joint: the same name, else the same human joint.
    let by_name: HashMap<&str, JointId> = skeleton
        .ids()
        .map(|id| (skeleton.joint(id).name.as_str(), id))
        .collect();
    let mut by_human: HashMap<&'static str, JointId> = HashMap::new();
    for id in skeleton.ids() {
        if let Some(h) = human_joint(&skeleton.joint(id).name) {
            by_human.entry(h).or_insert(id);
        }
    }
    let mut source_of: Vec<Option<usize>> = vec![None; n];
    let mut unknown = Vec::new();
    let mut matched = Vec::new();
    for (s, joint) in bvh.joints.iter().enumerate() {
        let target = by_name
            .get(joint.name.as_str())
            .copied()
            .or_else(|| human_joint(&joint.name).and_then(|h| by_human.get(h).copied()));
        match target {
            Some(j) if source_of[j.index()].is_none() => {
                source_of[j.index()] = Some(s);
                matched.push((joint.name.clone(), skeleton.joint(j).name.clone()));
            }
            _ => unknown.push(joint.name.clone()),
        }
    }
    if matched.is_empty() {
        return Err(MotionError::NoMatch {
            path: path.to_owned(),
            what: "joints",
            names: first_names(bvh.joints.iter().map(|j| j.name.clone())),
            model: skeleton.name().to_owned(),
        });
    }
    if bvh.frame_count() == 0 {
        return Err(MotionError::Empty {
            path: path.to_owned(),
        });
    }
    // Rest positions of the BVH's joints (offsets summed).
    let mut source_rest = vec![DVec3::ZERO; bvh.joints.len()];
    for (s, joint) in bvh.joints.iter().enumerate() {
        source_rest[s] = joint
            .parent
            .map_or(joint.offset, |p| source_rest[p] + joint.offset);
    }
    let model_rest = skeleton.rest_positions();
    // Alignment per mapped joint: the shortest arc from the model's rest bone (to its first
    // mapped descendant) to the BVH's bone between the same two joints.
    let mut align = vec![Quat::IDENTITY; n];
    for id in skeleton.ids() {
        let Some(s) = source_of[id.index()] else {
            continue;
        };
        let mut stack: Vec<JointId> = skeleton.children(id).iter().rev().copied().collect();
        while let Some(c) = stack.pop() {
            if let Some(cs) = source_of[c.index()] {
                let ours = model_rest[c.index()] - model_rest[id.index()];
                let theirs = (source_rest[cs] - source_rest[s]).as_vec3();
                if let (Some(from), Some(to)) = (ours.try_normalize(), theirs.try_normalize()) {
                    align[id.index()] = Quat::from_rotation_arc(from, to);
                }
                break;
            }
            stack.extend(skeleton.children(c).iter().rev());
        }
    }
    let hip_height = |rest: &[f32]| {
        let low = rest.iter().copied().fold(f32::INFINITY, f32::min);
        rest[0] - low
    };
    let model_heights: Vec<f32> = model_rest.iter().map(|p| p.y).collect();
    let source_heights: Vec<f32> = source_rest.iter().map(|p| p.y as f32).collect();
    let (model_h, source_h) = (hip_height(&model_heights), hip_height(&source_heights));
    let scale = if source_h > 1e-6 && model_h > 1e-6 {
        model_h / source_h
    } else {
        1.0
    };
    let root_source = source_of[0];
    let worlds = bvh_world(bvh);
    let start = root_source.map(|s| worlds[0][s].1);
    let mut poses = Vec::with_capacity(worlds.len());
    let mut world = vec![Quat::IDENTITY; n];
    for frame_world in &worlds {
        let mut pose = Pose::rest(n);
        for id in skeleton.ids() {
            let j = id.index();
            let parent = skeleton
                .parent(id)
                .map_or(Quat::IDENTITY, |p| world[p.index()]);
            world[j] = match source_of[j] {
                Some(s) => (frame_world[s].0.as_quat() * align[j].inverse()).normalize(),
                None => parent,
            };
            pose.rotations[j] = rotation_vector(parent.inverse() * world[j]);
        }
        if let (Some(s), Some(start)) = (root_source, start) {
            pose.root_translation = (frame_world[s].1 - start).as_vec3() * scale;
        }
        poses.push(pose);
    }
    Ok(Clip {
        path: path.to_owned(),
        fps: bvh.fps(),
        poses,
        matched,
        unknown,
    })
}
