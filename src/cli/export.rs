//! `pirouette export SONG [--model M] [--mapping F | --dance F] [--fps 60]
//! [--interp elastic|linear] [--wind STRENGTH[@FROM-TO]] [--start T] [--duration T] [--pmx MODEL.pmx]
//! -o OUT.bvh|OUT.json|OUT.glb|OUT.vmd|OUT.wav`: performs a dance headlessly over the song and
//! writes it (or the stretch `--start`/`--duration` name) as BVH (centimetres, rotation order
//! ZXY), as joint positions in JSON (metres), as glTF (skeleton, skinned body, the dance as an
//! animation), or as a MikuMikuDance motion (VMD, 30 fps, MMD's standard bones or `--pmx`'s);
//! `.wav` writes the song synthesized by the playback synth, loudness-normalised.
//!
//! Touch this when export grows an option or a format. The dance is `--dance` (a keyframe
//! timeline), else planned by the scheduler ([`pirouette::choreo::plan::plan`]: `--mapping`, the
//! song's own mapping, or the auto-choreographer). The performance is the library's [`Performer`]
//! (1 kHz elastic steps, eased targets, stiffness fitted to the tempo, grounding) sampled at
//! `--fps` and written as it is performed, so memory stays flat at any song length and the same
//! arguments always give a byte-identical file.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::Context;
use clap::{Args, ValueEnum};
use glam::Vec3;

use pirouette::audio::sequence::Sequence;
use pirouette::audio::synth;
use pirouette::choreo::floor::Stage;
use pirouette::choreo::perform::{Interp, Performer, PerformerSettings};
use pirouette::choreo::plan::plan;
use pirouette::choreo::timeline::Timeline;
use pirouette::export::sound::{self, SynthSource, WavReport};
use pirouette::export::{Frames, bvh, gltf, json};
use pirouette::midi;
use pirouette::model::SkinnedMesh;
use pirouette::model::file::ModelFileError;
use pirouette::model::{builtin, gltf_import};
use pirouette::physics::wind::Wind;

use super::model_arg::ModelArg;
use super::range::{RangeArgs, SongRange};
use super::usage;

/// How keyframes become motion, on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum InterpArg {
    /// The elastic joint model (eased targets, physical transitions).
    Elastic,
    /// The paper's baseline: poses linearly interpolated between keyframes, no dynamics.
    Linear,
}

/// Where a dance comes from, as `export` and `render` take it on the command line.
#[derive(Args, Debug)]
pub struct DanceArgs {
    /// The song: a MIDI file (`.mid`, `.rmi`) or a recording (`.wav`, `.flac`, `.ogg`, `.mp3`);
    /// the output covers all of it, or what `--start` and `--duration` say.
    pub song: PathBuf,
    /// The keyframe timeline to dance (`DANCE.toml`) instead of planning one.
    #[arg(long, value_name = "DANCE.toml", conflicts_with = "mapping")]
    pub dance: Option<PathBuf>,
    /// Mapping rules to plan the dance with (default: the song's own `NAME.map.toml`, else
    /// auto-choreography).
    #[arg(long, value_name = "FILE")]
    pub mapping: Option<PathBuf>,
    /// A built-in model, a model file, or a skinned character (`.glb`/`.gltf`) (default: the
    /// dance's model, else `human`).
    #[arg(long, value_name = "MODEL")]
    pub model: Option<String>,
    /// Folder of the user's posture pools (as for the other commands).
    #[arg(long, value_name = "DIR")]
    pub user_dir: Option<PathBuf>,
    /// The stage a stepping dancer travels on, metres across (x) by deep (z), round the origin.
    #[arg(long, default_value = "4x4", value_name = "WIDTHxDEPTH")]
    pub stage: String,
}

impl DanceArgs {
    /// The stage `--stage` names.
    pub(super) fn stage(&self) -> anyhow::Result<Stage> {
        let parsed = self.stage.split_once(['x', 'X']).and_then(|(w, d)| {
            Some((w.trim().parse::<f32>().ok()?, d.trim().parse::<f32>().ok()?))
        });
        match parsed {
            Some((width_m, depth_m))
                if width_m.is_finite()
                    && depth_m.is_finite()
                    && width_m >= 1.0
                    && depth_m >= 1.0 =>
            {
                Ok(Stage {
                    width_m,
                    depth_m,
                    ..Stage::default()
                })
            }
            _ => usage!(
                "--stage {}: give the stage as WIDTHxDEPTH in metres, each at least 1 (e.g. 4x4)",
                self.stage
            ),
        }
    }

