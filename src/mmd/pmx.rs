//! PMX (MMD's model format, versions 2.0 and 2.1): the bones of a model — names, rest positions,
//! parents and IK chains — which is all a motion needs of it. Vertices, faces, textures and
//! materials are stepped over.
//!
//! Touch this if a model's bones are read wrongly. The layout, little-endian: `PMX ` and the
//! version (`f32`); a count of globals (`u8`, at least 8): text encoding (0 UTF-16LE, 1 UTF-8),
//! extra UV count, then the byte widths (1, 2 or 4) of vertex, texture, material, bone, morph and
//! rigid-body indices; four texts (model name and comment, Japanese and English; a text is an
//! `i32` byte length and the bytes); vertices, faces, textures, materials; then the bones, each:
//! Japanese and English names, position (3 × `f32`, MMD units), parent index, transform level
//! (`i32`), flags (`u16`), and the fields the flags call for (tail, inherited rotation, fixed
//! axis, local axes, external parent, IK). Indices are signed (−1: none), except vertex indices of
//! width 1 and 2, which are unsigned.

use std::path::{Path, PathBuf};

use glam::Vec3;

/// One link of an IK chain.
#[derive(Clone, Debug, PartialEq)]
pub struct IkLink {
    /// The bone the solver turns.
    pub bone: usize,
    /// Its rotation's Euler limits `(min, max)`, radians, MMD's frame, if limited.
    pub limit: Option<(Vec3, Vec3)>,
}

/// A bone's IK chain.
#[derive(Clone, Debug, PartialEq)]
pub struct Ik {
    /// The bone brought to this bone's position.
    pub target: usize,
    /// Solver iterations.
    pub loops: u32,
    /// Largest turn of one link in one iteration, radians.
    pub limit_rad: f32,
    /// The links, nearest the target first.
    pub links: Vec<IkLink>,
}

/// One bone of a PMX model.
#[derive(Clone, Debug, PartialEq)]
pub struct PmxBone {
    /// Japanese name (what VMD motions key).
    pub name: String,
    /// English name.
    pub name_en: String,
    /// Rest position, MMD units, MMD's frame.
    pub position: Vec3,
    /// Parent bone.
    pub parent: Option<usize>,
    /// The IK chain this bone solves, if it is an IK bone.
    pub ik: Option<Ik>,
}

