//! VMD (Vocaloid Motion Data), MMD's motion file: bone keyframes with Bézier interpolation curves,
//! and the IK switches. Morph, camera, light and shadow sections are written empty and skipped on
//! reading.
//!
//! Touch this if a player reads our files wrongly. The layout, little-endian:
//!
//! * header: 30 bytes `Vocaloid Motion Data 0002` NUL-padded, the model name in 20 bytes of
//!   Shift-JIS (the old `Vocaloid Motion Data file` header has a 10-byte name; it is read too);
//! * bone keyframes: a `u32` count, then 111 bytes each — the bone name (15 bytes), the frame
//!   (`u32`), the translation from rest (3 × `f32`, MMD units, in the parent's frame), the
//!   rotation quaternion `x y z w` (4 × `f32`), and 64 bytes of interpolation: four curves (X, Y,
//!   Z translation and rotation), each `x1 y1 x2 y2` in `0..=127`, interleaved as
//!   `X.x1 Y.x1 Z.x1 R.x1 X.y1 … R.y2` in the first 16 bytes; MMD repeats those 16 bytes shifted
//!   by one byte in each of the next three rows, and so do we. A key's curves shape the segment
//!   that ends at it;
//! * morphs (`u32` count, 23 bytes each), cameras (61), lights (28), self-shadow (9);
//! * IK switches: a `u32` count, then per switch its frame (`u32`), the model's visibility (`u8`),
//!   a `u32` count of IK bones and each bone's name (20 bytes) with its on/off (`u8`).
//!
//! Readers stop where a file ends after a complete section (old files end after the bones or the
//! morphs); a section cut short, a wrong header or a number that is not finite is an error naming
//! the file.

use std::path::{Path, PathBuf};

use glam::{Quat, Vec3};

use super::bezier::Bezier;
use super::names::{self, BONE_NAME_BYTES, IK_NAME_BYTES, MODEL_NAME_BYTES, NameError};

/// The header of the VMD version every current player reads.
pub const MAGIC: &[u8] = b"Vocaloid Motion Data 0002";
/// The header of the first VMD version (10-byte model names).
pub const MAGIC_OLD: &[u8] = b"Vocaloid Motion Data file";

/// Bytes of one bone keyframe.
const BONE_KEY_BYTES: usize = 15 + 4 + 12 + 16 + 64;

/// The four interpolation curves of a bone keyframe.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Curves {
    /// Translation along X.
    pub x: Bezier,
    /// Translation along Y.
    pub y: Bezier,
    /// Translation along Z.
    pub z: Bezier,
    /// Rotation (the slerp's progress).
    pub rotation: Bezier,
}

impl Curves {
    /// All four straight (linear in time).
    pub const LINEAR: Curves = Curves {
        x: Bezier::LINEAR,
        y: Bezier::LINEAR,
        z: Bezier::LINEAR,
        rotation: Bezier::LINEAR,
    };

    /// The 64 interpolation bytes as MMD writes them.
    pub fn to_bytes(self) -> [u8; 64] {
        let c = [self.x, self.y, self.z, self.rotation];
        let mut row = [0u8; 16];
        for (i, b) in c.iter().enumerate() {
            row[i] = b.x1;
            row[4 + i] = b.y1;
            row[8 + i] = b.x2;
            row[12 + i] = b.y2;
        }
        let mut out = [0u8; 64];
        for r in 0..4 {
            for k in 0..16 {
                out[16 * r + k] = match row.get(k + r) {
                    Some(&v) => v,
                    // MMD fills the shifted rows' tails with 01 00 00.
                    None if k + r == 16 => 1,
                    None => 0,
                };
            }
        }
        out
    }

