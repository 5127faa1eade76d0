//! `pirouette choreograph SONG [--model M] [--mapping F] [-o DANCE.toml]
//! [--write-mapping OUT.map.toml] [--json]`: plans a dance for a song — from `--mapping`, else the
//! song's own `NAME.map.toml` (unless it is for another model), else the auto-choreographer —
//! writes the keyframe timeline (atomically) and prints a summary.
//!
//! Touch this when the summary should say more. The planning itself is
//! [`pirouette::choreo::plan::plan`]. With `--json`, stdout holds exactly one JSON document:
//! `{song, model, mapping, rules, keyframes, end_s, sources, styles, output, mapping_written}`
//! (`mapping` is the file used, or null for the auto-choreographer; `sources` and `styles` count
//! keyframes by their source and style). Anything the MIDI reader read leniently goes to stderr.

use std::collections::BTreeMap;
use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use serde::Serialize;

use pirouette::choreo::plan::{Plan, plan};
use pirouette::choreo::timeline::{Timeline, format_layer, style_name};

use super::model_arg::ModelArg;

/// Arguments of `pirouette choreograph`.
#[derive(Args, Debug)]
pub struct ChoreographArgs {
    /// The song: a MIDI file (`.mid`, `.rmi`) or a recording (`.wav`, `.flac`, `.ogg`, `.mp3`).
    pub song: PathBuf,
    /// A built-in model (`human`, `lily`, …) or the path of a model file.
    #[arg(long, value_name = "MODEL", default_value = "human")]
    pub model: String,
    /// Folder of the user's posture pools (as for the other commands).
    #[arg(long, value_name = "DIR")]
    pub user_dir: Option<PathBuf>,
    /// Mapping rules to use (default: `NAME.map.toml` beside the song when it is for this model,
    /// else auto-choreography).
    #[arg(long, value_name = "FILE")]
    pub mapping: Option<PathBuf>,
    /// Write the keyframe timeline here.
    #[arg(short = 'o', long = "output", value_name = "DANCE.toml")]
    pub output: Option<PathBuf>,
    /// Write the mapping rules used (the auto-choreographer's, or the file's) here, to tune by hand.
    #[arg(long, value_name = "OUT.map.toml")]
    pub write_mapping: Option<PathBuf>,
    /// Print the summary as one JSON document.
    #[arg(long)]
    pub json: bool,
}

#[derive(Serialize)]
struct Summary {
    song: String,
    model: String,
    mapping: Option<String>,
    rules: usize,
    keyframes: usize,
    end_s: f64,
    sources: BTreeMap<String, usize>,
    styles: BTreeMap<String, usize>,
    output: Option<String>,
    mapping_written: Option<String>,
}

/// At most this many keyframes are listed in the readable summary.
const LIST_MAX: usize = 12;

/// Runs `pirouette choreograph`.
pub fn run(args: &ChoreographArgs) -> anyhow::Result<()> {
    let score = pirouette::recording::load_song(&args.song)?.score;
    for warning in score.warnings() {
        eprintln!("warning: {}: {warning}", args.song.display());
    }
    let model = ModelArg {
        model: args.model.clone(),
        user_dir: args.user_dir.clone(),
    }
    .load()?;
    let Plan {
        mut timeline,
        rules,
        mapping: mapping_used,
    } = plan(&score, &model, Some(&args.song), args.mapping.as_deref())?;
    timeline.model = args.model.clone();
    if let Some(path) = &args.output {
        timeline
            .save(path)
            .with_context(|| format!("{}: cannot write the dance", path.display()))?;
    }
    if let Some(path) = &args.write_mapping {
        rules
            .save(path)
            .with_context(|| format!("{}: cannot write the mapping", path.display()))?;
    }
    let summary = Summary {
        song: args.song.display().to_string(),
        model: args.model.clone(),
        mapping: mapping_used.as_ref().map(|p| p.display().to_string()),
        rules: rules.rules.len(),
        keyframes: timeline.keyframes.len(),
        end_s: timeline.end_s(),
        sources: counts(&timeline, |k| base_source(&k.source).to_owned()),
        styles: counts(&timeline, |k| {
            k.style.map_or("normal", style_name).to_owned()
        }),
        output: args.output.as_ref().map(|p| p.display().to_string()),
        mapping_written: args.write_mapping.as_ref().map(|p| p.display().to_string()),
    };
    if args.json {
        return super::print_json(&summary);
    }
    print_summary(&summary, &timeline);
    Ok(())
}

/// The rule part of a keyframe's source (`auto: beat, repeat of bar 2` → `auto: beat`).
fn base_source(source: &str) -> &str {
    source.split(", ").next().unwrap_or(source)
}

fn counts(
    timeline: &Timeline,
    key: impl Fn(&pirouette::choreo::timeline::Keyframe) -> String,
) -> BTreeMap<String, usize> {
    let mut out = BTreeMap::new();
    for k in &timeline.keyframes {
        *out.entry(key(k)).or_insert(0) += 1;
    }
    out
}

fn print_summary(s: &Summary, timeline: &Timeline) {
    println!("{}", s.song);
    println!("  model:      {}", s.model);
    println!(
        "  mapping:    {} ({} rules)",
        s.mapping.as_deref().unwrap_or("auto-choreography"),
        s.rules
    );
    println!("  keyframes:  {} over {:.2} s", s.keyframes, s.end_s);
    let join = |m: &BTreeMap<String, usize>| {
        m.iter()
            .map(|(k, n)| format!("{k} {n}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    println!("  sources:    {}", join(&s.sources));
    println!("  styles:     {}", join(&s.styles));
    for k in timeline.keyframes.iter().take(LIST_MAX) {
        let mix: Vec<String> = k.layers.iter().map(format_layer).collect();
        let mix = if mix.is_empty() {
            "(rest)".to_owned()
        } else {
            mix.join(" + ")
        };
        println!(
            "    {:>8.3} s (sent {:>8.3} s)  {:<28} {}",
            k.time_s, k.send_s, mix, k.source
        );
    }
    if timeline.keyframes.len() > LIST_MAX {
        println!("    … ({} more)", timeline.keyframes.len() - LIST_MAX);
    }
    if let Some(path) = &s.output {
        println!("  wrote:      {path}");
    }
    if let Some(path) = &s.mapping_written {
        println!("  rules:      {path}");
    }
}