/// Why a PMX file could not be read: every message names the file.
#[derive(Debug, thiserror::Error)]
pub enum PmxError {
    /// The file could not be read.
    #[error("{}: cannot read: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// Not a PMX 2.x model.
    #[error("{}: not a PMX model ({reason})", path.display())]
    NotPmx {
        /// The file.
        path: PathBuf,
        /// What was found instead.
        reason: String,
    },
    /// The file ends early.
    #[error("{}: truncated: the file ends inside {what} (byte {offset} of {len})", path.display())]
    Truncated {
        /// The file.
        path: PathBuf,
        /// What was being read.
        what: &'static str,
        /// Where.
        offset: usize,
        /// The file's length.
        len: usize,
    },
    /// A value that cannot be right (a bone index out of range, a NaN position…).
    #[error("{}: {message}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

/// What a motion needs of a PMX model.
#[derive(Clone, Debug, PartialEq)]
pub struct PmxModel {
    /// The model's Japanese name.
    pub name: String,
    /// Its bones, in file order.
    pub bones: Vec<PmxBone>,
}

/// Reads the bones of the PMX model at `path`.
pub fn load(path: &Path) -> Result<PmxModel, PmxError> {
    let bytes = std::fs::read(path).map_err(|source| PmxError::Io {
        path: path.to_owned(),
        source,
    })?;
    parse(&bytes, path)
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
    path: &'a Path,
    utf8: bool,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize, what: &'static str) -> Result<&'a [u8], PmxError> {
        match self.at.checked_add(n) {
            Some(end) if end <= self.bytes.len() => {
                let s = &self.bytes[self.at..end];
                self.at = end;
                Ok(s)
            }
            _ => Err(PmxError::Truncated {
                path: self.path.to_owned(),
                what,
                offset: self.at,
                len: self.bytes.len(),
            }),
        }
    }

    fn skip(&mut self, n: usize, what: &'static str) -> Result<(), PmxError> {
        self.take(n, what).map(|_| ())
    }

    fn u8(&mut self, what: &'static str) -> Result<u8, PmxError> {
        Ok(self.take(1, what)?[0])
    }

    fn i32(&mut self, what: &'static str) -> Result<i32, PmxError> {
        Ok(i32::from_le_bytes(
            self.take(4, what)?.try_into().expect("4 bytes"),
        ))
    }

    fn f32(&mut self, what: &'static str) -> Result<f32, PmxError> {
        Ok(f32::from_le_bytes(
            self.take(4, what)?.try_into().expect("4 bytes"),
        ))
    }

    fn vec3(&mut self, what: &'static str) -> Result<Vec3, PmxError> {
        Ok(Vec3::new(self.f32(what)?, self.f32(what)?, self.f32(what)?))
    }

    fn count(&mut self, what: &'static str) -> Result<usize, PmxError> {
        let n = self.i32(what)?;
        usize::try_from(n).map_err(|_| PmxError::Invalid {
            path: self.path.to_owned(),
            message: format!("negative count {n} of {what}"),
        })
    }

    fn text(&mut self, what: &'static str) -> Result<String, PmxError> {
        let n = self.count(what)?;
        let b = self.take(n, what)?;
        Ok(if self.utf8 {
            String::from_utf8_lossy(b).into_owned()
        } else {
            let units: Vec<u16> = b
                .chunks_exact(2)
                .map(|c| u16::from_le_bytes([c[0], c[1]]))
                .collect();
            String::from_utf16_lossy(&units)
        })
    }

    /// A signed index of `width` bytes (`None` for −1 and other negatives).
    fn index(&mut self, width: u8, what: &'static str) -> Result<Option<usize>, PmxError> {
        let v: i64 = match width {
            1 => i64::from(self.take(1, what)?[0] as i8),
            2 => i64::from(i16::from_le_bytes(
                self.take(2, what)?.try_into().expect("2 bytes"),
            )),
            _ => i64::from(self.i32(what)?),
        };
        Ok(usize::try_from(v).ok())
    }
}

/// Parses the name and bones out of a PMX file's bytes; `path` is only for messages.
pub fn parse(bytes: &[u8], path: &Path) -> Result<PmxModel, PmxError> {
    let not_pmx = |reason: String| PmxError::NotPmx {
        path: path.to_owned(),
        reason,
    };
    if bytes.len() < 4 || &bytes[..4] != b"PMX " {
        let shown = String::from_utf8_lossy(&bytes[..bytes.len().min(4)]).into_owned();
        return Err(not_pmx(format!("it starts with {shown:?}, not \"PMX \"")));
    }
    let mut r = Reader {
        bytes,
        at: 4,
        path,
        utf8: false,
    };
    let version = r.f32("the header")?;
    if !(2.0..2.2).contains(&version) {
        return Err(not_pmx(format!("version {version}; 2.0 and 2.1 are read")));
    }
    let globals = r.u8("the header")? as usize;
    if globals < 8 {
        return Err(not_pmx(format!(
            "{globals} header globals; PMX has at least 8"
        )));
    }
    let g = r.take(globals, "the header")?.to_vec();
    r.utf8 = g[0] == 1;
    let extra_uv = g[1] as usize;
    let widths = [g[2], g[3], g[4], g[5], g[6], g[7]];
    if let Some(w) = widths.iter().find(|w| !matches!(w, 1 | 2 | 4)) {
        return Err(not_pmx(format!("index width {w}; PMX uses 1, 2 or 4")));
    }
    let [vertex_w, texture_w, material_w, bone_w, _morph_w, _rigid_w] = widths;
    let _ = material_w;
    let name = r.text("the model's names and comments")?;
    for _ in 0..3 {
        r.text("the model's names and comments")?;
    }
    let vertices = r.count("the vertices")?;
    for _ in 0..vertices {
        let what = "the vertices";
        r.skip(4 * (3 + 3 + 2) + 16 * extra_uv, what)?;
        let bw = usize::from(bone_w);
        match r.u8(what)? {
            0 => r.skip(bw, what)?,
            1 => r.skip(2 * bw + 4, what)?,
            2 | 4 => r.skip(4 * bw + 16, what)?,
            3 => r.skip(2 * bw + 4 + 36, what)?,
            other => {
                return Err(PmxError::Invalid {
                    path: path.to_owned(),
                    message: format!("unknown vertex weight type {other}"),
                });
            }
        }
        r.skip(4, what)?;
    }
    let faces = r.count("the faces")?;
    r.skip(faces.saturating_mul(usize::from(vertex_w)), "the faces")?;
    let textures = r.count("the textures")?;
    for _ in 0..textures {
        r.text("the textures")?;
    }
    let materials = r.count("the materials")?;
    for _ in 0..materials {
        let what = "the materials";
        r.text(what)?;
        r.text(what)?;
        r.skip(4 * (4 + 3 + 1 + 3), what)?;
        r.skip(1, what)?;
        r.skip(4 * 5, what)?;
        r.skip(2 * usize::from(texture_w), what)?;
        r.skip(1, what)?;
        let shared_toon = r.u8(what)?;
        r.skip(
            if shared_toon == 1 {
                1
            } else {
                usize::from(texture_w)
            },
            what,
        )?;
        r.text(what)?;
        r.skip(4, what)?;
    }
    let count = r.count("the bones")?;
    let mut bones = Vec::with_capacity(count.min(bytes.len() / 20));
    for _ in 0..count {
        let what = "the bones";
        let name = r.text(what)?;
        let name_en = r.text(what)?;
        let position = r.vec3(what)?;
        let parent = r.index(bone_w, what)?;
        r.skip(4, what)?;
        let flags = u16::from_le_bytes(r.take(2, what)?.try_into().expect("2 bytes"));
        if flags & 0x0001 != 0 {
            r.index(bone_w, what)?;
        } else {
            r.skip(12, what)?;
        }
        if flags & 0x0300 != 0 {
            r.index(bone_w, what)?;
            r.skip(4, what)?;
        }
        if flags & 0x0400 != 0 {
            r.skip(12, what)?;
        }
        if flags & 0x0800 != 0 {
            r.skip(24, what)?;
        }
        if flags & 0x2000 != 0 {
            r.skip(4, what)?;
        }
        let mut ik = None;
        if flags & 0x0020 != 0 {
            let target = r.index(bone_w, what)?;
            let loops = r.i32(what)?.max(0) as u32;
            let limit_rad = r.f32(what)?;
            let n = r.count(what)?;
            let mut links = Vec::with_capacity(n.min(64));
            for _ in 0..n {
                let bone = r.index(bone_w, what)?;
                let limit = if r.u8(what)? == 1 {
                    Some((r.vec3(what)?, r.vec3(what)?))
                } else {
                    None
                };
                if let Some(bone) = bone {
                    links.push(IkLink { bone, limit });
                }
            }
            if let Some(target) = target {
                ik = Some(Ik {
                    target,
                    loops,
                    limit_rad,
                    links,
                });
            }
        }
        if !position.is_finite() {
            return Err(PmxError::Invalid {
                path: path.to_owned(),
                message: format!("bone `{name}` has a non-finite position"),
            });
        }
        bones.push(PmxBone {
            name,
            name_en,
            position,
            parent,
            ik,
        });
    }
    let n = bones.len();
    for (i, b) in bones.iter().enumerate() {
        let bad = b.parent.is_some_and(|p| p >= n)
            || b.ik
                .as_ref()
                .is_some_and(|ik| ik.target >= n || ik.links.iter().any(|l| l.bone >= n));
        if bad {
            return Err(PmxError::Invalid {
                path: path.to_owned(),
                message: format!("bone {i} (`{}`) names a bone that does not exist", b.name),
            });
        }
    }
    Ok(PmxModel { name, bones })
}
