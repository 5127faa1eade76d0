//! Video export: a performed dance rendered offscreen frame by frame and written as an MP4 (H.264 +
//! AAC, through an `ffmpeg` subprocess fed raw `yuv420p` frames on its standard input), a GIF
//! (ffmpeg fed RGBA, with a palette made for the clip), or a folder of PNG frames with the song as
//! a WAV.
//!
//! Touch this to add a video format or change encoder settings. Nothing is written under the final
//! name until the end: an MP4 or GIF grows as `NAME.partial.EXT` and a frame folder as
//! `DIR.partial/`, renamed when complete; an error (or a drop before [`VideoWriter::finish`])
//! removes them. A process killed outright (Ctrl-C) may leave a `.partial` behind, never a half
//! file under the final name. Limits: ffmpeg must be on `PATH` (or in `$PIROUETTE_FFMPEG`) for
//! MP4 and GIF.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};

use glam::UVec2;

use crate::choreo::perform::Performer;
use crate::render::camera::FollowingCamera;
use crate::render::footprints::{FootprintMarks, stage_marks};
use crate::render::{CameraPreset, FloorMark, Offscreen, ReadbackError, Scene};

/// What a video output is, from its name.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum VideoFormat {
    /// `.mp4`: H.264 (yuv420p) and AAC.
    Mp4,
    /// `.gif`: no sound.
    Gif,
    /// A folder (`DIR/`, or any path without an extension): `frame_00000.png`… and `song.wav`.
    Frames,
}

impl VideoFormat {
    /// The format a path names, if it names one.
    pub fn of(path: &Path) -> Option<Self> {
        let text = path.to_string_lossy();
        if text.ends_with('/') || text.ends_with(std::path::MAIN_SEPARATOR) || path.is_dir() {
            return Some(Self::Frames);
        }
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("mp4") => Some(Self::Mp4),
            Some("gif") => Some(Self::Gif),
            None => Some(Self::Frames),
            Some(_) => None,
        }
    }
}

/// What can go wrong writing a video.
#[derive(Debug, thiserror::Error)]
pub enum VideoError {
    /// No ffmpeg to run.
    #[error(
        "{}: ffmpeg is needed for MP4 and GIF output and was not found ({ffmpeg}); install it \
         (apt-get install ffmpeg) or write PNG frames with `-o DIR/`",
        path.display()
    )]
    FfmpegMissing {
        /// The output asked for.
        path: PathBuf,
        /// The command tried.
        ffmpeg: String,
    },
    /// ffmpeg stopped with an error.
    #[error("{}: ffmpeg failed ({status}): {log}", path.display())]
    Ffmpeg {
        /// The output asked for.
        path: PathBuf,
        /// Its exit status.
        status: String,
        /// The last line of what it said.
        log: String,
    },
    /// A file or folder could not be written.
    #[error("{}: {what}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// What was being done.
        what: &'static str,
        /// Why it failed.
        source: std::io::Error,
    },
    /// A frame could not be encoded as PNG.
    #[error("{}: cannot write PNG: {source}", path.display())]
    Png {
        /// The frame file.
        path: PathBuf,
        /// Why.
        source: image::ImageError,
    },
    /// The output names no known format.
    #[error("{}: unknown video format; name the output `.mp4`, `.gif` or `DIR/` (PNG frames)", path.display())]
    UnknownFormat {
        /// The output.
        path: PathBuf,
    },
    /// A frame folder that already holds files.
    #[error("{}: the folder exists and is not empty; remove it or choose another", path.display())]
    FolderNotEmpty {
        /// The folder.
        path: PathBuf,
    },
    /// Reading a frame from the GPU failed.
    #[error(transparent)]
    Readback(#[from] ReadbackError),
}

