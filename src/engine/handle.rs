//! The engine's handle ([`Engine`]): what the studio, the CLI and the benches hold. Starting it
//! wires the channels and spawns the real-time and service threads; its methods send commands and
//! requests without ever waiting, and read the newest pose, the counters and the log. Touch this
//! to change what callers can ask of a running engine.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::{self, JoinHandle, Thread};

use crossbeam_channel::{Receiver, Sender, bounded};

use super::command::{COMMAND_CAPACITY, Command, CommandSender};
use super::core::EngineCore;
use super::graveyard::{GraveSlots, Graves, graveyard};
use super::midi_out;
use super::realtime::{Follow, LOG_CAPACITY, LogRecord, PoseFrame, RealtimeLoop, Transport};
use super::service::{REQUEST_CAPACITY, Service, ServiceRequest};
use super::source::ClockSource;
use super::stats::{EngineStats, StatsSnapshot};
use crate::audio::clock::{PlaybackClock, WallTransport};
use crate::audio::output::AudioCommand;
use crate::audio::sequence::Sequence;
use crate::choreo::live_steps::LiveSteps;
use crate::choreo::perform::Performer;
use crate::midi::out::MidiOut;
use crate::pose::Pose;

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
    /// The sender [`Engine::send`] uses and [`Engine::sender`] hands out copies of.
    sender: CommandSender,
    /// The service's queue (`None` once stopping: the service ends when no sender is left).
    requests: Option<Sender<ServiceRequest>>,
    clock: Arc<PlaybackClock>,
    stats: Arc<EngineStats>,
    poses: triple_buffer::Output<PoseFrame>,
    log: Receiver<LogRecord>,
    source: ClockSource,
    audio_commands: Option<Sender<AudioCommand>>,
    sequence: Arc<Sequence>,
    /// The MIDI-out thread's live-key channel and stop flag, once attached.
    midi_out: Option<(Sender<[u8; 3]>, Arc<AtomicBool>)>,
    /// Tells the real-time thread to end.
    shutdown: Arc<AtomicBool>,
    /// The real-time thread, which hands back what it owned when it ends (to be freed here).
    realtime: Option<JoinHandle<RealtimeLoop>>,
    /// The service and MIDI-out threads.
    threads: Vec<JoinHandle<()>>,
}

impl std::fmt::Debug for Engine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Engine")
            .field("source", &self.source)
            .finish()
    }
}

/// An engine's parts before any thread runs them: the handle, and what the real-time and service
/// threads (or a test, see [`super::ManualEngine`]) run.
pub(super) struct Parts {
    pub(super) engine: Engine,
    pub(super) realtime: RealtimeLoop,
    pub(super) service: Service,
}

/// The channels and counters of an engine whose real-time loop has no thread yet: what the
/// handle and the service are made of once it has one.
struct Wiring {
    commands: Sender<Command>,
    requests: Sender<ServiceRequest>,
    service_requests: Receiver<ServiceRequest>,
    graves: Graves,
    slots: Arc<GraveSlots>,
    stats: Arc<EngineStats>,
    poses: triple_buffer::Output<PoseFrame>,
    log: Receiver<LogRecord>,
    source: ClockSource,
    audio_commands: Option<Sender<AudioCommand>>,
    clock: Arc<PlaybackClock>,
    sequence: Arc<Sequence>,
    template: Performer,
    shutdown: Arc<AtomicBool>,
}

/// The parts of an engine for `setup` on `clock` (and `audio`, see [`Engine::start`]), its
/// real-time loop run by `thread` (the one senders wake).
pub(super) fn parts(
    setup: EngineSetup,
    clock: Arc<PlaybackClock>,
    audio: Option<(ClockSource, Sender<AudioCommand>)>,
    thread: Thread,
) -> Parts {
    let (realtime, wiring) = Wiring::new(setup, clock, audio);
    let (engine, service) = wiring.finish(thread);
    Parts {
        engine,
        realtime,
        service,
    }
}

