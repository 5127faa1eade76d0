//! Export: taking a dance elsewhere. [`record`] samples a [`Performer`] into a [`Recording`]
//! (poses and joint positions at a fixed frame rate); [`bvh`] writes it as BVH (and reads BVH back,
//! for `pirouette score` and round trips), [`json`] as joint positions, [`gltf`] as a skinned glTF
//! character with one animation; [`video`] renders the dance offscreen into MP4, GIF or PNG frames.
//!
//! Touch this to add an export format (a sibling file taking a [`Recording`]). Every writer formats
//! numbers with a fixed precision (`fixed`) and saves through [`crate::fsutil::write_atomic`], so
//! the same inputs give a byte-identical file and a crash never leaves half of one. Units: the
//! library works in metres; BVH files are written in **centimetres** (what Blender and most tools
//! expect), JSON and glTF in metres.

pub mod bvh;
pub mod gltf;
pub mod json;
pub mod video;
pub mod vmd;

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

/// Formats `x` with `decimals` places, never as `-0.000…`: exactly what `format!("{x:.decimals$}")`
/// prints (the exact binary value rounded half to even), with the sign dropped when every digit
/// is zero.
pub(crate) fn fixed(x: f64, decimals: usize, out: &mut String) {
    if !fixed_exact(x, decimals, out) {
        fixed_std(x, decimals, out);
    }
}

/// [`fixed`] through the standard formatter (NaN, infinities, huge values, many decimals).
fn fixed_std(x: f64, decimals: usize, out: &mut String) {
    use std::fmt::Write;
    let start = out.len();
    write!(out, "{x:.decimals$}").expect("writing to a String");
    let written = &out[start..];
    if written.starts_with('-') && written[1..].bytes().all(|b| b == b'0' || b == b'.') {
        out.remove(start);
    }
}

/// [`fixed`] in integer arithmetic, for finite `|x| < 2^53` and at most 9 decimals; returns
/// false (writing nothing) otherwise. `x = m · 2^e` exactly, so `x · 10^d = m · 10^d / 2^-e` is
/// split into quotient and remainder and rounded half to even, as the standard formatter does.
fn fixed_exact(x: f64, decimals: usize, out: &mut String) -> bool {
    const POW10: [u64; 10] = [
        1,
        10,
        100,
        1_000,
        10_000,
        100_000,
        1_000_000,
        10_000_000,
        100_000_000,
        1_000_000_000,
    ];
    if decimals >= POW10.len() || !x.is_finite() || x.abs() >= 9_007_199_254_740_992.0 {
        return false;
    }
    let bits = x.to_bits();
    let negative = bits >> 63 != 0;
    let biased = ((bits >> 52) & 0x7ff) as i32;
    let fraction = bits & ((1u64 << 52) - 1);
    let (m, e) = if biased == 0 {
        (fraction, -1074)
    } else {
        (fraction | (1u64 << 52), biased - 1075)
    };
    let scale = u128::from(POW10[decimals]);
    // m < 2^53 and scale < 2^30, so every product fits in 128 bits.
    let scaled = if e >= 0 {
        (u128::from(m) << e) * scale
    } else {
        let k = e.unsigned_abs();
        let p = u128::from(m) * scale;
        if k >= 128 {
            0
        } else {
            let q = p >> k;
            let r = p - (q << k);
            let half = 1u128 << (k - 1);
            if r > half || (r == half && q & 1 == 1) {
                q + 1
            } else {
                q
            }
        }
    };
    let mut buf = [0u8; 32];
    let mut at = buf.len();
    // Split in 64 bits where the value allows (every number a BVH or JSON file holds): 128-bit
    // division is a slow library call.
    let (int, mut frac) = match u64::try_from(scaled) {
        Ok(s) => (s / POW10[decimals], s % POW10[decimals]),
        Err(_) => ((scaled / scale) as u64, (scaled % scale) as u64),
    };
    for _ in 0..decimals {
        at -= 1;
        buf[at] = b'0' + (frac % 10) as u8;
        frac /= 10;
    }
    if decimals > 0 {
        at -= 1;
        buf[at] = b'.';
    }
    let mut int = int;
    loop {
        at -= 1;
        buf[at] = b'0' + (int % 10) as u8;
        int /= 10;
        if int == 0 {
            break;
        }
    }
    if negative && scaled != 0 {
        at -= 1;
        buf[at] = b'-';
    }
    out.push_str(std::str::from_utf8(&buf[at..]).expect("ASCII digits"));
    true
}

#[cfg(test)]
mod tests;