/// Writes frames to a video file or a frame folder; see the module doc.
pub struct VideoWriter {
    format: VideoFormat,
    output: PathBuf,
    partial: PathBuf,
    wav: Option<PathBuf>,
    log: Option<PathBuf>,
    size_px: UVec2,
    ffmpeg: Option<(Child, Option<ChildStdin>)>,
    /// For an MP4, until the song is written: the encoder to start then, and the frames (as it
    /// takes them) that wait for it.
    encoder: Option<Command>,
    held: Vec<Vec<u8>>,
    /// The song being synthesized beside the first frames (MP4 and frame folders), and its WAV.
    song: Option<(std::thread::JoinHandle<std::io::Result<()>>, PathBuf)>,
    /// For an MP4 (both sides even): each frame converted for the encoder, see [`yuv420`].
    yuv: Option<Vec<u8>>,
    frames: u64,
    done: bool,
}

/// The `ffmpeg` to run: `$PIROUETTE_FFMPEG`, else `ffmpeg` on `PATH`.
pub fn ffmpeg_command() -> String {
    std::env::var("PIROUETTE_FFMPEG").unwrap_or_else(|_| "ffmpeg".to_owned())
}

/// Whether ffmpeg can be run.
pub fn ffmpeg_available() -> bool {
    Command::new(ffmpeg_command())
        .arg("-version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

fn sibling(path: &Path, suffix: &str) -> PathBuf {
    let mut name = path
        .file_stem()
        .map(|s| s.to_os_string())
        .unwrap_or_default();
    name.push(suffix);
    path.with_file_name(name)
}

/// x264's speed presets, fastest first: each slower one spends more encoding time for a smaller
/// file of the same quality.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
#[allow(missing_docs)]
pub enum X264Preset {
    Ultrafast,
    Superfast,
    Veryfast,
    Faster,
    Fast,
    Medium,
    Slow,
    Slower,
    Veryslow,
}

impl X264Preset {
    /// Every preset, fastest first.
    pub const ALL: [Self; 9] = [
        Self::Ultrafast,
        Self::Superfast,
        Self::Veryfast,
        Self::Faster,
        Self::Fast,
        Self::Medium,
        Self::Slow,
        Self::Slower,
        Self::Veryslow,
    ];

    /// The preset x264 calls `name`.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|p| p.name() == name)
    }

    /// The name x264 knows it by.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Ultrafast => "ultrafast",
            Self::Superfast => "superfast",
            Self::Veryfast => "veryfast",
            Self::Faster => "faster",
            Self::Fast => "fast",
            Self::Medium => "medium",
            Self::Slow => "slow",
            Self::Slower => "slower",
            Self::Veryslow => "veryslow",
        }
    }
}

/// How an MP4's pictures are encoded (H.264 by x264).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct H264Settings {
    /// Encoding speed against file size.
    pub preset: X264Preset,
    /// Constant rate factor, 0–51: quality held throughout, lower is better (and larger); about
    /// 6 more halves the file.
    pub crf: u8,
}

impl H264Settings {
    /// `superfast` at CRF 24: the quality of x264's usual quick choice (`veryfast` at CRF 20) in
    /// a somewhat larger file, for much less encoding time (the measurement is in
    /// `docs/performance.md`, *Video*).
    pub const DEFAULT: Self = Self {
        preset: X264Preset::Superfast,
        crf: 24,
    };
}

impl Default for H264Settings {
    /// [`H264Settings::DEFAULT`].
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// Most bytes of frames an MP4 holds while its song is still being synthesized; beyond them the
/// next frame waits for the song.
const HELD_FRAMES_BYTES: usize = 64 << 20;

impl VideoWriter {
    /// Starts a video of `size_px` at `fps` at `output` (format from its name), an MP4 encoded
    /// with [`H264Settings::default`]. Where the format has sound, `write_audio` fills the WAV
    /// path it is given, on a thread of its own while the first frames are rendered (an MP4's
    /// encoder starts once the song is written; the frames before wait in memory, up to
    /// 64 MiB).
    pub fn create(
        output: &Path,
        size_px: UVec2,
        fps: f64,
        write_audio: impl FnOnce(&Path) -> std::io::Result<()> + Send + 'static,
    ) -> Result<Self, VideoError> {
        Self::create_with(output, size_px, fps, H264Settings::default(), write_audio)
    }