impl Wiring {
    /// The channels and the real-time loop for `setup` on `clock` (and `audio`).
    fn new(
        setup: EngineSetup,
        clock: Arc<PlaybackClock>,
        audio: Option<(ClockSource, Sender<AudioCommand>)>,
    ) -> (RealtimeLoop, Self) {
        let (commands, command_rx) = bounded(COMMAND_CAPACITY);
        let (requests, service_requests) = bounded(REQUEST_CAPACITY);
        let (log_tx, log) = bounded(LOG_CAPACITY);
        let stats = Arc::new(EngineStats::default());
        let slots = Arc::new(GraveSlots::new());
        let (buried, graves) = graveyard(&slots, &stats);
        let n = setup.core.model().skeleton.len();
        let first = PoseFrame {
            time_s: 0.0,
            pose: Pose::rest(n),
            positions: setup.core.performer().positions().to_vec(),
            controls: setup.core.live_controls(),
        };
        let (pose_in, poses) = triple_buffer::TripleBuffer::new(&first).split();
        let (source, audio_commands) = match audio {
            Some((out, tx)) => (out, Some(tx)),
            None => (ClockSource::Wall, None),
        };
        let transport = match &audio_commands {
            Some(tx) => Transport::Audio {
                commands: tx.clone(),
                stats: Arc::clone(&stats),
            },
            None => Transport::Wall(WallTransport::new(&clock)),
        };
        let template = setup.core.performer().clone();
        let shutdown = Arc::new(AtomicBool::new(false));
        let realtime = RealtimeLoop {
            core: setup.core,
            commands: command_rx,
            requests: requests.clone(),
            graveyard: buried,
            clock: Arc::clone(&clock),
            stats: Arc::clone(&stats),
            pose_in,
            log: log_tx,
            transport,
            rate_hz: setup.rate_hz,
            shutdown: Arc::clone(&shutdown),
            follow: Follow::new(),
        };
        let wiring = Self {
            commands,
            requests,
            service_requests,
            graves,
            slots,
            stats,
            poses,
            log,
            source,
            audio_commands,
            clock,
            sequence: setup.sequence,
            template,
            shutdown,
        };
        (realtime, wiring)
    }

    /// The handle and the service, with senders that wake `thread`.
    fn finish(self, thread: Thread) -> (Engine, Service) {
        let sender = CommandSender::new(
            self.commands.clone(),
            thread.clone(),
            Arc::clone(&self.stats),
            Arc::clone(&self.slots),
            self.audio_commands.clone(),
        );
        let service_sender = CommandSender::new(
            self.commands,
            thread,
            Arc::clone(&self.stats),
            self.slots,
            None,
        );
        let service = Service::new(
            self.template,
            self.service_requests,
            self.graves,
            service_sender,
            Arc::clone(&self.clock),
            self.sequence.end_s(),
            Arc::clone(&self.shutdown),
        );
        let engine = Engine {
            sender,
            requests: Some(self.requests),
            clock: self.clock,
            stats: self.stats,
            poses: self.poses,
            log: self.log,
            source: self.source,
            audio_commands: self.audio_commands,
            sequence: self.sequence,
            midi_out: None,
            shutdown: self.shutdown,
            realtime: None,
            threads: Vec::new(),
        };
        (engine, service)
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
        let (mut realtime, wiring) = Wiring::new(setup, clock, audio);
        let rt_handle = thread::Builder::new()
            .name("pirouette-engine".into())
            .spawn(move || {
                realtime.run();
                realtime
            })?;
        let (mut engine, mut service) = wiring.finish(rt_handle.thread().clone());
        engine.realtime = Some(rt_handle);
        let service_handle = thread::Builder::new()
            .name("pirouette-engine-service".into())
            .spawn(move || service.run())?;
        engine.threads.push(service_handle);
        Ok(engine)
    }

