//! The real-time engine: a named thread stepping the [`EngineCore`] at a fixed rate (1 kHz),
//! clocked by what the listener hears ([`PlaybackClock`], published by the audio callback; the
//! monotonic clock when there is no audio device). The only module that knows about threads.
//!
//! Touch this to change scheduling, the command set, or the hand-offs. The contract (DESIGN §5):
//!
//! * **Commands in** through a bounded crossbeam channel, read with `try_recv` only; senders
//!   unpark the thread, so a trigger is integrated at once instead of at the next tick.
//! * **Newest pose out** through a triple buffer (a single-slot hand-off: the engine never waits,
//!   the reader takes the latest and may skip some).
//! * **Stats** (steps, late steps, dropped commands, step time) as atomics.
//! * **No allocation and no lock in the loop**: anything that allocates (a performer for a seek, a
//!   new key map) is built by the *service* thread or the caller and handed over boxed; what the
//!   engine lets go of goes back to the service thread to be dropped there.
//!
//! Time: the engine keeps the performed time one step ahead of the clock (`steps = ⌊p·rate⌋ + 1`
//! at song position `p`), two right after a live trigger, so a key is integrated the moment it
//! arrives. A step run more than [`LATE_AFTER_PERIODS`] periods after it fell due counts as late. Seeks and loop
//! wraps change the clock's *epoch*: the engine swaps in a performer prepared at the new time and
//! steps again once the clock shows that epoch, so pose and sound jump together. A loop wraps on
//! the audio side, sample-exactly: the engine arms each pass with an epoch once it holds the
//! performer for the loop's start, and swaps it in when the clock shows that epoch; not armed in
//! time, the sound holds at the loop end rather than play past it.

pub mod core;
pub mod virtual_audio;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::thread::{self, JoinHandle, Thread};
use std::time::Duration;

use crossbeam_channel::{Receiver, Sender, TryRecvError, bounded};
use glam::Vec3;

pub use self::core::{EngineCore, LiveEffect, TriggerId};
use crate::audio::clock::{PlaybackClock, WallTransport};
use crate::audio::output::{AudioCommand, AudioOutput};
use crate::audio::sequence::Sequence;
use crate::choreo::perform::Performer;
use crate::midi::keymap::KeyMap;
use crate::midi::live::LiveMessage;
use crate::midi::out::{MidiFollower, MidiOut};
use crate::physics::wind::Wind;
use crate::pose::Pose;

/// A step is late when it runs more than this many periods after it fell due (2 ms at 1 kHz):
/// the pose is then behind what the listener hears by more than the step grid hides. Measured
/// on the 2-core VM this project runs on, idle, SCHED_FIFO granted: the engine thread still
/// stalls 3–5 ms a few times a minute (the hypervisor holding the vCPU); with a one-period
/// threshold 0.26–0.39 % of steps counted, with two 0–0.12 %.
pub const LATE_AFTER_PERIODS: f64 = 2.0;

/// Capacity of the command channel (a full channel drops the command and counts it).
pub const COMMAND_CAPACITY: usize = 4096;
/// Capacity of the live-message log channel.
pub const LOG_CAPACITY: usize = 8192;
/// Seconds between the service thread's seek checkpoints.
pub const CHECKPOINT_INTERVAL_S: f64 = 2.0;
/// How often the MIDI-out thread looks at the clock (a message goes out at most this late).
pub const MIDI_OUT_PERIOD: Duration = Duration::from_millis(1);

/// What the engine thread can be told.
#[derive(Debug)]
pub enum Command {
    /// A live MIDI message (from [`crate::midi::live`]), stamped on arrival.
    Midi(LiveMessage),
    /// Layer a posture (pool index) at an extent, as `id`.
    Trigger {
        /// Who triggered it (release with the same id).
        id: TriggerId,
        /// Pool index.
        posture: usize,
        /// Extent 0–2.
        extent: f32,
    },
    /// Release what `id` triggered.
    Release(TriggerId),
    /// Start or pause the song.
    SetPlaying(bool),
    /// Output gain (audio only).
    Volume(f32),
    /// Live stiffness and damping scales.
    LiveDynamics(f64, f64),
    /// Wind on the dancer.
    Wind(Wind),
    /// Hold a pose (posing) or dance again (`None`). The box comes back to be dropped.
    HoldPose(Option<Box<Pose>>),
    /// A new key map.
    KeyMap(Box<KeyMap>),
    /// Loop `[a, b)` seconds (the service sends the loop-start performer), or no loop.
    SetLoop(Option<(f64, f64)>),
    /// From the service: a performer at `time_s` for seek `epoch` (a seek: the sound jumps
    /// too), or with no epoch a new dance (edited timeline or model) taking over where the song
    /// is, without a jump: the engine catches it up to the clock.
    Replace {
        /// The performer, already at `time_s`.
        performer: Box<Performer>,
        /// Song time it is at.
        time_s: f64,
        /// The seek's epoch, or `None` for a new dance in place.
        epoch: Option<u64>,
    },
    /// From the service: the performer to swap in when the loop wraps.
    LoopStart(Box<Performer>, f64),
    /// Stop the thread.
    Shutdown,
}

