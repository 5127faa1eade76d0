//! Recordings: audio files (WAV, FLAC, OGG Vorbis, MP3) decoded and analysed into the musical
//! facts the MIDI analysis gives — a tempo curve, beats, downbeats and meter, onsets with their
//! strength — and a few that only sound has: energy per beat, sections found by novelty, coarse
//! drum hits.
//!
//! Touch this when a recording should yield another fact. The flow, one file per step:
//! `decode.rs` (symphonia, packet by packet) → `resample.rs` (mono at 24 kHz, rubato) →
//! `spectrum.rs` (frames at 100 a second and their features) → `onsets.rs`, `tempo.rs` and
//! `beats.rs` (the beat tracker), `meter.rs` (beats in a bar, downbeats), `structure.rs`
//! (energy, sections, drum hits) → [`RecordingAnalysis`] in `analysis.rs` → a [`Score`] for the
//! choreographer in `score.rs`; `song.rs` reads either kind of song file. The audio itself is
//! never held whole: memory grows with the length only by the frame features (about 7 kB a
//! second) and the tracker's back-pointers.
//!
//! ```no_run
//! use std::path::Path;
//! use pirouette::recording;
//!
//! let analysis = recording::analyze_file(Path::new("song.mp3")).unwrap();
//! println!("{} beats, {} a bar", analysis.beats_s.len(), analysis.beats_per_bar);
//! ```

mod analysis;
pub mod beats;
pub mod decode;
mod error;
pub mod meter;
pub mod onsets;
mod peaks;
pub mod resample;
mod score;
mod song;
pub mod spectrum;
pub mod structure;
pub mod tempo;
#[cfg(test)]
mod tests;

use std::path::Path;

use crate::midi::Score;

pub use analysis::{DrumHit, DrumKind, Onset, RecordingAnalysis, Section, analyze_features};
pub use decode::{AudioBlock, AudioInfo, AudioReader};
pub use error::LoadRecordingError;
pub use score::{FALLBACK_BPM, to_score};
pub use song::{LoadSongError, Song, load_song};
pub use spectrum::Features;

/// File extensions read as recordings (compared without regard to case).
pub const EXTENSIONS: [&str; 5] = ["wav", "flac", "ogg", "oga", "mp3"];

/// Whether `path` names a recording by its extension (rather than a MIDI file).
pub fn is_recording_path(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| EXTENSIONS.iter().any(|x| x.eq_ignore_ascii_case(e)))
}

/// Decodes `path` as a stream and returns its frame features, what its header says, and what was
/// read leniently.
pub fn load_features(
    path: &Path,
) -> Result<(Features, AudioInfo, Vec<String>), LoadRecordingError> {
    let mut reader = AudioReader::open(path)?;
    let rate = reader.info().sample_rate_hz;
    let mut stream =
        resample::MonoStream::new(rate).ok_or_else(|| LoadRecordingError::Unsupported {
            path: path.to_owned(),
            reason: format!("sample rate {rate} Hz"),
        })?;
    let mut extractor = spectrum::FeatureExtractor::new();
    while let Some(block) = reader.next_block()? {
        stream.push(block.samples, block.channels, &mut |mono| {
            extractor.push(mono)
        });
    }
    stream.finish(&mut |mono| extractor.push(mono));
    let info = reader.info().clone();
    let warnings = reader.warnings().to_vec();
    Ok((extractor.finish(), info, warnings))
}

/// Decodes and analyses the recording at `path`, and writes what was found as a score for the
/// choreographer (see [`to_score`]).
pub fn load_score(path: &Path) -> Result<(Score, RecordingAnalysis), LoadRecordingError> {
    let analysis = analyze_file(path)?;
    Ok((to_score(&analysis, path), analysis))
}

/// Decodes and analyses the recording at `path`.
pub fn analyze_file(path: &Path) -> Result<RecordingAnalysis, LoadRecordingError> {
    let (features, info, mut warnings) = load_features(path)?;
    let mut analysis = analyze_features(&features);
    warnings.append(&mut analysis.warnings);
    analysis.warnings = warnings;
    analysis.sample_rate_hz = info.sample_rate_hz;
    analysis.channels = info.channels;
    Ok(analysis)
}
