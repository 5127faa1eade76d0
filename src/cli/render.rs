//! `pirouette render SONG [--model M] [--mapping F | --dance F] [--wind S[@FROM-TO]] [--size WxH]
//! [--fps N] [--camera orbit|front|side] [--msaa 4|1] [--preset P] [--crf N] [--joints]
//! [--footprints]
//! [--start T] [--duration T] -o OUT.mp4|OUT.gif|DIR/`: performs the dance exactly as `export`
//! does, renders every frame of the song (or of the stretch `--start`/`--duration` name: the
//! frames before it are performed, not rendered) offscreen (wgpu; Mesa's lavapipe where there is
//! no GPU), synthesizes the song with the playback synth (normalised as `export`'s WAV is), and
//! writes an MP4 (H.264 + AAC through ffmpeg), a GIF, or PNG frames with `song.wav`.
//!
//! Touch this when `render` grows an option. The work is the library's
//! ([`pirouette::export::video`]); this file parses, reports progress (a bar with ETA on stderr)
//! and prints one line at the end.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use clap::{Args, ValueEnum};
use glam::UVec2;

use pirouette::audio::synth;
use pirouette::choreo::perform::{Interp, PerformerSettings};
use pirouette::export::Frames;
use pirouette::export::sound;
use pirouette::export::video::{
    self, FilmSettings, H264Settings, VideoFormat, VideoWriter, X264Preset,
};
use pirouette::render::{CameraPreset, Offscreen};

use super::export::{DanceArgs, InterpArg, performer_for, song_and_synth, wind_of};
use super::range::RangeArgs;
use super::usage;

/// Camera presets on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum CameraArg {
    /// Circling the model once every 24 s.
    Orbit,
    /// In front of the character.
    Front,
    /// At the character's left.
    Side,
}

/// x264's presets by name, as `--preset` takes them.
fn preset_parser() -> impl clap::builder::TypedValueParser<Value = X264Preset> {
    use clap::builder::TypedValueParser;
    clap::builder::PossibleValuesParser::new(X264Preset::ALL.map(X264Preset::name))
        .map(|name| X264Preset::from_name(&name).expect("one of the names listed"))
}

/// Arguments of `pirouette render`.
#[derive(Args, Debug)]
pub struct RenderArgs {
    /// The song and where its dance comes from.
    #[command(flatten)]
    pub source: DanceArgs,
    /// Which stretch of the song to film (a preview renders only that).
    #[command(flatten)]
    pub range: RangeArgs,
    /// Image size, pixels (`WIDTHxHEIGHT`; even numbers for MP4).
    #[arg(long, default_value = "1280x720", value_name = "WxH")]
    pub size: String,
    /// Frames per second.
    #[arg(long, default_value_t = 30.0)]
    pub fps: f64,
    /// Where the camera is.
    #[arg(long, value_enum, default_value_t = CameraArg::Orbit)]
    pub camera: CameraArg,
    /// Samples per pixel: 4 (MSAA, smooth edges) or 1 (rendering about 2.3 times faster on a
    /// software renderer such as lavapipe).
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u32).range(1..=4))]
    pub msaa: u32,
    /// MP4: x264's speed preset (slower ones make smaller files of the same quality).
    #[arg(long, default_value = H264Settings::DEFAULT.preset.name(), value_parser = preset_parser())]
    pub preset: X264Preset,
    /// MP4: constant rate factor, 0 (lossless) to 51; lower is better and larger, about 6 more
    /// halves the file.
    #[arg(
        long,
        default_value_t = H264Settings::DEFAULT.crf,
        value_parser = clap::value_parser!(u8).range(0..=51)
    )]
    pub crf: u8,
    /// Draw the joints as balls over the body.
    #[arg(long)]
    pub joints: bool,
    /// Draw the stage's edges and the dancer's footprints on the floor (those of the last and the
    /// next two seconds, fading with the time to them; left feet blue, right feet orange).
    #[arg(long)]
    pub footprints: bool,
    /// Elastic dynamics or the linear baseline.
    #[arg(long, value_enum, default_value_t = InterpArg::Elastic)]
    pub interp: InterpArg,
    /// Wind speed towards +X, m/s (gusty; 0 is calm); `8@10-20` blows only from 10 s to 20 s of
    /// the song, so the sway can be seen dying away after it.
    #[arg(long, default_value = "0", value_name = "STRENGTH[@FROM-TO]")]
    pub wind: String,
    /// SoundFont for the sound (default: `$PIROUETTE_SOUNDFONT`, else the usual places, else the
    /// built-in synth).
    #[arg(long, value_name = "SF2")]
    pub soundfont: Option<PathBuf>,
    /// The video: `.mp4` (H.264 + AAC), `.gif`, or `DIR/` for PNG frames and `song.wav`.
    #[arg(short = 'o', long = "output", value_name = "OUT")]
    pub output: PathBuf,
}

/// Parses `WIDTHxHEIGHT`.
fn parse_size(text: &str, format: VideoFormat) -> anyhow::Result<UVec2> {
    let parsed = text
        .split_once(['x', 'X'])
        .and_then(|(w, h)| Some(UVec2::new(w.trim().parse().ok()?, h.trim().parse().ok()?)));
    let Some(size) = parsed.filter(|s| s.x >= 16 && s.y >= 16 && s.x <= 8192 && s.y <= 8192) else {
        usage!("--size {text}: give WIDTHxHEIGHT in pixels, each 16 to 8192 (e.g. 1280x720)");
    };
    if format == VideoFormat::Mp4 && (size.x % 2 != 0 || size.y % 2 != 0) {
        usage!("--size {text}: H.264 needs even width and height (e.g. 1280x720)");
    }
    Ok(size)
}