/// What the engine hands the service thread.
enum ServiceRequest {
    Seek(f64),
    Load(Box<Performer>, f64),
    LoopStart(f64),
    DropPerformer(Box<Performer>),
    DropPose(Box<Pose>),
    DropKeyMap(Box<KeyMap>),
    Shutdown,
}

/// Engine counters, readable from any thread.
#[derive(Debug, Default)]
pub struct EngineStats {
    /// Steps taken.
    pub steps: AtomicU64,
    /// Steps run more than [`LATE_AFTER_PERIODS`] periods after they fell due.
    pub late_steps: AtomicU64,
    /// Of the late steps, those run when the engine thread woke more than a period after it
    /// asked to (the thread was not run in time: the machine, not the clock).
    pub late_after_oversleep: AtomicU64,
    /// Of the late steps, those run in time by the thread's own schedule but after the playback
    /// clock ran more than a period ahead of the monotonic clock since its last reading (the audio
    /// side's clock jumping forward, as after an xrun).
    pub late_after_clock_jump: AtomicU64,
    /// Commands or log lines dropped because a channel was full.
    pub dropped: AtomicU64,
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
    /// Dropped commands and log lines.
    pub dropped: u64,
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
            last_step_us: self.last_step_ns.load(Ordering::Relaxed) as f64 / 1e3,
            max_step_us: self.max_step_ns.load(Ordering::Relaxed) as f64 / 1e3,
            time_s: self.time_us.load(Ordering::Relaxed) as f64 / 1e6,
            epoch: self.epoch.load(Ordering::Relaxed),
            realtime: self.realtime.load(Ordering::Relaxed),
            nan_resets: self.nan_resets.load(Ordering::Relaxed),
        }
    }
}

/// One received live message and when the integrator first used it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LogRecord {
    /// When midir delivered it (engine clock seconds).
    pub t_recv_s: f64,
    /// When the step that first integrated it started (same clock).
    pub t_applied_s: f64,
    /// Status, data1, data2.
    pub bytes: [u8; 3],
    /// The posture it triggered (pool index), if any.
    pub posture: Option<usize>,
}

/// The newest pose, as handed to the renderer.
#[derive(Clone, Debug, PartialEq)]
pub struct PoseFrame {
    /// Performed time, seconds.
    pub time_s: f64,
    /// Local rotations and root.
    pub pose: Pose,
    /// World joint positions, metres.
    pub positions: Vec<Vec3>,
}

/// Where the engine's time comes from.
#[derive(Debug)]
pub enum ClockSource {
    /// An audio device plays the song and publishes the clock.
    Audio(AudioOutput),
    /// The paced virtual device ([`virtual_audio`]) plays it, unheard.
    Virtual(virtual_audio::VirtualAudio),
    /// No audio device: the monotonic clock.
    Wall,
}

/// Everything an engine starts with.
pub struct EngineSetup {
    /// The dancer: performer at time 0, model, key map.
    pub core: EngineCore,
    /// The song the audio plays (empty: live only, the clock runs forever).
    pub sequence: Arc<Sequence>,
    /// Step rate, Hz (the performer's own rate).
    pub rate_hz: f64,
}

/// A running engine: the real-time thread, its service thread, and the hand-offs.
pub struct Engine {
    commands: Sender<Command>,
    rt_thread: Thread,
    threads: Vec<JoinHandle<()>>,
    service: Sender<ServiceRequest>,
    clock: Arc<PlaybackClock>,
    stats: Arc<EngineStats>,
    poses: triple_buffer::Output<PoseFrame>,
    log: Receiver<LogRecord>,
    source: ClockSource,
    audio_commands: Option<Sender<AudioCommand>>,
    sequence: Arc<Sequence>,
    /// The MIDI-out thread's live-key channel and stop flag, once attached.
    midi_out: Option<(Sender<[u8; 3]>, Arc<AtomicBool>)>,
}

impl std::fmt::Debug for Engine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Engine")
            .field("source", &self.source)
            .finish()
    }
}

