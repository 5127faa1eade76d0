//! `pirouette score DANCE.bvh SONG [--json]`: how well a dance fits its music — the Beat
//! Alignment Score (Bailando protocol) against the song's beats, RMS jerk, and how its feet meet
//! the floor: the foot-skate ratio, PFC (EDGE's physical foot contact score) and foot travel.
//!
//! Touch this when a metric is added. Reads BVH (any tool's; `--unit` says its length unit,
//! centimetres by default as `pirouette export` writes) or the JSON positions export (metres).
//! Metrics are computed at the file's frame rate (Bailando's numbers assume 60 fps), PFC at EDGE's
//! 30 fps. The feet are found by joint name ([`feet::Feet::find`]); a model without feet (a plant)
//! gets no foot measures.

use std::path::PathBuf;

use anyhow::bail;
use clap::{Args, ValueEnum};
use serde::Serialize;

use pirouette::choreo::metrics::{self, feet};
use pirouette::export::{bvh, json};

/// Length unit of a BVH file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum UnitArg {
    /// Centimetres (what `pirouette export` writes).
    Cm,
    /// Metres.
    M,
    /// Millimetres.
    Mm,
    /// Inches.
    In,
}

impl UnitArg {
    fn metres(self) -> f64 {
        match self {
            UnitArg::Cm => 0.01,
            UnitArg::M => 1.0,
            UnitArg::Mm => 0.001,
            UnitArg::In => 0.0254,
        }
    }
}

/// Arguments of `pirouette score`.
#[derive(Args, Debug)]
pub struct ScoreArgs {
    /// The dance: a `.bvh` file, or a `.json` positions export.
    pub dance: PathBuf,
    /// The song it dances to: a MIDI file (`.mid`, `.rmi`) or a recording (`.wav`, `.flac`,
    /// `.ogg`, `.mp3`).
    pub song: PathBuf,
    /// Length unit of a BVH file.
    #[arg(long, value_enum, default_value_t = UnitArg::Cm)]
    pub unit: UnitArg,
    /// Print JSON: `{"bas": …, "rms_jerk_m_s3": …, "foot_skate_ratio": …, "pfc": …,
    /// "foot_travel_m_per_min": …, "fps": …, "frames": …, "beats": …}` (the foot measures `null`
    /// where the dance has no such feet).
    #[arg(long)]
    pub json: bool,
}

#[derive(Serialize)]
struct ScoreJson {
    bas: Option<f64>,
    rms_jerk_m_s3: f64,
    foot_skate_ratio: Option<f64>,
    pfc: Option<f64>,
    foot_travel_m_per_min: Option<f64>,
    fps: f64,
    frames: usize,
    joints: usize,
    beats: usize,
}

/// Runs `pirouette score`.
pub fn run(args: &ScoreArgs) -> anyhow::Result<()> {
    let extension = args
        .dance
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let (fps, names, positions) = match extension.as_deref() {
        Some("bvh") => {
            let file = bvh::load(&args.dance)?;
            let names = file.joints.iter().map(|j| j.name.clone()).collect();
            (file.fps(), names, file.positions(args.unit.metres()))
        }
        Some("json") => {
            let file = json::read(&args.dance)?;
            (file.fps, file.joints, file.positions)
        }
        _ => super::usage!(
            "{}: unknown dance format; give a `.bvh` or a `.json` positions export",
            args.dance.display()
        ),
    };
    let joints = names.len();
    if joints == 0 {
        bail!("{}: no joints", args.dance.display());
    }
    let score = pirouette::recording::load_song(&args.song)?.score;
    let frames = positions.len() / joints;
    if let Some(warning) = length_mismatch(frames, fps, score.end_time_s()) {
        eprintln!("warning: {warning}");
    }
    let bas = metrics::beat_alignment_score(&positions, joints, fps, score.beats_s());
    let jerk = metrics::rms_jerk(&positions, joints, fps);
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    let feet = FootScores::of(&positions, &names, fps);
    let beats = score
        .beats_s()
        .iter()
        .filter(|t| (**t * fps).round() < frames as f64)
        .count();
    if args.json {
        return super::print_json(&ScoreJson {
            bas,
            rms_jerk_m_s3: jerk,
            foot_skate_ratio: feet.as_ref().and_then(|f| f.skate_ratio),
            pfc: feet.as_ref().and_then(|f| f.pfc),
            foot_travel_m_per_min: feet.as_ref().map(|f| f.travel_m_per_min),
            fps,
            frames,
            joints,
            beats,
        });
    }
    match bas {
        Some(bas) => println!("beat alignment score {bas:.3} ({beats} beats)"),
        None => println!("beat alignment score: none (no beat falls inside the dance)"),
    }
    println!("RMS jerk {jerk:.2} m/s³ ({frames} frames at {fps:.2} fps, {joints} joints)");
    let Some(feet) = feet else {
        println!("feet: none (no heel, toe, ankle, foot or paw joint): no foot measures");
        return Ok(());
    };
    match feet.skate_ratio {
        Some(r) => println!(
            "foot skate {:.1} % (foot joints within 3 cm of the floor moving over 5 cm/s)",
            r * 100.0
        ),
        None => println!("foot skate: none (no foot joint comes within 3 cm of the floor)"),
    }
    match feet.pfc {
        Some(pfc) => {
            println!("PFC {pfc:.4} (EDGE's physical foot contact at 30 fps; lower is better)")
        }
        None => println!("PFC: none (it needs an ankle and a toe on each side)"),
    }
    println!(
        "foot travel {:.1} m a minute ({})",
        feet.travel_m_per_min, feet.travelling
    );
    Ok(())
}

/// The foot measures of a dance with feet.
struct FootScores {
    skate_ratio: Option<f64>,
    /// `None` where the feet are no left and right ankle and toe.
    pfc: Option<f64>,
    travel_m_per_min: f64,
    /// Which joints travel, in words.
    travelling: String,
}

impl FootScores {
    /// The foot measures of `positions` (`frames × names.len()` at `fps`); `None` when no joint
    /// is a foot.
    fn of(positions: &[glam::Vec3], names: &[&str], fps: f64) -> Option<FootScores> {
        let joints = names.len();
        let found = feet::Feet::find(names)?;
        let pfc = found.pfc.map(|pfc_joints| {
            let at_30 = feet::resample(positions, joints, fps, feet::PFC_FPS);
            feet::pfc(&at_30, joints, pfc_joints)
        });
        let travelling = match found.ankles.len() {
            2 => "both ankles".to_owned(),
            n => format!("{n} ankles, paws or feet, summed"),
        };
        Some(FootScores {
            skate_ratio: feet::skate_ratio(positions, joints, fps, &found.contacts),
            pfc,
            travel_m_per_min: feet::foot_travel_m_per_min(positions, joints, fps, &found.ankles),
            travelling,
        })
    }
}

/// What to say when a dance of `frames` at `fps` and a song of `song_s` seconds differ in length
/// by more than a frame (a whole-song export's last frame lies within one of the song's end).
fn length_mismatch(frames: usize, fps: f64, song_s: f64) -> Option<String> {
    let dance_s = frames.saturating_sub(1) as f64 / fps;
    let apart_s = dance_s - song_s;
    (apart_s.abs() > 1.0 / fps + 1e-6).then(|| {
        let which = if apart_s < 0.0 {
            "shorter; beats after its end are not scored"
        } else {
            "longer"
        };
        format!(
            "the dance lasts {dance_s:.2} s and the song {song_s:.2} s: the dance is {:.2} s \
             {which}",
            apart_s.abs()
        )
    })
}
