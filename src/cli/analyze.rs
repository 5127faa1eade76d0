//! `pirouette analyze SONG [--json]`: the musical analysis (docs/design.md, *Analysis definitions*) of
//! one MIDI file, or the same facts tracked in a recording (WAV, FLAC, OGG Vorbis, MP3), as a
//! readable summary or as the reference JSON document.
//!
//! Touch this when the summary should show another feature; the analyses themselves live in
//! `pirouette::midi` and `pirouette::recording`. With `--json`, stdout holds exactly one JSON
//! document and anything read leniently goes to stderr as `warning: …` lines.

use std::fmt::Write as _;
use std::path::PathBuf;

use pirouette::midi::{self, Score, TempoChange, TimeSignature};
use pirouette::recording::{self, RecordingAnalysis};

/// Arguments of `pirouette analyze`.
#[derive(clap::Args, Debug)]
pub struct AnalyzeArgs {
    /// The MIDI file (`.mid`, or a RIFF `.rmi`) or recording (`.wav`, `.flac`, `.ogg`, `.mp3`).
    song: PathBuf,
    /// Print the analysis as one JSON document (the reference keys) instead of a summary.
    #[arg(long)]
    json: bool,
}

/// Runs `pirouette analyze`.
pub fn run(args: &AnalyzeArgs) -> anyhow::Result<()> {
    if recording::is_recording_path(&args.song) {
        let analysis = recording::analyze_file(&args.song)?;
        for warning in &analysis.warnings {
            eprintln!("warning: {}: {warning}", args.song.display());
        }
        return if args.json {
            super::print_json(&analysis.analysis_json())
        } else {
            print!(
                "{}",
                recording_summary(&args.song.display().to_string(), &analysis)
            );
            Ok(())
        };
    }
    let score = midi::load_score(&args.song)?;
    if args.json {
        for warning in score.warnings() {
            eprintln!("warning: {}: {warning}", args.song.display());
        }
        super::print_json(&score.analysis_json())
    } else {
        print!("{}", summary(&args.song.display().to_string(), &score));
        Ok(())
    }
}

/// At most this many items of a list are spelt out in the summary.
const LIST_MAX: usize = 8;

/// `m:ss.ss`.
fn clock(time_s: f64) -> String {
    let minutes = (time_s / 60.0).floor();
    format!("{}:{:05.2}", minutes as u64, time_s - minutes * 60.0)
}

/// Joins the first [`LIST_MAX`] items, with `, … (N more)` after them.
fn list(items: &[String]) -> String {
    if items.is_empty() {
        return "none".to_owned();
    }
    let mut out = items
        .iter()
        .take(LIST_MAX)
        .cloned()
        .collect::<Vec<_>>()
        .join(", ");
    if items.len() > LIST_MAX {
        let _ = write!(out, ", … ({} more)", items.len() - LIST_MAX);
    }
    out
}

/// A tempo in the meter in force where it starts: `120.0 BPM` where the beat is a quarter note,
/// else the beats a minute with the MIDI file's quarter-note tempo beside them, e.g.
/// `112.0 dotted-quarter beats a minute (168.0 quarter-note BPM)` in 6/8.
fn tempo_in(score: &Score, change: &TempoChange) -> String {
    let signature = score
        .time_signatures()
        .iter()
        .rev()
        .find(|sig| score.signature_time_s(sig) <= change.time_s + 1e-9)
        .copied()
        .unwrap_or(TimeSignature::DEFAULT);
    let beat_quarters = signature.beat_quarters();
    if beat_quarters == 1.0 {
        return format!("{:.1} BPM", change.bpm());
    }
    let note = match beat_quarters {
        0.25 => "sixteenth".to_owned(),
        0.5 => "eighth".to_owned(),
        0.75 => "dotted-eighth".to_owned(),
        1.5 => "dotted-quarter".to_owned(),
        2.0 => "half-note".to_owned(),
        3.0 => "dotted-half".to_owned(),
        4.0 => "whole-note".to_owned(),
        q => format!("{q}-quarter"),
    };
    format!(
        "{:.1} {note} beats a minute ({:.1} quarter-note BPM)",
        change.bpm() / beat_quarters,
        change.bpm()
    )
}

fn plural(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

/// The readable summary of a recording: length, tempo, meter, beats and bars, onsets, sections,
/// drum hits.
fn recording_summary(name: &str, analysis: &RecordingAnalysis) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{name}");
    let _ = writeln!(
        s,
        "  audio:         {} Hz, {}",
        analysis.sample_rate_hz,
        plural(analysis.channels, "channel", "channels")
    );
    let _ = writeln!(
        s,
        "  length:        {} ({:.3} s, sound to {:.3} s)",
        clock(analysis.duration_s),
        analysis.duration_s,
        analysis.end_time_s
    );
    let tempi: Vec<String> = analysis
        .tempo_changes
        .iter()
        .map(|t| format!("{:.1} BPM at {}", t.bpm, clock(t.time_s)))
        .collect();
    let _ = writeln!(s, "  tempo:         {}", list(&tempi));
    let (numerator, denominator) = analysis.signature();
    let _ = writeln!(s, "  meter:         {numerator}/{denominator}");
    let _ = writeln!(
        s,
        "  beats:         {} in {}",
        analysis.beats_s.len(),
        plural(analysis.downbeats_s.len(), "bar", "bars")
    );
    let _ = writeln!(s, "  onsets:        {}", analysis.onsets.len());
    let sections: Vec<String> = analysis.sections.iter().map(|x| clock(x.start_s)).collect();
    let _ = writeln!(s, "  sections at:   {}", list(&sections));
    let kinds: Vec<String> = [
        recording::DrumKind::Kick,
        recording::DrumKind::Snare,
        recording::DrumKind::HiHat,
    ]
    .iter()
    .map(|&kind| {
        let n = analysis.drum_hits.iter().filter(|d| d.kind == kind).count();
        format!("{} {n}", kind.name())
    })
    .collect();
    let _ = writeln!(s, "  drum hits:     {}", kinds.join(", "));
    s
}

