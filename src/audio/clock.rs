//! The playback clock: where in the song the listener is, now. The audio callback publishes it
//! after every buffer (samples played, corrected by the output latency); without an audio device
//! the wall-clock transport publishes it instead. The engine reads it to know how far to step.
//!
//! Touch this to change how the position is interpolated between audio buffers. Lock-free: a
//! sequence counter around plain atomics (a seqlock), so neither side ever waits or allocates.
//!
//! A publication is `(epoch, frame F, instant T, playing)`: frame `F` of the song is heard at
//! monotonic instant `T`. Read at `now`, the position is `F + (now − T)·rate` while playing
//! (limited to `max_ahead_frames` past `F`, so a late callback stalls the clock instead of running
//! past the sound), and `F` while paused. `epoch` counts seeks and loop wraps, so the engine knows
//! a jump from a late sample.

use std::sync::atomic::{AtomicBool, AtomicU32, AtomicU64, Ordering};
use std::time::Instant;

/// A lock-free, single-writer playback clock shared between the audio side and the engine.
#[derive(Debug)]
pub struct PlaybackClock {
    origin: Instant,
    seq: AtomicU64,
    epoch: AtomicU64,
    frame: AtomicU64,
    stamp_ns: AtomicU64,
    playing: AtomicBool,
    sample_rate_hz: AtomicU32,
    max_ahead_frames: AtomicU64,
    /// Epochs handed out by [`PlaybackClock::next_epoch`].
    epochs: AtomicU64,
}

/// One reading of the clock.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClockReading {
    /// Seeks and loop wraps so far.
    pub epoch: u64,
    /// Song position heard now, seconds (≥ 0).
    pub position_s: f64,
    /// Whether the song is playing.
    pub playing: bool,
}

impl PlaybackClock {
    /// A paused clock at the song's start, epoch 0, counting `sample_rate_hz` frames a second.
    pub fn new(sample_rate_hz: u32) -> Self {
        Self {
            origin: Instant::now(),
            seq: AtomicU64::new(0),
            epoch: AtomicU64::new(0),
            frame: AtomicU64::new(0),
            stamp_ns: AtomicU64::new(0),
            playing: AtomicBool::new(false),
            sample_rate_hz: AtomicU32::new(sample_rate_hz.max(1)),
            max_ahead_frames: AtomicU64::new(u64::MAX),
            epochs: AtomicU64::new(0),
        }
    }

    /// Monotonic seconds since the clock was made: the time base of every stamp in the engine
    /// (MIDI receive times, step times, log lines).
    pub fn now_s(&self) -> f64 {
        self.origin.elapsed().as_secs_f64()
    }

    /// Monotonic nanoseconds since the clock was made.
    pub fn now_ns(&self) -> u64 {
        u64::try_from(self.origin.elapsed().as_nanos()).unwrap_or(u64::MAX)
    }

    /// The instant all stamps count from.
    pub fn origin(&self) -> Instant {
        self.origin
    }

    /// Frames a second.
    pub fn sample_rate_hz(&self) -> u32 {
        self.sample_rate_hz.load(Ordering::Relaxed)
    }

    /// Sets the frame rate (when the audio device is opened) and how far past a publication a
    /// reading may run (one or two buffers for audio; `u64::MAX` for the wall clock).
    pub fn configure(&self, sample_rate_hz: u32, max_ahead_frames: u64) {
        self.sample_rate_hz
            .store(sample_rate_hz.max(1), Ordering::Relaxed);
        self.max_ahead_frames
            .store(max_ahead_frames, Ordering::Relaxed);
    }

    /// A new epoch number for a seek (unique across every writer).
    pub fn next_epoch(&self) -> u64 {
        self.epochs.fetch_add(1, Ordering::Relaxed) + 1
    }

    /// Publishes: song frame `frame` is heard at `stamp_ns` (monotonic, see
    /// [`PlaybackClock::now_ns`]). Only one thread may publish at a time.
    pub fn publish(&self, epoch: u64, frame: u64, stamp_ns: u64, playing: bool) {
        self.seq.fetch_add(1, Ordering::AcqRel);
        self.epoch.store(epoch, Ordering::Release);
        self.frame.store(frame, Ordering::Release);
        self.stamp_ns.store(stamp_ns, Ordering::Release);
        self.playing.store(playing, Ordering::Release);
        self.seq.fetch_add(1, Ordering::AcqRel);
    }

    /// The raw publication `(epoch, frame, stamp_ns, playing)`, consistent.
    pub fn publication(&self) -> (u64, u64, u64, bool) {
        loop {
            let s1 = self.seq.load(Ordering::Acquire);
            if s1 % 2 == 1 {
                std::hint::spin_loop();
                continue;
            }
            let epoch = self.epoch.load(Ordering::Acquire);
            let frame = self.frame.load(Ordering::Acquire);
            let stamp_ns = self.stamp_ns.load(Ordering::Acquire);
            let playing = self.playing.load(Ordering::Acquire);
            if self.seq.load(Ordering::Acquire) == s1 {
                return (epoch, frame, stamp_ns, playing);
            }
        }
    }

