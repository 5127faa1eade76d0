//! The service thread: the engine's work that allocates, done beside the real-time thread. It
//! keeps seek checkpoints of the dance (a performer every [`CHECKPOINT_INTERVAL_S`] of song, built
//! while idle), prepares performers for seeks, new dances and loop starts from the nearest one,
//! and frees what the real-time thread buried in the graveyard. Touch this to change how a seek or
//! an edit is prepared.
//!
//! It stops when the engine stops, or is gone (its request queue or the graveyard disconnected).

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use crossbeam_channel::{Receiver, TryRecvError, select};

use super::command::{Command, CommandSender};
use super::graveyard::Graves;
use super::graveyard::LivePlan;
use crate::audio::clock::PlaybackClock;
use crate::choreo::live_steps::LiveSteps;
use crate::choreo::perform::Performer;

/// Seconds between the service thread's seek checkpoints.
pub const CHECKPOINT_INTERVAL_S: f64 = 2.0;

/// Capacity of the service's request queue (a full queue drops the request and counts it).
pub const REQUEST_CAPACITY: usize = 4096;

/// What the service is asked for, by the engine's handle and by the real-time thread.
#[derive(Debug)]
pub(super) enum ServiceRequest {
    /// A performer at this song time, for a seek.
    Seek(f64),
    /// A new dance taking over where the song is (at least at this song time).
    Load(Box<Performer>, f64),
    /// A performer at this loop start, for the next pass.
    LoopStart(f64),
    /// The steps a live step key adds to (see [`crate::choreo::live_steps`]).
    LiveSteps(Box<LiveSteps>),
    /// A step key pressed: step `step` of the footwork, at song time `press_s`.
    Step {
        /// An index into the model's footwork steps.
        step: usize,
        /// Where the dance was when the press was integrated, seconds.
        press_s: f64,
    },
}

/// What one round of the service did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Round {
    /// It freed boxes, handled a request or built a checkpoint.
    Worked,
    /// There was nothing to do.
    Idle,
    /// The engine is gone: the service ends.
    EngineGone,
}

/// The service's state: checkpoints, the performer building the next one, its ends of the
/// channels.
pub(super) struct Service {
    checkpoints: Vec<Performer>,
    builder: Performer,
    build_until_s: f64,
    requests: Receiver<ServiceRequest>,
    graves: Graves,
    engine: CommandSender,
    clock: Arc<PlaybackClock>,
    /// Set when the engine stops (the requests still queued are not served).
    shutdown: Arc<AtomicBool>,
    /// The steps live keys add to, once the caller gave them.
    live: Option<Box<LiveSteps>>,
}

impl Service {
    /// A service for the dance `template` (at time 0) of a song `song_end_s` long.
    pub(super) fn new(
        template: Performer,
        requests: Receiver<ServiceRequest>,
        graves: Graves,
        engine: CommandSender,
        clock: Arc<PlaybackClock>,
        song_end_s: f64,
        shutdown: Arc<AtomicBool>,
    ) -> Self {
        Self {
            checkpoints: vec![template.clone()],
            builder: template,
            build_until_s: song_end_s + CHECKPOINT_INTERVAL_S,
            requests,
            graves,
            engine,
            clock,
            shutdown,
            live: None,
        }
    }

    /// The thread's body: rounds until the engine is gone, waiting when there is nothing to do.
    pub(super) fn run(&mut self) {
        while self.round(true) != Round::EngineGone {}
    }

