//! VMD export: a dance as a MikuMikuDance motion, for MMD, Blender's mmd_tools, three.js and the
//! rest of MMD's world.
//!
//! Touch this if MMD plays our files differently from the dance. What [`write`] produces:
//!
//! * **Bones:** MMD's standard names (センター, 上半身, 左腕…), on a rig ([`crate::mmd::rig`]) that is
//!   either MMD's standard bones placed on the character in MMD's rest stance or a PMX model's
//!   own bones (`--pmx`). Each bone's rotation is retargeted from our joints; the centre
//!   (センター) carries the body's translation (the footwork travels with it).
//! * **Leg IK: off.** An IK switch at frame 0 turns 左足ＩＫ, 右足ＩＫ, 左つま先ＩＫ and 右つま先ＩＫ
//!   off, so MMD plays the legs by their rotations; the IK bones are still keyed where the ankles
//!   are and turned like them, so a player that ignores the switch (three.js) solves the same feet.
//! * **Frame and unit:** MMD's left-handed frame, 1 unit = 8 cm, frames of 1/30 s: the recording
//!   must be sampled at 30 fps.
//! * **Keys:** every bone's motion reduced to keys with fitted Bézier curves
//!   ([`crate::mmd::reduce`]), then replayed on the rig and checked against the dense motion: if
//!   any bone strays more than [`MAX_ERROR_M`] (or more than [`RMS_ERROR_M`] RMS), the
//!   tolerance is halved and the reduction done again.
//! * **Names:** Shift-JIS, at most 15 bytes (a name that does not fit is an error, never cut).

use std::path::Path;

use glam::{Quat, Vec3};

use super::{ExportError, Recording};
use crate::mmd::bones::IK_BONES;
use crate::mmd::frame::{self, METRES_PER_UNIT};
use crate::mmd::names::{MODEL_NAME_BYTES, encoded_len};
use crate::mmd::reduce::{self, Tolerance, Track};
use crate::mmd::replay::Replay;
use crate::mmd::rig::{Rig, RigPose};
use crate::mmd::vmd::{BoneKey, IkSwitch, Vmd, VmdWriteError};

/// Largest distance any rig bone may replay from the dense motion, metres.
pub const MAX_ERROR_M: f32 = 0.012;
/// Largest RMS distance over every bone and frame, metres.
pub const RMS_ERROR_M: f32 = 0.005;
/// The reduction's first tolerance: distance at a bone's reach, metres, and angle.
const FIRST_TOLERANCE: (f32, f32) = (0.004, 0.01);
/// Halvings of the tolerance tried before giving up on the error bounds.
const TIGHTENINGS: usize = 4;

/// A VMD export and what it took.
#[derive(Clone, Debug)]
pub struct VmdExport {
    /// The motion.
    pub vmd: Vmd,
    /// Frames of the motion.
    pub frames: usize,
    /// Bones with keys.
    pub keyed_bones: usize,
    /// Keys written.
    pub keys: usize,
    /// Keys over `frames × keyed bones`.
    pub keyed_fraction: f64,
    /// RMS distance of the replay from the dense motion over every bone and frame, metres.
    pub rms_error_m: f32,
    /// Largest such distance, metres.
    pub max_error_m: f32,
}

/// The dense motion of `rig` for every frame of `recording`.
pub fn rig_motion(recording: &Recording, rig: &Rig) -> Vec<RigPose> {
    let n = recording.joint_count();
    let mut positions = vec![Vec3::ZERO; n];
    let mut world = vec![Quat::IDENTITY; n];
    (0..recording.frame_count())
        .map(|f| {
            recording
                .pose(f)
                .forward_kinematics(&recording.skeleton, &mut positions, &mut world);
            let mut pose = RigPose::rest(rig);
            rig.retarget(&world, &positions, &mut pose);
            pose
        })
        .collect()
}

