//! BVH (Biovision Hierarchy) export and import: the dance as a skeleton plus one line of channel
//! values per frame, which Blender, MotionBuilder and most retargeting tools read.
//!
//! Touch this if a tool reads the files wrongly. What [`BvhWriter`] writes as frames are performed
//! (and [`write()`] from a whole [`Recording`]):
//!
//! * **Units: centimetres** for offsets and positions (metres × 100), **degrees** for rotations.
//!   BVH has no comment syntax, so the unit is stated here and in the README; Blender's importer
//!   with its default scale 1 reads them as centimetre-sized bones in a metre scene, set its scale
//!   to 0.01 for metres.
//! * **HIERARCHY** from the skeleton, joints in index order (parents first), names as given
//!   (whitespace replaced by `_`). Every joint is a `JOINT` — leaves included, so every joint
//!   becomes a bone — and each leaf closes with an `End Site` that continues its bone by 30 % of
//!   its length (at least 2 cm). `OFFSET`s are the rest offsets; the root's is `0 0 0` and its
//!   position channels carry its absolute position (as CMU files do, so tools that add the offset
//!   and tools that do not agree).
//! * **CHANNELS**: the root `Xposition Yposition Zposition Zrotation Xrotation Yrotation`, every
//!   other joint `Zrotation Xrotation Yrotation`. Channel order is rotation order, applied
//!   left to right as intrinsic rotations: `R = Rz(z) · Rx(x) · Ry(y)` — the local rotation of
//!   the joint in its parent's frame, exactly what [`crate::pose::Pose::forward_kinematics`]
//!   uses. Each angle is unwrapped (±360°) to stay nearest the previous frame, so curves do not flip.
//! * **MOTION**: `Frames:`, `Frame Time:` (seconds, 8 decimals), then one line per frame, every
//!   value with 4 decimals.
//!
//! [`parse`] reads any BVH with this grammar (any channel order, position channels on any joint,
//! which replace that joint's `OFFSET` as Blender reads them); [`Bvh::positions`] runs forward
//! kinematics over its frames.

use std::io::Write;
use std::path::{Path, PathBuf};

use glam::{DQuat, DVec3, EulerRot, Vec3};

use super::{ExportError, FrameSink, Frames, Recording, fixed, save_with};
use crate::choreo::perform::Performer;
use crate::pose::Pose;
use crate::skeleton::Skeleton;

/// Centimetres per metre: BVH files are written in centimetres.
pub const CM_PER_M: f64 = 100.0;

/// Decimals of every number in the MOTION section.
const DECIMALS: usize = 4;

/// Frames the writer holds before converting and writing them: enough to keep every core busy,
/// few enough that a two-hour dance takes a few megabytes.
const BLOCK_FRAMES: usize = 4096;

/// Writes BVH to `out` as frames arrive (see the module docs for the conventions): the
/// hierarchy and the frame count at once, then each block of [`BLOCK_FRAMES`] frames, its Euler
/// angles and text computed on every core.
pub struct BvhWriter<W: Write> {
    out: W,
    /// Root position at rest, metres.
    root_rest: Vec3,
    joints: usize,
    /// Frames still to come, as the header promised.
    frames_left: u64,
    /// The block being filled: root translations and rotations, frame by frame.
    roots: Vec<Vec3>,
    rotations: Vec<Vec3>,
    /// The block's unwrapped Euler angles, degrees, and the last frame's before it.
    angles: Vec<DVec3>,
    previous: Vec<DVec3>,
    /// Text of the block, one string per thread.
    texts: Vec<String>,
}

impl<W: Write> BvhWriter<W> {
    /// Starts a BVH of `skeleton` holding `frames`, writing the hierarchy and the MOTION header.
    pub fn new(mut out: W, skeleton: &Skeleton, frames: Frames) -> std::io::Result<Self> {
        let mut header = String::new();
        header.push_str("HIERARCHY\n");
        write_joint(skeleton, 0, 0, &mut header);
        header.push_str("MOTION\n");
        header.push_str(&format!("Frames: {}\n", frames.count));
        header.push_str("Frame Time: ");
        fixed(1.0 / frames.fps, 8, &mut header);
        header.push('\n');
        out.write_all(header.as_bytes())?;
        let n = skeleton.len();
        let block = BLOCK_FRAMES.min(frames.count as usize);
        Ok(Self {
            out,
            root_rest: skeleton.rest_positions()[0],
            joints: n,
            frames_left: frames.count,
            roots: Vec::with_capacity(block),
            rotations: Vec::with_capacity(block * n),
            angles: Vec::with_capacity(block * n),
            previous: Vec::new(),
            texts: Vec::new(),
        })
    }

