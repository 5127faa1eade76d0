//! A recording played as the song: a ring of its frames, already at the output rate, that a
//! feeder fills ahead of the player and the player mixes in at the song position. Memory is the
//! ring's (two seconds) at any length of recording.
//!
//! Touch this to change how the player and the feeder meet. The player's side ([`Backing::mix`])
//! is lock-free and allocation-free, for the audio callback; the feeder (a thread of the engine's,
//! `engine/backing.rs`) decodes, resamples and [`Backing::push`]es. A jump the ring does not hold
//! (a seek, a loop wrap, a new output rate) is asked of the feeder, which refills from there; until
//! it has, the player hears silence and the ring counts an underrun.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};

/// Frames the ring holds (two seconds at 48 kHz).
pub const RING_FRAMES: usize = 96_000;

/// The shared ring of a recording's frames, interleaved stereo.
pub struct Backing {
    path: PathBuf,
    duration_s: f64,
    samples: Box<[AtomicU32]>,
    /// Odd while the feeder moves the ring to a new start; bumped twice per move.
    generation: AtomicU64,
    /// The song frame of the first frame held, and one past the last.
    start_frame: AtomicU64,
    end_frame: AtomicU64,
    /// The rate the held frames are at (0 before the first fill).
    rate_hz: AtomicU32,
    /// What the player asks: the next frame it reads, its output rate, and the last jump asked
    /// (count and frame).
    read_frame: AtomicU64,
    want_rate_hz: AtomicU32,
    jumps_asked: AtomicU64,
    jump_frame: AtomicU64,
    underruns: AtomicU64,
}

impl std::fmt::Debug for Backing {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Backing")
            .field("path", &self.path)
            .field("duration_s", &self.duration_s)
            .field("underruns", &self.underruns())
            .finish_non_exhaustive()
    }
}

/// What the feeder is asked to provide: frames from `start_frame` at `rate_hz`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FeedRequest {
    /// How many jumps were asked so far (a change means: refill from `start_frame`).
    pub jumps: u64,
    /// The song frame to refill from.
    pub start_frame: u64,
    /// The output rate the player runs at (0 before it first plays).
    pub rate_hz: u32,
}

impl Backing {
    /// An empty ring for the recording at `path`, `duration_s` long.
    pub fn new(path: &Path, duration_s: f64) -> Self {
        Self {
            path: path.to_owned(),
            duration_s,
            samples: (0..2 * RING_FRAMES).map(|_| AtomicU32::new(0)).collect(),
            generation: AtomicU64::new(0),
            start_frame: AtomicU64::new(0),
            end_frame: AtomicU64::new(0),
            rate_hz: AtomicU32::new(0),
            read_frame: AtomicU64::new(0),
            want_rate_hz: AtomicU32::new(0),
            jumps_asked: AtomicU64::new(0),
            jump_frame: AtomicU64::new(0),
            underruns: AtomicU64::new(0),
        }
    }

    /// The recording.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Its length, seconds.
    pub fn duration_s(&self) -> f64 {
        self.duration_s
    }

    /// Blocks the player mixed silence into because the feeder had not reached them (within the
    /// recording; past its end is silence by right).
    pub fn underruns(&self) -> u64 {
        self.underruns.load(Ordering::Relaxed)
    }

    /// Asks the feeder to refill from `frame` at `rate_hz` (a seek, a wrap).
    pub fn ask_jump(&self, frame: u64, rate_hz: u32) {
        self.want_rate_hz.store(rate_hz, Ordering::Relaxed);
        self.read_frame.store(frame, Ordering::Relaxed);
        self.jump_frame.store(frame, Ordering::Relaxed);
        self.jumps_asked.fetch_add(1, Ordering::Release);
    }