    /// The curves in 64 interpolation bytes (the first row; the others repeat it).
    pub fn from_bytes(bytes: &[u8; 64]) -> Curves {
        let curve = |i: usize| Bezier {
            x1: bytes[i].min(127),
            y1: bytes[4 + i].min(127),
            x2: bytes[8 + i].min(127),
            y2: bytes[12 + i].min(127),
        };
        Curves {
            x: curve(0),
            y: curve(1),
            z: curve(2),
            rotation: curve(3),
        }
    }
}

/// One bone keyframe.
#[derive(Clone, Debug, PartialEq)]
pub struct BoneKey {
    /// The bone's name.
    pub bone: String,
    /// The frame (thirtieths of a second).
    pub frame: u32,
    /// Translation from the bone's rest, MMD units, in its parent's frame.
    pub translation: Vec3,
    /// Rotation from rest, in its parent's frame (MMD's left-handed frame), as the file holds
    /// it (players make it unit length).
    pub rotation: Quat,
    /// The curves of the segment that ends at this key.
    pub curves: Curves,
}

/// One IK switch: from `frame` on, each named IK bone is on or off.
#[derive(Clone, Debug, PartialEq)]
pub struct IkSwitch {
    /// The frame it takes effect.
    pub frame: u32,
    /// Whether the model is shown.
    pub visible: bool,
    /// IK bones and whether each is on.
    pub bones: Vec<(String, bool)>,
}

/// A motion as a VMD file holds it (bones and IK switches).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Vmd {
    /// The model the motion was made for.
    pub model_name: String,
    /// Bone keyframes, in file order.
    pub bones: Vec<BoneKey>,
    /// IK switches, in file order.
    pub ik: Vec<IkSwitch>,
}

/// Why a VMD could not be written.
#[derive(Debug, thiserror::Error)]
pub enum VmdWriteError {
    /// A name does not fit its field.
    #[error("VMD name: {0}")]
    Name(#[from] NameError),
    /// A value is NaN or infinite.
    #[error("bone `{bone}` at frame {frame} has a non-finite value")]
    NonFinite {
        /// The bone.
        bone: String,
        /// The frame.
        frame: u32,
    },
}

/// Why a VMD file could not be read: every message names the file.
#[derive(Debug, thiserror::Error)]
pub enum VmdError {
    /// The file could not be read.
    #[error("{}: cannot read: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The header is not a VMD header.
    #[error("{}: not a VMD motion (it starts with {found:?}, not `Vocaloid Motion Data 0002`)", path.display())]
    Magic {
        /// The file.
        path: PathBuf,
        /// The first bytes, as text.
        found: String,
    },
    /// The file ends inside a section.
    #[error("{}: truncated: the file ends inside {what} (byte {offset} of {len})", path.display())]
    Truncated {
        /// The file.
        path: PathBuf,
        /// What was being read.
        what: String,
        /// Where it was being read.
        offset: usize,
        /// The file's length.
        len: usize,
    },
    /// A number is NaN or infinite.
    #[error("{}: bone keyframe {index} (`{bone}`, frame {frame}) has a non-finite {what}", path.display())]
    NonFinite {
        /// The file.
        path: PathBuf,
        /// Index of the keyframe in the file.
        index: usize,
        /// Its bone.
        bone: String,
        /// Its frame.
        frame: u32,
        /// `translation` or `rotation`.
        what: &'static str,
    },
    /// A rotation is not a rotation (length far from 1).
    #[error("{}: bone keyframe {index} (`{bone}`, frame {frame}) has a rotation of length {length} (a quaternion of length 1 is expected)", path.display())]
    NotARotation {
        /// The file.
        path: PathBuf,
        /// Index of the keyframe in the file.
        index: usize,
        /// Its bone.
        bone: String,
        /// Its frame.
        frame: u32,
        /// The quaternion's length.
        length: f32,
    },
}

impl Vmd {
    /// The file's bytes. Every name must fit its field in Shift-JIS and every value be finite.
    pub fn to_bytes(&self) -> Result<Vec<u8>, VmdWriteError> {
        let mut out = Vec::with_capacity(50 + 4 * 6 + self.bones.len() * BONE_KEY_BYTES);
        let mut magic = MAGIC.to_vec();
        magic.resize(30, 0);
        out.extend_from_slice(&magic);
        out.extend_from_slice(&names::encode(&self.model_name, MODEL_NAME_BYTES)?);
        out.extend_from_slice(&(self.bones.len() as u32).to_le_bytes());
        for key in &self.bones {
            let finite = key.translation.is_finite() && key.rotation.is_finite();
            if !finite {
                return Err(VmdWriteError::NonFinite {
                    bone: key.bone.clone(),
                    frame: key.frame,
                });
            }
            out.extend_from_slice(&names::encode(&key.bone, BONE_NAME_BYTES)?);
            out.extend_from_slice(&key.frame.to_le_bytes());
            for v in key.translation.to_array() {
                out.extend_from_slice(&v.to_le_bytes());
            }
            for v in key.rotation.to_array() {
                out.extend_from_slice(&v.to_le_bytes());
            }
            out.extend_from_slice(&key.curves.to_bytes());
        }
        // Morphs, cameras, lights, self-shadow: none.
        for _ in 0..4 {
            out.extend_from_slice(&0u32.to_le_bytes());
        }
        out.extend_from_slice(&(self.ik.len() as u32).to_le_bytes());
        for switch in &self.ik {
            out.extend_from_slice(&switch.frame.to_le_bytes());
            out.push(u8::from(switch.visible));
            out.extend_from_slice(&(switch.bones.len() as u32).to_le_bytes());
            for (name, on) in &switch.bones {
                out.extend_from_slice(&names::encode(name, IK_NAME_BYTES)?);
                out.push(u8::from(*on));
            }
        }
        Ok(out)
    }