    /// Adds the next frame's pose.
    pub fn push(&mut self, pose: &Pose) -> std::io::Result<()> {
        assert!(self.frames_left > 0, "more frames than the BVH header says");
        self.frames_left -= 1;
        self.roots.push(pose.root_translation);
        self.rotations.extend_from_slice(&pose.rotations);
        if self.roots.len() == BLOCK_FRAMES {
            self.write_block()?;
        }
        Ok(())
    }

    /// Writes what is left and returns the output.
    pub fn finish(mut self) -> std::io::Result<W> {
        assert_eq!(self.frames_left, 0, "fewer frames than the BVH header says");
        self.write_block()?;
        self.out.flush()?;
        Ok(self.out)
    }

    /// Converts the block to Euler angles in parallel, unwraps them in order (each frame's angles
    /// stay nearest the previous frame's), formats the lines in parallel and writes them.
    fn write_block(&mut self) -> std::io::Result<()> {
        let frames = self.roots.len();
        let n = self.joints;
        if frames == 0 {
            return Ok(());
        }
        let threads = writer_threads(frames);
        let per_thread = frames.div_ceil(threads).max(1);
        self.angles.clear();
        self.angles.resize(frames * n, DVec3::ZERO);
        std::thread::scope(|scope| {
            for (c, chunk) in self.angles.chunks_mut(per_thread * n.max(1)).enumerate() {
                let rotations = &self.rotations[c * per_thread * n..];
                scope.spawn(move || {
                    for (out, r) in chunk.iter_mut().zip(rotations) {
                        let (z, x, y) =
                            DQuat::from_scaled_axis(r.as_dvec3()).to_euler(EulerRot::ZXY);
                        *out = DVec3::new(z, x, y) * (180.0 / std::f64::consts::PI);
                    }
                });
            }
        });
        if self.previous.len() == n {
            for j in 0..n {
                self.angles[j] = unwrap_degrees(self.angles[j], self.previous[j]);
            }
        }
        for i in n..frames * n {
            self.angles[i] = unwrap_degrees(self.angles[i], self.angles[i - n]);
        }
        self.previous.clear();
        self.previous
            .extend_from_slice(&self.angles[(frames - 1) * n..frames * n]);
        self.texts.resize_with(threads, String::new);
        let (angles, roots, root_rest) = (&self.angles, &self.roots, self.root_rest);
        std::thread::scope(|scope| {
            for (c, text) in self.texts.iter_mut().enumerate() {
                scope.spawn(move || {
                    text.clear();
                    let first = c * per_thread;
                    let last = (first + per_thread).min(frames);
                    for f in first..last {
                        write_frame(root_rest + roots[f], &angles[f * n..(f + 1) * n], text);
                    }
                });
            }
        });
        for text in &self.texts {
            self.out.write_all(text.as_bytes())?;
        }
        self.roots.clear();
        self.rotations.clear();
        Ok(())
    }
}

impl<W: Write> FrameSink for BvhWriter<W> {
    type Error = std::io::Error;

    fn frame(&mut self, pose: &Pose, _positions: &[Vec3]) -> std::io::Result<()> {
        self.push(pose)
    }
}

/// The BVH text of a recording (see the module docs for the conventions).
pub fn write(recording: &Recording) -> String {
    let mut out = Vec::new();
    let mut writer = BvhWriter::new(&mut out, &recording.skeleton, recording.frames())
        .expect("writing to memory");
    recording.replay(&mut writer).expect("writing to memory");
    writer.finish().expect("writing to memory");
    String::from_utf8(out).expect("BVH text is ASCII")
}

/// Writes a recording as BVH to `path`, atomically.
pub fn save_bvh(path: &Path, recording: &Recording) -> Result<(), ExportError> {
    save_with(path, |file| {
        let mut writer = BvhWriter::new(file, &recording.skeleton, recording.frames())?;
        recording.replay(&mut writer)?;
        writer.finish().map(drop)
    })
}

/// Performs `frames` of `performer` and writes them as BVH to `path` as they are performed,
/// atomically.
pub fn export(path: &Path, performer: &mut Performer, frames: Frames) -> Result<(), ExportError> {
    let skeleton = performer.body().skeleton().clone();
    save_with(path, |file| {
        let mut writer = BvhWriter::new(file, &skeleton, frames)?;
        super::perform(performer, frames, &mut writer)?;
        writer.finish().map(drop)
    })
}