/// The readable summary: format, tracks, tempi, meters, length, beats and bars, notes, drums by
/// kind, repeated bars, and what was read leniently.
fn summary(name: &str, score: &Score) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{name}");
    let division = match score.division() {
        midi::Division::TicksPerBeat(t) => format!("{t} ticks per beat"),
        midi::Division::Timecode {
            frames_per_second,
            ticks_per_frame,
        } => format!(
            "SMPTE {frames_per_second:.2} fps × {ticks_per_frame} ticks per frame (fixed rate)"
        ),
    };
    let _ = writeln!(
        s,
        "  format:        {}, {}",
        score.format().number(),
        division
    );

    let tracks: Vec<String> = score
        .tracks()
        .iter()
        .enumerate()
        .map(|(i, t)| match &t.name {
            Some(name) if !name.trim().is_empty() => {
                format!("{i} \"{}\" ({} notes)", name.trim(), t.notes)
            }
            _ => format!("{i} ({} notes)", t.notes),
        })
        .collect();
    let _ = writeln!(
        s,
        "  tracks:        {}: {}",
        score.tracks().len(),
        list(&tracks)
    );

    let tempo = |c: &TempoChange| format!("{} at {}", tempo_in(score, c), clock(c.time_s));
    let changes = score.tempo_map().changes();
    if let [only] = changes {
        let _ = writeln!(s, "  tempo:         {}", tempo_in(score, only));
    } else {
        let items: Vec<String> = changes.iter().map(tempo).collect();
        let _ = writeln!(
            s,
            "  tempo:         {} changes: {}",
            changes.len(),
            list(&items)
        );
    }

    let meters: Vec<String> = score
        .time_signatures()
        .iter()
        .map(|sig| {
            format!(
                "{}/{} at {}",
                sig.numerator,
                sig.denominator,
                clock(score.signature_time_s(sig))
            )
        })
        .collect();
    let _ = writeln!(s, "  meter:         {}", list(&meters));
    let _ = writeln!(
        s,
        "  length:        {} ({:.3} s, to the end of the last note)",
        clock(score.end_time_s()),
        score.end_time_s()
    );
    let bars = score.bars();
    let _ = writeln!(
        s,
        "  beats:         {} in {}",
        score.beats_s().len(),
        plural(bars.len(), "bar", "bars")
    );

    let notes = score.notes();
    let mut channels: Vec<u8> = notes.iter().map(|n| n.channel.number()).collect();
    channels.sort_unstable();
    channels.dedup();
    let range = match (
        notes.iter().map(|n| n.key).min(),
        notes.iter().map(|n| n.key).max(),
    ) {
        (Some(lo), Some(hi)) => format!(", keys {}–{}", lo.name(), hi.name()),
        _ => String::new(),
    };
    let channel_list: Vec<String> = channels.iter().map(u8::to_string).collect();
    let _ = writeln!(
        s,
        "  notes:         {} at {}{}{}",
        notes.len(),
        plural(score.onsets_s().len(), "onset", "onsets"),
        range,
        if channels.is_empty() {
            String::new()
        } else {
            format!(", channels {}", channel_list.join(" "))
        }
    );

    let drums = score.drum_notes().count();
    let kinds: Vec<String> = score
        .drum_kind_counts()
        .into_iter()
        .filter(|c| c.notes > 0)
        .map(|c| format!("{} {}", c.kind.name(), c.notes))
        .collect();
    if kinds.is_empty() {
        let _ = writeln!(s, "  drum notes:    {drums}");
    } else {
        let _ = writeln!(s, "  drum notes:    {drums}: {}", kinds.join(", "));
    }

    let repeats: Vec<String> = score
        .repeated_bars()
        .iter()
        .enumerate()
        .filter_map(|(b, r)| r.map(|first| format!("{} = {}", b + 1, first + 1)))
        .collect();
    if repeats.is_empty() {
        let _ = writeln!(s, "  repeated bars: none");
    } else {
        let _ = writeln!(
            s,
            "  repeated bars: {} of {} repeat an earlier bar: {}",
            repeats.len(),
            bars.len(),
            list(&repeats)
        );
    }

    if !score.warnings().is_empty() {
        let _ = writeln!(s, "  read leniently:");
        for warning in score.warnings() {
            let _ = writeln!(s, "    {warning}");
        }
    }
    s
}