    /// Reads a VMD file.
    pub fn load(path: &Path) -> Result<Vmd, VmdError> {
        let bytes = std::fs::read(path).map_err(|source| VmdError::Io {
            path: path.to_owned(),
            source,
        })?;
        Vmd::parse(&bytes, path)
    }

    /// Parses a VMD file's bytes; `path` is only for messages.
    pub fn parse(bytes: &[u8], path: &Path) -> Result<Vmd, VmdError> {
        let mut r = Reader { bytes, at: 0, path };
        let header = r.take(30, "the header")?;
        let name_bytes = if header.starts_with(MAGIC) {
            MODEL_NAME_BYTES
        } else if header.starts_with(MAGIC_OLD) {
            10
        } else {
            let shown = &bytes[..bytes.len().min(25)];
            return Err(VmdError::Magic {
                path: path.to_owned(),
                found: String::from_utf8_lossy(shown).into_owned(),
            });
        };
        let model_name = names::decode(r.take(name_bytes, "the header")?);
        let mut vmd = Vmd {
            model_name,
            ..Vmd::default()
        };
        if r.done() {
            return Ok(vmd);
        }
        let count = r.count(BONE_KEY_BYTES, "the bone keyframes")?;
        vmd.bones.reserve(count);
        for index in 0..count {
            let what = "the bone keyframes";
            let bone = names::decode(r.take(BONE_NAME_BYTES, what)?);
            let frame = r.u32(what)?;
            let translation = Vec3::new(r.f32(what)?, r.f32(what)?, r.f32(what)?);
            let rotation = Quat::from_xyzw(r.f32(what)?, r.f32(what)?, r.f32(what)?, r.f32(what)?);
            let curve_bytes: &[u8; 64] = r.take(64, what)?.try_into().expect("64 bytes");
            let bad = |what| VmdError::NonFinite {
                path: path.to_owned(),
                index,
                bone: bone.clone(),
                frame,
                what,
            };
            if !translation.is_finite() {
                return Err(bad("translation"));
            }
            if !rotation.is_finite() {
                return Err(bad("rotation"));
            }
            let length = rotation.length();
            if !(0.5..=1.5).contains(&length) {
                return Err(VmdError::NotARotation {
                    path: path.to_owned(),
                    index,
                    bone,
                    frame,
                    length,
                });
            }
            vmd.bones.push(BoneKey {
                bone,
                frame,
                translation,
                rotation,
                curves: Curves::from_bytes(curve_bytes),
            });
        }
        for (size, what) in [
            (23, "the morph keyframes"),
            (61, "the camera keyframes"),
            (28, "the light keyframes"),
            (9, "the self-shadow keyframes"),
        ] {
            if r.done() {
                return Ok(vmd);
            }
            let count = r.count(size, what)?;
            r.take(count * size, what)?;
        }
        if r.done() {
            return Ok(vmd);
        }
        let what = "the IK switches";
        let count = r.count(9, what)?;
        for _ in 0..count {
            let frame = r.u32(what)?;
            let visible = r.take(1, what)?[0] != 0;
            let n = r.count(IK_NAME_BYTES + 1, what)?;
            let mut bones = Vec::with_capacity(n);
            for _ in 0..n {
                let name = names::decode(r.take(IK_NAME_BYTES, what)?);
                bones.push((name, r.take(1, what)?[0] != 0));
            }
            vmd.ik.push(IkSwitch {
                frame,
                visible,
                bones,
            });
        }
        Ok(vmd)
    }

