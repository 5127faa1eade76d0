//! Audio output through cpal: the [`Player`] runs inside the device's callback, and after every
//! buffer the callback publishes the [`PlaybackClock`] (song frame, and when it will be heard:
//! now plus the output latency cpal reports). Touch this to change device selection.
//!
//! The host is ALSA by default on Linux; built with the `jack` feature it is JACK
//! (`cpal::HostId::Jack`, chosen explicitly). Commands reach the callback through a bounded
//! crossbeam channel read with `try_recv`, so the callback never blocks; the song is fixed when
//! the stream opens, so it never frees one either. A device that vanishes mid-song is reported
//! (one warning line) and the clock is set free to run on, so the dance goes on silently
//! ([`on_stream_error`]) and [`AudioOutput::is_lost`] says so, for whoever owns the stream to open
//! a device again (the studio does, at the same song position).

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use cpal::traits::{DeviceTrait, HostTrait, StreamTrait};
use crossbeam_channel::{Receiver, Sender};

use super::clock::PlaybackClock;
use super::player::Player;
use super::sequence::Sequence;
use super::synth::Synth;

/// What the audio callback can be told.
#[derive(Debug)]
pub enum AudioCommand {
    /// Start or pause the song.
    SetPlaying(bool),
    /// Jump to a time, as seek number `epoch`.
    Seek {
        /// Song time, seconds.
        time_s: f64,
        /// The seek's epoch ([`PlaybackClock::next_epoch`]).
        epoch: u64,
    },
    /// A live MIDI message to sound now.
    Live([u8; 3]),
    /// Output gain, 0–2.
    Volume(f32),
    /// The loop end, seconds (`None`: no loop); see [`Player::set_loop_end`].
    LoopEnd(Option<f64>),
    /// The next wrap at the loop end, `(start_s, epoch)`, or none; see [`Player::arm_wrap`].
    ArmWrap(Option<(f64, u64)>),
}

/// Capacity of the command channel into the callback.
pub const AUDIO_COMMAND_CAPACITY: usize = 1024;

/// Why no audio device could be used.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The host (ALSA, JACK) is not there.
    #[error("audio host {0} unavailable: {1}")]
    Host(String, String),
    /// The host has no output device.
    #[error("no audio output device on {0}")]
    NoDevice(String),
    /// The device refused a stream.
    #[error("audio device {0}: {1}")]
    Stream(String, String),
}

/// A running output stream (dropping it stops the sound).
pub struct AudioOutput {
    /// The stream (`None` only while dropping).
    stream: Option<cpal::Stream>,
    /// Host and device, for the user.
    pub description: String,
    /// Frames a second.
    pub sample_rate_hz: u32,
    lost: Arc<AtomicBool>,
}

impl Drop for AudioOutput {
    /// A stream whose device is gone is let go of without closing it: closing a JACK client
    /// after its server shut down crashes inside libjack (`jack_deactivate`), and so does
    /// closing one opened on a restarted server later in the same process. So once a device has
    /// vanished, streams are no longer closed (the engine has paused them, so they play
    /// silence): one client per reconnection is left to the end of the process.
    fn drop(&mut self) {
        if (self.is_lost() || DEVICE_LOST_ONCE.load(Ordering::Relaxed))
            && let Some(stream) = self.stream.take()
        {
            std::mem::forget(stream);
        }
    }
}

impl AudioOutput {
    /// Whether the device went away mid-stream (see [`device_gone`]): the stream calls back no
    /// more, and the clock runs on by itself.
    pub fn is_lost(&self) -> bool {
        self.lost.load(Ordering::Relaxed)
    }
}

/// Set when a device vanished in this process (see [`AudioOutput`]'s `Drop`).
static DEVICE_LOST_ONCE: AtomicBool = AtomicBool::new(false);

/// Whether a sound device vanished earlier in this process. After a JACK server died, libjack
/// crashes when a client of this process is closed, so owners of JACK clients (the streams
/// here, midir's MIDI connections) leave them open from then on.
pub fn device_lost_once() -> bool {
    DEVICE_LOST_ONCE.load(Ordering::Relaxed)
}