    /// The same with the MP4's pictures encoded as `h264` says.
    pub fn create_with(
        output: &Path,
        size_px: UVec2,
        fps: f64,
        h264: H264Settings,
        write_audio: impl FnOnce(&Path) -> std::io::Result<()> + Send + 'static,
    ) -> Result<Self, VideoError> {
        let format = VideoFormat::of(output).ok_or_else(|| VideoError::UnknownFormat {
            path: output.to_owned(),
        })?;
        let io = |path: &Path, what| {
            let path = path.to_owned();
            move |source| VideoError::Io { path, what, source }
        };
        let mut writer = Self {
            format,
            output: output.to_owned(),
            partial: PathBuf::new(),
            wav: None,
            log: None,
            size_px,
            ffmpeg: None,
            encoder: None,
            held: Vec::new(),
            song: None,
            yuv: None,
            frames: 0,
            done: false,
        };
        match format {
            VideoFormat::Frames => {
                let dir = output.components().as_path().to_owned();
                if dir.is_dir()
                    && std::fs::read_dir(&dir)
                        .map_err(io(&dir, "cannot read folder"))?
                        .next()
                        .is_some()
                {
                    return Err(VideoError::FolderNotEmpty { path: dir });
                }
                let name = dir
                    .file_name()
                    .map(|n| n.to_os_string())
                    .unwrap_or_default();
                let mut partial_name = name;
                partial_name.push(".partial");
                writer.partial = dir.with_file_name(partial_name);
                writer.output = dir;
                if writer.partial.exists() {
                    std::fs::remove_dir_all(&writer.partial)
                        .map_err(io(&writer.partial, "cannot remove an old partial folder"))?;
                }
                std::fs::create_dir_all(&writer.partial)
                    .map_err(io(&writer.partial, "cannot create folder"))?;
                let wav = writer.partial.join("song.wav");
                writer.song = Some(spawn_song(write_audio, wav)?);
            }
            VideoFormat::Mp4 | VideoFormat::Gif => {
                let ext = if format == VideoFormat::Mp4 {
                    "mp4"
                } else {
                    "gif"
                };
                writer.partial = sibling(output, &format!(".partial.{ext}"));
                let log = sibling(output, ".partial.log");
                let mut command = Command::new(ffmpeg_command());
                command.args(["-y", "-hide_banner", "-loglevel", "error", "-nostats"]);
                // H.264 takes YUV 4:2:0, which the frames are converted to here, faster than
                // ffmpeg's own conversion (see `yuv420`); a GIF's palette is made from RGBA.
                let even = size_px.x.is_multiple_of(2) && size_px.y.is_multiple_of(2);
                if format == VideoFormat::Mp4 && even {
                    writer.yuv = Some(vec![0; (size_px.x * size_px.y * 3 / 2) as usize]);
                }
                let pix_fmt = if writer.yuv.is_some() {
                    "yuv420p"
                } else {
                    "rgba"
                };
                command.args(["-f", "rawvideo", "-pix_fmt", pix_fmt]);
                command.args(["-s", &format!("{}x{}", size_px.x, size_px.y)]);
                command.args(["-r", &format!("{fps}"), "-i", "-"]);
                if format == VideoFormat::Mp4 {
                    let wav = sibling(output, ".partial.wav");
                    writer.song = Some(spawn_song(write_audio, wav.clone())?);
                    command.arg("-i").arg(&wav);
                    command.args(["-c:v", "libx264", "-preset", h264.preset.name()]);
                    command.args(["-crf", &h264.crf.min(51).to_string()]);
                    // Say what the frames are: BT.601 sums of sRGB-encoded colours.
                    command.args(["-colorspace", "smpte170m", "-color_range", "tv"]);
                    command.args(["-color_primaries", "bt709", "-color_trc", "iec61966-2-1"]);
                    command.args(["-pix_fmt", "yuv420p", "-c:a", "aac", "-b:a", "160k"]);
                    command.args(["-shortest", "-movflags", "+faststart"]);
                    writer.wav = Some(wav);
                } else {
                    command.args([
                        "-vf",
                        "split[a][b];[a]palettegen=stats_mode=diff[p];[b][p]paletteuse=dither=bayer",
                    ]);
                }
                command.arg(&writer.partial);
                let log_file = std::fs::File::create(&log).map_err(io(&log, "cannot create"))?;
                writer.log = Some(log);
                command
                    .stdin(Stdio::piped())
                    .stdout(Stdio::null())
                    .stderr(log_file);
                if format == VideoFormat::Mp4 {
                    // Started once the song is written (`song_written`).
                    writer.encoder = Some(command);
                } else {
                    writer.start_encoder(command)?;
                }
            }
        }
        Ok(writer)
    }

