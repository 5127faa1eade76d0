//! Starting a session's engine: the performer for the dance, the sound device (or the monotonic
//! clock when there is none), and what the engine plays at a tempo scale.
//!
//! Touch this to change how the studio's engine is set up; the engine itself is
//! [`crate::engine`].

use std::path::Path;
use std::sync::Arc;

use anyhow::Context as _;

use super::song::Song;
use crate::audio::clock::PlaybackClock;
use crate::audio::output;
use crate::audio::sequence::{Sequence, TimedMessage};
use crate::choreo::perform::{Performer, PerformerSettings};
use crate::choreo::timeline::Timeline;
use crate::engine::{ClockSource, Engine, EngineCore, EngineSetup};
use crate::midi::keymap::KeyMap;
use crate::model::file::Model;

/// Sample rate used for the clock when there is no device to ask, Hz.
const FALLBACK_RATE_HZ: u32 = 48_000;

/// How the studio makes sound.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AudioMode {
    /// The default output device (the wall clock if there is none).
    Device,
    /// No sound: the engine runs on the monotonic clock (tests, `--no-audio`).
    Off,
}

/// Where the engine's time comes from, for the status bar.
#[derive(Clone, Debug, PartialEq)]
pub enum AudioState {
    /// A device plays the song.
    Device(String),
    /// No device (or sound off): the monotonic clock. Why, briefly (`no sound device (ALSA)`),
    /// then after `: ` the error in full.
    Wall(String),
}

/// What the engine needs to start, besides the sound.
pub struct EnginePlan<'a> {
    /// The model danced.
    pub model: &'a Arc<Model>,
    /// The dance, already at the tempo scale.
    pub timeline: &'a Timeline,
    /// How it is performed.
    pub settings: PerformerSettings,
    /// MIDI keys → postures.
    pub keymap: &'a KeyMap,
    /// What the synth plays, already at the tempo scale.
    pub sequence: Arc<Sequence>,
}

/// An engine just started and where its time comes from.
pub struct StartedEngine {
    /// The engine.
    pub engine: Engine,
    /// Its clock: a sound device, or the monotonic clock and why.
    pub audio_state: AudioState,
}

/// Starts an engine on `plan`, playing through the default device with `soundfont` when
/// `audio_mode` asks for sound (the monotonic clock if no device opens).
pub fn start_engine(
    plan: EnginePlan<'_>,
    audio_mode: AudioMode,
    soundfont: Option<&Path>,
) -> anyhow::Result<StartedEngine> {
    let performer = Box::new(Performer::new(plan.model, plan.timeline, plan.settings)?);
    let core = EngineCore::new(Arc::clone(plan.model), performer, plan.keymap.clone());
    let clock = Arc::new(PlaybackClock::new(FALLBACK_RATE_HZ));
    let sequence = plan.sequence;
    let (audio, audio_state) = match audio_mode {
        AudioMode::Off => (None, AudioState::Wall("sound off".into())),
        AudioMode::Device => match output::open_default(Arc::clone(&sequence), soundfont, &clock) {
            Ok((out, tx, synth)) => {
                let state = AudioState::Device(format!(
                    "{} at {} Hz, {synth}",
                    out.description, out.sample_rate_hz
                ));
                (Some((ClockSource::Audio(out), tx)), state)
            }
            Err(e) => (
                None,
                AudioState::Wall(format!("no sound device ({}): {e}", host_label())),
            ),
        },
    };
    let engine = Engine::start(
        EngineSetup {
            core,
            sequence,
            rate_hz: plan.settings.rate_hz,
        },
        clock,
        audio,
    )
    .context("cannot start the engine thread")?;
    Ok(StartedEngine {
        engine,
        audio_state,
    })
}

/// The sound host's name for people: `ALSA`, `JACK`.
fn host_label() -> String {
    output::host().map_or_else(
        |_| "no host".to_owned(),
        |h| format!("{:?}", h.id()).to_uppercase(),
    )
}

/// The song's messages at `scale` times its tempo (none without a song).
pub fn song_sequence(song: Option<&Song>, scale: f64) -> Arc<Sequence> {
    match song {
        None => Arc::new(Sequence::empty()),
        Some(s) if scale == 1.0 => Arc::clone(&s.sequence),
        Some(s) => {
            let messages = s
                .sequence
                .messages()
                .iter()
                .map(|m| TimedMessage {
                    time_s: m.time_s / scale,
                    ..*m
                })
                .collect();
            Arc::new(Sequence::from_messages(
                messages,
                s.sequence.end_s() / scale,
            ))
        }
    }
}

/// The dance at `scale` times its tempo: every landing and send time divided by `scale`.
pub fn scaled_timeline(timeline: &Timeline, scale: f64) -> Timeline {
    let mut t = timeline.clone();
    if scale != 1.0 {
        for k in &mut t.keyframes {
            k.time_s /= scale;
            k.send_s /= scale;
        }
        for s in &mut t.steps {
            s.time_s /= scale;
        }
        for b in t.beats_s.iter_mut().chain(&mut t.phrases_s) {
            *b /= scale;
        }
    }
    t
}