/// The engine that live inputs send to, swapped when the engine restarts (a new model, a sound
/// device back); `None` while there is none.
pub type EngineSlot = Arc<std::sync::Mutex<Option<CommandSender>>>;

/// A sink for [`crate::midi::live::LiveInputs`] that sends each message to the engine in `slot`
/// (see [`CommandSender::live`]), so the inputs outlive an engine restart.
pub fn live_sink(slot: &EngineSlot) -> crate::midi::live::LiveSink {
    let slot = Arc::clone(slot);
    Arc::new(move |m| {
        if let Ok(s) = slot.lock()
            && let Some(s) = s.as_ref()
        {
            s.live(m);
        }
    })
}

/// A clonable way to send commands (for MIDI callbacks): sends and wakes the engine.
#[derive(Clone, Debug)]
pub struct CommandSender {
    sender: Sender<Command>,
    thread: Thread,
    stats: Arc<EngineStats>,
    audio: Option<Sender<AudioCommand>>,
    midi_out: Option<Sender<[u8; 3]>>,
}

impl CommandSender {
    /// Sends `command` without blocking (a full channel drops it and counts it) and wakes the engine.
    pub fn send(&self, command: Command) {
        if self.sender.try_send(command).is_err() {
            self.stats.dropped.fetch_add(1, Ordering::Relaxed);
        }
        self.thread.unpark();
    }

    /// A live message: to the engine, and to the synth (and the MIDI out) so the key is heard.
    pub fn live(&self, message: LiveMessage) {
        if let Some(audio) = &self.audio {
            let _ = audio.try_send(AudioCommand::Live(message.bytes));
        }
        if let Some(out) = &self.midi_out
            && (0x80..0xF0).contains(&message.bytes[0])
        {
            let _ = out.try_send(message.bytes);
        }
        self.send(Command::Midi(message));
    }
}

impl Engine {
    /// Starts the engine. With `audio` (a player on an output device, see
    /// [`crate::audio::output::start`], or on the virtual device, and the sender of its commands)
    /// the clock is the audio's; without, the monotonic clock.
    pub fn start(
        setup: EngineSetup,
        clock: Arc<PlaybackClock>,
        audio: Option<(ClockSource, Sender<AudioCommand>)>,
    ) -> std::io::Result<Engine> {
        let (commands, command_rx) = bounded(COMMAND_CAPACITY);
        let (service, service_rx) = bounded::<ServiceRequest>(COMMAND_CAPACITY);
        let (log_tx, log) = bounded(LOG_CAPACITY);
        let stats = Arc::new(EngineStats::default());
        let n = setup.core.model().skeleton.len();
        let first = PoseFrame {
            time_s: 0.0,
            pose: Pose::rest(n),
            positions: setup.core.performer().positions().to_vec(),
        };
        let (pose_in, poses) = triple_buffer::TripleBuffer::new(&first).split();
        let (source, audio_commands) = match audio {
            Some((out, tx)) => (out, Some(tx)),
            None => (ClockSource::Wall, None),
        };
        let transport = match &audio_commands {
            Some(tx) => Transport::Audio(tx.clone()),
            None => Transport::Wall(WallTransport::new(&clock)),
        };
        let song_end_s = setup.sequence.end_s();
        let template = setup.core.performer().clone();
        let rate_hz = setup.rate_hz;

        let shutdown = Arc::new(AtomicBool::new(false));
        let rt = RtLoop {
            core: setup.core,
            commands: command_rx,
            service: service.clone(),
            clock: Arc::clone(&clock),
            stats: Arc::clone(&stats),
            pose_in,
            log: log_tx,
            transport,
            rate_hz,
            epoch: 0,
            loop_range: None,
            loop_start: None,
            armed: None,
            disarmed: None,
            pending: [None; PENDING_LOGS],
            lead_steps: 1,
            catching_up: false,
            wake_due_ns: 0,
            last_reading: None,
            shutdown: Arc::clone(&shutdown),
        };
        let rt_handle = thread::Builder::new()
            .name("pirouette-engine".into())
            .spawn(move || rt.run())?;
        let rt_thread = rt_handle.thread().clone();
        let sender = CommandSender {
            sender: commands.clone(),
            thread: rt_thread.clone(),
            stats: Arc::clone(&stats),
            audio: None,
            midi_out: None,
        };
        let service_clock = Arc::clone(&clock);
        let service_handle = thread::Builder::new()
            .name("pirouette-engine-service".into())
            .spawn(move || service_loop(template, service_rx, sender, service_clock, song_end_s))?;
        Ok(Engine {
            commands,
            rt_thread,
            threads: vec![rt_handle, service_handle],
            service,
            clock,
            stats,
            poses,
            log,
            source,
            audio_commands,
            sequence: setup.sequence,
            midi_out: None,
        })
    }

