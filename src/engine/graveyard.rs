//! Memory the real-time thread lets go of, freed on the service thread. Every box handed to the
//! real-time thread (a performer, a held pose, a key map) goes back, after use, through the
//! graveyard: a bounded channel that the service empties.
//!
//! Touch this to add a kind of box. The graveyard is never full when the real-time thread buries
//! something: a command that carries a box takes a grave slot ([`GraveSlots::reserve`]) before it
//! is sent, a slot comes free only when the service has freed a box, and the real-time thread
//! gives back at most one box for each it was handed (it starts with one performer and always
//! holds one). So the boxes waiting never outnumber the slots taken, and the channel holds as many
//! as there are slots. With no slot free, the sender keeps its box (freeing it on its own thread)
//! and the command counts as dropped.

use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use crossbeam_channel::{Receiver, Sender, bounded};

use super::stats::EngineStats;
use crate::choreo::floor::{FloorCursor, FloorPlan};
use crate::choreo::perform::Performer;
use crate::midi::keymap::KeyMap;
use crate::pose::Pose;

/// A floor plan laid off the real-time thread, with a cursor for it, to swap into the dance.
#[derive(Debug)]
pub struct LivePlan {
    /// The plan.
    pub plan: Arc<FloorPlan>,
    /// A cursor made for it.
    pub cursor: FloorCursor,
}

/// Boxes that may be on their way to or back from the real-time thread at once: commands in
/// flight carrying one, plus those waiting in the graveyard. More than the service ever has in
/// flight (one performer for a seek, one for the loop start) and than a studio sends in the
/// moment it takes the service to empty the graveyard.
pub const GRAVE_SLOTS: usize = 256;

/// A box the real-time thread is done with, held only to be dropped by the service.
#[derive(Debug)]
#[allow(dead_code, reason = "the boxes are never read, only freed")]
pub(super) enum Retired {
    /// A performer replaced by a seek, a loop wrap or a new dance, or prepared too late.
    Performer(Box<Performer>),
    /// A pose the body was told to hold (the body keeps its own copy).
    Pose(Box<Pose>),
    /// The key map a new one replaced.
    KeyMap(Box<KeyMap>),
    /// A floor plan a live step replaced (or one that found no dancer stepping).
    FloorPlan(Box<LivePlan>),
}

/// The free grave slots, shared by every sender of boxes and the service.
#[derive(Debug)]
pub(super) struct GraveSlots {
    free: AtomicUsize,
}

impl GraveSlots {
    /// [`GRAVE_SLOTS`] slots, all free.
    pub(super) fn new() -> Self {
        Self {
            free: AtomicUsize::new(GRAVE_SLOTS),
        }
    }

    /// Takes a slot for a box about to be sent; false when none is free.
    pub(super) fn reserve(&self) -> bool {
        self.free
            .fetch_update(Ordering::AcqRel, Ordering::Acquire, |n| n.checked_sub(1))
            .is_ok()
    }

    /// Gives a slot back (its box was freed, or never sent).
    pub(super) fn release(&self) {
        self.free.fetch_add(1, Ordering::AcqRel);
    }
}

/// The real-time thread's end of the graveyard.
#[derive(Debug)]
pub(super) struct Graveyard {
    graves: Sender<Retired>,
    stats: Arc<EngineStats>,
}

/// The service thread's end of the graveyard.
#[derive(Debug)]
pub(super) struct Graves {
    graves: Receiver<Retired>,
    slots: Arc<GraveSlots>,
}

/// A graveyard with room for every slot of `slots`: the real-time end and the service's.
pub(super) fn graveyard(slots: &Arc<GraveSlots>, stats: &Arc<EngineStats>) -> (Graveyard, Graves) {
    let (tx, rx) = bounded(GRAVE_SLOTS);
    (
        Graveyard {
            graves: tx,
            stats: Arc::clone(stats),
        },
        Graves {
            graves: rx,
            slots: Arc::clone(slots),
        },
    )
}

impl Graveyard {
    /// Hands `retired` to the service, to be freed there. The graveyard has room (see the module
    /// docs); were it ever full, or the service gone, the box is leaked rather than freed on this
    /// thread, and counted as dropped.
    pub(super) fn bury(&self, retired: Retired) {
        if let Err(e) = self.graves.try_send(retired) {
            debug_assert!(e.is_disconnected(), "the graveyard overflowed");
            std::mem::forget(e.into_inner());
            self.stats.count_dropped();
        }
    }
}

impl Graves {
    /// Frees everything buried so far, giving its slots back; how many boxes that was.
    pub(super) fn empty(&self) -> usize {
        let mut freed = 0;
        while let Ok(retired) = self.graves.try_recv() {
            self.free(retired);
            freed += 1;
        }
        freed
    }

    /// Frees one box taken from [`Graves::receiver`], giving its slot back.
    pub(super) fn free(&self, retired: Retired) {
        drop(retired);
        self.slots.release();
    }

    /// The channel, for a service that waits on it and on its requests at once.
    pub(super) fn receiver(&self) -> &Receiver<Retired> {
        &self.graves
    }
}