/// Threads formatting a block: the machine's cores, fewer for short blocks.
fn writer_threads(frames: usize) -> usize {
    const MIN_FRAMES_PER_THREAD: usize = 512;
    let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
    cores.min(frames / MIN_FRAMES_PER_THREAD).max(1)
}

/// Appends one frame's line: the root position (`root_m`, written in centimetres), then every
/// joint's unwrapped `angles_deg` (`Z X Y`, degrees).
fn write_frame(root_m: Vec3, angles_deg: &[DVec3], out: &mut String) {
    let n = angles_deg.len();
    let root = root_m.as_dvec3() * CM_PER_M;
    for v in root.to_array() {
        fixed(v, DECIMALS, out);
        out.push(' ');
    }
    for (j, zxy) in angles_deg.iter().enumerate() {
        for (i, v) in zxy.to_array().into_iter().enumerate() {
            fixed(v, DECIMALS, out);
            if j + 1 < n || i < 2 {
                out.push(' ');
            }
        }
    }
    out.push('\n');
}

fn unwrap_degrees(angles: DVec3, previous: DVec3) -> DVec3 {
    let unwrap = |a: f64, p: f64| a + 360.0 * ((p - a) / 360.0).round();
    DVec3::new(
        unwrap(angles.x, previous.x),
        unwrap(angles.y, previous.y),
        unwrap(angles.z, previous.z),
    )
}

fn bvh_name(name: &str) -> String {
    name.chars()
        .map(|c| if c.is_whitespace() { '_' } else { c })
        .collect()
}

fn write_joint(s: &Skeleton, joint: usize, depth: usize, out: &mut String) {
    let id = crate::skeleton::JointId(joint as u16);
    let indent = "\t".repeat(depth);
    let name = bvh_name(&s.joint(id).name);
    let offset = if joint == 0 {
        Vec3::ZERO
    } else {
        s.joint(id).rest_offset
    };
    if joint == 0 {
        out.push_str(&format!("ROOT {name}\n"));
    } else {
        out.push_str(&format!("{indent}JOINT {name}\n"));
    }
    out.push_str(&format!("{indent}{{\n"));
    write_offset(out, &indent, offset);
    if joint == 0 {
        out.push_str(&format!(
            "{indent}\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
        ));
    } else {
        out.push_str(&format!(
            "{indent}\tCHANNELS 3 Zrotation Xrotation Yrotation\n"
        ));
    }
    let children = s.children(id);
    if children.is_empty() {
        let own = s.joint(id).rest_offset;
        let length = (0.3 * own.length()).max(0.02);
        let direction = own.try_normalize().unwrap_or(Vec3::Y);
        out.push_str(&format!("{indent}\tEnd Site\n{indent}\t{{\n"));
        write_offset(out, &format!("{indent}\t"), direction * length);
        out.push_str(&format!("{indent}\t}}\n"));
    }
    for c in children {
        write_joint(s, c.index(), depth + 1, out);
    }
    out.push_str(&format!("{indent}}}\n"));
}

fn write_offset(out: &mut String, indent: &str, offset_m: Vec3) {
    out.push_str(indent);
    out.push_str("\tOFFSET");
    for v in offset_m.to_array() {
        out.push(' ');
        fixed(f64::from(v) * CM_PER_M, DECIMALS, out);
    }
    out.push('\n');
}

/// One channel of a BVH joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Channel {
    /// Translation along X.
    Xposition,
    /// Translation along Y.
    Yposition,
    /// Translation along Z.
    Zposition,
    /// Rotation about X, degrees.
    Xrotation,
    /// Rotation about Y, degrees.
    Yrotation,
    /// Rotation about Z, degrees.
    Zrotation,
}

impl Channel {
    fn parse(word: &str) -> Option<Channel> {
        Some(match word.to_ascii_lowercase().as_str() {
            "xposition" => Channel::Xposition,
            "yposition" => Channel::Yposition,
            "zposition" => Channel::Zposition,
            "xrotation" => Channel::Xrotation,
            "yrotation" => Channel::Yrotation,
            "zrotation" => Channel::Zrotation,
            _ => return None,
        })
    }
}