/// Whether a stream error means the device is gone (unplugged, its server stopped, its stream
/// invalidated), not a hiccup the stream goes on after.
pub fn device_gone(kind: cpal::ErrorKind) -> bool {
    matches!(
        kind,
        cpal::ErrorKind::DeviceNotAvailable
            | cpal::ErrorKind::HostUnavailable
            | cpal::ErrorKind::StreamInvalidated
    )
}

/// Whether the build's host has a default output device now (cheap: opens nothing).
pub fn device_available() -> bool {
    host().is_ok_and(|h| h.default_output_device().is_some())
}

impl std::fmt::Debug for AudioOutput {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("AudioOutput")
            .field("description", &self.description)
            .field("sample_rate_hz", &self.sample_rate_hz)
            .finish()
    }
}

/// Keeps alsa-lib's own error lines (`ALSA lib confmisc.c:… cannot find card '0'`, eight or nine
/// of them on a machine without a sound card) off stderr: they go into a buffer of the calling
/// thread instead, and the caller says what failed in one line of its own. alsa-lib's handler is
/// per thread, so everything here that asks ALSA for devices, and the MIDI ports, calls this
/// first; a thread's buffer is emptied once it grows past [`ALSA_NOISE_BYTES`].
pub fn quiet_alsa() {
    #[cfg(target_os = "linux")]
    alsa_noise::capture();
}

/// How much of alsa-lib's error text one thread keeps before its buffer is emptied.
pub const ALSA_NOISE_BYTES: usize = 16 * 1024;

#[cfg(target_os = "linux")]
mod alsa_noise {
    use std::cell::RefCell;
    use std::rc::Rc;

    thread_local! {
        static BUFFER: RefCell<Option<Rc<RefCell<alsa::Output>>>> = const { RefCell::new(None) };
    }

    /// Installs this thread's handler (again, dropping the old buffer, once it is full).
    pub(super) fn capture() {
        BUFFER.with_borrow_mut(|buffer| {
            let full = buffer.as_ref().is_none_or(|b| {
                b.try_borrow()
                    .is_ok_and(|o| o.buffer_string(<[u8]>::len) > super::ALSA_NOISE_BYTES)
            });
            if full {
                *buffer = alsa::Output::local_error_handler().ok();
            }
        });
    }
}

/// The host this build uses: JACK with the `jack` feature, else the platform default (ALSA).
pub fn host() -> Result<cpal::Host, OutputError> {
    quiet_alsa();
    #[cfg(all(feature = "jack", target_os = "linux"))]
    {
        cpal::host_from_id(cpal::HostId::Jack)
            .map_err(|e| OutputError::Host("JACK".into(), e.to_string()))
    }
    #[cfg(not(all(feature = "jack", target_os = "linux")))]
    {
        Ok(cpal::default_host())
    }
}

/// The output device's sample rate, to build the [`Player`] at (opening nothing yet).
pub fn device_rate() -> Result<u32, OutputError> {
    let host = host()?;
    let name = format!("{:?}", host.id());
    let device = host
        .default_output_device()
        .ok_or_else(|| OutputError::NoDevice(name.clone()))?;
    let config = device
        .default_output_config()
        .map_err(|e| OutputError::Stream(name, e.to_string()))?;
    Ok(config.sample_rate())
}

/// Opens the build's default output device playing `sequence` through the best synth found
/// ([`Synth::best`], `soundfont` first), publishing `clock`. Returns the stream, the sender of its
/// commands, and which synth plays (for the user).
pub fn open_default(
    sequence: Arc<Sequence>,
    soundfont: Option<&std::path::Path>,
    clock: &Arc<PlaybackClock>,
) -> Result<(AudioOutput, Sender<AudioCommand>, String), OutputError> {
    let rate = device_rate()?;
    let (synth, which) = Synth::best(soundfont, rate);
    let (tx, rx) = crossbeam_channel::bounded(AUDIO_COMMAND_CAPACITY);
    let out = start(Player::new(synth, sequence, rate), Arc::clone(clock), rx)?;
    Ok((out, tx, which))
}

