//! Where the engine's time comes from ([`ClockSource`]): a sound device playing the song, the
//! paced virtual device playing it unheard, or the monotonic clock; and the two ways of opening
//! an engine's audio ([`engine_audio`] on the virtual device, [`device_or_virtual_audio`] on the
//! build's device when there is one). Touch this to change what an engine falls back to.

use std::sync::Arc;

use crossbeam_channel::Sender;

use super::virtual_audio::{CapturedBuffer, VirtualAudio};
use crate::audio::clock::PlaybackClock;
use crate::audio::output::{AUDIO_COMMAND_CAPACITY, AudioCommand, AudioOutput, Callback};
use crate::audio::player::Player;
use crate::audio::sequence::Sequence;
use crate::audio::synth::Synth;

/// Where the engine's time comes from.
#[derive(Debug)]
pub enum ClockSource {
    /// An audio device plays the song and publishes the clock.
    Audio(AudioOutput),
    /// The paced virtual device ([`super::virtual_audio`]) plays it, unheard.
    Virtual(VirtualAudio),
    /// No audio device: the monotonic clock.
    Wall,
}

/// An engine's audio on the virtual device: `sequence` played by `synth` at `rate_hz`, buffers of
/// `buffer_frames`, `latency_ns` of output latency, each buffer's summary sent to `capture` (if
/// given). Returns the clock, the source to give [`super::Engine::start`] and the sender of its
/// commands.
pub fn engine_audio(
    sequence: Arc<Sequence>,
    synth: Synth,
    rate_hz: u32,
    buffer_frames: usize,
    latency_ns: u64,
    capture: Option<Sender<CapturedBuffer>>,
) -> std::io::Result<(Arc<PlaybackClock>, ClockSource, Sender<AudioCommand>)> {
    let clock = Arc::new(PlaybackClock::new(rate_hz));
    let (tx, rx) = crossbeam_channel::bounded(AUDIO_COMMAND_CAPACITY);
    let player = Player::new(synth, sequence, rate_hz);
    let device = VirtualAudio::start(
        Callback::new(player, Arc::clone(&clock), rx),
        buffer_frames,
        latency_ns,
        capture,
    )?;
    Ok((clock, ClockSource::Virtual(device), tx))
}

/// An engine's audio on the build's output device (ALSA, or JACK with the `jack` feature) when
/// there is one that opens, else on the virtual device (256 frames, 5 ms latency); the synth is
/// the best found ([`Synth::best`]).
pub fn device_or_virtual_audio(
    sequence: Arc<Sequence>,
) -> std::io::Result<(Arc<PlaybackClock>, ClockSource, Sender<AudioCommand>)> {
    let clock = Arc::new(PlaybackClock::new(48_000));
    if let Ok((out, tx, _)) =
        crate::audio::output::open_default(Arc::clone(&sequence), None, &clock)
    {
        return Ok((clock, ClockSource::Audio(out), tx));
    }
    engine_audio(
        sequence,
        Synth::best(None, 48_000).0,
        48_000,
        256,
        5_000_000,
        None,
    )
}
