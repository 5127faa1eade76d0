//! Export: taking a dance elsewhere. [`record`] samples a [`Performer`] into a [`Recording`]
//! (poses and joint positions at a fixed frame rate); [`bvh`] writes it as BVH (and reads BVH back,
//! for `pirouette score` and round trips); [`json`] writes joint positions as JSON.
//!
//! Touch this to add an export format (a sibling file taking a [`Recording`]). Every writer formats
//! numbers with a fixed precision and saves through [`crate::fsutil::write_atomic`], so the same
//! inputs give a byte-identical file and a crash never leaves half of one. Units: the library works
//! in metres; BVH files are written in **centimetres** (what Blender and most tools expect), JSON in
//! metres. Later: video and glTF.

pub mod bvh;
pub mod json;

use std::path::{Path, PathBuf};

use glam::Vec3;

use crate::choreo::perform::Performer;
use crate::pose::Pose;
use crate::skeleton::Skeleton;

/// A performance sampled at a fixed frame rate: per frame, every joint's local rotation, the root
/// translation, and every joint's world position.
#[derive(Clone, Debug, PartialEq)]
pub struct Recording {
    /// Frames per second.
    pub fps: f64,
    /// The skeleton danced.
    pub skeleton: Skeleton,
    /// Root translation from rest per frame, metres.
    pub root_translations: Vec<Vec3>,
    /// Local rotation vectors, `frames × joints`, radians.
    pub rotations: Vec<Vec3>,
    /// World joint positions, `frames × joints`, metres.
    pub positions: Vec<Vec3>,
}

impl Recording {
    /// Number of frames.
    pub fn frame_count(&self) -> usize {
        self.root_translations.len()
    }

    /// Number of joints.
    pub fn joint_count(&self) -> usize {
        self.skeleton.len()
    }

    /// Frame `f`'s world joint positions, metres.
    pub fn frame_positions(&self, f: usize) -> &[Vec3] {
        let n = self.joint_count();
        &self.positions[f * n..(f + 1) * n]
    }

    /// Frame `f`'s pose.
    pub fn pose(&self, f: usize) -> Pose {
        let n = self.joint_count();
        Pose {
            root_translation: self.root_translations[f],
            rotations: self.rotations[f * n..(f + 1) * n].to_vec(),
        }
    }
}

/// Samples `performer` from time 0 to `duration_s` (inclusive) at `fps`: frame `f` is the
/// performance at `f / fps` seconds (to the performer's internal step).
pub fn record(performer: &mut Performer, fps: f64, duration_s: f64) -> Recording {
    assert!(fps.is_finite() && fps > 0.0, "fps must be positive");
    let frames = (duration_s.max(0.0) * fps + 1e-9).floor() as usize + 1;
    let skeleton = performer.body().skeleton().clone();
    let n = skeleton.len();
    let mut recording = Recording {
        fps,
        skeleton,
        root_translations: Vec::with_capacity(frames),
        rotations: Vec::with_capacity(frames * n),
        positions: Vec::with_capacity(frames * n),
    };
    let mut pose = Pose::rest(n);
    performer.seek(0.0);
    for f in 0..frames {
        performer.step_to(f as f64 / fps);
        performer.write_pose(&mut pose);
        recording.root_translations.push(pose.root_translation);
        recording.rotations.extend_from_slice(&pose.rotations);
        recording.positions.extend_from_slice(performer.positions());
    }
    recording
}

/// Error writing an export.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// The file could not be written.
    #[error("{}: cannot write: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
}

pub(crate) fn save(path: &Path, text: &str) -> Result<(), ExportError> {
    crate::fsutil::write_atomic(path, text.as_bytes()).map_err(|source| ExportError::Io {
        path: path.to_owned(),
        source,
    })
}

/// Formats `x` with `decimals` places, never as `-0.000…`.
pub(crate) fn fixed(x: f64, decimals: usize, out: &mut String) {
    use std::fmt::Write;
    let start = out.len();
    write!(out, "{x:.decimals$}").expect("writing to a String");
    let written = &out[start..];
    if written.starts_with('-') && written[1..].bytes().all(|b| b == b'0' || b == b'.') {
        out.remove(start);
    }
}