    /// Starts ffmpeg as `command` says.
    fn start_encoder(&mut self, mut command: Command) -> Result<(), VideoError> {
        let mut child = command.spawn().map_err(|e| {
            let ffmpeg = command.get_program().to_string_lossy().into_owned();
            if e.kind() == std::io::ErrorKind::NotFound {
                VideoError::FfmpegMissing {
                    path: self.output.clone(),
                    ffmpeg,
                }
            } else {
                VideoError::Io {
                    path: PathBuf::from(ffmpeg),
                    what: "cannot start ffmpeg",
                    source: e,
                }
            }
        })?;
        let stdin = child.stdin.take();
        self.ffmpeg = Some((child, stdin));
        Ok(())
    }

    /// Whether the song is written (or there is none), waiting for it if `wait`; once it is,
    /// an MP4's encoder starts and gets the frames held for it.
    fn song_written(&mut self, wait: bool) -> Result<bool, VideoError> {
        if let Some((song, _)) = &self.song {
            if !wait && !song.is_finished() {
                return Ok(false);
            }
            let (song, wav) = self.song.take().expect("checked above");
            song.join()
                .unwrap_or_else(|_| Err(std::io::Error::other("the synthesizer stopped")))
                .map_err(|source| VideoError::Io {
                    path: wav,
                    what: "cannot write the song",
                    source,
                })?;
        }
        if let Some(command) = self.encoder.take() {
            self.start_encoder(command)?;
            for frame in std::mem::take(&mut self.held) {
                self.send(&frame)?;
            }
        }
        Ok(true)
    }

    /// Sends `frame` (as the encoder takes it) to ffmpeg, or, while an MP4's song is still being
    /// written and fewer than [`HELD_FRAMES_BYTES`] of frames wait, holds it for the encoder.
    fn send_or_hold(&mut self, frame: &[u8]) -> Result<(), VideoError> {
        if self.encoder.is_some() {
            // Every frame is as long as this one.
            let full = (self.held.len() + 1) * frame.len() > HELD_FRAMES_BYTES;
            if !self.song_written(full)? {
                self.held.push(frame.to_vec());
                return Ok(());
            }
        }
        self.send(frame)
    }

    /// Sends one frame, as the encoder takes it, to ffmpeg.
    fn send(&mut self, frame: &[u8]) -> Result<(), VideoError> {
        let stdin = self
            .ffmpeg
            .as_mut()
            .and_then(|(_, s)| s.as_mut())
            .expect("ffmpeg runs until finish");
        if let Err(e) = stdin.write_all(frame) {
            return Err(if e.kind() == std::io::ErrorKind::BrokenPipe {
                self.ffmpeg_failure()
            } else {
                VideoError::Io {
                    path: self.partial.clone(),
                    what: "cannot send a frame to ffmpeg",
                    source: e,
                }
            });
        }
        Ok(())
    }