    /// One round: the graveyard emptied, then one request handled, or (none waiting) one more
    /// checkpoint built while some are missing. With nothing left to do, `wait` waits for a
    /// request or a box to free.
    pub(super) fn round(&mut self, wait: bool) -> Round {
        let freed = self.graves.empty();
        if self.shutdown.load(Ordering::Relaxed) {
            return Round::EngineGone;
        }
        match self.requests.try_recv() {
            Ok(request) => {
                self.handle(request);
                return Round::Worked;
            }
            Err(TryRecvError::Disconnected) => return Round::EngineGone,
            Err(TryRecvError::Empty) => {}
        }
        if self.builder.time_s() < self.build_until_s {
            self.builder
                .step_to(self.builder.time_s() + CHECKPOINT_INTERVAL_S);
            self.checkpoints.push(self.builder.clone());
            return Round::Worked;
        }
        if !wait {
            return if freed > 0 {
                Round::Worked
            } else {
                Round::Idle
            };
        }
        // Nothing to do: wait for a request or a box to free.
        let woke = select! {
            recv(self.requests) -> request => request.map(Ok),
            recv(self.graves.receiver()) -> retired => retired.map(Err),
        };
        match woke {
            Ok(Ok(request)) => self.handle(request),
            Ok(Err(retired)) => self.graves.free(retired),
            Err(_) => return Round::EngineGone,
        }
        Round::Worked
    }

    fn handle(&mut self, request: ServiceRequest) {
        match request {
            ServiceRequest::Seek(t) => self.seek(t),
            ServiceRequest::Load(fresh, resume_s) => self.load(fresh, resume_s),
            ServiceRequest::LoopStart(a) => self.loop_start(a),
            ServiceRequest::LiveSteps(live) => self.live = Some(live),
            ServiceRequest::Step { step, press_s } => self.step(step, press_s),
        }
    }

    /// A step key pressed: the plan laid again with the step and sent to the engine.
    fn step(&mut self, step: usize, press_s: f64) {
        let Some(live) = &mut self.live else {
            return;
        };
        if live.press(step, press_s).is_some() {
            let plan = Arc::clone(live.plan());
            let cursor = plan.cursor();
            self.send(Command::FloorPlan(Box::new(LivePlan { plan, cursor })));
        }
    }

    /// A performer at `t`, stepped from the nearest checkpoint before it.
    fn prepare(&self, t: f64) -> Box<Performer> {
        let i = self
            .checkpoints
            .partition_point(|p| p.time_s() <= t + 1e-9)
            .max(1)
            - 1;
        let mut p = Box::new(self.checkpoints[i].clone());
        // The checkpoints predate the live steps: the plan is stateless, so the newest one
        // swapped in before stepping on is exact.
        if let Some(live) = &self.live {
            let mut plan = Arc::clone(live.plan());
            let mut cursor = plan.cursor();
            p.swap_floor_plan(&mut plan, &mut cursor);
        }
        p.step_to(t);
        p
    }

    /// Sends the engine a command carrying a box, after freeing what it buried (so that a grave
    /// slot is free for it).
    fn send(&self, command: Command) {
        self.graves.empty();
        self.engine.send(command);
    }

    fn seek(&mut self, t: f64) {
        let performer = self.prepare(t);
        let epoch = self.clock.next_epoch();
        let time_s = performer.time_s();
        self.send(Command::Replace {
            performer,
            time_s,
            epoch: Some(epoch),
        });
    }

    fn loop_start(&mut self, a: f64) {
        let performer = self.prepare(a);
        self.send(Command::LoopStart(performer, a));
    }

    /// A new dance: checkpoints start again from it, and it takes over where the song is.
    fn load(&mut self, mut fresh: Box<Performer>, mut resume_s: f64) {
        // Edits come in bursts (a slider dragged): only the newest counts.
        let mut later = Vec::new();
        while let Ok(r) = self.requests.try_recv() {
            match r {
                ServiceRequest::Load(p, t) => {
                    fresh = p;
                    resume_s = t;
                }
                other => later.push(other),
            }
        }
        fresh.rewind();
        // A new dance has steps of its own: live steps start again once the caller gives them.
        self.live = None;
        self.checkpoints.clear();
        self.checkpoints.push((*fresh).clone());
        self.builder = *fresh;
        // Where the song is now (it went on while this was prepared).
        let now_s = self.clock.read().position_s.max(resume_s);
        let performer = self.prepare(now_s);
        let time_s = performer.time_s();
        self.send(Command::Replace {
            performer,
            time_s,
            epoch: None,
        });
        for r in later {
            self.handle(r);
        }
    }
}
