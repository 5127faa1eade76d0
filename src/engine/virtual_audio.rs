//! A paced virtual audio device: a thread that calls the audio [`Callback`] one buffer at a time
//! at the pace a sound card would (buffer after buffer on the monotonic clock), discarding the
//! samples or summing each buffer up for a test. Tests use it to check that pose and sound stay in
//! step without a sound card (`super::engine_audio` opens an engine's audio on it); touch it when
//! the real device's behaviour (buffer size, latency) changes.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::{self, JoinHandle};
use std::time::{Duration, Instant};

use crossbeam_channel::Sender;

use crate::audio::output::Callback;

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

impl Drop for VirtualAudio {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
