//! The recovery copy of unsaved edits to the dance: written every [`AUTOSAVE_INTERVAL_S`] while
//! there are some (and when the window closes with some), removed when they are saved or
//! discarded, and offered back when the song is opened again. It goes in the user's data folder
//! (`recovery/SONG-HASH.dance.toml`, the hash naming the dance file it stands for), never beside
//! the song: a song the user only opened gets nothing written next to it.
//!
//! Touch this to change when or where recovery copies are written. Its timer reads the studio's
//! [`Clock`], so tests move time on by hand.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use super::clock::Clock;
use super::session::Session;

/// Seconds between recovery copies of unsaved edits.
pub const AUTOSAVE_INTERVAL_S: f64 = 30.0;

/// The timer that writes recovery copies.
#[derive(Clone, Debug)]
pub struct Recovery {
    clock: Clock,
    last_write: Instant,
}

impl Recovery {
    /// A timer on `clock`, its first interval starting now.
    pub fn new(clock: Clock) -> Recovery {
        let last_write = clock.now();
        Recovery { clock, last_write }
    }

    /// Writes the recovery copy when `session` has unsaved edits and [`AUTOSAVE_INTERVAL_S`]
    /// have passed since the last copy (or the start). Returns where it went, or why it could
    /// not be written; `None` when nothing was due. Call it every frame.
    pub fn tick(&mut self, session: &Session) -> Option<anyhow::Result<PathBuf>> {
        let now = self.clock.now();
        let due = now.saturating_duration_since(self.last_write)
            >= Duration::from_secs_f64(AUTOSAVE_INTERVAL_S);
        if !(session.has_unsaved_edits() && due) {
            return None;
        }
        self.last_write = now;
        Some(write(session))
    }
}

/// Where the recovery copy of unsaved edits to the dance goes: the user's data folder,
/// `recovery/SONG-HASH.dance.toml`, where HASH names the dance file's full path (two songs of
/// the same name in different folders get different copies).
pub fn recovery_path(session: &Session) -> Option<PathBuf> {
    let dance = session.dance_path()?;
    let stem = dance.file_name()?.to_string_lossy();
    let stem = stem.strip_suffix(".dance.toml").unwrap_or(&stem);
    let hash = fnv1a(dance.as_os_str().as_encoded_bytes());
    Some(
        session
            .data_dir()
            .join("recovery")
            .join(format!("{stem}-{hash:016x}.dance.toml")),
    )
}

/// The recovery copy for the song open, if there is one (unsaved edits a crash or a kill left).
pub fn pending(session: &Session) -> Option<PathBuf> {
    recovery_path(session).filter(|p| p.is_file())
}

/// FNV-1a, 64 bits: a hash that stays the same from one build to the next.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// Writes the recovery copy of the dance now (atomically); returns where.
pub fn write(session: &Session) -> anyhow::Result<PathBuf> {
    let path = recovery_path(session).ok_or_else(|| anyhow::anyhow!("no song open"))?;
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)
            .map_err(|e| anyhow::anyhow!("{}: cannot create: {e}", dir.display()))?;
    }
    crate::fsutil::write_atomic(&path, session.timeline().to_toml().as_bytes())
        .map_err(|e| anyhow::anyhow!("{}: cannot write the recovery copy: {e}", path.display()))?;
    Ok(path)
}

/// Removes the recovery copy, if there is one (the edits were saved or discarded).
pub fn remove(session: &Session) {
    if let Some(p) = recovery_path(session) {
        let _ = std::fs::remove_file(p);
    }
}