    /// The format being written.
    pub fn format(&self) -> VideoFormat {
        self.format
    }

    /// Frames written so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Appends one frame: `size_px` RGBA pixels, rows top to bottom.
    pub fn push(&mut self, rgba: &[u8]) -> Result<(), VideoError> {
        debug_assert_eq!(rgba.len(), (self.size_px.x * self.size_px.y * 4) as usize);
        match self.format {
            VideoFormat::Frames => {
                let path = self.partial.join(format!("frame_{:05}.png", self.frames));
                image::save_buffer(
                    &path,
                    rgba,
                    self.size_px.x,
                    self.size_px.y,
                    image::ExtendedColorType::Rgba8,
                )
                .map_err(|source| VideoError::Png { path, source })?;
            }
            VideoFormat::Mp4 | VideoFormat::Gif => {
                // Taken out while the frame borrows it, and put back whatever happens.
                let mut yuv = self.yuv.take();
                let frame = match &mut yuv {
                    Some(yuv) => {
                        yuv420(rgba, self.size_px, yuv);
                        &yuv[..]
                    }
                    None => rgba,
                };
                let pushed = self.send_or_hold(frame);
                self.yuv = yuv;
                pushed?;
            }
        }
        self.frames += 1;
        Ok(())
    }

    /// Waits for ffmpeg and says why it failed.
    fn ffmpeg_failure(&mut self) -> VideoError {
        let status = self
            .ffmpeg
            .take()
            .map(|(mut child, stdin)| {
                drop(stdin);
                child
                    .wait()
                    .map_or_else(|e| e.to_string(), |s| s.to_string())
            })
            .unwrap_or_default();
        let log = self
            .log
            .as_ref()
            .and_then(|l| std::fs::read_to_string(l).ok())
            .and_then(|t| {
                t.lines()
                    .rev()
                    .find(|l| !l.trim().is_empty())
                    .map(str::to_owned)
            })
            .unwrap_or_else(|| "no message".to_owned());
        VideoError::Ffmpeg {
            path: self.output.clone(),
            status,
            log,
        }
    }

    /// Completes the video and moves it to its final name.
    pub fn finish(mut self) -> Result<PathBuf, VideoError> {
        self.song_written(true)?;
        if let Some((mut child, stdin)) = self.ffmpeg.take() {
            drop(stdin);
            let status = child.wait().map_err(|source| VideoError::Io {
                path: self.partial.clone(),
                what: "cannot wait for ffmpeg",
                source,
            })?;
            if !status.success() {
                self.ffmpeg = Some((child, None));
                return Err(self.ffmpeg_failure());
            }
        }
        if self.format == VideoFormat::Frames && self.output.is_dir() {
            // Checked empty at the start.
            std::fs::remove_dir(&self.output).map_err(|source| VideoError::Io {
                path: self.output.clone(),
                what: "cannot replace the empty folder",
                source,
            })?;
        }
        std::fs::rename(&self.partial, &self.output).map_err(|source| VideoError::Io {
            path: self.output.clone(),
            what: "cannot move the finished video into place",
            source,
        })?;
        self.done = true;
        self.cleanup();
        Ok(self.output.clone())
    }