/// One joint of a parsed BVH file (End Sites are not joints: they are [`BvhJoint::end_site`]).
#[derive(Clone, Debug, PartialEq)]
pub struct BvhJoint {
    /// The joint's name.
    pub name: String,
    /// Index of its parent joint.
    pub parent: Option<usize>,
    /// Offset from the parent, in the file's units.
    pub offset: DVec3,
    /// Its channels, in file order.
    pub channels: Vec<Channel>,
    /// Index of its first channel within a frame's values.
    pub first_channel: usize,
    /// The End Site's offset, if the joint has one.
    pub end_site: Option<DVec3>,
}

/// A parsed BVH file: hierarchy and motion, numbers as in the file.
#[derive(Clone, Debug, PartialEq)]
pub struct Bvh {
    /// Joints in file order (parents first).
    pub joints: Vec<BvhJoint>,
    /// Seconds per frame.
    pub frame_time_s: f64,
    /// Channel values, `frames × channel_count`, in the file's units and degrees.
    pub motion: Vec<f64>,
    /// Values per frame.
    pub channel_count: usize,
}

/// Error reading a BVH file: what, and where.
#[derive(Debug, thiserror::Error)]
pub enum BvhError {
    /// The file could not be read.
    #[error("{}: cannot read: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The file is not valid BVH.
    #[error("{}:{line}: {message}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// What is wrong, in one line.
        message: String,
    },
}

impl Bvh {
    /// Number of frames.
    pub fn frame_count(&self) -> usize {
        self.motion
            .len()
            .checked_div(self.channel_count)
            .unwrap_or(0)
    }

    /// Frames per second.
    pub fn fps(&self) -> f64 {
        1.0 / self.frame_time_s
    }

    /// Joint names, in file order.
    pub fn joint_names(&self) -> Vec<&str> {
        self.joints.iter().map(|j| j.name.as_str()).collect()
    }

    /// World positions of every joint for every frame, `frames × joints`, in metres given the
    /// file's unit (`unit_m`: 0.01 for centimetres, as [`write()`] uses).
    pub fn positions(&self, unit_m: f64) -> Vec<Vec3> {
        let n = self.joints.len();
        let mut out = Vec::with_capacity(self.frame_count() * n);
        let mut world = vec![(DVec3::ZERO, DQuat::IDENTITY); n];
        for f in 0..self.frame_count() {
            let values = &self.motion[f * self.channel_count..(f + 1) * self.channel_count];
            for (i, joint) in self.joints.iter().enumerate() {
                let mut translation = joint.offset;
                let mut rotation = DQuat::IDENTITY;
                let mut has_position = false;
                let mut position = DVec3::ZERO;
                for (c, channel) in joint.channels.iter().enumerate() {
                    let v = values[joint.first_channel + c];
                    let angle = v.to_radians();
                    match channel {
                        Channel::Xposition => (position.x, has_position) = (v, true),
                        Channel::Yposition => (position.y, has_position) = (v, true),
                        Channel::Zposition => (position.z, has_position) = (v, true),
                        Channel::Xrotation => rotation *= DQuat::from_rotation_x(angle),
                        Channel::Yrotation => rotation *= DQuat::from_rotation_y(angle),
                        Channel::Zrotation => rotation *= DQuat::from_rotation_z(angle),
                    }
                }
                if has_position {
                    translation = position;
                }
                world[i] = match joint.parent {
                    None => (translation, rotation),
                    Some(p) => {
                        let (pp, pr) = world[p];
                        (pp + pr * translation, pr * rotation)
                    }
                };
                out.push((world[i].0 * unit_m).as_vec3());
            }
        }
        out
    }
}

/// Reads a BVH file.
pub fn load(path: &Path) -> Result<Bvh, BvhError> {
    let text = std::fs::read_to_string(path).map_err(|source| BvhError::Io {
        path: path.to_owned(),
        source,
    })?;
    parse(&text, path)
}

struct Tokens<'a> {
    words: Vec<(usize, &'a str)>,
    at: usize,
    path: &'a Path,
}

impl<'a> Tokens<'a> {
    fn new(text: &'a str, path: &'a Path) -> Self {
        let words = text
            .lines()
            .enumerate()
            .flat_map(|(i, line)| line.split_whitespace().map(move |w| (i + 1, w)))
            .collect();
        Self { words, at: 0, path }
    }

    fn line(&self) -> usize {
        self.words
            .get(self.at.min(self.words.len().saturating_sub(1)))
            .map_or(1, |(l, _)| *l)
    }