    /// Stops sending to the MIDI out (after all notes off), if there is one.
    pub fn detach_midi_out(&mut self) {
        if let Some((_, stop)) = self.midi_out.take() {
            stop.store(true, Ordering::Relaxed);
        }
        self.sender.set_midi_out(None);
    }

    /// Sends the song to `out` in step with the clock (see [`crate::midi::out::MidiFollower`]),
    /// and the keys played live through senders taken from now on, from a thread of its own
    /// until the engine stops.
    pub fn attach_midi_out(&mut self, out: MidiOut) -> std::io::Result<()> {
        let (keys, keys_rx) = bounded::<[u8; 3]>(COMMAND_CAPACITY);
        let stop = Arc::new(AtomicBool::new(false));
        let handle = midi_out::spawn(
            out,
            Arc::clone(&self.clock),
            Arc::clone(&self.sequence),
            keys_rx,
            Arc::clone(&stop),
        )?;
        self.sender.set_midi_out(Some(keys.clone()));
        if let Some((_, old)) = self.midi_out.replace((keys, stop)) {
            old.store(true, Ordering::Relaxed);
        }
        self.threads.push(handle);
        Ok(())
    }

    /// A sender for other threads (MIDI callbacks).
    pub fn sender(&self) -> CommandSender {
        self.sender.clone()
    }

    /// Sends a command (never blocks; see [`CommandSender::send`]).
    pub fn send(&self, command: Command) {
        self.sender.send(command);
    }

    /// Asks the service for `request` (a full queue drops it and counts it).
    fn request(&self, request: ServiceRequest) {
        let sent = self
            .requests
            .as_ref()
            .is_some_and(|r| r.try_send(request).is_ok());
        if !sent {
            self.stats.count_dropped_request();
        }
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
        self.request(ServiceRequest::Seek(time_s.max(0.0)));
    }

    /// Dances `performer` (an edited timeline, new dynamics, a new model's performer at time 0)
    /// from where the song is now, without a jump in the sound. Prepared off the real-time
    /// thread; of several sent quickly, the newest wins.
    pub fn load_performer(&self, performer: Performer) {
        let now_s = self.clock.read().position_s;
        self.request(ServiceRequest::Load(Box::new(performer), now_s));
    }

    /// Lets step keys step: `live` holds the dance's steps, which the service adds each pressed
    /// step to, sending the engine the new floor plan. The performer must stand on its feet
    /// ([`Performer::stand_on_feet`]); a new dance ([`Engine::load_performer`]) ends it.
    pub fn set_live_steps(&self, live: LiveSteps) {
        self.request(ServiceRequest::LiveSteps(Box::new(live)));
    }

    /// Loops `[a, b)` seconds, or stops looping.
    pub fn set_loop(&self, range: Option<(f64, f64)>) {
        let range = range.filter(|(a, b)| a.is_finite() && b.is_finite() && *b > *a + 0.01);
        self.send(Command::SetLoop(range));
        if let Some((a, _)) = range {
            self.request(ServiceRequest::LoopStart(a.max(0.0)));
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

    /// Stops every thread and waits for them.
    pub fn stop(mut self) {
        self.shutdown();
    }

    fn shutdown(&mut self) {
        // Silence first: a stream that cannot be closed (see `AudioOutput`) plays on paused.
        if let Some(tx) = &self.audio_commands {
            let _ = tx.try_send(AudioCommand::SetPlaying(false));
        }
        if let Some((_, stop)) = &self.midi_out {
            stop.store(true, Ordering::Relaxed);
        }
        self.shutdown.store(true, Ordering::Relaxed);
        if let Some(realtime) = self.realtime.take() {
            realtime.thread().unpark();
            // What the real-time thread owned (the performers, its ends of the channels) is
            // freed here, not on it.
            drop(realtime.join());
        }
        // With the real-time loop gone, the service's last request sender is this one.
        self.requests = None;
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
