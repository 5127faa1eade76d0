//! The song a session dances to: the MIDI file, its analysis, and the messages the synth plays.
//!
//! Touch this when the studio needs more from a song than its score and sequence (the analysis
//! itself is [`crate::midi`]'s).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::Context as _;

use crate::audio::sequence::Sequence;
use crate::midi::{self, Score};

/// The song being danced: its file, analysis and what the synth plays.
#[derive(Clone, Debug)]
pub struct Song {
    /// Where it was read from.
    pub path: PathBuf,
    /// Tempo, meter, beats, notes.
    pub score: Arc<Score>,
    /// The messages the synth plays.
    pub sequence: Arc<Sequence>,
}

impl Song {
    /// Reads and analyses the MIDI file at `path`.
    pub fn load(path: &Path) -> anyhow::Result<Song> {
        let bytes =
            std::fs::read(path).with_context(|| format!("{}: cannot read", path.display()))?;
        let score = midi::parse_score(&bytes, path)?;
        let sequence = Arc::new(Sequence::from_midi(&bytes, &score));
        Ok(Song {
            path: path.to_owned(),
            score: Arc::new(score),
            sequence,
        })
    }

    /// The song's name for people (file stem).
    pub fn name(&self) -> String {
        self.path
            .file_stem()
            .map_or_else(|| "song".into(), |s| s.to_string_lossy().into_owned())
    }
}

/// A stretch of song time, `[start_s, end_s)`: a loop, a selection in the timeline.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimeSpan {
    /// Where it starts, seconds.
    pub start_s: f64,
    /// Where it ends, seconds.
    pub end_s: f64,
}

impl TimeSpan {
    /// The span between `a` and `b`, whichever comes first.
    pub fn between(a: f64, b: f64) -> TimeSpan {
        TimeSpan {
            start_s: a.min(b),
            end_s: a.max(b),
        }
    }

    /// Its length, seconds.
    pub fn length_s(&self) -> f64 {
        self.end_s - self.start_s
    }

    /// The same span at `scale` times the song's tempo (both ends divided by `scale`).
    pub fn scaled(self, scale: f64) -> TimeSpan {
        TimeSpan {
            start_s: self.start_s / scale,
            end_s: self.end_s / scale,
        }
    }
}