    /// The skinned mesh of an imported character (`--model x.glb`), if that is the model.
    pub(super) fn imported_mesh(&self) -> anyhow::Result<Option<SkinnedMesh>> {
        match self.model.as_deref().map(Path::new) {
            Some(path) if gltf_import::is_gltf_path(path) => {
                let human = builtin::load("human").expect("the human is built in");
                Ok(Some(gltf_import::load(path, &human)?.mesh))
            }
            _ => Ok(None),
        }
    }
}

/// Arguments of `pirouette export`.
#[derive(Args, Debug)]
pub struct ExportArgs {
    /// The song and where its dance comes from.
    #[command(flatten)]
    pub source: DanceArgs,
    /// Which stretch of the song to write.
    #[command(flatten)]
    pub range: RangeArgs,
    /// Frames per second of the export.
    #[arg(long, default_value_t = 60.0)]
    pub fps: f64,
    /// Elastic dynamics or the linear baseline.
    #[arg(long, value_enum, default_value_t = InterpArg::Elastic)]
    pub interp: InterpArg,
    /// Internal simulation rate, Hz. The integrator is exact, so this sets only the time
    /// resolution of target changes and grounding; the real-time engine runs at 1000.
    #[arg(long, default_value_t = 1000.0, value_name = "HZ")]
    pub rate: f64,
    /// Wind speed towards +X, m/s (gusty; 0 is calm); `8@10-20` blows only from 10 s to 20 s of
    /// the song, so the sway can be seen dying away after it.
    #[arg(long, default_value = "0", value_name = "STRENGTH[@FROM-TO]")]
    pub wind: String,
    /// SoundFont for `.wav` output (default: `$PIROUETTE_SOUNDFONT`, else the usual places, else
    /// the built-in synth).
    #[arg(long, value_name = "SF2")]
    pub soundfont: Option<PathBuf>,
    /// A PMX model to write a `.vmd` for: its bones and rest pose (default: MMD's standard bones
    /// on the dancer).
    #[arg(long, value_name = "MODEL.pmx")]
    pub pmx: Option<PathBuf>,
    /// The file to write: `.bvh` (centimetres), `.json` (joint positions, metres), `.glb`/`.gltf`,
    /// `.vmd` (MikuMikuDance, always 30 fps) or `.wav` (the song synthesized, 44.1 kHz 16-bit
    /// stereo, at −16 LUFS with peaks at most −1 dBTP).
    #[arg(short = 'o', long = "output", value_name = "OUT")]
    pub output: PathBuf,
}

enum Format {
    Bvh,
    Json,
    Wav,
    Gltf,
    Vmd,
}

fn format_of(path: &Path) -> anyhow::Result<Format> {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("bvh") => Ok(Format::Bvh),
        Some("json") => Ok(Format::Json),
        Some("wav") => Ok(Format::Wav),
        Some("glb" | "gltf") => Ok(Format::Gltf),
        Some("vmd") => Ok(Format::Vmd),
        _ => usage!(
            "{}: unknown export format; name the output `.bvh`, `.json`, `.glb`, `.gltf`, `.vmd` or `.wav`",
            path.display()
        ),
    }
}

/// Reads `--wind`: a speed ≥ 0, m/s, towards +X, optionally `@FROM-TO` (seconds of the song,
/// `FROM` < `TO`) for a wind that blows only then.
pub(super) fn wind_of(text: &str) -> anyhow::Result<Wind> {
    let (speed, span) = match text.split_once('@') {
        Some((speed, span)) => (speed, Some(span)),
        None => (text, None),
    };
    let strength: f32 = match speed.trim().parse() {
        Ok(v) if f32::is_finite(v) && v >= 0.0 => v,
        _ => usage!("--wind {text} must be a speed ≥ 0 (m/s), optionally with @FROM-TO seconds"),
    };
    let wind = Wind::new(Vec3::X, strength, Wind::default().gustiness);
    let Some(span) = span else {
        return Ok(wind);
    };
    let times = span
        .split_once('-')
        .and_then(|(a, b)| Some((a.trim().parse::<f32>().ok()?, b.trim().parse::<f32>().ok()?)));
    match times {
        Some((from, to)) if from.is_finite() && to.is_finite() && 0.0 <= from && from < to => {
            Ok(wind.between(from, to))
        }
        _ => usage!("--wind {text}: give the span as @FROM-TO, seconds, FROM before TO"),
    }
}