    /// The position heard at monotonic instant `now_ns`.
    pub fn read_at(&self, now_ns: u64) -> ClockReading {
        let (epoch, frame, stamp_ns, playing) = self.publication();
        let rate = f64::from(self.sample_rate_hz());
        let mut position = frame as f64;
        if playing {
            let ahead = (now_ns as f64 - stamp_ns as f64) * 1e-9 * rate;
            let max_ahead = self.max_ahead_frames.load(Ordering::Relaxed) as f64;
            position += ahead.min(max_ahead);
        }
        ClockReading {
            epoch,
            position_s: (position / rate).max(0.0),
            playing,
        }
    }

    /// The position heard now.
    pub fn read(&self) -> ClockReading {
        self.read_at(self.now_ns())
    }
}

/// The transport when there is no audio device: the clock follows the monotonic clock while
/// playing. Plain struct; whoever owns the transport calls it.
#[derive(Debug)]
pub struct WallTransport {
    epoch: u64,
    frame: u64,
    stamp_ns: u64,
    playing: bool,
}

impl WallTransport {
    /// Paused at 0; configures `clock` to run unbounded.
    pub fn new(clock: &PlaybackClock) -> Self {
        clock.configure(clock.sample_rate_hz(), u64::MAX);
        let t = Self {
            epoch: 0,
            frame: 0,
            stamp_ns: clock.now_ns(),
            playing: false,
        };
        t.publish(clock);
        t
    }

    fn publish(&self, clock: &PlaybackClock) {
        clock.publish(self.epoch, self.frame, self.stamp_ns, self.playing);
    }

    fn rebase(&mut self, clock: &PlaybackClock) {
        let now = clock.now_ns();
        if self.playing {
            let rate = f64::from(clock.sample_rate_hz());
            let ahead = (now.saturating_sub(self.stamp_ns)) as f64 * 1e-9 * rate;
            self.frame += ahead.round() as u64;
        }
        self.stamp_ns = now;
    }

    /// Starts or stops the clock where it is.
    pub fn set_playing(&mut self, clock: &PlaybackClock, playing: bool) {
        self.rebase(clock);
        self.playing = playing;
        self.publish(clock);
    }

    /// Jumps to `time_s` as epoch `epoch`.
    pub fn seek(&mut self, clock: &PlaybackClock, time_s: f64, epoch: u64) {
        self.rebase(clock);
        self.frame = seconds_to_frames(time_s, clock.sample_rate_hz());
        self.epoch = epoch;
        self.publish(clock);
    }
}

/// `time_s` as a whole number of frames at `rate_hz` (negative and NaN: 0).
pub fn seconds_to_frames(time_s: f64, rate_hz: u32) -> u64 {
    let f = (time_s * f64::from(rate_hz)).round();
    if f.is_finite() && f > 0.0 {
        f as u64
    } else {
        0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reading_interpolates_between_publications_and_stops_when_paused() {
        let clock = PlaybackClock::new(48_000);
        clock.configure(48_000, 512);
        clock.publish(3, 48_000, 1_000_000_000, true);
        // 2 ms after frame 48000 is heard: 1.002 s.
        let r = clock.read_at(1_002_000_000);
        assert_eq!(r.epoch, 3);
        assert!((r.position_s - 1.002).abs() < 1e-9, "{r:?}");
        // A late callback: the reading stops one buffer (512 frames) ahead.
        let r = clock.read_at(2_000_000_000);
        assert!((r.position_s - (48_000.0 + 512.0) / 48_000.0).abs() < 1e-9);
        clock.publish(3, 48_000, 1_000_000_000, false);
        assert_eq!(clock.read_at(5_000_000_000).position_s, 1.0);
    }

    #[test]
    fn wall_transport_seeks_and_pauses() {
        let clock = PlaybackClock::new(48_000);
        let mut t = WallTransport::new(&clock);
        assert_eq!(clock.read().position_s, 0.0);
        t.seek(&clock, 2.5, 7);
        let r = clock.read();
        assert_eq!((r.epoch, r.position_s, r.playing), (7, 2.5, false));
        t.set_playing(&clock, true);
        std::thread::sleep(std::time::Duration::from_millis(20));
        let r = clock.read();
        assert!(r.position_s >= 2.52 && r.position_s < 2.7, "{r:?}");
        t.set_playing(&clock, false);
        let a = clock.read().position_s;
        std::thread::sleep(std::time::Duration::from_millis(5));
        assert_eq!(clock.read().position_s, a);
    }
}
