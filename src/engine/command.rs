//! What the real-time thread can be told ([`Command`]) and the clonable way to tell it
//! ([`CommandSender`]: MIDI callbacks, the studio, the service thread), plus the slot live inputs
//! send through across engine restarts ([`EngineSlot`]). Touch this to add a command (and its
//! arm in `realtime.rs`).
//!
//! Sending never blocks: a full channel drops the command and counts it. A command that carries a
//! box takes a grave slot first (see `graveyard.rs`), so the real-time thread can always give the
//! box back to be freed elsewhere.

use std::sync::Arc;
use std::thread::Thread;

use crossbeam_channel::Sender;

use super::core::TriggerId;
use super::graveyard::{GraveSlots, LivePlan};
use super::stats::EngineStats;
use crate::audio::output::AudioCommand;
use crate::choreo::perform::Performer;
use crate::midi::keymap::KeyMap;
use crate::midi::live::{LiveMessage, LiveSink};
use crate::physics::wind::Wind;
use crate::pose::Pose;

/// Capacity of the command channel (a full channel drops the command and counts it).
pub const COMMAND_CAPACITY: usize = 4096;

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
    /// The live stiffness scale set (the mod wheel moves it on from there).
    LiveStiffness(f64),
    /// The live damping scale set (CC 74 moves it on from there).
    LiveDamping(f64),
    /// Wind on the dancer.
    Wind(Wind),
    /// Hold a pose (posing) or dance again (`None`). The box goes back to be freed elsewhere.
    HoldPose(Option<Box<Pose>>),
    /// A new key map (the old one goes back to be freed elsewhere).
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
    /// From the service: the floor plan with a live step added, swapped in at once (it agrees
    /// with the one in force until the step's first change). The box goes back holding the old
    /// plan.
    FloorPlan(Box<LivePlan>),
    /// Stop the thread.
    Shutdown,
}

impl Command {
    /// Whether the command hands the real-time thread a box, which comes back through the
    /// graveyard (so sending it takes a grave slot).
    fn carries_box(&self) -> bool {
        matches!(
            self,
            Command::HoldPose(Some(_))
                | Command::KeyMap(_)
                | Command::Replace { .. }
                | Command::LoopStart(..)
                | Command::FloorPlan(_)
        )
    }
}

/// The engine that live inputs send to, swapped when the engine restarts (a new model, a sound
/// device back); `None` while there is none.
pub type EngineSlot = Arc<std::sync::Mutex<Option<CommandSender>>>;

/// A sink for [`crate::midi::live::LiveInputs`] that sends each message to the engine in `slot`
/// (see [`CommandSender::live`]), so the inputs outlive an engine restart.
pub fn live_sink(slot: &EngineSlot) -> LiveSink {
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
    slots: Arc<GraveSlots>,
    audio: Option<Sender<AudioCommand>>,
    midi_out: Option<Sender<[u8; 3]>>,
}

impl CommandSender {
    /// A sender into `sender` that wakes `thread`, counting into `stats` and taking grave slots
    /// from `slots`; live keys go to `audio` too.
    pub(super) fn new(
        sender: Sender<Command>,
        thread: Thread,
        stats: Arc<EngineStats>,
        slots: Arc<GraveSlots>,
        audio: Option<Sender<AudioCommand>>,
    ) -> Self {
        Self {
            sender,
            thread,
            stats,
            slots,
            audio,
            midi_out: None,
        }
    }

    /// Where live keys go besides the engine and the synth: the MIDI out's channel, or nowhere.
    pub(super) fn set_midi_out(&mut self, keys: Option<Sender<[u8; 3]>>) {
        self.midi_out = keys;
    }

    /// Sends `command` without blocking and wakes the engine. A full channel drops it and counts
    /// it, and so does a command carrying a box when no grave slot is free (the box is then
    /// freed here, on the caller's thread).
    pub fn send(&self, command: Command) {
        let boxed = command.carries_box();
        if boxed && !self.slots.reserve() {
            self.stats.count_dropped();
            return;
        }
        if self.sender.try_send(command).is_err() {
            if boxed {
                self.slots.release();
            }
            self.stats.count_dropped();
        }
        self.thread.unpark();
    }

    /// A live message: to the engine, and to the synth (and the MIDI out) so the key is heard.
    pub fn live(&self, message: LiveMessage) {
        if let Some(audio) = &self.audio
            && audio.try_send(AudioCommand::Live(message.bytes)).is_err()
        {
            self.stats.count_dropped();
        }
        if let Some(out) = &self.midi_out
            && (0x80..0xF0).contains(&message.bytes[0])
            && out.try_send(message.bytes).is_err()
        {
            self.stats.count_dropped();
        }
        self.send(Command::Midi(message));
    }
}
