//! Joint positions as JSON: `{"fps": …, "joints": [names], "frames": [[[x, y, z], …], …],
//! "root": [[x, y, z, qx, qy, qz, qw], …]}`, one line per frame, positions in **metres** (Y up)
//! with 6 decimals (1 µm, fine enough for jerk); `root` is the root joint's translation from rest
//! and its rotation (a unit quaternion) in each frame, so a travelling, turning dancer's path and
//! facing read straight off. For plotting, metrics and other tools. [`read`] loads such a file back (what `pirouette score`
//! does with `.json`).
//!
//! [`JsonWriter`] writes it as frames are performed. Touch this if the shape changes; it is a
//! stable interface, so add keys rather than change them.

use std::fs::File;
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use glam::{Quat, Vec3};
use serde::Deserialize;

use super::{ExportError, FrameSink, Frames, Recording, fixed, save_with};
use crate::choreo::perform::Performer;
use crate::pose::Pose;
use crate::skeleton::Skeleton;

/// Decimals of every coordinate (metres).
const DECIMALS: usize = 6;

/// Writes the JSON positions to `out` as frames arrive: the header at once, then one line a
/// frame.
pub struct JsonWriter<W: Write> {
    out: W,
    /// Frames written so far.
    frames: u64,
    /// The line being formatted.
    line: String,
    /// Each frame's root translation and rotation as text, spilled to an anonymous temporary
    /// file and copied in after the frames, so the export holds no frame it has written.
    roots: BufWriter<File>,
    /// Roots noted so far.
    root_count: u64,
}

impl<W: Write> JsonWriter<W> {
    /// Starts the positions of `skeleton` at `fps`, writing the header.
    pub fn new(mut out: W, skeleton: &Skeleton, fps: f64) -> std::io::Result<Self> {
        let mut header = String::new();
        header.push_str("{\"fps\":");
        header.push_str(&serde_json::to_string(&fps).expect("a finite number"));
        header.push_str(",\"joints\":[");
        for (i, j) in skeleton.joints().iter().enumerate() {
            if i > 0 {
                header.push(',');
            }
            header.push_str(&serde_json::to_string(&j.name).expect("a string"));
        }
        header.push_str("],\"frames\":[");
        out.write_all(header.as_bytes())?;
        Ok(Self {
            out,
            frames: 0,
            line: String::with_capacity(32 * skeleton.len() + 8),
            roots: BufWriter::new(tempfile::tempfile()?),
            root_count: 0,
        })
    }

    /// Adds the next frame's joint positions.
    pub fn push(&mut self, positions: &[Vec3]) -> std::io::Result<()> {
        let out = &mut self.line;
        out.clear();
        out.push_str(if self.frames == 0 { "\n[" } else { ",\n[" });
        for (i, p) in positions.iter().enumerate() {
            out.push_str(if i == 0 { "[" } else { ",[" });
            for (c, v) in p.to_array().into_iter().enumerate() {
                if c > 0 {
                    out.push(',');
                }
                fixed(f64::from(v), DECIMALS, out);
            }
            out.push(']');
        }
        out.push(']');
        self.frames += 1;
        self.out.write_all(self.line.as_bytes())
    }

    /// Notes the root of the frame last pushed (its translation from rest and its rotation).
    pub fn push_root(&mut self, pose: &Pose) -> std::io::Result<()> {
        let t = pose.root_translation;
        let q = pose
            .rotations
            .first()
            .map_or(Quat::IDENTITY, |r| Quat::from_scaled_axis(*r));
        let out = &mut self.line;
        out.clear();
        out.push_str(if self.root_count == 0 { "\n[" } else { ",\n[" });
        for (c, v) in [t.x, t.y, t.z, q.x, q.y, q.z, q.w].into_iter().enumerate() {
            if c > 0 {
                out.push(',');
            }
            fixed(f64::from(v), DECIMALS, out);
        }
        out.push(']');
        self.root_count += 1;
        self.roots.write_all(self.line.as_bytes())
    }

