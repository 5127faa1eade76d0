//! A song from either kind of file: MIDI read as a score, a recording analysed into one. Every
//! command that takes a song calls [`load_song`], so each takes both.
//!
//! Touch this when another kind of song file should be read.

use std::path::Path;

use super::{LoadRecordingError, RecordingAnalysis, is_recording_path};
use crate::midi::{self, LoadScoreError, Score};

/// Why a song could not be read: the MIDI reader's or the recording reader's one line.
#[derive(Debug, thiserror::Error)]
pub enum LoadSongError {
    /// A MIDI file that could not be read.
    #[error(transparent)]
    Midi(#[from] LoadScoreError),
    /// A recording that could not be read.
    #[error(transparent)]
    Recording(#[from] LoadRecordingError),
}

/// A song as the choreographer reads it, and, for a recording, what its analysis found.
#[derive(Debug)]
pub struct Song {
    /// The score: the MIDI file's, or the one written from a recording's analysis.
    pub score: Score,
    /// The recording's analysis, for a recording.
    pub analysis: Option<RecordingAnalysis>,
}

impl Song {
    /// Whether the song is a recording (its own sound plays, not a synth's).
    pub fn is_recording(&self) -> bool {
        self.analysis.is_some()
    }
}

/// Reads the song at `path`: a recording by its extension (`.wav`, `.flac`, `.ogg`, `.mp3`),
/// else a MIDI file.
pub fn load_song(path: &Path) -> Result<Song, LoadSongError> {
    if is_recording_path(path) {
        let (score, analysis) = super::load_score(path)?;
        Ok(Song {
            score,
            analysis: Some(analysis),
        })
    } else {
        Ok(Song {
            score: midi::load_score(path)?,
            analysis: None,
        })
    }
}