    /// Stops sending to the MIDI out (after all notes off), if there is one.
    pub fn detach_midi_out(&mut self) {
        if let Some((_, stop)) = self.midi_out.take() {
            stop.store(true, Ordering::Relaxed);
        }
    }

    /// Sends the song to `out` in step with the clock (see [`MidiFollower`]), and the keys played
    /// live through senders taken from now on, from a thread of its own until the engine stops.
    pub fn attach_midi_out(&mut self, mut out: MidiOut) -> std::io::Result<()> {
        let (keys, keys_rx) = bounded::<[u8; 3]>(COMMAND_CAPACITY);
        let stop = Arc::new(AtomicBool::new(false));
        let (clock, sequence, stop2) = (
            Arc::clone(&self.clock),
            Arc::clone(&self.sequence),
            Arc::clone(&stop),
        );
        let handle = thread::Builder::new()
            .name("pirouette-midi-out".into())
            .spawn(move || {
                let mut follower = MidiFollower::new(sequence);
                while !stop2.load(Ordering::Relaxed) {
                    while let Ok(bytes) = keys_rx.try_recv() {
                        out.send(&bytes);
                    }
                    follower.follow(clock.read(), &mut |b: &[u8]| out.send(b));
                    thread::sleep(MIDI_OUT_PERIOD);
                }
                out.all_notes_off();
                // Give the last messages time to leave: a JACK client sends in its next cycle.
                thread::sleep(Duration::from_millis(30));
                if crate::audio::output::device_lost_once() {
                    // See `AudioOutput`: a JACK client cannot be closed after its server died.
                    std::mem::forget(out);
                }
            })?;
        if let Some((_, old)) = self.midi_out.replace((keys, stop)) {
            old.store(true, Ordering::Relaxed);
        }
        self.threads.push(handle);
        Ok(())
    }

    /// A sender for other threads (MIDI callbacks).
    pub fn sender(&self) -> CommandSender {
        CommandSender {
            sender: self.commands.clone(),
            thread: self.rt_thread.clone(),
            stats: Arc::clone(&self.stats),
            audio: self.audio_commands.clone(),
            midi_out: self.midi_out.as_ref().map(|(keys, _)| keys.clone()),
        }
    }

    /// Sends a command (never blocks; see [`CommandSender::send`]).
    pub fn send(&self, command: Command) {
        self.sender().send(command);
    }

    /// Starts playback.
    pub fn play(&self) {
        self.send(Command::SetPlaying(true));
    }

    /// Pauses playback.
    pub fn pause(&self) {
        self.send(Command::SetPlaying(false));
    }

    /// Jumps pose and sound to `time_s` (prepared off the real-time thread).
    pub fn seek(&self, time_s: f64) {
        let _ = self.service.try_send(ServiceRequest::Seek(time_s.max(0.0)));
    }

    /// Dances `performer` (an edited timeline, new dynamics, a new model's performer at time 0)
    /// from where the song is now, without a jump in the sound. Prepared off the real-time
    /// thread; of several sent quickly, the newest wins.
    pub fn load_performer(&self, performer: Performer) {
        let now_s = self.clock.read().position_s;
        let _ = self
            .service
            .try_send(ServiceRequest::Load(Box::new(performer), now_s));
    }

    /// Loops `[a, b)` seconds, or stops looping.
    pub fn set_loop(&self, range: Option<(f64, f64)>) {
        let range = range.filter(|(a, b)| a.is_finite() && b.is_finite() && *b > *a + 0.01);
        self.send(Command::SetLoop(range));
        if let Some((a, _)) = range {
            let _ = self.service.try_send(ServiceRequest::LoopStart(a.max(0.0)));
        }
    }

    /// The newest pose (never waits for the engine).
    pub fn latest(&mut self) -> &PoseFrame {
        self.poses.read()
    }

    /// The counters.
    pub fn stats(&self) -> StatsSnapshot {
        self.stats.snapshot()
    }

    /// The playback clock.
    pub fn clock(&self) -> &Arc<PlaybackClock> {
        &self.clock
    }

    /// Where the time comes from.
    pub fn source(&self) -> &ClockSource {
        &self.source
    }

    /// The song's length, seconds.
    pub fn song_end_s(&self) -> f64 {
        self.sequence.end_s()
    }

    /// Live messages received, with when they were integrated.
    pub fn log(&self) -> &Receiver<LogRecord> {
        &self.log
    }