    fn cleanup(&mut self) {
        for path in [self.wav.take(), self.log.take()].into_iter().flatten() {
            let _ = std::fs::remove_file(path);
        }
    }
}

impl Drop for VideoWriter {
    fn drop(&mut self) {
        // Let the song's thread finish before its files are removed.
        if let Some((song, _)) = self.song.take() {
            let _ = song.join();
        }
        if let Some((mut child, stdin)) = self.ffmpeg.take() {
            drop(stdin);
            let _ = child.kill();
            let _ = child.wait();
        }
        if !self.done {
            let _ = if self.format == VideoFormat::Frames {
                std::fs::remove_dir_all(&self.partial)
            } else {
                std::fs::remove_file(&self.partial)
            };
        }
        self.cleanup();
    }
}

/// Runs `write_audio` on `wav` on a thread of its own; the thread and the WAV.
fn spawn_song(
    write_audio: impl FnOnce(&Path) -> std::io::Result<()> + Send + 'static,
    wav: PathBuf,
) -> Result<(std::thread::JoinHandle<std::io::Result<()>>, PathBuf), VideoError> {
    let path = wav.clone();
    match std::thread::Builder::new()
        .name("pirouette-song".to_owned())
        .spawn(move || write_audio(&wav))
    {
        Ok(thread) => Ok((thread, path)),
        Err(source) => Err(VideoError::Io {
            path,
            what: "cannot start the song's synthesis",
            source,
        }),
    }
}

/// Converts `rgba` (`size_px`, both sides even, rows top to bottom) into `yuv`, a raw `yuv420p`
/// frame (the luma plane, then the Cb and Cr planes at half the width and height): BT.601,
/// limited range, as ffmpeg converts by default (`Y = 16 + 219 (0.299 R + 0.587 G + 0.114 B)` on
/// encoded values), each chroma sample the mean of its 2×2 pixels. Converted here (yuvutils'
/// SIMD conversion) rather than by ffmpeg, because it is cheaper than ffmpeg's own conversion and
/// the pipe then carries 1.5 bytes a pixel instead of 4.
pub fn yuv420(rgba: &[u8], size_px: UVec2, yuv: &mut [u8]) {
    use yuvutils_rs::{BufferStoreMut, YuvConversionMode, YuvPlanarImageMut, YuvRange};
    let (w, h) = (size_px.x as usize, size_px.y as usize);
    let (y_plane, chroma) = yuv.split_at_mut(w * h);
    let (u_plane, v_plane) = chroma.split_at_mut(w * h / 4);
    let mut image = YuvPlanarImageMut {
        y_plane: BufferStoreMut::Borrowed(y_plane),
        y_stride: size_px.x,
        u_plane: BufferStoreMut::Borrowed(u_plane),
        u_stride: size_px.x / 2,
        v_plane: BufferStoreMut::Borrowed(v_plane),
        v_stride: size_px.x / 2,
        width: size_px.x,
        height: size_px.y,
    };
    yuvutils_rs::rgba_to_yuv420(
        &mut image,
        rgba,
        size_px.x * 4,
        YuvRange::Limited,
        yuvutils_rs::YuvStandardMatrix::Bt601,
        YuvConversionMode::Balanced,
    )
    .expect("planes sized for the frame");
}

/// How [`render_dance`] films.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FilmSettings {
    /// Frames per second.
    pub fps: f64,
    /// Where the camera is (it follows the dancer over the floor).
    pub camera: CameraPreset,
    /// Whether the stage's edges and the footprints of the dancer's floor plan (those of the
    /// last and next two seconds) are drawn on the floor.
    pub footprints: bool,
}

/// Time spent, for reports: seconds rendering (GPU and read-back), stepping the dance, and
/// handing frames to the writer.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FilmTimes {
    /// Frames written.
    pub frames: u64,
    /// Seconds stepping the performer.
    pub perform_s: f64,
    /// Seconds rendering and reading frames back.
    pub render_s: f64,
    /// Seconds writing frames (to ffmpeg's pipe or PNG files).
    pub write_s: f64,
}

/// Number of frames filmed over `duration_s` at `fps`: one at time 0 and one every `1/fps`, as
/// [`super::record`] samples.
pub fn frame_count(duration_s: f64, fps: f64) -> u64 {
    super::Frames::whole(fps, duration_s).count
}