/// The recording as a VMD for `rig` (see the module docs). The recording must be at 30 fps.
pub fn write(recording: &Recording, rig: &Rig) -> Result<VmdExport, VmdWriteError> {
    assert!(
        (recording.fps - frame::FPS).abs() < 1e-9,
        "a VMD is written from a recording at 30 fps, not {}",
        recording.fps
    );
    let dense = rig_motion(recording, rig);
    let frames = dense.len();
    let keyed: Vec<usize> = (0..rig.bones.len()).filter(|&b| rig.keyed(b)).collect();
    let tracks: Vec<Track> = keyed
        .iter()
        .map(|&b| Track {
            rotations: dense
                .iter()
                .map(|p| frame::rotation_to_mmd(p.rotations[b]))
                .collect(),
            translations: rig.translates(b).then(|| {
                dense
                    .iter()
                    .map(|p| frame::position_to_mmd(p.translations[b]))
                    .collect()
            }),
            reach: reach_m(rig, b) / METRES_PER_UNIT,
        })
        .collect();
    let (mut distance_m, mut angle_rad) = FIRST_TOLERANCE;
    let mut result = None;
    for _ in 0..=TIGHTENINGS {
        let tolerance = Tolerance {
            distance: distance_m / METRES_PER_UNIT,
            angle_rad,
        };
        let mut keys = Vec::new();
        let mut keyed_bones = 0;
        for (track, &b) in tracks.iter().zip(&keyed) {
            let reduced = reduce::reduce(track, tolerance);
            keyed_bones += usize::from(!reduced.is_empty());
            keys.extend(reduced.into_iter().map(|k| BoneKey {
                bone: rig.bones[b].name.clone(),
                frame: k.frame,
                translation: k.translation,
                rotation: k.rotation,
                curves: k.curves,
            }));
        }
        let vmd = Vmd {
            model_name: header_name(&rig.model_name),
            bones: keys,
            ik: vec![IkSwitch {
                frame: 0,
                visible: true,
                bones: IK_BONES
                    .iter()
                    .filter(|n| rig.find(n).is_some())
                    .map(|n| ((*n).to_owned(), false))
                    .collect(),
            }],
        };
        let (rms_error_m, max_error_m) = replay_error(&vmd, rig, &dense);
        let export = VmdExport {
            frames,
            keyed_bones,
            keys: vmd.bones.len(),
            keyed_fraction: vmd.bones.len() as f64 / (frames * keyed_bones).max(1) as f64,
            rms_error_m,
            max_error_m,
            vmd,
        };
        let good = max_error_m <= MAX_ERROR_M && rms_error_m <= RMS_ERROR_M;
        result = Some(export);
        if good {
            break;
        }
        distance_m *= 0.5;
        angle_rad *= 0.5;
    }
    let export = result.expect("at least one reduction");
    export.vmd.to_bytes()?;
    Ok(export)
}

/// Writes the recording as a VMD for `rig` to `path`, atomically.
pub fn save_vmd(path: &Path, recording: &Recording, rig: &Rig) -> Result<VmdExport, ExportError> {
    let export = write(recording, rig).map_err(|e| ExportError::Io {
        path: path.to_owned(),
        source: std::io::Error::other(e.to_string()),
    })?;
    let bytes = export.vmd.to_bytes().map_err(|e| ExportError::Io {
        path: path.to_owned(),
        source: std::io::Error::other(e.to_string()),
    })?;
    crate::fsutil::write_atomic(path, &bytes).map_err(|source| ExportError::Io {
        path: path.to_owned(),
        source,
    })?;
    Ok(export)
}

/// RMS and largest distance, metres, of every rig bone replayed from `vmd` (IK as the file
/// switches it: off) from the dense motion.
pub fn replay_error(vmd: &Vmd, rig: &Rig, dense: &[RigPose]) -> (f32, f32) {
    let replay = Replay::new(vmd, rig);
    let mut pose = RigPose::rest(rig);
    let (mut sum, mut count, mut max) = (0.0f64, 0usize, 0.0f32);
    for (f, want) in dense.iter().enumerate() {
        replay.pose_at(f as f64, &mut pose);
        for (a, b) in pose.positions.iter().zip(&want.positions) {
            let d = a.distance(*b);
            sum += f64::from(d * d);
            count += 1;
            max = max.max(d);
        }
    }
    (((sum / count.max(1) as f64).sqrt()) as f32, max)
}

/// Distance from bone `b` to its farthest descendant at rest, metres (at least 1 cm).
fn reach_m(rig: &Rig, b: usize) -> f32 {
    let mut reach = 0.01f32;
    for (i, bone) in rig.bones.iter().enumerate() {
        let mut at = bone.parent;
        let mut guard = 0;
        while let Some(p) = at {
            if p == b {
                reach = reach.max(rig.bones[i].rest_m.distance(rig.bones[b].rest_m));
                break;
            }
            at = rig.bones[p].parent;
            guard += 1;
            if guard > rig.bones.len() {
                break;
            }
        }
    }
    reach
}

/// The model name cut (at a character) to fit the header's 20 Shift-JIS bytes; characters
/// Shift-JIS lacks are dropped.
fn header_name(name: &str) -> String {
    let mut out = String::new();
    for c in name.chars() {
        let mut next = out.clone();
        next.push(c);
        match encoded_len(&next) {
            Some(len) if len <= MODEL_NAME_BYTES => out = next,
            Some(_) => break,
            None => {}
        }
    }
    out
}