    /// Stops both threads and waits for them.
    pub fn stop(mut self) {
        self.shutdown();
    }

    fn shutdown(&mut self) {
        // Silence first: a stream that cannot be closed (see `AudioOutput`) plays on paused.
        if let Some(tx) = &self.audio_commands {
            let _ = tx.try_send(AudioCommand::SetPlaying(false));
        }
        let _ = self.commands.try_send(Command::Shutdown);
        let _ = self.service.try_send(ServiceRequest::Shutdown);
        if let Some((_, stop)) = &self.midi_out {
            stop.store(true, Ordering::Relaxed);
        }
        self.rt_thread.unpark();
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}

impl Drop for Engine {
    fn drop(&mut self) {
        self.shutdown();
    }
}

/// How the engine moves the clock.
enum Transport {
    Audio(Sender<AudioCommand>),
    Wall(WallTransport),
}

impl Transport {
    fn set_playing(&mut self, clock: &PlaybackClock, playing: bool) {
        match self {
            Transport::Audio(tx) => {
                let _ = tx.try_send(AudioCommand::SetPlaying(playing));
            }
            Transport::Wall(w) => w.set_playing(clock, playing),
        }
    }

    fn seek(&mut self, clock: &PlaybackClock, time_s: f64, epoch: u64) {
        match self {
            Transport::Audio(tx) => {
                let _ = tx.try_send(AudioCommand::Seek { time_s, epoch });
            }
            Transport::Wall(w) => w.seek(clock, time_s, epoch),
        }
    }

    fn loop_end(&mut self, clock: &PlaybackClock, end_s: Option<f64>) {
        match self {
            Transport::Audio(tx) => {
                let _ = tx.try_send(AudioCommand::LoopEnd(end_s));
            }
            Transport::Wall(w) => w.set_loop_end(clock, end_s),
        }
    }

    fn arm_wrap(&mut self, wrap: Option<(f64, u64)>) {
        match self {
            Transport::Audio(tx) => {
                let _ = tx.try_send(AudioCommand::ArmWrap(wrap));
            }
            Transport::Wall(w) => w.arm_wrap(wrap),
        }
    }

    /// The wall clock's loop wrap (the audio side wraps by itself).
    fn poll(&mut self, clock: &PlaybackClock) {
        if let Transport::Wall(w) = self {
            w.poll(clock);
        }
    }

    fn volume(&mut self, volume: f32) {
        if let Transport::Audio(tx) = self {
            let _ = tx.try_send(AudioCommand::Volume(volume));
        }
    }
}

const PENDING_LOGS: usize = 64;

struct RtLoop {
    core: EngineCore,
    commands: Receiver<Command>,
    service: Sender<ServiceRequest>,
    clock: Arc<PlaybackClock>,
    stats: Arc<EngineStats>,
    pose_in: triple_buffer::Input<PoseFrame>,
    log: Sender<LogRecord>,
    transport: Transport,
    rate_hz: f64,
    epoch: u64,
    loop_range: Option<(f64, f64)>,
    loop_start: Option<(Box<Performer>, f64)>,
    /// The epoch the transport's next loop wrap will show (armed with `loop_start`'s time).
    armed: Option<u64>,
    /// A wrap disarmed by a loop change that the sound may still have taken: its performer and
    /// epoch, swapped in if the clock shows that epoch.
    disarmed: Option<(Box<Performer>, u64)>,
    pending: [Option<LogRecord>; PENDING_LOGS],
    lead_steps: u64,
    /// A new dance was swapped in: the steps up to the clock are a catch-up, not late.
    catching_up: bool,
    /// When the thread asked to wake (monotonic ns), to tell an oversleep from a clock jump.
    wake_due_ns: u64,
    /// The last clock reading while playing: (epoch, position s, monotonic ns).
    last_reading: Option<(u64, f64, u64)>,
    shutdown: Arc<AtomicBool>,
}

impl RtLoop {
    fn run(mut self) {
        let realtime = raise_priority();
        self.stats.realtime.store(realtime, Ordering::Relaxed);
        self.publish_pose();
        loop {
            if self.shutdown.load(Ordering::Relaxed) {
                return;
            }
            if !self.drain_commands() {
                return;
            }
            let wait_s = self.step_due();
            // Sleep until the next step falls due (or a command wakes us).
            let wait = Duration::from_secs_f64(wait_s.clamp(20e-6, 2e-3));
            self.wake_due_ns = self.clock.now_ns() + wait.as_nanos() as u64;
            thread::park_timeout(wait);
        }
    }

