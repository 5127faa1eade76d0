//! The one error type of the recording stage: why an audio file could not be analysed.
//!
//! Touch this when a new way of failing appears (a new container, a new decoder error). Every
//! variant names the file, and its message is one line saying what is wrong and what to do.

use std::io;
use std::path::PathBuf;

/// Why a recording could not be read.
#[derive(Debug, thiserror::Error)]
pub enum LoadRecordingError {
    /// The file could not be opened or read from disk.
    #[error("{}: cannot read: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        #[source]
        source: io::Error,
    },
    /// The bytes are not a container Pirouette reads, or the codec inside is not one it decodes.
    #[error(
        "{}: unsupported audio ({reason}); Pirouette reads WAV, FLAC, OGG Vorbis and MP3",
        path.display()
    )]
    Unsupported {
        /// The file.
        path: PathBuf,
        /// What was found, e.g. `no audio track` or `codec opus`.
        reason: String,
    },
    /// The container was recognised but its audio cannot be decoded.
    #[error("{}: damaged audio: {reason}", path.display())]
    Damaged {
        /// The file.
        path: PathBuf,
        /// What went wrong and where.
        reason: String,
    },
    /// The file decodes to no samples at all.
    #[error("{}: holds no audio (zero samples decoded)", path.display())]
    Empty {
        /// The file.
        path: PathBuf,
    },
}
