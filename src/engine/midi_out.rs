//! The MIDI-out thread: sends the song to an external synth in step with the playback clock
//! (through a [`MidiFollower`]) and forwards the keys played live, until told to stop. Touch this
//! for when messages leave; what they are is [`crate::midi::out`]'s.
//!
//! It wakes when a live key arrives and when the next message of the song falls due, so neither
//! waits for a poll; with nothing due it looks at the clock every [`MIDI_OUT_PERIOD`] (a pause, a
//! seek or a loop wrap is seen that late at most).

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::{self, JoinHandle};
use std::time::Duration;

use crossbeam_channel::{Receiver, RecvTimeoutError};

use crate::audio::clock::PlaybackClock;
use crate::audio::sequence::Sequence;
use crate::midi::out::{MidiFollower, MidiOut};

/// The longest the MIDI-out thread sleeps between two looks at the clock.
pub const MIDI_OUT_PERIOD: Duration = Duration::from_millis(1);

/// The shortest sleep (a thread asleep wakes some tens of microseconds late anyway), so that a
/// clock standing still just before a message is not looked at in a spin.
const MIN_SLEEP: Duration = Duration::from_micros(20);

/// How long the last messages get to leave before the connection closes (a JACK client sends in
/// its next cycle).
const LINGER: Duration = Duration::from_millis(30);

/// Starts the thread: `sequence` followed on `clock` and `keys` forwarded to `out`, until `stop`
/// is set; then all notes off.
pub(super) fn spawn(
    mut out: MidiOut,
    clock: Arc<PlaybackClock>,
    sequence: Arc<Sequence>,
    keys: Receiver<[u8; 3]>,
    stop: Arc<AtomicBool>,
) -> std::io::Result<JoinHandle<()>> {
    thread::Builder::new()
        .name("pirouette-midi-out".into())
        .spawn(move || {
            let mut follower = MidiFollower::new(sequence);
            while !stop.load(Ordering::Relaxed) {
                while let Ok(bytes) = keys.try_recv() {
                    out.send(&bytes);
                }
                let reading = clock.read();
                follower.follow(reading, &mut |b: &[u8]| out.send(b));
                let wait = follower.until_next_s(reading).map_or(MIDI_OUT_PERIOD, |s| {
                    Duration::from_secs_f64(s.max(0.0)).clamp(MIN_SLEEP, MIDI_OUT_PERIOD)
                });
                match keys.recv_timeout(wait) {
                    Ok(bytes) => out.send(&bytes),
                    Err(RecvTimeoutError::Timeout) => {}
                    // No sender left to send keys: sleep instead.
                    Err(RecvTimeoutError::Disconnected) => thread::sleep(wait),
                }
            }
            out.all_notes_off();
            thread::sleep(LINGER);
            if crate::audio::output::device_lost_once() {
                // See `AudioOutput`: a JACK client cannot be closed after its server died.
                std::mem::forget(out);
            }
        })
}