    /// Applies every waiting command; false on shutdown.
    fn drain_commands(&mut self) -> bool {
        loop {
            match self.commands.try_recv() {
                Ok(Command::Shutdown) | Err(TryRecvError::Disconnected) => {
                    self.shutdown.store(true, Ordering::Relaxed);
                    return false;
                }
                Ok(cmd) => self.apply(cmd),
                Err(TryRecvError::Empty) => return true,
            }
        }
    }

    fn apply(&mut self, cmd: Command) {
        match cmd {
            Command::Midi(m) => {
                let effect = self.core.midi(m.bytes);
                let posture = match effect {
                    LiveEffect::Triggered(p) => Some(p),
                    _ => None,
                };
                if matches!(effect, LiveEffect::Triggered(_) | LiveEffect::Released(_)) {
                    self.lead_steps = 2;
                }
                let record = LogRecord {
                    t_recv_s: m.t_recv_s,
                    t_applied_s: f64::NAN,
                    bytes: m.bytes,
                    posture,
                };
                match self.pending.iter_mut().find(|p| p.is_none()) {
                    Some(slot) => *slot = Some(record),
                    None => self.emit(LogRecord {
                        t_applied_s: self.clock.now_s(),
                        ..record
                    }),
                }
            }
            Command::Trigger {
                id,
                posture,
                extent,
            } => {
                self.core.trigger(id, posture, extent);
                self.lead_steps = 2;
            }
            Command::Release(id) => {
                self.core.release(id);
                self.lead_steps = 2;
            }
            Command::SetPlaying(p) => self.transport.set_playing(&self.clock, p),
            Command::Volume(v) => self.transport.volume(v),
            Command::LiveDynamics(k, c) => self.core.set_live_dynamics(k, c),
            Command::Wind(w) => self.core.set_wind(w),
            Command::HoldPose(pose) => {
                self.core.hold_pose(pose.as_deref());
                if let Some(p) = pose {
                    let _ = self.service.try_send(ServiceRequest::DropPose(p));
                }
            }
            Command::KeyMap(k) => {
                let old = self.core.replace_keymap(k);
                let _ = self.service.try_send(ServiceRequest::DropKeyMap(old));
            }
            Command::SetLoop(range) => {
                let same_start = matches!((self.loop_range, range),
                    (Some((a0, _)), Some((a1, _))) if (a0 - a1).abs() < 1e-9);
                self.loop_range = range;
                self.transport
                    .loop_end(&self.clock, range.map(|(_, end_s)| end_s));
                if !same_start {
                    self.transport.arm_wrap(None);
                    if let Some((p, _)) = self.loop_start.take() {
                        match self.armed.take() {
                            Some(epoch) => {
                                if let Some((old, _)) = self.disarmed.replace((p, epoch)) {
                                    let _ =
                                        self.service.try_send(ServiceRequest::DropPerformer(old));
                                }
                            }
                            None => {
                                let _ = self.service.try_send(ServiceRequest::DropPerformer(p));
                            }
                        }
                    }
                }
            }
            Command::Replace {
                performer,
                time_s,
                epoch,
            } => {
                let old = self.core.replace_performer(performer);
                let _ = self.service.try_send(ServiceRequest::DropPerformer(old));
                match epoch {
                    Some(epoch) => {
                        self.epoch = epoch;
                        self.transport.seek(&self.clock, time_s, epoch);
                        self.stats.epoch.store(epoch, Ordering::Relaxed);
                    }
                    None => {
                        // A new dance: the loop start must be prepared from it (the armed wrap
                        // keeps the old one until it arrives), and the steps that catch it up
                        // to the clock are not late.
                        self.catching_up = true;
                        if let Some((a, _)) = self.loop_range {
                            let _ = self.service.try_send(ServiceRequest::LoopStart(a));
                        }
                    }
                }
                self.publish_pose();
            }
            Command::LoopStart(p, a) => {
                if self.loop_range.is_some_and(|(la, _)| (la - a).abs() < 1e-9) {
                    let start_s = p.time_s();
                    if let Some((old, _)) = self.loop_start.replace((p, a)) {
                        let _ = self.service.try_send(ServiceRequest::DropPerformer(old));
                    }
                    if self.armed.is_none() {
                        let epoch = self.clock.next_epoch();
                        self.armed = Some(epoch);
                        self.transport.arm_wrap(Some((start_s, epoch)));
                    }
                } else {
                    let _ = self.service.try_send(ServiceRequest::DropPerformer(p));
                }
            }
            Command::Shutdown => {}
        }
    }

    fn emit(&self, record: LogRecord) {
        if self.log.try_send(record).is_err() {
            self.stats.dropped.fetch_add(1, Ordering::Relaxed);
        }
    }

