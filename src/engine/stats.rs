//! The engine's counters: atomics the real-time and service threads bump and any thread reads
//! ([`EngineStats`]), and a plain copy of them ([`StatsSnapshot`]) for the studio's status line
//! and the CLI's summary. Touch this to count something new; the real-time loop never returns an
//! error, so a problem it meets is a counter here.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

/// Engine counters, readable from any thread.
#[derive(Debug, Default)]
pub struct EngineStats {
    /// Steps taken.
    pub steps: AtomicU64,
    /// Steps run more than [`super::LATE_AFTER_PERIODS`] periods after they fell due.
    pub late_steps: AtomicU64,
    /// Of the late steps, those run when the engine thread woke more than a period after it
    /// asked to (the thread was not run in time: the machine, not the clock).
    pub late_after_oversleep: AtomicU64,
    /// Of the late steps, those run in time by the thread's own schedule but after the playback
    /// clock ran more than a period ahead of the monotonic clock since its last reading (the audio
    /// side's clock jumping forward, as after an xrun).
    pub late_after_clock_jump: AtomicU64,
    /// Messages that found no room: commands to the engine thread (a full channel, or a command
    /// carrying a box when every grave slot was taken, see [`super::GRAVE_SLOTS`]), commands and
    /// live notes to the audio callback or the MIDI out, and log lines.
    pub dropped: AtomicU64,
    /// Requests to the service thread (seeks, new dances, loop starts) dropped because its queue
    /// was full.
    pub dropped_requests: AtomicU64,
    /// Duration of the last step, nanoseconds.
    pub last_step_ns: AtomicU64,
    /// Longest step, nanoseconds.
    pub max_step_ns: AtomicU64,
    /// Performed time, microseconds.
    pub time_us: AtomicU64,
    /// The clock epoch the engine is stepping in.
    pub epoch: AtomicU64,
    /// Whether the engine thread got real-time scheduling (SCHED_FIFO), else raised priority.
    pub realtime: AtomicBool,
    /// Joints the elastic model reset because their state became NaN or infinite, in the
    /// performance now playing (a seek or loop starts a new one).
    pub nan_resets: AtomicU64,
}

/// A snapshot of [`EngineStats`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StatsSnapshot {
    /// Steps taken.
    pub steps: u64,
    /// Late steps.
    pub late_steps: u64,
    /// Late steps after the engine thread overslept (see [`EngineStats`]).
    pub late_after_oversleep: u64,
    /// Late steps after the playback clock jumped ahead (see [`EngineStats`]).
    pub late_after_clock_jump: u64,
    /// Dropped commands, live notes and log lines (see [`EngineStats::dropped`]).
    pub dropped: u64,
    /// Dropped service requests: seeks, new dances, loop starts.
    pub dropped_requests: u64,
    /// Last step, µs.
    pub last_step_us: f64,
    /// Longest step, µs.
    pub max_step_us: f64,
    /// Performed time, s.
    pub time_s: f64,
    /// Clock epoch.
    pub epoch: u64,
    /// Whether the engine thread runs with real-time scheduling.
    pub realtime: bool,
    /// NaN resets of the elastic model in the performance now playing.
    pub nan_resets: u64,
}

impl EngineStats {
    /// The counters now.
    pub fn snapshot(&self) -> StatsSnapshot {
        StatsSnapshot {
            steps: self.steps.load(Ordering::Relaxed),
            late_steps: self.late_steps.load(Ordering::Relaxed),
            late_after_oversleep: self.late_after_oversleep.load(Ordering::Relaxed),
            late_after_clock_jump: self.late_after_clock_jump.load(Ordering::Relaxed),
            dropped: self.dropped.load(Ordering::Relaxed),
            dropped_requests: self.dropped_requests.load(Ordering::Relaxed),
            last_step_us: self.last_step_ns.load(Ordering::Relaxed) as f64 / 1e3,
            max_step_us: self.max_step_ns.load(Ordering::Relaxed) as f64 / 1e3,
            time_s: self.time_us.load(Ordering::Relaxed) as f64 / 1e6,
            epoch: self.epoch.load(Ordering::Relaxed),
            realtime: self.realtime.load(Ordering::Relaxed),
            nan_resets: self.nan_resets.load(Ordering::Relaxed),
        }
    }

    /// Counts one dropped command, live note or log line.
    pub(super) fn count_dropped(&self) {
        self.dropped.fetch_add(1, Ordering::Relaxed);
    }

    /// Counts one dropped service request.
    pub(super) fn count_dropped_request(&self) {
        self.dropped_requests.fetch_add(1, Ordering::Relaxed);
    }
}
