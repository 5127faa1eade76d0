//! Export: taking a dance elsewhere. [`perform`] steps a [`Performer`] through the [`Frames`] an
//! export holds and hands each frame, as it is performed, to a [`FrameSink`]: the writers of
//! [`bvh`] (BVH, which it also reads back for `pirouette score` and round trips), [`json`] (joint
//! positions) and [`gltf`] (a skinned glTF character with one animation) write it to the file at
//! once, so a long song's export holds a few thousand frames at a time, never the whole dance.
//! [`record`] keeps every frame instead, as a [`Recording`] (for tests and tools that want the
//! numbers); [`video`] renders the dance offscreen into MP4, GIF or PNG frames, and [`sound`]
//! writes the song, loudness-normalised, as WAV.
//!
//! Touch this to add an export format (a sibling file with a writer that is a [`FrameSink`]).
//! Every writer formats numbers with a fixed precision (`fixed`) and saves through
//! [`crate::fsutil::AtomicFile`], so the same inputs give a byte-identical file — streamed or
//! from a [`Recording`] — and a crash never leaves half of one. Units: the library works in
//! metres; BVH files are written in **centimetres** (what Blender and most tools expect), JSON and
//! glTF in metres.

pub mod bvh;
pub mod gltf;
pub mod json;
pub mod sound;
pub mod video;
pub mod vmd;

use std::path::{Path, PathBuf};

use glam::Vec3;

use crate::choreo::perform::Performer;
use crate::pose::Pose;
use crate::skeleton::Skeleton;

/// Which frames of a performance an export holds. Frame `f` is the performance at `f / fps`
/// seconds into the song, on the grid every export of the song at that rate shares; an export
/// holds frames `first .. first + count`, and its own clock starts at 0 on frame `first`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frames {
    /// Frames per second.
    pub fps: f64,
    /// The first frame held, counted from the song's start.
    pub first: u64,
    /// Frames held (at least one).
    pub count: u64,
}

impl Frames {
    /// Every frame from time 0 to `duration_s` inclusive.
    pub fn whole(fps: f64, duration_s: f64) -> Self {
        Self::between(fps, 0.0, duration_s)
    }

    /// The frames whose times lie in `[start_s, end_s]` (at least the first at or after
    /// `start_s`).
    pub fn between(fps: f64, start_s: f64, end_s: f64) -> Self {
        assert!(fps.is_finite() && fps > 0.0, "fps must be positive");
        let first = (start_s.max(0.0) * fps - 1e-9).ceil().max(0.0) as u64;
        let last = (end_s.max(0.0) * fps + 1e-9).floor() as u64;
        Self {
            fps,
            first,
            count: last.saturating_sub(first) + 1,
        }
    }

    /// Song time of the `i`-th frame held, seconds.
    pub fn time_s(&self, i: u64) -> f64 {
        (self.first + i) as f64 / self.fps
    }

    /// Song time of the first frame held, seconds.
    pub fn start_s(&self) -> f64 {
        self.time_s(0)
    }

    /// Song time of the last frame held, seconds.
    pub fn end_s(&self) -> f64 {
        self.time_s(self.count.saturating_sub(1))
    }
}

/// Where performed frames go, one at a time and in order.
pub trait FrameSink {
    /// What can go wrong taking a frame.
    type Error;

    /// Takes the next frame: its pose (local rotations and root translation) and every joint's
    /// world position, metres.
    fn frame(&mut self, pose: &Pose, positions: &[Vec3]) -> Result<(), Self::Error>;
}

/// Performs `frames` of `performer` and hands each to `sink`. The performance starts at time 0,
/// so the motion at the first frame held is the real one; frames before it are stepped through
/// (the physics only) but not handed on.
pub fn perform<S: FrameSink>(
    performer: &mut Performer,
    frames: Frames,
    sink: &mut S,
) -> Result<(), S::Error> {
    let n = performer.body().skeleton().len();
    let mut pose = Pose::rest(n);
    performer.seek(0.0);
    for f in 0..frames.first {
        performer.step_to(f as f64 / frames.fps);
    }
    for i in 0..frames.count {
        performer.step_to(frames.time_s(i));
        performer.write_pose(&mut pose);
        sink.frame(&pose, performer.positions())?;
    }
    Ok(())
}

/// A performance sampled at a fixed frame rate and kept whole: per frame, every joint's local
/// rotation, the root translation, and every joint's world position.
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
    /// An empty recording of `skeleton` at `fps`.
    pub fn new(skeleton: Skeleton, fps: f64) -> Self {
        Self {
            fps,
            skeleton,
            root_translations: Vec::new(),
            rotations: Vec::new(),
            positions: Vec::new(),
        }
    }

    /// Number of frames.
    pub fn frame_count(&self) -> usize {
        self.root_translations.len()
    }

    /// Number of joints.
    pub fn joint_count(&self) -> usize {
        self.skeleton.len()
    }

    /// The frames held, as an export of them counts them.
    pub fn frames(&self) -> Frames {
        Frames {
            fps: self.fps,
            first: 0,
            count: self.frame_count() as u64,
        }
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

    /// Hands every frame, in order, to `sink` (what a writer gets from [`perform`]).
    pub fn replay<S: FrameSink>(&self, sink: &mut S) -> Result<(), S::Error> {
        let n = self.joint_count();
        let mut pose = Pose::rest(n);
        for f in 0..self.frame_count() {
            pose.root_translation = self.root_translations[f];
            pose.rotations
                .copy_from_slice(&self.rotations[f * n..(f + 1) * n]);
            sink.frame(&pose, self.frame_positions(f))?;
        }
        Ok(())
    }
}

impl FrameSink for Recording {
    type Error = std::convert::Infallible;

    fn frame(&mut self, pose: &Pose, positions: &[Vec3]) -> Result<(), Self::Error> {
        self.root_translations.push(pose.root_translation);
        self.rotations.extend_from_slice(&pose.rotations);
        self.positions.extend_from_slice(positions);
        Ok(())
    }
}

/// Samples `performer` from time 0 to `duration_s` (inclusive) at `fps`: frame `f` is the
/// performance at `f / fps` seconds (to the performer's internal step).
pub fn record(performer: &mut Performer, fps: f64, duration_s: f64) -> Recording {
    record_frames(performer, Frames::whole(fps, duration_s))
}

/// Samples `frames` of `performer` (see [`perform`]) into a [`Recording`].
pub fn record_frames(performer: &mut Performer, frames: Frames) -> Recording {
    let skeleton = performer.body().skeleton().clone();
    let n = skeleton.len();
    let mut recording = Recording::new(skeleton, frames.fps);
    let count = frames.count as usize;
    recording.root_translations.reserve(count);
    recording.rotations.reserve(count * n);
    recording.positions.reserve(count * n);
    match perform(performer, frames, &mut recording) {
        Ok(()) => recording,
        Err(never) => match never {},
    }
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

impl ExportError {
    /// An I/O error writing `path`.
    pub(crate) fn io(path: &Path) -> impl FnOnce(std::io::Error) -> ExportError + '_ {
        move |source| ExportError::Io {
            path: path.to_owned(),
            source,
        }
    }
}

/// Writes a file at `path` atomically with `write`, which gets the file to write into.
pub(crate) fn save_with(
    path: &Path,
    write: impl FnOnce(&mut crate::fsutil::AtomicFile) -> std::io::Result<()>,
) -> Result<(), ExportError> {
    let mut file = crate::fsutil::AtomicFile::create(path).map_err(ExportError::io(path))?;
    write(&mut file).map_err(ExportError::io(path))?;
    file.commit().map_err(ExportError::io(path))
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