    /// Runs the steps that are due; returns seconds until the next one is.
    fn step_due(&mut self) -> f64 {
        let period = 1.0 / self.rate_hz;
        self.transport.poll(&self.clock);
        let now_ns = self.clock.now_ns();
        let reading = self.clock.read_at(now_ns);
        if reading.epoch != self.epoch && !self.follow_wrap(reading.epoch) {
            return 50e-6; // the audio has not jumped yet
        }
        let position = reading.position_s;
        // Why steps would be late now: the thread woke late, or the clock ran ahead of time.
        let overslept = now_ns.saturating_sub(self.wake_due_ns) as f64 * 1e-9 > period;
        let clock_jumped = self.last_reading.is_some_and(|(epoch, p, t)| {
            epoch == reading.epoch
                && (position - p) - now_ns.saturating_sub(t) as f64 * 1e-9 > period
        });
        self.last_reading = reading.playing.then_some((reading.epoch, position, now_ns));
        let steps_done = (self.core.time_s() * self.rate_hz).round() as i64;
        let goal = (position * self.rate_hz).floor() as i64 + self.lead_steps as i64;
        let mut stepped = false;
        let mut k = steps_done;
        while k < goal {
            let started_ns = self.clock.now_ns();
            let t_step_s = started_ns as f64 * 1e-9;
            for slot in &mut self.pending {
                if let Some(mut r) = slot.take() {
                    r.t_applied_s = t_step_s;
                    if self.log.try_send(r).is_err() {
                        self.stats.dropped.fetch_add(1, Ordering::Relaxed);
                    }
                }
            }
            // Due when the clock reached the step's start (one step of lead): late if more than
            // LATE_AFTER_PERIODS after that.
            let due_s = (k + 1 - self.lead_steps as i64) as f64 * period;
            if position - due_s > LATE_AFTER_PERIODS * period && !self.catching_up {
                self.stats.late_steps.fetch_add(1, Ordering::Relaxed);
                if overslept {
                    self.stats
                        .late_after_oversleep
                        .fetch_add(1, Ordering::Relaxed);
                } else if clock_jumped {
                    self.stats
                        .late_after_clock_jump
                        .fetch_add(1, Ordering::Relaxed);
                }
            }
            self.core.step();
            let took = self.clock.now_ns().saturating_sub(started_ns);
            self.stats.last_step_ns.store(took, Ordering::Relaxed);
            self.stats.max_step_ns.fetch_max(took, Ordering::Relaxed);
            self.stats.steps.fetch_add(1, Ordering::Relaxed);
            let resets = self.core.performer().body().elastic.stats().nan_resets;
            self.stats.nan_resets.store(resets, Ordering::Relaxed);
            k += 1;
            stepped = true;
        }
        self.catching_up = false;
        if stepped {
            self.lead_steps = 1;
            self.stats
                .time_us
                .store((self.core.time_s() * 1e6).round() as u64, Ordering::Relaxed);
            self.publish_pose();
        }
        if !reading.playing {
            return 1e-3;
        }
        // The next step falls due when the position reaches (k + 1 − lead)·period.
        let next_due_s = (k + 1 - self.lead_steps as i64) as f64 * period;
        next_due_s - position
    }

    /// The sound wrapped the loop as `epoch` (armed, or armed and then disarmed too late): the
    /// performer prepared for the loop's start takes over. False for any other epoch (a seek the
    /// audio has not taken yet).
    fn follow_wrap(&mut self, epoch: u64) -> bool {
        let performer = if self.armed == Some(epoch) {
            self.armed = None;
            let Some((p, a)) = self.loop_start.take() else {
                return false;
            };
            let _ = self.service.try_send(ServiceRequest::LoopStart(a));
            p
        } else if let Some((p, _)) = self.disarmed.take_if(|(_, e)| *e == epoch) {
            p
        } else {
            return false;
        };
        let old = self.core.replace_performer(performer);
        let _ = self.service.try_send(ServiceRequest::DropPerformer(old));
        self.epoch = epoch;
        self.stats.epoch.store(epoch, Ordering::Relaxed);
        // The clock shows a wrap inside a buffer at the next buffer: the steps up to it are a
        // catch-up.
        self.catching_up = true;
        self.publish_pose();
        true
    }

