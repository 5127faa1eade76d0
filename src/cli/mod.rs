//! Command-line interface (clap): one file per command, all with `--json` where they print data.
//!
//! Touch this to add a command: a variant in [`Command`], a file beside this one with its `Args`
//! struct and `run`, and one arm in [`run`]. `anyhow` is used here and in the studio (the two
//! applications), nowhere else in the library. Errors print as one line, `error: …`, and exit
//! with status 1; usage errors exit 2: clap's own, and every value a command checks itself (a
//! number out of range, a malformed size, an unknown joint or posture named in an argument),
//! which it returns as [`UsageError`] (the [`usage!`] macro).

pub mod analyze;
mod choreograph;
mod export;
mod import;
mod live;
mod model_arg;
mod models;
mod pose;
mod range;
mod render;
mod score;
mod studio;
mod tour;
mod vmd;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Pirouette turns music into dance.
#[derive(Parser, Debug)]
#[command(name = "pirouette", version, about, long_about = None)]
pub struct Cli {
    /// What to do; without one, the studio window opens.
    #[command(subcommand)]
    pub command: Option<Command>,
}

/// The commands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// List the built-in models.
    Models(models::ModelsArgs),
    /// Print a model's skeleton (joints, parents, rest positions).
    Skeleton(models::SkeletonArgs),
    /// List a model's postures (presets and the user's own), or import a motion as postures.
    Postures(models::PosturesArgs),
    /// Pose a model: apply postures, drag joints with the spring model, save the result.
    Pose(pose::PoseArgs),
    /// Analyse a MIDI file or a recording: tempo, meter, beats, bars, onsets, drums.
    Analyze(analyze::AnalyzeArgs),
    /// Plan a dance for a song (its mapping rules, else auto-choreography) and write DANCE.toml.
    Choreograph(choreograph::ChoreographArgs),
    /// Perform a dance over a whole song and write it as BVH (centimetres), joint positions (JSON),
    /// glTF or VMD (MikuMikuDance), or write the song itself as WAV.
    Export(export::ExportArgs),
    /// Render the dance of a song as a video (MP4 with sound, GIF, or PNG frames).
    Render(render::RenderArgs),
    /// Play postures live from a MIDI keyboard, over a song's dance or alone.
    Live(live::LiveArgs),
    /// Score a dance (BVH or JSON positions) against a song: beat alignment, RMS jerk, foot skate,
    /// PFC and foot travel.
    Score(score::ScoreArgs),
    /// Open the studio window (what `pirouette` alone does).
    Studio(studio::StudioArgs),
    /// A short tour of the commands, and a small demo of the elastic model in the terminal.
    Tour,
}

/// An argument mistake found by a command (a value out of range, malformed, or naming nothing
/// there is): one line, exit status 2, as clap's own usage errors.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct UsageError(pub String);

/// Returns a [`UsageError`] from the enclosing function, formatted as `format!` does.
macro_rules! usage {
    ($($arg:tt)*) => {
        return Err(anyhow::Error::new($crate::cli::UsageError(format!($($arg)*))))
    };
}
pub(crate) use usage;

/// Exit status of usage errors (as clap's).
const USAGE_STATUS: u8 = 2;

/// Parses the command line, runs the command, and turns errors into one line and exit status 1
/// (2 for usage errors).
pub fn main() -> ExitCode {
    quiet_on_closed_stdout();
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", one_line(&e));
            if e.chain().any(|cause| cause.is::<UsageError>()) {
                ExitCode::from(USAGE_STATUS)
            } else {
                ExitCode::FAILURE
            }
        }
    }
}

/// `pirouette … | head` closes stdout early; `println!` then panics with a broken pipe. Like any
/// Unix tool, stop quietly instead (status 0: the reader had what it wanted). Every other panic
/// still reports as usual.
fn quiet_on_closed_stdout() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let message = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("");
        if message.contains("failed printing to stdout") && message.contains("Broken pipe") {
            std::process::exit(0);
        }
        default(info);
    }));
}

/// Runs one parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        None => studio::run(&studio::StudioArgs::default()),
        Some(Command::Studio(args)) => studio::run(&args),
        Some(Command::Tour) => tour::run(),
        Some(Command::Models(args)) => models::run_models(&args),
        Some(Command::Skeleton(args)) => models::run_skeleton(&args),
        Some(Command::Postures(args)) => models::run_postures(&args),
        Some(Command::Pose(args)) => pose::run(&args),
        Some(Command::Analyze(args)) => analyze::run(&args),
        Some(Command::Choreograph(args)) => choreograph::run(&args),
        Some(Command::Export(args)) => export::run(&args),
        Some(Command::Render(args)) => render::run(&args),
        Some(Command::Score(args)) => score::run(&args),
        Some(Command::Live(args)) => live::run(&args),
    }
}

/// The error and its causes on one line (`outer: inner: cause`), without repeats.
fn one_line(e: &anyhow::Error) -> String {
    let mut parts: Vec<String> = Vec::new();
    for cause in e.chain() {
        let s = cause.to_string();
        if !parts.iter().any(|p| p.contains(&s)) {
            parts.push(s);
        }
    }
    parts.join(": ").replace('\n', " ")
}

/// Prints a value as JSON on one line.
fn print_json(value: &impl serde::Serialize) -> anyhow::Result<()> {
    println!("{}", serde_json::to_string(value)?);
    Ok(())
}