/// Runs `pirouette export`.
pub fn run(args: &ExportArgs) -> anyhow::Result<()> {
    let format = format_of(&args.output)?;
    if !(args.fps.is_finite() && args.fps > 0.0 && args.fps <= 1000.0) {
        usage!(
            "--fps {}: give frames per second above 0 and at most 1000",
            args.fps
        );
    }
    if !(args.rate.is_finite() && args.rate > 0.0 && args.rate <= 100_000.0) {
        usage!(
            "--rate {}: give steps per second above 0 and at most 100000",
            args.rate
        );
    }
    let wind = wind_of(&args.wind)?;
    let song = pirouette::recording::load_song(&args.source.song)?;
    if song.is_recording() {
        for warning in song.score.warnings() {
            eprintln!("warning: {}: {warning}", args.source.song.display());
        }
    }
    let score = song.score;
    let range = args.range.resolve(&score)?;
    if let Format::Wav = format {
        if song.analysis.is_some() {
            return export_recording_wav(args, range);
        }
        return export_wav(args, &score, range);
    }
    let settings = PerformerSettings {
        interp: match args.interp {
            InterpArg::Elastic => Interp::Elastic,
            InterpArg::Linear => Interp::Linear,
        },
        wind,
        rate_hz: args.rate,
        stage: args.source.stage()?,
        ..PerformerSettings::default()
    };
    if args.pmx.is_some() && !matches!(format, Format::Vmd) {
        usage!("--pmx retargets a `.vmd` export; name the output `.vmd`");
    }
    let mut performer = performer_for(&score, &args.source, settings)?;
    if let Format::Vmd = format {
        if !range.is_whole() {
            usage!(
                "--start and --duration do not apply to a `.vmd` export: it holds the whole song"
            );
        }
        return super::vmd::export(&args.output, args.pmx.as_deref(), &score, &mut performer);
    }
    let joints = performer.body().skeleton().len();
    let frames = Frames::between(args.fps, range.start_s, range.end_s);
    match format {
        Format::Bvh => bvh::export(&args.output, &mut performer, frames)?,
        Format::Json => json::export(&args.output, &mut performer, frames)?,
        Format::Gltf => {
            // An imported character keeps its own skinned mesh; built-in models get the
            // renderer's procedural body.
            let mesh = match args.source.imported_mesh()? {
                Some(mesh) => mesh,
                None => {
                    pirouette::render::mesh::BodyMesh::new(performer.body().skeleton()).to_skinned()
                }
            };
            gltf::export(&args.output, &mut performer, frames, &mesh)?
        }
        Format::Wav | Format::Vmd => unreachable!("handled before the recording"),
    }
    println!(
        "wrote {}: {} joints, {} frames at {} fps {}{}",
        args.output.display(),
        joints,
        frames.count,
        args.fps,
        range.describe(),
        match format {
            Format::Bvh => ", centimetres, rotations ZXY",
            Format::Json => ", metres",
            Format::Gltf => ", metres, skinned body, one animation",
            Format::Wav | Format::Vmd => "",
        }
    );
    Ok(())
}

