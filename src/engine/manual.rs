//! The engine with no threads of its own ([`ManualEngine`]): the same handle, real-time loop and
//! service as [`Engine::start`] wires, run a round at a time on the caller's thread. Tests use it
//! to put the real-time loop in states a running engine reaches only by chance (a service that
//! has fallen behind, a full queue) and to count what it allocates and frees; touch it when they
//! need another way in.

use std::sync::Arc;

use super::handle::{Engine, EngineSetup, Parts, parts};
use super::realtime::RealtimeLoop;
use super::service::{Round, Service};
use crate::audio::clock::PlaybackClock;

/// An engine on the monotonic clock whose real-time loop and service run only when told.
pub struct ManualEngine {
    engine: Engine,
    realtime: RealtimeLoop,
    service: Service,
}

impl std::fmt::Debug for ManualEngine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ManualEngine")
            .field("engine", &self.engine)
            .finish_non_exhaustive()
    }
}

impl ManualEngine {
    /// An engine for `setup` on `clock` (the wall-clock transport: no audio).
    pub fn new(setup: EngineSetup, clock: Arc<PlaybackClock>) -> Self {
        let Parts {
            engine,
            realtime,
            service,
        } = parts(setup, clock, None, std::thread::current());
        Self {
            engine,
            realtime,
            service,
        }
    }

    /// The handle, to send commands and requests and read the counters, as with a running
    /// engine.
    pub fn engine(&mut self) -> &mut Engine {
        &mut self.engine
    }

    /// One round of the real-time thread: every waiting command applied, the steps that are due
    /// by the clock run. Seconds until the next step falls due; `None` once shut down.
    pub fn tick(&mut self) -> Option<f64> {
        self.realtime.tick()
    }

    /// One round of the service thread, without waiting: what the real-time loop buried freed,
    /// then one request handled or one seek checkpoint built. False when there was nothing to do.
    pub fn serve(&mut self) -> bool {
        self.service.round(false) == Round::Worked
    }
}
