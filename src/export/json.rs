//! Joint positions as JSON: `{"fps": …, "joints": [names], "frames": [[[x, y, z], …], …]}`, one
//! line per frame, positions in **metres** (Y up) with 6 decimals (1 µm, fine enough for jerk),
//! for plotting, metrics and other tools. [`read`] loads such a file back (what `pirouette score`
//! does with `.json`).
//!
//! Touch this if the shape changes; it is a stable interface, so add keys rather than change them.

use std::path::{Path, PathBuf};

use glam::Vec3;
use serde::Deserialize;

use super::{ExportError, Recording, fixed, save};

/// Decimals of every coordinate (metres).
const DECIMALS: usize = 6;

/// The JSON text of a recording's joint positions.
pub fn write(recording: &Recording) -> String {
    let n = recording.joint_count();
    let mut out = String::with_capacity(64 + n * 24 + recording.frame_count() * n * 30);
    out.push_str("{\"fps\":");
    out.push_str(&serde_json::to_string(&recording.fps).expect("a finite number"));
    out.push_str(",\"joints\":[");
    for (i, j) in recording.skeleton.joints().iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        out.push_str(&serde_json::to_string(&j.name).expect("a string"));
    }
    out.push_str("],\"frames\":[");
    for f in 0..recording.frame_count() {
        out.push_str(if f == 0 { "\n[" } else { ",\n[" });
        for (i, p) in recording.frame_positions(f).iter().enumerate() {
            out.push_str(if i == 0 { "[" } else { ",[" });
            for (c, v) in p.to_array().into_iter().enumerate() {
                if c > 0 {
                    out.push(',');
                }
                fixed(f64::from(v), DECIMALS, &mut out);
            }
            out.push(']');
        }
        out.push(']');
    }
    out.push_str("\n]}\n");
    out
}

/// Writes a recording's joint positions as JSON to `path`, atomically.
pub fn save_json(path: &Path, recording: &Recording) -> Result<(), ExportError> {
    save(path, &write(recording))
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
