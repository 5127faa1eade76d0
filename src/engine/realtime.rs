//! The real-time loop: what the engine thread does between two sleeps. It applies every waiting
//! [`Command`], runs the steps that are due by the playback clock, publishes the newest pose and
//! sleeps until the next step falls due (or a sender wakes it). Touch this to change scheduling,
//! what a command does on the real-time side, or how seeks and loop wraps are followed.
//!
//! Nothing here allocates, frees, locks or waits: commands come through a bounded channel read
//! with `try_recv`, boxes it lets go of go to the graveyard (freed by the service thread), and a
//! request the service's queue has no room for is counted, as is a step run late.
//!
//! Time: the engine keeps the performed time one step ahead of the clock (`steps = ⌊p·rate⌋ + 1`
//! at song position `p`), two right after a live trigger, so a key is integrated the moment it
//! arrives. Seeks and loop wraps change the clock's *epoch*: the engine swaps in a performer
//! prepared at the new time and steps again once the clock shows that epoch, so pose and sound
//! jump together. A loop wraps on the audio side, sample-exactly: the engine arms each pass with
//! an epoch once it holds the performer for the loop's start, and swaps it in when the clock
//! shows that epoch; not armed in time, the sound holds at the loop end rather than play past it.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread;
use std::time::Duration;

use crossbeam_channel::{Receiver, Sender, TryRecvError};
use glam::Vec3;

use super::command::Command;
use super::controls::LiveControls;
use super::core::{EngineCore, LiveEffect};
use super::graveyard::LivePlan;
use super::graveyard::{Graveyard, Retired};
use super::service::ServiceRequest;
use super::stats::EngineStats;
use crate::audio::clock::{PlaybackClock, WallTransport};
use crate::audio::output::AudioCommand;
use crate::choreo::perform::Performer;
use crate::pose::Pose;

/// A step is late when it runs more than this many periods after it fell due (2 ms at 1 kHz):
/// the pose is then behind what the listener hears by more than the step grid hides. One period
/// would count the few-millisecond stalls a virtual machine's scheduler gives any thread now and
/// then; see `docs/performance.md` for the late-step analysis.
pub const LATE_AFTER_PERIODS: f64 = 2.0;

/// Capacity of the live-message log channel.
pub const LOG_CAPACITY: usize = 8192;

/// Live messages waiting for the step that first integrates them (a full list logs the newest
/// at once, with the time it was applied rather than stepped).
const PENDING_LOGS: usize = 64;

/// One received live message and when the integrator first used it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LogRecord {
    /// When midir delivered it (engine clock seconds).
    pub t_recv_s: f64,
    /// When the step that first integrated it started (same clock).
    pub t_applied_s: f64,
    /// Where in the song that step was, seconds (the dance's time: a take is placed by it).
    pub song_s: f64,
    /// Status, data1, data2.
    pub bytes: [u8; 3],
    /// The posture it triggered (pool index), if any.
    pub posture: Option<usize>,
}

/// The newest pose, as handed to the renderer, with the live controls it was stepped under.
#[derive(Clone, Debug, PartialEq)]
pub struct PoseFrame {
    /// Performed time, seconds.
    pub time_s: f64,
    /// Local rotations and root.
    pub pose: Pose,
    /// World joint positions, metres.
    pub positions: Vec<Vec3>,
    /// The stiffness and damping scales and the wind in effect, and who set each (the studio's
    /// physics panel shows them).
    pub controls: LiveControls,
}

/// How the engine moves the clock: through the audio callback's commands, or, with no audio
/// device, by moving the wall-clock transport itself.
pub(super) enum Transport {
    /// The audio callback plays the song and publishes the clock.
    Audio {
        /// Its command channel.
        commands: Sender<AudioCommand>,
        /// Where a command it had no room for is counted.
        stats: Arc<EngineStats>,
    },
    /// The monotonic clock.
    Wall(WallTransport),
}

impl Transport {
    /// Sends `command` to the audio callback (a full channel drops it and counts it).
    fn send(commands: &Sender<AudioCommand>, stats: &EngineStats, command: AudioCommand) {
        if commands.try_send(command).is_err() {
            stats.count_dropped();
        }
    }

