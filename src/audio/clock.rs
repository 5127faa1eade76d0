//! The playback clock: where in the song the listener is, now. The audio callback publishes it
//! after every buffer (samples played, corrected by the output latency); without an audio device
//! the wall-clock transport publishes it instead. The engine reads it to know how far to step.
//!
//! Touch this to change how the position is interpolated between audio buffers. Lock-free: a
//! sequence counter around plain atomics (a seqlock), so neither side ever waits or allocates.
//! A clock's instants come from the monotonic clock, or, made with [`PlaybackClock::manual`],
//! from a counter that moves only when told, for tests that must not depend on how fast the
//! machine runs.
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
    /// The instant now, nanoseconds, for a manual clock (`None`: the monotonic clock's).
    manual_ns: Option<AtomicU64>,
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
        Self::with_time(sample_rate_hz, None)
    }

    /// A clock as [`PlaybackClock::new`] makes, whose monotonic time stands at 0 until moved with
    /// [`PlaybackClock::advance`]: readings, stamps and the wall-clock transport then depend on
    /// nothing but the calls made.
    pub fn manual(sample_rate_hz: u32) -> Self {
        Self::with_time(sample_rate_hz, Some(AtomicU64::new(0)))
    }

    fn with_time(sample_rate_hz: u32, manual_ns: Option<AtomicU64>) -> Self {
        Self {
            origin: Instant::now(),
            manual_ns,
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
        match &self.manual_ns {
            Some(ns) => ns.load(Ordering::Acquire) as f64 * 1e-9,
            None => self.origin.elapsed().as_secs_f64(),
        }
    }

    /// Monotonic nanoseconds since the clock was made (a manual clock's: as far as it was moved).
    pub fn now_ns(&self) -> u64 {
        match &self.manual_ns {
            Some(ns) => ns.load(Ordering::Acquire),
            None => u64::try_from(self.origin.elapsed().as_nanos()).unwrap_or(u64::MAX),
        }
    }

    /// Moves a manual clock's time on by `dt_ns`.
    ///
    /// # Panics
    /// On a clock that follows the monotonic clock ([`PlaybackClock::new`]).
    pub fn advance(&self, dt_ns: u64) {
        let ns = self
            .manual_ns
            .as_ref()
            .expect("only a manual PlaybackClock can be moved");
        ns.fetch_add(dt_ns, Ordering::AcqRel);
    }

    /// The instant all stamps count from (stamps taken elsewhere, such as MIDI receive times,
    /// are its `elapsed()`; a manual clock's readings do not follow it).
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
mod tests;
