//! Playing a VMD on a rig as MMD does: each bone's keys interpolated with their curves (slerp for
//! rotations, each translation axis on its own curve), held before the first key and after the
//! last, then forward kinematics, then the IK chains that are switched on.
//!
//! Touch this if our reading of a motion differs from MMD's. Keys of bones the rig does not have
//! are counted and left out; two keys of one bone on the same frame keep the later in the file.

use std::collections::BTreeMap;

use glam::{Quat, Vec3};

use super::frame;
use super::ik;
use super::rig::{Rig, RigPose};
use super::vmd::{BoneKey, Vmd};

/// A VMD's keys sorted per rig bone, ready to be sampled at any frame.
#[derive(Clone, Debug)]
pub struct Replay<'a> {
    rig: &'a Rig,
    tracks: Vec<Vec<&'a BoneKey>>,
    vmd: &'a Vmd,
    /// Names of keyed bones the rig lacks, each once.
    pub unknown: Vec<String>,
}

impl<'a> Replay<'a> {
    /// Sorts `vmd`'s keys onto `rig`'s bones.
    pub fn new(vmd: &'a Vmd, rig: &'a Rig) -> Replay<'a> {
        let mut by_bone: Vec<BTreeMap<u32, &BoneKey>> = vec![BTreeMap::new(); rig.bones.len()];
        let mut index: BTreeMap<&str, Option<usize>> = BTreeMap::new();
        let mut unknown = Vec::new();
        for key in &vmd.bones {
            let bone = *index
                .entry(key.bone.as_str())
                .or_insert_with(|| rig.find(&key.bone));
            match bone {
                Some(b) => {
                    by_bone[b].insert(key.frame, key);
                }
                None if !unknown.contains(&key.bone) => unknown.push(key.bone.clone()),
                None => {}
            }
        }
        Replay {
            rig,
            tracks: by_bone
                .into_iter()
                .map(|m| m.into_values().collect())
                .collect(),
            vmd,
            unknown,
        }
    }

    /// Whether rig bone `b` has keys.
    pub fn has_keys(&self, b: usize) -> bool {
        !self.tracks[b].is_empty()
    }

    /// Number of rig bones with at least one key.
    pub fn keyed_bones(&self) -> usize {
        self.tracks.iter().filter(|t| !t.is_empty()).count()
    }

    /// The rig's pose at `frame` (fractional frames interpolate too), IK solved where on.
    pub fn pose_at(&self, frame: f64, pose: &mut RigPose) {
        for (b, track) in self.tracks.iter().enumerate() {
            let (r, t) = sample(track, frame);
            pose.rotations[b] = frame::rotation_from_mmd(r);
            pose.translations[b] = frame::position_from_mmd(t);
        }
        self.rig.forward_kinematics(pose);
        let at = frame.max(0.0).floor() as u32;
        for chain in &self.rig.ik {
            if self.vmd.ik_on(&self.rig.bones[chain.bone].name, at) {
                ik::solve(self.rig, chain, pose);
            }
        }
    }
}

/// One bone's rotation and translation (MMD's frame) at `frame` from its sorted keys.
pub fn sample(track: &[&BoneKey], frame: f64) -> (Quat, Vec3) {
    let Some(first) = track.first() else {
        return (Quat::IDENTITY, Vec3::ZERO);
    };
    let next = track.partition_point(|k| f64::from(k.frame) <= frame);
    if next == 0 {
        return (first.rotation.normalize(), first.translation);
    }
    let a = track[next - 1];
    let Some(b) = track.get(next) else {
        return (a.rotation.normalize(), a.translation);
    };
    let t = (frame - f64::from(a.frame)) / f64::from(b.frame - a.frame);
    let c = b.curves;
    let lerp =
        |x: f32, y: f32, curve: super::bezier::Bezier| x + (y - x) * curve.progress(t) as f32;
    let translation = Vec3::new(
        lerp(a.translation.x, b.translation.x, c.x),
        lerp(a.translation.y, b.translation.y, c.y),
        lerp(a.translation.z, b.translation.z, c.z),
    );
    let rotation = slerp(a.rotation, b.rotation, c.rotation.progress(t) as f32);
    (rotation, translation)
}

/// Spherical interpolation the short way round (as MMD and three.js do), of `a` and `b` made
/// unit length.
pub fn slerp(a: Quat, b: Quat, u: f32) -> Quat {
    let (a, b) = (a.normalize(), b.normalize());
    let b = if a.dot(b) < 0.0 { -b } else { b };
    a.slerp(b, u).normalize()
}