    fn set_playing(&mut self, clock: &PlaybackClock, playing: bool) {
        match self {
            Transport::Audio { commands, stats } => {
                Self::send(commands, stats, AudioCommand::SetPlaying(playing));
            }
            Transport::Wall(w) => w.set_playing(clock, playing),
        }
    }

    fn seek(&mut self, clock: &PlaybackClock, time_s: f64, epoch: u64) {
        match self {
            Transport::Audio { commands, stats } => {
                Self::send(commands, stats, AudioCommand::Seek { time_s, epoch });
            }
            Transport::Wall(w) => w.seek(clock, time_s, epoch),
        }
    }

    fn loop_end(&mut self, clock: &PlaybackClock, end_s: Option<f64>) {
        match self {
            Transport::Audio { commands, stats } => {
                Self::send(commands, stats, AudioCommand::LoopEnd(end_s));
            }
            Transport::Wall(w) => w.set_loop_end(clock, end_s),
        }
    }

    fn arm_wrap(&mut self, wrap: Option<(f64, u64)>) {
        match self {
            Transport::Audio { commands, stats } => {
                Self::send(commands, stats, AudioCommand::ArmWrap(wrap));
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
        if let Transport::Audio { commands, stats } = self {
            Self::send(commands, stats, AudioCommand::Volume(volume));
        }
    }
}

/// Everything the engine thread owns, and its loop.
pub(super) struct RealtimeLoop {
    pub(super) core: EngineCore,
    pub(super) commands: Receiver<Command>,
    pub(super) requests: Sender<ServiceRequest>,
    pub(super) graveyard: Graveyard,
    pub(super) clock: Arc<PlaybackClock>,
    pub(super) stats: Arc<EngineStats>,
    pub(super) pose_in: triple_buffer::Input<PoseFrame>,
    pub(super) log: Sender<LogRecord>,
    pub(super) transport: Transport,
    pub(super) rate_hz: f64,
    pub(super) shutdown: Arc<AtomicBool>,
    pub(super) follow: Follow,
}

/// Where the loop is in the clock's epochs and the loop's passes, and what it is waiting for.
pub(super) struct Follow {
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
    /// A controller or setting changed the live controls: publish them even with no step due
    /// (paused).
    controls_changed: bool,
    /// When the thread asked to wake (monotonic ns), to tell an oversleep from a clock jump.
    wake_due_ns: u64,
    /// The last clock reading while playing: (epoch, position s, monotonic ns).
    last_reading: Option<(u64, f64, u64)>,
}

impl Follow {
    /// At epoch 0, one step of lead, nothing armed.
    pub(super) fn new() -> Self {
        Self {
            epoch: 0,
            loop_range: None,
            loop_start: None,
            armed: None,
            disarmed: None,
            pending: [None; PENDING_LOGS],
            lead_steps: 1,
            catching_up: false,
            controls_changed: false,
            wake_due_ns: 0,
            last_reading: None,
        }
    }
}

impl RealtimeLoop {
    /// The thread's body: raises its priority, then ticks and sleeps until shut down.
    pub(super) fn run(&mut self) {
        let realtime = raise_priority();
        self.stats.realtime.store(realtime, Ordering::Relaxed);
        self.publish_pose();
        while let Some(wait_s) = self.tick() {
            // Sleep until the next step falls due (or a command wakes us).
            let wait = Duration::from_secs_f64(wait_s.clamp(20e-6, 2e-3));
            self.follow.wake_due_ns = self.clock.now_ns() + wait.as_nanos() as u64;
            thread::park_timeout(wait);
        }
    }

    /// One round: every waiting command applied, the steps that are due run. Seconds until the
    /// next step falls due; `None` once shut down.
    pub(super) fn tick(&mut self) -> Option<f64> {
        if self.shutdown.load(Ordering::Relaxed) || !self.drain_commands() {
            return None;
        }
        Some(self.step_due())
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

    /// Asks the service for the performer at the loop's start `a` (counted if its queue is full).
    fn request_loop_start(&self, a: f64) {
        if self
            .requests
            .try_send(ServiceRequest::LoopStart(a))
            .is_err()
        {
            self.stats.count_dropped_request();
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
                if let LiveEffect::Step(step) = effect {
                    let press_s = self.core.time_s();
                    if self
                        .requests
                        .try_send(ServiceRequest::Step { step, press_s })
                        .is_err()
                    {
                        self.stats.count_dropped_request();
                    }
                }
                match effect {
                    LiveEffect::Triggered(_) | LiveEffect::Released(_) => {
                        self.follow.lead_steps = 2;
                    }
                    LiveEffect::Control => self.follow.controls_changed = true,
                    LiveEffect::None | LiveEffect::Step(_) => {}
                }
                let record = LogRecord {
                    t_recv_s: m.t_recv_s,
                    t_applied_s: f64::NAN,
                    song_s: f64::NAN,
                    bytes: m.bytes,
                    posture,
                };
                match self.follow.pending.iter_mut().find(|p| p.is_none()) {
                    Some(slot) => *slot = Some(record),
                    None => self.emit(LogRecord {
                        t_applied_s: self.clock.now_s(),
                        song_s: self.core.time_s(),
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
                self.follow.lead_steps = 2;
            }
            Command::Release(id) => {
                self.core.release(id);
                self.follow.lead_steps = 2;
            }
            Command::SetPlaying(p) => self.transport.set_playing(&self.clock, p),
            Command::Volume(v) => self.transport.volume(v),
            Command::LiveStiffness(k) => {
                self.core.set_live_stiffness(k);
                self.follow.controls_changed = true;
            }
            Command::LiveDamping(c) => {
                self.core.set_live_damping(c);
                self.follow.controls_changed = true;
            }
            Command::Wind(w) => {
                self.core.set_wind(w);
                self.follow.controls_changed = true;
            }
            Command::HoldPose(pose) => {
                self.core.hold_pose(pose.as_deref());
                if let Some(p) = pose {
                    self.graveyard.bury(Retired::Pose(p));
                }
            }
            Command::KeyMap(k) => {
                let old = self.core.replace_keymap(k);
                self.graveyard.bury(Retired::KeyMap(old));
            }
            Command::FloorPlan(mut live) => {
                let LivePlan { plan, cursor } = &mut *live;
                self.core.swap_floor_plan(plan, cursor);
                self.graveyard.bury(Retired::FloorPlan(live));
            }
            Command::SetLoop(range) => self.set_loop(range),
            Command::Replace {
                performer,
                time_s,
                epoch,
            } => {
                let old = self.core.replace_performer(performer);
                self.graveyard.bury(Retired::Performer(old));
                match epoch {
                    Some(epoch) => {
                        self.follow.epoch = epoch;
                        self.transport.seek(&self.clock, time_s, epoch);
                        self.stats.epoch.store(epoch, Ordering::Relaxed);
                    }
                    None => {
                        // A new dance: the loop start must be prepared from it (the armed wrap
                        // keeps the old one until it arrives), and the steps that catch it up
                        // to the clock are not late.
                        self.follow.catching_up = true;
                        if let Some((a, _)) = self.follow.loop_range {
                            self.request_loop_start(a);
                        }
                    }
                }
                self.publish_pose();
            }
            Command::LoopStart(p, a) => {
                let follow = &mut self.follow;
                if follow
                    .loop_range
                    .is_some_and(|(la, _)| (la - a).abs() < 1e-9)
                {
                    let start_s = p.time_s();
                    if let Some((old, _)) = follow.loop_start.replace((p, a)) {
                        self.graveyard.bury(Retired::Performer(old));
                    }
                    if follow.armed.is_none() {
                        let epoch = self.clock.next_epoch();
                        follow.armed = Some(epoch);
                        self.transport.arm_wrap(Some((start_s, epoch)));
                    }
                } else {
                    self.graveyard.bury(Retired::Performer(p));
                }
            }
            Command::Shutdown => {}
        }
    }

    /// A new loop range (or none): the transport's loop end moves, and a new start disarms the
    /// wrap, keeping its performer in case the sound took the wrap already.
    fn set_loop(&mut self, range: Option<(f64, f64)>) {
        let follow = &mut self.follow;
        let same_start = matches!((follow.loop_range, range),
            (Some((a0, _)), Some((a1, _))) if (a0 - a1).abs() < 1e-9);
        follow.loop_range = range;
        self.transport
            .loop_end(&self.clock, range.map(|(_, end_s)| end_s));
        if same_start {
            return;
        }
        self.transport.arm_wrap(None);
        if let Some((p, _)) = follow.loop_start.take() {
            match follow.armed.take() {
                Some(epoch) => {
                    if let Some((old, _)) = follow.disarmed.replace((p, epoch)) {
                        self.graveyard.bury(Retired::Performer(old));
                    }
                }
                None => self.graveyard.bury(Retired::Performer(p)),
            }
        }
    }

    fn emit(&self, record: LogRecord) {
        if self.log.try_send(record).is_err() {
            self.stats.count_dropped();
        }
    }

    /// Runs the steps that are due; returns seconds until the next one is.
    fn step_due(&mut self) -> f64 {
        let period = 1.0 / self.rate_hz;
        self.transport.poll(&self.clock);
        let now_ns = self.clock.now_ns();
        let reading = self.clock.read_at(now_ns);
        if reading.epoch != self.follow.epoch && !self.follow_wrap(reading.epoch) {
            return 50e-6; // the audio has not jumped yet
        }
        let position = reading.position_s;
        // Why steps would be late now: the thread woke late, or the clock ran ahead of time.
        let overslept = now_ns.saturating_sub(self.follow.wake_due_ns) as f64 * 1e-9 > period;
        let clock_jumped = self.follow.last_reading.is_some_and(|(epoch, p, t)| {
            epoch == reading.epoch
                && (position - p) - now_ns.saturating_sub(t) as f64 * 1e-9 > period
        });
        self.follow.last_reading = reading.playing.then_some((reading.epoch, position, now_ns));
        let lead = self.follow.lead_steps as i64;
        let steps_done = (self.core.time_s() * self.rate_hz).round() as i64;
        let goal = (position * self.rate_hz).floor() as i64 + lead;
        let mut stepped = false;
        let mut k = steps_done;
        while k < goal {
            let started_ns = self.clock.now_ns();
            let t_step_s = started_ns as f64 * 1e-9;
            for slot in &mut self.follow.pending {
                if let Some(mut r) = slot.take() {
                    r.t_applied_s = t_step_s;
                    r.song_s = self.core.time_s();
                    if self.log.try_send(r).is_err() {
                        self.stats.count_dropped();
                    }
                }
            }
            // Due when the clock reached the step's start (one step of lead): late if more than
            // LATE_AFTER_PERIODS after that.
            let due_s = (k + 1 - lead) as f64 * period;
            if position - due_s > LATE_AFTER_PERIODS * period && !self.follow.catching_up {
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
        self.follow.catching_up = false;
        if stepped {
            self.follow.lead_steps = 1;
            self.stats
                .time_us
                .store((self.core.time_s() * 1e6).round() as u64, Ordering::Relaxed);
        }
        if stepped || std::mem::take(&mut self.follow.controls_changed) {
            self.publish_pose();
        }
        if !reading.playing {
            return 1e-3;
        }
        // The next step falls due when the position reaches (k + 1 − lead)·period.
        let next_due_s = (k + 1 - self.follow.lead_steps as i64) as f64 * period;
        next_due_s - position
    }

    /// The sound wrapped the loop as `epoch` (armed, or armed and then disarmed too late): the
    /// performer prepared for the loop's start takes over. False for any other epoch (a seek the
    /// audio has not taken yet).
    fn follow_wrap(&mut self, epoch: u64) -> bool {
        let follow = &mut self.follow;
        let performer = if follow.armed == Some(epoch) {
            follow.armed = None;
            let Some((p, a)) = follow.loop_start.take() else {
                return false;
            };
            self.request_loop_start(a);
            p
        } else if let Some((p, _)) = follow.disarmed.take_if(|(_, e)| *e == epoch) {
            p
        } else {
            return false;
        };
        let old = self.core.replace_performer(performer);
        self.graveyard.bury(Retired::Performer(old));
        self.follow.epoch = epoch;
        self.stats.epoch.store(epoch, Ordering::Relaxed);
        // The clock shows a wrap inside a buffer at the next buffer: the steps up to it are a
        // catch-up.
        self.follow.catching_up = true;
        self.publish_pose();
        true
    }

    pub(super) fn publish_pose(&mut self) {
        let frame = self.pose_in.input_buffer_mut();
        frame.time_s = self.core.time_s();
        frame.controls = self.core.live_controls();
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