    /// Adds the recording's frames `frame .. frame + left.len()` at `rate_hz` into `left` and
    /// `right`. Frames the ring does not hold yet are silence; one it will not come to (before
    /// its start, far past its end, at another rate) asks the feeder to jump there.
    pub fn mix(&self, frame: u64, rate_hz: u32, left: &mut [f32], right: &mut [f32]) {
        let n = left.len().min(right.len()) as u64;
        if self.want_rate_hz.load(Ordering::Relaxed) != rate_hz {
            self.ask_jump(frame, rate_hz);
            return;
        }
        // While these frames are read the feeder must not write over them: it keeps clear of
        // `read_frame`, which moves past them only once they are read.
        self.read_frame.store(frame, Ordering::Release);
        let generation = self.generation.load(Ordering::Acquire);
        let (start, end) = (
            self.start_frame.load(Ordering::Acquire),
            self.end_frame.load(Ordering::Acquire),
        );
        let held_rate = self.rate_hz.load(Ordering::Acquire);
        let in_recording = (frame as f64) < self.duration_s * f64::from(rate_hz);
        if generation % 2 == 1 || held_rate != rate_hz {
            self.count_underrun(in_recording);
            return;
        }
        if frame < start || frame > end + RING_FRAMES as u64 {
            // Not where the ring is going: a jump the player made without asking.
            self.ask_jump(frame, rate_hz);
            self.count_underrun(in_recording);
            return;
        }
        let have = end.saturating_sub(frame).min(n);
        let mut mixed = [0.0f32; 2];
        for i in 0..have {
            let slot = ((frame + i) % RING_FRAMES as u64) as usize;
            mixed[0] = f32::from_bits(self.samples[2 * slot].load(Ordering::Relaxed));
            mixed[1] = f32::from_bits(self.samples[2 * slot + 1].load(Ordering::Relaxed));
            left[i as usize] += mixed[0];
            right[i as usize] += mixed[1];
        }
        if self.generation.load(Ordering::Acquire) != generation {
            // The feeder moved the ring while these were read: they may be torn.
            for i in 0..have as usize {
                left[i] = 0.0;
                right[i] = 0.0;
            }
        }
        self.read_frame.store(frame + n, Ordering::Release);
        if have < n {
            self.count_underrun(in_recording);
        }
    }

    fn count_underrun(&self, in_recording: bool) {
        if in_recording {
            self.underruns.fetch_add(1, Ordering::Relaxed);
        }
    }

    /// What the feeder should do now.
    pub fn request(&self) -> FeedRequest {
        let jumps = self.jumps_asked.load(Ordering::Acquire);
        FeedRequest {
            jumps,
            start_frame: self.jump_frame.load(Ordering::Relaxed),
            rate_hz: self.want_rate_hz.load(Ordering::Relaxed),
        }
    }

    /// The feeder's side: empties the ring and makes `frame` at `rate_hz` the next one pushed.
    pub fn restart_at(&self, frame: u64, rate_hz: u32) {
        self.generation.fetch_add(1, Ordering::AcqRel);
        self.start_frame.store(frame, Ordering::Release);
        self.end_frame.store(frame, Ordering::Release);
        self.rate_hz.store(rate_hz, Ordering::Release);
        self.generation.fetch_add(1, Ordering::AcqRel);
    }

    /// The feeder's side: how many more frames fit before the player's position is overwritten.
    pub fn room(&self) -> usize {
        let end = self.end_frame.load(Ordering::Acquire);
        let read = self
            .read_frame
            .load(Ordering::Relaxed)
            .max(self.start_frame.load(Ordering::Acquire));
        let ahead = end.saturating_sub(read) as usize;
        RING_FRAMES.saturating_sub(ahead + 1)
    }

    /// The feeder's side: appends interleaved stereo `frames` (at most [`Backing::room`]).
    pub fn push(&self, frames: &[f32]) {
        let end = self.end_frame.load(Ordering::Acquire);
        let count = (frames.len() / 2).min(self.room());
        for i in 0..count {
            let slot = ((end + i as u64) % RING_FRAMES as u64) as usize;
            self.samples[2 * slot].store(frames[2 * i].to_bits(), Ordering::Relaxed);
            self.samples[2 * slot + 1].store(frames[2 * i + 1].to_bits(), Ordering::Relaxed);
        }
        let start = self.start_frame.load(Ordering::Acquire);
        let new_end = end + count as u64;
        if new_end - start > RING_FRAMES as u64 {
            self.start_frame
                .store(new_end - RING_FRAMES as u64, Ordering::Release);
        }
        self.end_frame.store(new_end, Ordering::Release);
    }
}

#[cfg(test)]
mod tests;
