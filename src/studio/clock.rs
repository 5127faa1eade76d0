//! The clock the studio's own timers read (the recovery copy's): the monotonic clock, or one a
//! test moves by hand so that "30 s later" takes no 30 s.
//!
//! Touch this to put another timer on it. The engine keeps its own clock
//! ([`crate::audio::clock`]); this one never drives the dance.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// The studio's clock: [`Clock::monotonic`] in a run, [`Clock::manual`] in tests.
#[derive(Clone, Debug, Default)]
pub struct Clock {
    manual: Option<ManualTime>,
}

/// A clock's hand-set time: nanoseconds past `origin`, moved only by [`Clock::advance`].
#[derive(Clone, Debug)]
struct ManualTime {
    origin: Instant,
    elapsed_ns: Arc<AtomicU64>,
}

impl Clock {
    /// The monotonic clock ([`Instant::now`]).
    pub fn monotonic() -> Clock {
        Clock { manual: None }
    }

    /// A clock standing still at the moment it was made, until [`Clock::advance`] moves it.
    /// Its clones share its time.
    pub fn manual() -> Clock {
        Clock {
            manual: Some(ManualTime {
                origin: Instant::now(),
                elapsed_ns: Arc::new(AtomicU64::new(0)),
            }),
        }
    }

    /// Moves a manual clock (and its clones) on by `by`; the monotonic clock is not moved.
    pub fn advance(&self, by: Duration) {
        if let Some(m) = &self.manual {
            let ns = u64::try_from(by.as_nanos()).unwrap_or(u64::MAX);
            m.elapsed_ns.fetch_add(ns, Ordering::Relaxed);
        }
    }

    /// The time now.
    pub fn now(&self) -> Instant {
        match &self.manual {
            None => Instant::now(),
            Some(m) => m.origin + Duration::from_nanos(m.elapsed_ns.load(Ordering::Relaxed)),
        }
    }
}