/// The performer of a song's dance: `--dance`, else planned by the scheduler (`--mapping`, the
/// song's own mapping, or the auto-choreographer), on `--model`.
pub(super) fn performer_for(
    score: &midi::Score,
    source: &DanceArgs,
    settings: PerformerSettings,
) -> anyhow::Result<Performer> {
    // The dance is read once without its postures checked (its `model` may pick the model), then
    // again against that model's pool, so an unknown posture is reported at its line.
    let dance_text = match source.dance.as_deref() {
        Some(path) => Some(
            std::fs::read_to_string(path).map_err(|source| ModelFileError::Io {
                path: path.to_owned(),
                source,
            })?,
        ),
        None => None,
    };
    let dance = dance_text
        .as_deref()
        .zip(source.dance.as_deref())
        .map(|(text, path)| Timeline::parse(text, path))
        .transpose()?;
    let model_name = source
        .model
        .clone()
        .or_else(|| {
            dance
                .as_ref()
                .filter(|t| !t.model.is_empty())
                .map(|t| t.model.clone())
        })
        .unwrap_or_else(|| "human".to_owned());
    let model = ModelArg {
        model: model_name,
        user_dir: source.user_dir.clone(),
    }
    .load()?;
    let (timeline, origin) = match (dance, source.dance.as_deref()) {
        (Some(_), Some(path)) => {
            let text = dance_text.as_deref().unwrap_or_default();
            let timeline = Timeline::parse_checked(text, path, &model.pool)?;
            (timeline, path.display().to_string())
        }
        _ => {
            let timeline =
                plan(score, &model, Some(&source.song), source.mapping.as_deref())?.timeline;
            (timeline, source.song.display().to_string())
        }
    };
    Performer::new(&model, &timeline, settings).with_context(|| origin)
}

/// Sample rate of WAV exports, Hz.
pub(super) const WAV_RATE_HZ: u32 = 44_100;

/// Seconds of sound after the song's last note, for it to ring out.
pub(super) const TAIL_S: f64 = 2.0;

/// The song at `song` (whose `score` is loaded) as the playback synth plays it, the synths for a
/// WAV (`soundfont`, else the usual places, else the built-in one) and which synth that is.
pub(super) fn song_and_synth(
    song: &Path,
    score: &midi::Score,
    soundfont: Option<&Path>,
) -> anyhow::Result<(Arc<Sequence>, SynthSource, String)> {
    let bytes = std::fs::read(song).with_context(|| format!("{}: cannot read", song.display()))?;
    let sequence = Arc::new(Sequence::from_midi(&bytes, score));
    let (synths, which) = SynthSource::best(soundfont, WAV_RATE_HZ);
    Ok((sequence, synths, which))
}

/// How a WAV's loudness reads in a report: what it was and what it is.
pub(super) fn loudness_note(report: &WavReport) -> String {
    let (was, now) = (report.rendered, report.written());
    if !was.integrated_lufs.is_finite() {
        return "silent".to_owned();
    }
    format!(
        "{:.1} LUFS, true peak {:.1} dBTP (rendered at {:.1} LUFS, {:.1} dBTP; {:+.1} dB)",
        now.integrated_lufs,
        now.true_peak_dbtp,
        was.integrated_lufs,
        was.true_peak_dbtp,
        report.gain_db
    )
}

/// `.wav` of a recording: the stretch of the recording itself, normalised.
fn export_recording_wav(args: &ExportArgs, range: SongRange) -> anyhow::Result<()> {
    let report =
        sound::write_recording_wav(&args.output, &args.source.song, range.start_s, range.end_s)
            .with_context(|| format!("{}: cannot write", args.output.display()))?;
    println!(
        "wrote {}: {} frames of {}, 16-bit stereo, {}",
        args.output.display(),
        report.frames,
        args.source.song.display(),
        loudness_note(&report),
    );
    Ok(())
}

fn export_wav(args: &ExportArgs, score: &midi::Score, range: SongRange) -> anyhow::Result<()> {
    if let Some(sf) = &args.soundfont {
        synth::load_soundfont(sf)?;
    }
    let (sequence, synths, which) =
        song_and_synth(&args.source.song, score, args.soundfont.as_deref())?;
    // A range to the song's end lets the last notes ring out.
    let end_s = if range.reaches_end() {
        sequence.end_s() + TAIL_S
    } else {
        range.end_s
    };
    let report = sound::write_wav(&args.output, &synths, &sequence, range.start_s, end_s)
        .with_context(|| format!("{}: cannot write", args.output.display()))?;
    println!(
        "wrote {}: {:.2} s at {} Hz, 16-bit stereo, {} ({which})",
        args.output.display(),
        report.frames as f64 / f64::from(WAV_RATE_HZ),
        WAV_RATE_HZ,
        loudness_note(&report),
    );
    Ok(())
}