/// Runs `pirouette render`.
pub fn run(args: &RenderArgs) -> anyhow::Result<()> {
    let Some(format) = VideoFormat::of(&args.output) else {
        usage!(
            "{}: unknown video format; name the output `.mp4`, `.gif` or `DIR/` (PNG frames)",
            args.output.display()
        );
    };
    let size = parse_size(&args.size, format)?;
    if !(args.fps.is_finite() && args.fps > 0.0 && args.fps <= 240.0) {
        usage!(
            "--fps {}: give frames per second above 0 and at most 240",
            args.fps
        );
    }
    let wind = wind_of(&args.wind)?;
    if format != VideoFormat::Frames && !video::ffmpeg_available() {
        bail!(
            "{}: ffmpeg is needed for MP4 and GIF output and was not found ({}); install it \
             (apt-get install ffmpeg) or write PNG frames with `-o DIR/`",
            args.output.display(),
            video::ffmpeg_command()
        );
    }
    if let Some(sf) = &args.soundfont {
        synth::load_soundfont(sf)?;
    }
    let song = pirouette::recording::load_song(&args.source.song)?;
    let is_recording = song.is_recording();
    if is_recording {
        for warning in song.score.warnings() {
            eprintln!("warning: {}: {warning}", args.source.song.display());
        }
    }
    let score = song.score;
    let range = args.range.resolve(&score)?;
    let frames = Frames::between(args.fps, range.start_s, range.end_s);
    let settings = PerformerSettings {
        interp: match args.interp {
            InterpArg::Elastic => Interp::Elastic,
            InterpArg::Linear => Interp::Linear,
        },
        wind,
        stage: args.source.stage()?,
        ..PerformerSettings::default()
    };
    let mut performer = performer_for(&score, &args.source, settings)?;
    let skeleton = performer.body().skeleton().clone();
    // An imported character is drawn with its own skinned mesh.
    let body = match args.source.imported_mesh()? {
        Some(mesh) => pirouette::render::mesh::BodyMesh::from_skinned(&skeleton, &mesh),
        None => pirouette::render::mesh::BodyMesh::new(&skeleton),
    };
    let mut target = Offscreen::with_mesh(&skeleton, body, size, args.msaa, args.joints)
        .with_context(|| args.output.display().to_string())?;
    let h264 = H264Settings {
        preset: args.preset,
        crf: args.crf,
    };
    // A GIF has no sound. The sound covers the frames filmed, and is normalised as a WAV
    // export's is.
    type WriteSong = Box<dyn FnOnce(&Path) -> std::io::Result<sound::WavReport> + Send>;
    let (write_song, synth_name): (Option<WriteSong>, String) = if format == VideoFormat::Gif {
        (None, String::new())
    } else if is_recording {
        // A recording's own sound, the stretch filmed.
        let recording = args.source.song.clone();
        let (start_s, end_s) = (
            frames.start_s(),
            frames.start_s() + frames.count as f64 / frames.fps,
        );
        let write = move |wav: &Path| sound::write_recording_wav(wav, &recording, start_s, end_s);
        (
            Some(Box::new(write)),
            "the recording's own sound".to_owned(),
        )
    } else {
        let (sequence, synths, which) =
            song_and_synth(&args.source.song, &score, args.soundfont.as_deref())?;
        let (start_s, end_s) = (
            frames.start_s(),
            frames.start_s() + frames.count as f64 / frames.fps,
        );
        let write = move |wav: &Path| sound::write_wav(wav, &synths, &sequence, start_s, end_s);
        (Some(Box::new(write)), which)
    };
    let mut writer = VideoWriter::create_with(&args.output, size, args.fps, h264, move |wav| {
        write_song.map_or(Ok(()), |write| write(wav).map(|_| ()))
    })?;
    let total = frames.count;
    let bar = indicatif::ProgressBar::new(total);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{msg} [{bar:30}] {pos}/{len} frames, {per_sec}, ETA {eta}",
        )
        .expect("a valid template")
        .progress_chars("=> "),
    );
    bar.set_message(format!("rendering {}", args.output.display()));
    let started = std::time::Instant::now();
    let times = video::render_dance_frames(
        &mut performer,
        frames,
        FilmSettings {
            fps: args.fps,
            camera: match args.camera {
                CameraArg::Orbit => CameraPreset::Orbit,
                CameraArg::Front => CameraPreset::Front,
                CameraArg::Side => CameraPreset::Side,
            },
            footprints: args.footprints,
        },
        &mut target,
        &mut writer,
        |done, _| bar.set_position(done),
    )?;
    let path = writer.finish()?;
    bar.finish_and_clear();
    let wall_s = started.elapsed().as_secs_f64();
    println!(
        "wrote {}: {} frames {}x{} at {} fps {} in {:.1} s ({:.1}x real time; \
         render {:.1} ms/frame on {}){}",
        path.display(),
        times.frames,
        size.x,
        size.y,
        args.fps,
        range.describe(),
        wall_s,
        (range.end_s - range.start_s) / wall_s.max(1e-9),
        1e3 * times.render_s / times.frames.max(1) as f64,
        target.adapter(),
        if synth_name.is_empty() {
            String::new()
        } else {
            format!(", sound: {synth_name}")
        }
    );
    Ok(())
}
