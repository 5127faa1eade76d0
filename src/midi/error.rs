//! [`LoadScoreError`]: why a MIDI file could not be read, for every stage of reading it (the
//! container, the header, the beat grid).
//!
//! Touch this when a new way of failing appears; keep each message one line that starts with the
//! file's path and says what was found.

use std::io;
use std::path::PathBuf;

use super::tempo::MAX_GRID_BEATS;

/// Why a MIDI file could not be read. Every message is one line that starts with the file's path.
#[derive(Debug, thiserror::Error)]
pub enum LoadScoreError {
    /// The file could not be read from disk.
    #[error("{}: cannot read: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        #[source]
        source: io::Error,
    },
    /// The bytes are not a Standard MIDI File (nor a RIFF `.rmi` holding one).
    #[error("{}: not a MIDI file ({reason})", path.display())]
    NotMidi {
        /// The file.
        path: PathBuf,
        /// What was found instead, e.g. `no MThd header`.
        reason: String,
    },
    /// The header chunk is there but cannot be used.
    #[error("{}: bad MIDI header: {reason}", path.display())]
    BadHeader {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// The file stops before any track could be read.
    #[error("{}: truncated: {reason}", path.display())]
    Truncated {
        /// The file.
        path: PathBuf,
        /// Where it stops.
        reason: String,
    },
    /// The timing is so large that the beat grid would not fit in memory: corrupt deltas or meter.
    #[error(
        "{}: implausible timing: the beat grid would hold {beats} beats (at most {} are allowed); the file's deltas or time signatures look corrupt",
        path.display(),
        MAX_GRID_BEATS
    )]
    ImplausibleTiming {
        /// The file.
        path: PathBuf,
        /// How many beats the grid would hold.
        beats: u64,
    },
}