    fn publish_pose(&mut self) {
        let frame = self.pose_in.input_buffer_mut();
        frame.time_s = self.core.time_s();
        self.core.write_pose(&mut frame.pose);
        frame
            .positions
            .copy_from_slice(self.core.performer().positions());
        self.pose_in.publish();
    }
}

/// Asks for real-time scheduling for the calling thread (SCHED_FIFO, as audio threads get; it
/// sleeps between steps, so it cannot starve the machine), else for the highest normal priority.
/// Returns whether real-time scheduling was granted (it needs the privilege: root, rtkit limits).
/// The engine thread calls it; it is public for threads that measure beside it (the soak bench).
pub fn raise_priority() -> bool {
    use thread_priority::{ThreadPriority, set_current_thread_priority};
    #[cfg(target_os = "linux")]
    {
        use thread_priority::unix::{
            RealtimeThreadSchedulePolicy, ThreadSchedulePolicy, set_thread_priority_and_policy,
            thread_native_id,
        };
        if let Ok(value) = 50u8.try_into()
            && set_thread_priority_and_policy(
                thread_native_id(),
                ThreadPriority::Crossplatform(value),
                ThreadSchedulePolicy::Realtime(RealtimeThreadSchedulePolicy::Fifo),
            )
            .is_ok()
        {
            return true;
        }
    }
    let _ = set_current_thread_priority(ThreadPriority::Max);
    false
}

/// The service thread: seek checkpoints of the timeline, performers prepared for seeks and loop
/// starts, and dropping what the real-time thread lets go of.
fn service_loop(
    template: Performer,
    requests: Receiver<ServiceRequest>,
    engine: CommandSender,
    clock: Arc<PlaybackClock>,
    song_end_s: f64,
) {
    let mut checkpoints = vec![template.clone()];
    let mut builder = template;
    let build_until = song_end_s + CHECKPOINT_INTERVAL_S;
    let prepare = |checkpoints: &[Performer], t: f64| -> Box<Performer> {
        let i = checkpoints
            .partition_point(|p| p.time_s() <= t + 1e-9)
            .max(1)
            - 1;
        let mut p = Box::new(checkpoints[i].clone());
        p.step_to(t);
        p
    };
    loop {
        let request = if builder.time_s() < build_until {
            match requests.try_recv() {
                Ok(r) => Some(r),
                Err(TryRecvError::Empty) => {
                    builder.step_to(builder.time_s() + CHECKPOINT_INTERVAL_S);
                    checkpoints.push(builder.clone());
                    None
                }
                Err(TryRecvError::Disconnected) => return,
            }
        } else {
            match requests.recv() {
                Ok(r) => Some(r),
                Err(_) => return,
            }
        };
        match request {
            None => {}
            Some(ServiceRequest::Seek(t)) => {
                let performer = prepare(&checkpoints, t);
                let epoch = clock.next_epoch();
                let time_s = performer.time_s();
                engine.send(Command::Replace {
                    performer,
                    time_s,
                    epoch: Some(epoch),
                });
            }
            Some(ServiceRequest::Load(mut fresh, mut resume_s)) => {
                // Edits come in bursts (a slider dragged): only the newest counts.
                let mut later = Vec::new();
                while let Ok(r) = requests.try_recv() {
                    match r {
                        ServiceRequest::Load(p, t) => {
                            fresh = p;
                            resume_s = t;
                        }
                        other => later.push(other),
                    }
                }
                fresh.rewind();
                checkpoints.clear();
                checkpoints.push((*fresh).clone());
                builder = *fresh;
                // Where the song is now (it went on while this was prepared).
                let now_s = clock.read().position_s.max(resume_s);
                let performer = prepare(&checkpoints, now_s);
                let time_s = performer.time_s();
                engine.send(Command::Replace {
                    performer,
                    time_s,
                    epoch: None,
                });
                for r in later {
                    match r {
                        ServiceRequest::Seek(t) => {
                            let performer = prepare(&checkpoints, t);
                            let time_s = performer.time_s();
                            engine.send(Command::Replace {
                                performer,
                                time_s,
                                epoch: Some(clock.next_epoch()),
                            });
                        }
                        ServiceRequest::LoopStart(a) => {
                            let performer = prepare(&checkpoints, a);
                            engine.send(Command::LoopStart(performer, a));
                        }
                        ServiceRequest::Shutdown => return,
                        _ => {}
                    }
                }
            }
            Some(ServiceRequest::LoopStart(a)) => {
                let performer = prepare(&checkpoints, a);
                engine.send(Command::LoopStart(performer, a));
            }
            Some(ServiceRequest::DropPerformer(p)) => drop(p),
            Some(ServiceRequest::DropPose(p)) => drop(p),
            Some(ServiceRequest::DropKeyMap(k)) => drop(k),
            Some(ServiceRequest::Shutdown) => return,
        }
    }
}