    /// Names of the bones keyed, each once, in order of first appearance.
    pub fn bone_names(&self) -> Vec<&str> {
        let mut names: Vec<&str> = Vec::new();
        for key in &self.bones {
            if !names.contains(&key.bone.as_str()) {
                names.push(&key.bone);
            }
        }
        names
    }

    /// Last keyed frame (0 with no keys).
    pub fn last_frame(&self) -> u32 {
        self.bones.iter().map(|k| k.frame).max().unwrap_or(0)
    }

    /// Whether the IK bone `name` is on at `frame` (on unless a switch at or before it says off).
    pub fn ik_on(&self, name: &str, frame: u32) -> bool {
        let mut on = true;
        let mut at = None;
        for switch in &self.ik {
            if switch.frame <= frame
                && at.is_none_or(|f| switch.frame >= f)
                && let Some((_, o)) = switch.bones.iter().find(|(n, _)| n == name)
            {
                on = *o;
                at = Some(switch.frame);
            }
        }
        on
    }
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
    path: &'a Path,
}

impl<'a> Reader<'a> {
    fn done(&self) -> bool {
        self.at >= self.bytes.len()
    }

    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], VmdError> {
        match self.at.checked_add(n) {
            Some(end) if end <= self.bytes.len() => {
                let s = &self.bytes[self.at..end];
                self.at = end;
                Ok(s)
            }
            _ => Err(VmdError::Truncated {
                path: self.path.to_owned(),
                what: what.to_owned(),
                offset: self.at,
                len: self.bytes.len(),
            }),
        }
    }

    fn u32(&mut self, what: &str) -> Result<u32, VmdError> {
        let b = self.take(4, what)?;
        Ok(u32::from_le_bytes(b.try_into().expect("4 bytes")))
    }

    fn f32(&mut self, what: &str) -> Result<f32, VmdError> {
        let b = self.take(4, what)?;
        Ok(f32::from_le_bytes(b.try_into().expect("4 bytes")))
    }

    /// A count of records of `size` bytes each, refused when the rest of the file cannot hold
    /// them (so a garbage count does not allocate gigabytes).
    fn count(&mut self, size: usize, what: &str) -> Result<usize, VmdError> {
        let start = self.at;
        let n = self.u32(what)? as usize;
        if n.saturating_mul(size) > self.bytes.len() - self.at {
            return Err(VmdError::Truncated {
                path: self.path.to_owned(),
                what: format!("{what} ({n} announced at byte {start})"),
                offset: self.bytes.len(),
                len: self.bytes.len(),
            });
        }
        Ok(n)
    }
}