/// Opens the default output device and plays `player` in its callback, reading `commands` and
/// publishing `clock`.
pub fn start(
    player: Player,
    clock: Arc<PlaybackClock>,
    commands: Receiver<AudioCommand>,
) -> Result<AudioOutput, OutputError> {
    let host = host()?;
    let host_name = format!("{:?}", host.id());
    let device = host
        .default_output_device()
        .ok_or_else(|| OutputError::NoDevice(host_name.clone()))?;
    let device_name = device
        .description()
        .map(|d| d.to_string())
        .unwrap_or_else(|_| "default".into());
    let description = format!("{host_name}: {device_name}");
    let supported = device
        .default_output_config()
        .map_err(|e| OutputError::Stream(description.clone(), e.to_string()))?;
    let channels = usize::from(supported.channels());
    if supported.sample_format() != cpal::SampleFormat::F32 {
        return Err(OutputError::Stream(
            description,
            format!("sample format {} (f32 needed)", supported.sample_format()),
        ));
    }
    let rate = supported.sample_rate();
    if rate != player.rate_hz() {
        return Err(OutputError::Stream(
            description,
            format!("runs at {rate} Hz, the player at {} Hz", player.rate_hz()),
        ));
    }
    let config: cpal::StreamConfig = supported.into();
    let clock_for_errors = Arc::clone(&clock);
    let lost = Arc::new(AtomicBool::new(false));
    let lost_for_errors = Arc::clone(&lost);
    let description_for_errors = description.clone();
    let mut callback = Callback::new(player, clock, commands);
    let stream = device
        .build_output_stream(
            config,
            move |data: &mut [f32], info: &cpal::OutputCallbackInfo| {
                let ts = info.timestamp();
                let latency_ns = ts
                    .playback
                    .checked_duration_since(ts.callback)
                    .map_or(0, |d| d.as_nanos() as u64);
                callback.process(data, channels, latency_ns);
            },
            {
                let clock = Arc::clone(&clock_for_errors);
                move |err: cpal::Error| {
                    if device_gone(err.kind()) {
                        lost_for_errors.store(true, Ordering::Relaxed);
                        DEVICE_LOST_ONCE.store(true, Ordering::Relaxed);
                    }
                    if let Some(message) = on_stream_error(&clock, rate, err.kind()) {
                        eprintln!(
                            "warning: audio device {description_for_errors}: {err}; {message}"
                        );
                    }
                }
            },
            None,
        )
        .map_err(|e| OutputError::Stream(description.clone(), e.to_string()))?;
    stream
        .play()
        .map_err(|e| OutputError::Stream(description.clone(), e.to_string()))?;
    Ok(AudioOutput {
        stream: Some(stream),
        description,
        sample_rate_hz: rate,
        lost,
    })
}

/// What a stream error means for the clock, and the words for the user (`None`: not worth a
/// line, such as a reroute the stream followed by itself).
///
/// A device that is gone (unplugged, its server stopped, its stream invalidated) calls back no
/// more, and the clock, which runs at most a buffer or two past its last publication, would stop
/// the dance with the sound. So the clock is set free to run on from that publication on the
/// monotonic clock (`max_ahead` unlimited, as the wall-clock transport does): the dance plays on
/// silently. An xrun or other hiccup only gets its warning; callbacks go on.
pub fn on_stream_error(
    clock: &PlaybackClock,
    sample_rate_hz: u32,
    kind: cpal::ErrorKind,
) -> Option<&'static str> {
    use cpal::ErrorKind as K;
    match kind {
        K::DeviceChanged => None,
        k if device_gone(k) => {
            clock.configure(sample_rate_hz, u64::MAX);
            Some("the dance goes on with the monotonic clock, without sound")
        }
        _ => Some("playing on"),
    }
}

