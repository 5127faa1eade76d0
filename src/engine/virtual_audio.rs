//! A paced virtual audio device: a thread that calls the audio [`Callback`] one buffer at a time
//! at the pace a sound card would (buffer after buffer on the monotonic clock), discarding or
//! capturing the samples. Tests use it to check that pose and sound stay in step without a sound
//! card; touch it when the real device's behaviour (buffer size, latency) changes.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::{self, JoinHandle};
use std::time::{Duration, Instant};

use crossbeam_channel::Sender;

use crate::audio::clock::PlaybackClock;
use crate::audio::output::{AUDIO_COMMAND_CAPACITY, AudioCommand, Callback};
use crate::audio::player::Player;
use crate::audio::sequence::Sequence;
use crate::audio::synth::Synth;

/// One rendered buffer, as captured.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CapturedBuffer {
    /// Seek epoch the buffer belongs to (after a loop wrap inside it: the wrap's).
    pub epoch: u64,
    /// Song frame of its first sample (after the callback's commands were applied).
    pub first_frame: u64,
    /// Whether the song was playing.
    pub playing: bool,
    /// RMS of its samples (both channels).
    pub rms: f32,
}

/// A running virtual device (dropping it stops the thread).
#[derive(Debug)]
pub struct VirtualAudio {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl VirtualAudio {
    /// Starts calling `callback` every `buffer_frames` frames' worth of time (stereo), reporting
    /// `latency_ns` as the output latency, and sending each buffer's summary to `capture` (if
    /// given; a full channel drops summaries).
    pub fn start(
        mut callback: Callback,
        buffer_frames: usize,
        latency_ns: u64,
        capture: Option<Sender<CapturedBuffer>>,
    ) -> std::io::Result<Self> {
        let stop = Arc::new(AtomicBool::new(false));
        let stop2 = Arc::clone(&stop);
        let thread = thread::Builder::new()
            .name("pirouette-virtual-audio".into())
            .spawn(move || {
                let rate = f64::from(callback.player().rate_hz());
                let period = Duration::from_secs_f64(buffer_frames as f64 / rate);
                let mut data = vec![0.0f32; 2 * buffer_frames];
                let start = Instant::now();
                let mut n: u32 = 0;
                while !stop2.load(Ordering::Relaxed) {
                    callback.process(&mut data, 2, latency_ns);
                    if let Some(tx) = &capture {
                        let p = callback.player();
                        let rms =
                            (data.iter().map(|s| s * s).sum::<f32>() / data.len() as f32).sqrt();
                        let _ = tx.try_send(CapturedBuffer {
                            epoch: p.epoch(),
                            first_frame: p.rendered_from_frames(),
                            playing: p.is_playing(),
                            rms,
                        });
                    }
                    n += 1;
                    let next = start + period * n;
                    if let Some(wait) = next.checked_duration_since(Instant::now()) {
                        thread::sleep(wait);
                    }
                }
            })?;
        Ok(Self {
            stop,
            thread: Some(thread),
        })
    }
}

/// An engine's audio on the virtual device: `sequence` played by `synth` at `rate_hz`, buffers of
/// `buffer_frames`, `latency_ns` of output latency. Returns the clock, the source to give
/// [`super::Engine::start`] and the sender of its commands.
pub fn engine_audio(
    sequence: Arc<Sequence>,
    synth: Synth,
    rate_hz: u32,
    buffer_frames: usize,
    latency_ns: u64,
    capture: Option<Sender<CapturedBuffer>>,
) -> std::io::Result<(Arc<PlaybackClock>, super::ClockSource, Sender<AudioCommand>)> {
    let clock = Arc::new(PlaybackClock::new(rate_hz));
    let (tx, rx) = crossbeam_channel::bounded(AUDIO_COMMAND_CAPACITY);
    let player = Player::new(synth, sequence, rate_hz);
    let device = VirtualAudio::start(
        Callback::new(player, Arc::clone(&clock), rx),
        buffer_frames,
        latency_ns,
        capture,
    )?;
    Ok((clock, super::ClockSource::Virtual(device), tx))
}

/// An engine's audio on the build's output device (ALSA, or JACK with the `jack` feature) when
/// there is one that opens, else on the virtual device (256 frames, 5 ms latency); the synth is
/// the best found ([`Synth::best`]).
pub fn device_or_virtual_audio(
    sequence: Arc<Sequence>,
) -> std::io::Result<(Arc<PlaybackClock>, super::ClockSource, Sender<AudioCommand>)> {
    let clock = Arc::new(PlaybackClock::new(48_000));
    if let Ok((out, tx, _)) =
        crate::audio::output::open_default(Arc::clone(&sequence), None, &clock)
    {
        return Ok((clock, super::ClockSource::Audio(out), tx));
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

impl Drop for VirtualAudio {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
