//! The streaming glTF writer (see the parent module's docs): the document first, then the
//! animation's samples into the buffer block by block, and, for a `.gltf`, the buffer encoded
//! into the document at the end. Touch this to change how files are laid down, not what they
//! hold (that is the parent's [`layout`](super)).

use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use glam::Vec3;
use gltf::json;

use super::{DATA_URI, Samples, layout};
use crate::choreo::perform::Performer;
use crate::export::{ExportError, FrameSink, Frames, Recording, save_with};
use crate::model::SkinnedMesh;
use crate::pose::Pose;
use crate::skeleton::Skeleton;

/// Stands in the text document for the base64 of the buffer until it is written; no base64 or
/// JSON escape makes it.
const BUFFER_MARK: &str = "@pirouette-buffer@";

/// Which glTF a [`GltfWriter`] writes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum GltfForm {
    /// `.glb`: the document, then the buffer, in one binary file.
    Binary,
    /// `.gltf`: the document as text, the buffer inside it as base64; the buffer is laid out in
    /// the scratch file named here first (removed at the end).
    Text {
        /// The scratch file.
        scratch: PathBuf,
    },
}

impl GltfForm {
    /// The form `path` names (`.gltf`: text, its scratch file beside it; otherwise binary).
    pub fn of(path: &Path) -> Self {
        let text = path
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| e.eq_ignore_ascii_case("gltf"));
        if text {
            let mut name = std::ffi::OsString::from(".");
            name.push(path.file_name().unwrap_or_default());
            name.push(format!(".buffer-{}", std::process::id()));
            GltfForm::Text {
                scratch: path.with_file_name(name),
            }
        } else {
            GltfForm::Binary
        }
    }
}

/// Writes a glTF character and its dance to `out` as frames arrive (see the module docs).
pub struct GltfWriter<W: Write + Seek> {
    out: W,
    /// Where the buffer goes: in `out` at `base` (binary), or in a scratch file (text).
    scratch: Option<Scratch>,
    base: u64,
    /// The buffer's length, and the text document around its base64.
    bin_len: usize,
    text_after: String,
    samples: Option<Samples>,
    frames_left: u64,
}

impl<W: Write + Seek> GltfWriter<W> {
    /// Starts the glTF of `skeleton` with `mesh` holding `frames`, in `form`: writes the document
    /// and the buffer's mesh.
    pub fn new(
        out: W,
        form: GltfForm,
        skeleton: &Skeleton,
        frames: Frames,
        mesh: &SkinnedMesh,
    ) -> std::io::Result<Self> {
        let (mut root, bin, animation) = layout(skeleton, frames, mesh);
        let mut writer = Self {
            out,
            scratch: None,
            base: 0,
            bin_len: bin.end,
            text_after: String::new(),
            samples: animation.map(|a| Samples::new(skeleton, frames.fps, a)),
            frames_left: frames.count,
        };
        match form {
            GltfForm::Binary => {
                let json = json::serialize::to_vec(&root).expect("a glTF document serializes");
                let json_len = json.len().next_multiple_of(4);
                let bin_len = bin.end.next_multiple_of(4);
                let total = 12 + 8 + json_len + 8 + bin_len;
                let mut head = Vec::with_capacity(28 + json_len);
                head.extend_from_slice(b"glTF");
                head.extend_from_slice(&2u32.to_le_bytes());
                head.extend_from_slice(&(total as u32).to_le_bytes());
                head.extend_from_slice(&(json_len as u32).to_le_bytes());
                head.extend_from_slice(b"JSON");
                head.extend_from_slice(&json);
                head.resize(20 + json_len, b' ');
                head.extend_from_slice(&(bin_len as u32).to_le_bytes());
                head.extend_from_slice(b"BIN\0");
                writer.out.write_all(&head)?;
                writer.base = head.len() as u64;
                writer.out.write_all(&bin.bytes)?;
                // The buffer's padding, so the file has its whole length however it is filled.
                writer
                    .out
                    .seek(SeekFrom::Start(writer.base + bin_len as u64 - 1))?;
                if bin_len > bin.bytes.len() {
                    writer.out.write_all(&[0])?;
                }
            }
            GltfForm::Text { scratch } => {
                if let Some(buffer) = root.buffers.first_mut() {
                    buffer.uri = Some(format!("{DATA_URI}{BUFFER_MARK}"));
                }
                let text =
                    json::serialize::to_string_pretty(&root).expect("a glTF document serializes");
                let (before, after) = text
                    .split_once(BUFFER_MARK)
                    .expect("the document holds the buffer's mark");
                writer.out.write_all(before.as_bytes())?;
                writer.text_after = after.to_owned();
                let mut file = Scratch::create(scratch)?;
                file.write_all(&bin.bytes)?;
                writer.scratch = Some(file);
            }
        }
        Ok(writer)
    }