/// The body of an audio callback: commands in, the clock published, the player rendered. The
/// cpal stream calls it, and so does the engine's paced virtual device (tests, no sound card).
pub struct Callback {
    player: Player,
    clock: Arc<PlaybackClock>,
    commands: Receiver<AudioCommand>,
    smoother: StampSmoother,
}

impl std::fmt::Debug for Callback {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Callback")
            .field("player", &self.player)
            .finish()
    }
}

impl Callback {
    /// A callback playing `player`, publishing `clock` (configured here for the player's rate,
    /// readings running at most 50 ms past a publication).
    pub fn new(
        player: Player,
        clock: Arc<PlaybackClock>,
        commands: Receiver<AudioCommand>,
    ) -> Self {
        let rate = player.rate_hz();
        clock.configure(rate, u64::from(rate) / 20);
        player.publish(&clock, clock.now_ns());
        Self {
            player,
            clock,
            commands,
            smoother: StampSmoother::default(),
        }
    }

    /// The player (for inspection between callbacks).
    pub fn player(&self) -> &Player {
        &self.player
    }

    /// One buffer: applies waiting commands, publishes when its first frame will be heard (now
    /// plus `latency_ns`, smoothed), and renders `data` (`channels` interleaved). Allocates nothing.
    pub fn process(&mut self, data: &mut [f32], channels: usize, latency_ns: u64) {
        let now_ns = self.clock.now_ns();
        while let Ok(cmd) = self.commands.try_recv() {
            match cmd {
                AudioCommand::SetPlaying(p) => self.player.set_playing(p),
                AudioCommand::Seek { time_s, epoch } => self.player.seek(time_s, epoch),
                AudioCommand::Live([s, d1, d2]) => self.player.live_message(s, d1, d2),
                AudioCommand::Volume(v) => self.player.set_volume(v),
                AudioCommand::LoopEnd(end_s) => self.player.set_loop_end(end_s),
                AudioCommand::ArmWrap(wrap) => self.player.arm_wrap(wrap),
            }
        }
        let heard_ns = self.smoother.update(
            now_ns + latency_ns,
            self.player.position_frames(),
            self.player.epoch(),
            self.player.is_playing(),
            self.player.rate_hz(),
        );
        self.player.publish(&self.clock, heard_ns);
        self.player.render_interleaved(data, channels);
    }
}

/// Smooths the instants at which buffers are heard: between two callbacks the song advances by
/// the frames rendered, so the next stamp is predicted from the last, and the measured one only
/// pulls it by [`StampSmoother::GAIN`]. A jump (seek, pause, an xrun: more than
/// [`StampSmoother::RESET_NS`] off) restarts it from the measurement.
#[derive(Clone, Copy, Debug, Default)]
pub struct StampSmoother {
    last: Option<(u64, u64, u64, bool)>,
}

impl StampSmoother {
    /// Share of each measurement's error taken in.
    pub const GAIN: f64 = 0.02;
    /// Error beyond which the smoother starts again, nanoseconds.
    pub const RESET_NS: f64 = 20e6;

    /// The smoothed instant at which `frame` (of `epoch`) is heard, given the measured one.
    pub fn update(
        &mut self,
        measured_ns: u64,
        frame: u64,
        epoch: u64,
        playing: bool,
        rate_hz: u32,
    ) -> u64 {
        let out = match self.last {
            Some((last_ns, last_frame, last_epoch, last_playing))
                if last_epoch == epoch && last_playing && playing && frame >= last_frame =>
            {
                let predicted =
                    last_ns as f64 + (frame - last_frame) as f64 * 1e9 / f64::from(rate_hz.max(1));
                let error = measured_ns as f64 - predicted;
                if error.abs() > Self::RESET_NS {
                    measured_ns
                } else {
                    (predicted + Self::GAIN * error).max(0.0) as u64
                }
            }
            _ => measured_ns,
        };
        self.last = Some((out, frame, epoch, playing));
        out
    }
}

#[cfg(test)]
mod tests;
