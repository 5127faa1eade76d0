//! The recovery copy of unsaved edits to the dance: written every [`AUTOSAVE_INTERVAL_S`] while
//! there are some (and when the window closes with some), removed when they are saved or
//! discarded. It goes beside the dance, as `SONG.dance.toml.recovery`.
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

/// Where the recovery copy of unsaved edits to the dance goes: `SONG.dance.toml.recovery`.
pub fn recovery_path(session: &Session) -> Option<PathBuf> {
    let dance = session.dance_path()?;
    let mut name = dance.file_name()?.to_os_string();
    name.push(".recovery");
    Some(dance.with_file_name(name))
}

/// Writes the recovery copy of the dance now (atomically); returns where.
pub fn write(session: &Session) -> anyhow::Result<PathBuf> {
    let path = recovery_path(session).ok_or_else(|| anyhow::anyhow!("no song open"))?;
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