    fn error(&self, message: impl Into<String>) -> BvhError {
        BvhError::Invalid {
            path: self.path.to_owned(),
            line: self.line(),
            message: message.into(),
        }
    }

    fn next(&mut self, what: &str) -> Result<&'a str, BvhError> {
        match self.words.get(self.at) {
            Some((_, w)) => {
                self.at += 1;
                Ok(w)
            }
            None => Err(self.error(format!("file ends where {what} was expected"))),
        }
    }

    fn peek(&self) -> Option<&'a str> {
        self.words.get(self.at).map(|(_, w)| *w)
    }

    fn expect(&mut self, word: &str) -> Result<(), BvhError> {
        let got = self.next(&format!("`{word}`"))?;
        if got.eq_ignore_ascii_case(word) {
            Ok(())
        } else {
            self.at -= 1;
            Err(self.error(format!("expected `{word}`, found `{got}`")))
        }
    }

    fn number(&mut self, what: &str) -> Result<f64, BvhError> {
        let w = self.next(what)?;
        w.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| {
                self.at -= 1;
                self.error(format!("expected {what}, found `{w}`"))
            })
    }

    fn vector(&mut self, what: &str) -> Result<DVec3, BvhError> {
        Ok(DVec3::new(
            self.number(what)?,
            self.number(what)?,
            self.number(what)?,
        ))
    }
}

/// Parses BVH text; `path` is only for messages.
pub fn parse(text: &str, path: &Path) -> Result<Bvh, BvhError> {
    let mut t = Tokens::new(text, path);
    t.expect("HIERARCHY")?;
    t.expect("ROOT")?;
    let mut joints = Vec::new();
    let mut channel_count = 0;
    parse_joint(&mut t, None, &mut joints, &mut channel_count)?;
    t.expect("MOTION")?;
    t.expect("Frames:")?;
    let frames = t.number("a frame count")?;
    if frames < 0.0 || frames.fract() != 0.0 {
        return Err(t.error(format!("frame count {frames} is not a whole number")));
    }
    t.expect("Frame")?;
    t.expect("Time:")?;
    let frame_time_s = t.number("the frame time")?;
    if frame_time_s <= 0.0 {
        return Err(t.error(format!("frame time {frame_time_s} must be positive")));
    }
    let values = frames as usize * channel_count;
    let mut motion = Vec::with_capacity(values);
    for _ in 0..values {
        motion.push(t.number("a channel value")?);
    }
    if let Some(extra) = t.peek() {
        return Err(t.error(format!(
            "more values than {frames} frames of {channel_count} channels (found `{extra}`)"
        )));
    }
    Ok(Bvh {
        joints,
        frame_time_s,
        motion,
        channel_count,
    })
}

fn parse_joint(
    t: &mut Tokens,
    parent: Option<usize>,
    joints: &mut Vec<BvhJoint>,
    channel_count: &mut usize,
) -> Result<(), BvhError> {
    let name = t.next("a joint name")?.to_owned();
    t.expect("{")?;
    t.expect("OFFSET")?;
    let offset = t.vector("an offset")?;
    t.expect("CHANNELS")?;
    let count = t.number("a channel count")?;
    if !(0.0..=6.0).contains(&count) || count.fract() != 0.0 {
        return Err(t.error(format!("channel count {count} must be 0 to 6")));
    }
    let mut channels = Vec::with_capacity(count as usize);
    for _ in 0..count as usize {
        let w = t.next("a channel name")?;
        channels.push(Channel::parse(w).ok_or_else(|| {
            t.at -= 1;
            t.error(format!("unknown channel `{w}`"))
        })?);
    }
    let index = joints.len();
    joints.push(BvhJoint {
        name,
        parent,
        offset,
        first_channel: *channel_count,
        channels,
        end_site: None,
    });
    *channel_count += count as usize;
    loop {
        let w = t.next("`JOINT`, `End Site` or `}`")?;
        match w {
            "}" => return Ok(()),
            "JOINT" => parse_joint(t, Some(index), joints, channel_count)?,
            "End" => {
                t.expect("Site")?;
                t.expect("{")?;
                t.expect("OFFSET")?;
                joints[index].end_site = Some(t.vector("an offset")?);
                t.expect("}")?;
            }
            other => {
                t.at -= 1;
                return Err(t.error(format!(
                    "expected `JOINT`, `End Site` or `}}`, found `{other}`"
                )));
            }
        }
    }
}

#[cfg(test)]
mod tests;
