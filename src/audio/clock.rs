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
//! past the sound), and `F` while paused, and never past the publication's `end` frame (the loop
//! end, where the sound wraps or holds). `epoch` counts seeks and loop wraps, so the engine knows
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
    end_frame: AtomicU64,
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
            end_frame: AtomicU64::new(u64::MAX),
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
        self.publish_until(epoch, frame, stamp_ns, playing, u64::MAX);
    }

    /// Publishes as [`PlaybackClock::publish`] does, with readings going no further than
    /// `end_frame` (the loop end: this epoch's sound stops there, to wrap or to hold).
    pub fn publish_until(
        &self,
        epoch: u64,
        frame: u64,
        stamp_ns: u64,
        playing: bool,
        end_frame: u64,
    ) {
        self.seq.fetch_add(1, Ordering::AcqRel);
        self.epoch.store(epoch, Ordering::Release);
        self.frame.store(frame, Ordering::Release);
        self.stamp_ns.store(stamp_ns, Ordering::Release);
        self.playing.store(playing, Ordering::Release);
        self.end_frame.store(end_frame, Ordering::Release);
        self.seq.fetch_add(1, Ordering::AcqRel);
    }

    /// The raw publication `(epoch, frame, stamp_ns, playing)`, consistent.
    pub fn publication(&self) -> (u64, u64, u64, bool) {
        let (epoch, frame, stamp_ns, playing, _) = self.publication_until();
        (epoch, frame, stamp_ns, playing)
    }

    /// The raw publication with its end frame, consistent.
    fn publication_until(&self) -> (u64, u64, u64, bool, u64) {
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
            let end_frame = self.end_frame.load(Ordering::Acquire);
            if self.seq.load(Ordering::Acquire) == s1 {
                return (epoch, frame, stamp_ns, playing, end_frame);
            }
        }
    }

    /// The position heard at monotonic instant `now_ns`.
    pub fn read_at(&self, now_ns: u64) -> ClockReading {
        let (epoch, frame, stamp_ns, playing, end_frame) = self.publication_until();
        let rate = f64::from(self.sample_rate_hz());
        let mut position = frame as f64;
        if playing {
            let ahead = (now_ns as f64 - stamp_ns as f64) * 1e-9 * rate;
            let max_ahead = self.max_ahead_frames.load(Ordering::Relaxed) as f64;
            position += ahead.min(max_ahead);
            position = position.min((end_frame as f64).max(frame as f64));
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
    /// Loop end frame and the armed wrap `(start_s, epoch)`, as the audio player has them.
    loop_end: Option<u64>,
    wrap: Option<(f64, u64)>,
    /// Held at the loop end, waiting to be armed.
    holding: bool,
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
            loop_end: None,
            wrap: None,
            holding: false,
        };
        t.publish(clock);
        t
    }

    fn publish(&self, clock: &PlaybackClock) {
        let end = self.loop_end.unwrap_or(u64::MAX);
        clock.publish_until(self.epoch, self.frame, self.stamp_ns, self.playing, end);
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
        self.holding = false;
        self.publish(clock);
    }

    /// Sets the loop end (`None`: no loop), keeping the armed wrap, as
    /// [`crate::audio::player::Player::set_loop_end`] does.
    pub fn set_loop_end(&mut self, clock: &PlaybackClock, end_s: Option<f64>) {
        self.rebase(clock);
        self.loop_end = end_s.map(|t| seconds_to_frames(t, clock.sample_rate_hz()));
        self.holding = false;
        self.publish(clock);
    }

    /// Arms the next wrap (`(start_s, epoch)`, used once) or disarms.
    pub fn arm_wrap(&mut self, wrap: Option<(f64, u64)>) {
        self.wrap = wrap;
    }

    /// Wraps or holds at the loop end: whoever owns the transport calls this before reading the
    /// clock. A wrap carries the time run past the end into the loop's start (none after a hold),
    /// so the loop is seamless when polled often.
    pub fn poll(&mut self, clock: &PlaybackClock) {
        let Some(end) = self.loop_end else { return };
        if !self.playing {
            return;
        }
        self.rebase(clock);
        if self.frame < end {
            return;
        }
        let past = if self.holding { 0 } else { self.frame - end };
        match self.wrap.take() {
            Some((start_s, epoch)) => {
                self.frame = seconds_to_frames(start_s, clock.sample_rate_hz()) + past;
                self.epoch = epoch;
                self.holding = false;
            }
            None => {
                self.frame = end;
                self.holding = true;
            }
        }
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

    #[test]
    fn wall_transport_wraps_a_loop_when_armed_and_holds_when_not() {
        let clock = PlaybackClock::new(48_000);
        let mut t = WallTransport::new(&clock);
        t.seek(&clock, 1.0, 1);
        t.set_loop_end(&clock, Some(1.05));
        t.arm_wrap(Some((1.0, 2)));
        t.set_playing(&clock, true);
        std::thread::sleep(std::time::Duration::from_millis(70));
        // Before the poll the reading stops at the loop end.
        assert!(clock.read().position_s <= 1.05 + 1e-9);
        t.poll(&clock);
        let r = clock.read();
        assert_eq!(r.epoch, 2);
        // 70 ms from 1.0 s is 20 ms past the end: 1.02 s, carried into the start (plus the
        // scheduler's slack).
        assert!((1.015..1.045).contains(&r.position_s), "{r:?}");
        // Not armed again: holds at the end, however long it is left.
        std::thread::sleep(std::time::Duration::from_millis(60));
        t.poll(&clock);
        std::thread::sleep(std::time::Duration::from_millis(20));
        t.poll(&clock);
        let r = clock.read();
        assert_eq!((r.epoch, r.position_s), (2, 1.05), "held");
        // Armed while holding: wraps to exactly the start.
        t.arm_wrap(Some((1.0, 3)));
        t.poll(&clock);
        let r = clock.read();
        assert_eq!(r.epoch, 3);
        assert!((1.0..1.005).contains(&r.position_s), "{r:?}");
    }
}