    /// Closes the document and returns the output.
    pub fn finish(mut self) -> std::io::Result<W> {
        self.out.write_all(b"\n],\"root\":[")?;
        let mut roots = self.roots.into_inner().map_err(|e| e.into_error())?;
        roots.seek(SeekFrom::Start(0))?;
        std::io::copy(&mut roots, &mut self.out)?;
        self.out.write_all(b"\n]}\n")?;
        self.out.flush()?;
        Ok(self.out)
    }
}

impl<W: Write> FrameSink for JsonWriter<W> {
    type Error = std::io::Error;

    fn frame(&mut self, pose: &Pose, positions: &[Vec3]) -> std::io::Result<()> {
        self.push(positions)?;
        self.push_root(pose)
    }
}

/// The JSON text of a recording's joint positions.
pub fn write(recording: &Recording) -> String {
    let mut out = Vec::new();
    let mut writer =
        JsonWriter::new(&mut out, &recording.skeleton, recording.fps).expect("writing to memory");
    recording.replay(&mut writer).expect("writing to memory");
    writer.finish().expect("writing to memory");
    String::from_utf8(out).expect("JSON text is UTF-8")
}

/// Writes a recording's joint positions as JSON to `path`, atomically.
pub fn save_json(path: &Path, recording: &Recording) -> Result<(), ExportError> {
    save_with(path, |file| {
        let mut writer = JsonWriter::new(file, &recording.skeleton, recording.fps)?;
        recording.replay(&mut writer)?;
        writer.finish().map(drop)
    })
}

/// Performs `frames` of `performer` and writes their joint positions as JSON to `path` as they
/// are performed, atomically.
pub fn export(path: &Path, performer: &mut Performer, frames: Frames) -> Result<(), ExportError> {
    let skeleton = performer.body().skeleton().clone();
    save_with(path, |file| {
        let mut writer = JsonWriter::new(file, &skeleton, frames.fps)?;
        super::perform(performer, frames, &mut writer)?;
        writer.finish().map(drop)
    })
}

/// Joint positions read back from a JSON export.
#[derive(Clone, Debug, PartialEq)]
pub struct Positions {
    /// Frames per second.
    pub fps: f64,
    /// Joint names.
    pub joints: Vec<String>,
    /// Positions, `frames × joints`, metres.
    pub positions: Vec<Vec3>,
}

/// Error reading a positions file.
#[derive(Debug, thiserror::Error)]
pub enum JsonError {
    /// The file could not be read.
    #[error("{}: cannot read: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The file is not a positions export.
    #[error("{}: {message}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong, in one line.
        message: String,
    },
}

#[derive(Deserialize)]
struct PositionsJson {
    fps: f64,
    joints: Vec<String>,
    frames: Vec<Vec<[f32; 3]>>,
}

/// Reads a JSON positions export.
pub fn read(path: &Path) -> Result<Positions, JsonError> {
    let invalid = |message: String| JsonError::Invalid {
        path: path.to_owned(),
        message,
    };
    let text = std::fs::read_to_string(path).map_err(|source| JsonError::Io {
        path: path.to_owned(),
        source,
    })?;
    let file: PositionsJson = serde_json::from_str(&text).map_err(|e| invalid(e.to_string()))?;
    if !(file.fps.is_finite() && file.fps > 0.0) {
        return Err(invalid(format!("fps {} must be positive", file.fps)));
    }
    let n = file.joints.len();
    let mut positions = Vec::with_capacity(file.frames.len() * n);
    for (f, frame) in file.frames.iter().enumerate() {
        if frame.len() != n {
            return Err(invalid(format!(
                "frame {f} has {} positions for {n} joints",
                frame.len()
            )));
        }
        positions.extend(frame.iter().map(|p| Vec3::from_array(*p)));
    }
    Ok(Positions {
        fps: file.fps,
        joints: file.joints,
        positions,
    })
}