    /// Adds the next frame's pose.
    pub fn push(&mut self, pose: &Pose) -> std::io::Result<()> {
        assert!(
            self.frames_left > 0,
            "more frames than the glTF document says"
        );
        self.frames_left -= 1;
        let Some(samples) = &mut self.samples else {
            return Ok(());
        };
        if samples.push(pose) {
            match &mut self.scratch {
                Some(scratch) => samples.write(scratch, 0)?,
                None => samples.write(&mut self.out, self.base)?,
            }
        }
        Ok(())
    }

    /// Writes what is left (a text document's base64 buffer and its end) and returns the output.
    pub fn finish(mut self) -> std::io::Result<W> {
        assert_eq!(
            self.frames_left, 0,
            "fewer frames than the glTF document says"
        );
        if let Some(samples) = &mut self.samples {
            match &mut self.scratch {
                Some(scratch) => samples.write(scratch, 0)?,
                None => samples.write(&mut self.out, self.base)?,
            }
        }
        if let Some(scratch) = self.scratch.take() {
            scratch.encode_into(&mut self.out, self.bin_len)?;
            self.out.write_all(self.text_after.as_bytes())?;
        }
        self.out.flush()?;
        Ok(self.out)
    }
}

impl<W: Write + Seek> FrameSink for GltfWriter<W> {
    type Error = std::io::Error;

    fn frame(&mut self, pose: &Pose, _positions: &[Vec3]) -> std::io::Result<()> {
        self.push(pose)
    }
}

/// A text glTF's buffer while it is laid out: a file removed when dropped.
struct Scratch {
    file: std::io::BufWriter<std::fs::File>,
    path: PathBuf,
}

impl Scratch {
    fn create(path: PathBuf) -> std::io::Result<Self> {
        let file = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(true)
            .open(&path)?;
        Ok(Self {
            file: std::io::BufWriter::with_capacity(1 << 20, file),
            path,
        })
    }

    /// Writes the first `len` bytes as base64 into `out`, a few hundred kilobytes at a time.
    fn encode_into(mut self, out: &mut impl Write, len: usize) -> std::io::Result<()> {
        use base64::Engine as _;
        self.file.flush()?;
        let file = self.file.get_mut();
        file.seek(SeekFrom::Start(0))?;
        // A multiple of 3 bytes, so the pieces' base64 joins into the whole's.
        let mut chunk = vec![0u8; 3 << 18];
        let mut text = String::new();
        let mut left = len;
        while left > 0 {
            let take = left.min(chunk.len());
            file.read_exact(&mut chunk[..take])?;
            text.clear();
            base64::engine::general_purpose::STANDARD.encode_string(&chunk[..take], &mut text);
            out.write_all(text.as_bytes())?;
            left -= take;
        }
        Ok(())
    }
}

impl Write for Scratch {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.file.write(buf)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.file.flush()
    }
}

impl Seek for Scratch {
    fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
        self.file.seek(pos)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

/// Writes `recording` as `.glb` (binary) or `.gltf` (text, buffer embedded), by the extension.
pub fn save_gltf(
    path: &Path,
    recording: &Recording,
    mesh: &SkinnedMesh,
) -> Result<(), ExportError> {
    save_with(path, |file| {
        let mut writer = GltfWriter::new(
            file,
            GltfForm::of(path),
            &recording.skeleton,
            recording.frames(),
            mesh,
        )?;
        recording.replay(&mut writer)?;
        writer.finish().map(drop)
    })
}

/// Performs `frames` of `performer` and writes them with `mesh` as `.glb` or `.gltf` (by the
/// extension) to `path` as they are performed, atomically.
pub fn export(
    path: &Path,
    performer: &mut Performer,
    frames: Frames,
    mesh: &SkinnedMesh,
) -> Result<(), ExportError> {
    let skeleton = performer.body().skeleton().clone();
    save_with(path, |file| {
        let mut writer = GltfWriter::new(file, GltfForm::of(path), &skeleton, frames, mesh)?;
        crate::export::perform(performer, frames, &mut writer)?;
        writer.finish().map(drop)
    })
}
