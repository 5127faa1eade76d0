//! The real-time engine: a named thread stepping the [`EngineCore`] at a fixed rate (1 kHz),
//! clocked by what the listener hears ([`crate::audio::clock::PlaybackClock`], published by the
//! audio callback; the monotonic clock when there is no audio device), and a service thread
//! doing beside it the work that allocates. The only module that knows about threads.
//!
//! The contract (`docs/design.md`, section "Real-time contract"):
//!
//! * **Commands in** through a bounded crossbeam channel, read with `try_recv` only; senders
//!   unpark the thread, so a trigger is integrated at once instead of at the next tick.
//! * **Newest pose out** through a triple buffer (a single-slot hand-off: the engine never waits,
//!   the reader takes the latest and may skip some), with the live controls in effect beside it
//!   (published as soon as a controller moves, even while paused).
//! * **Stats** (steps, late steps, dropped commands and requests, step time) as atomics.
//! * **Nothing allocates, frees or locks in the loop**: anything that allocates (a performer for
//!   a seek, a new key map) is built by the service thread or the caller and handed over boxed;
//!   what the engine lets go of goes back through a graveyard the service empties, which always
//!   has room (a box is sent only with a grave slot taken).
//!
//! Where things are: `handle.rs` is what callers hold ([`Engine`]); `realtime.rs` the engine
//! thread's loop (scheduling, what each command does, seeks and loop wraps); `service.rs` the
//! service thread (seek checkpoints, performers prepared for seeks, loads and loop starts);
//! `command.rs` the commands and their sender; `graveyard.rs` how memory gets back;
//! `stats.rs` the counters; `source.rs` where the time comes from; `midi_out.rs` the thread
//! feeding an external synth; [`backing`] the thread feeding a recording to the player;
//! `manual.rs` the engine without threads, for tests; [`core`] what
//! a live message does to the dancer, as a plain struct; [`controls`] the stiffness, damping and
//! wind the controllers have set, published with each pose; [`virtual_audio`] a paced sound card
//! with no sound.

pub mod backing;
pub mod controls;
pub mod core;
pub mod virtual_audio;

mod command;
mod graveyard;
mod handle;
mod manual;
mod midi_out;
mod realtime;
mod service;
mod source;
mod stats;

pub use self::command::{COMMAND_CAPACITY, Command, CommandSender, EngineSlot, live_sink};
pub use self::controls::{ControlSource, LiveControls};
pub use self::core::{EngineCore, LiveEffect, TriggerId};
pub use self::graveyard::{GRAVE_SLOTS, LivePlan};
pub use self::handle::{Engine, EngineSetup};
pub use self::manual::ManualEngine;
pub use self::midi_out::MIDI_OUT_PERIOD;
pub use self::realtime::{LATE_AFTER_PERIODS, LOG_CAPACITY, LogRecord, PoseFrame, raise_priority};
pub use self::service::{CHECKPOINT_INTERVAL_S, REQUEST_CAPACITY};
pub use self::source::{ClockSource, device_or_virtual_audio, engine_audio};
pub use self::stats::{EngineStats, StatsSnapshot};