/// Performs `performer` from time 0 to `duration_s`, renders every frame with `target` and
/// writes it to `writer`; `progress` hears (frames done, frames in all) after each frame.
pub fn render_dance(
    performer: &mut Performer,
    duration_s: f64,
    settings: FilmSettings,
    target: &mut Offscreen,
    writer: &mut VideoWriter,
    progress: impl FnMut(u64, u64),
) -> Result<FilmTimes, VideoError> {
    let frames = super::Frames::whole(settings.fps, duration_s);
    render_dance_frames(performer, frames, settings, target, writer, progress)
}

/// Performs `performer` from time 0 and films `frames` of it (`frames.fps` is the video's rate):
/// the frames before the first are only performed, never rendered or encoded, so a short
/// preview late in a song costs the physics up to it and its own frames. Each frame is rendered
/// with `target` (the camera where `settings` puts it at that time of the song, following the
/// dancer's hips frame by frame from time 0) and written to `writer`; `settings.fps` is not
/// used. `progress` hears (frames done, frames in all) after each frame.
pub fn render_dance_frames(
    performer: &mut Performer,
    frames: super::Frames,
    settings: FilmSettings,
    target: &mut Offscreen,
    writer: &mut VideoWriter,
    mut progress: impl FnMut(u64, u64),
) -> Result<FilmTimes, VideoError> {
    let total = frames.count;
    let skeleton = performer.body().skeleton().clone();
    let floor_y_m = performer.settings().ground.map_or(0.0, |g| g.floor_y_m);
    let mut camera = FollowingCamera::new(settings.camera, &skeleton);
    let prints = settings
        .footprints
        .then(|| {
            performer
                .floor_plan()
                .map(|plan| FootprintMarks::new(plan, &skeleton))
        })
        .flatten();
    let mut stage = Vec::new();
    if settings.footprints {
        stage_marks(&performer.settings().stage, &mut stage);
    }
    let mut marks: Vec<FloorMark> = Vec::with_capacity(crate::render::passes::marks::MAX_MARKS);
    let mut times = FilmTimes::default();
    let t0 = std::time::Instant::now();
    performer.seek(0.0);
    for f in 0..frames.first {
        let time_s = f as f64 / frames.fps;
        performer.step_to(time_s);
        camera.follow(performer.body().positions(), time_s);
    }
    times.perform_s += t0.elapsed().as_secs_f64();
    for i in 0..total {
        let time_s = frames.time_s(i);
        let t0 = std::time::Instant::now();
        performer.step_to(time_s);
        let t1 = std::time::Instant::now();
        camera.follow(performer.body().positions(), time_s);
        let camera = camera.camera(&skeleton, target.size_px(), time_s);
        if settings.footprints {
            marks.clear();
            marks.extend_from_slice(&stage);
            if let Some(prints) = &prints {
                prints.marks_at(time_s, &mut marks);
            }
            target.set_floor_marks(&marks);
        }
        let body = performer.body();
        let scene = Scene {
            positions: body.positions(),
            rotations: body.world_rotations(),
            floor_y_m,
        };
        // The GPU draws this frame while the one before goes to the encoder.
        let rgba = target.render_pipelined(&scene, &camera)?;
        let t2 = std::time::Instant::now();
        if let Some(rgba) = rgba {
            writer.push(rgba)?;
        }
        let t3 = std::time::Instant::now();
        times.perform_s += (t1 - t0).as_secs_f64();
        times.render_s += (t2 - t1).as_secs_f64();
        times.write_s += (t3 - t2).as_secs_f64();
        times.frames += 1;
        let frames_in_flight = crate::render::offscreen::FRAMES_IN_FLIGHT as u64;
        if i >= frames_in_flight {
            progress(i + 1 - frames_in_flight, total);
        }
    }
    let t2 = std::time::Instant::now();
    while let Some(rgba) = target.finish_pipelined()? {
        writer.push(rgba)?;
    }
    times.render_s += t2.elapsed().as_secs_f64();
    progress(total, total);
    Ok(times)
}

#[cfg(test)]
mod tests;
