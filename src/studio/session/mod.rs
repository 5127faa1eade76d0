//! The studio's document: the model, the song and its analysis, the dance (timeline) and its
//! mapping rules, the performer settings, and the running [`Engine`] that plays them — everything
//! the panels edit, with no UI in it, so tests drive it directly.
//!
//! Touch this folder when an edit needs to reach the engine. Edits that change what the dancer
//! does (keyframes, rules, dynamics, settings) rebuild the performer and hand it over with
//! [`Engine::load_performer`], which takes over where the song is without a jump; edits that
//! change the model's pool or the song restart the engine at the same position.
//!
//! This file holds the session itself: opening, the transport, the live input and the engine's
//! restarts. Its edits are grouped by what they change: [`dance`] (keyframes, rules, saving),
//! [`pool`] (the user's postures and key map), [`physics`] (dynamics, styles, wind), [`steps`]
//! (the footwork's steps on the beats, and the floor plan they make). What a
//! session opens with is [`plan`], the song [`song`], starting the engine [`start`].

mod dance;
mod physics;
pub mod plan;
mod pool;
pub mod song;
pub mod start;
mod steps;

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::Context as _;

use self::plan::{Plan, load_keymap, load_model, plan_for};
use self::start::{EnginePlan, StartedEngine, song_sequence, start_engine};
use crate::audio::output;
use crate::choreo::mapping::MappingRules;
use crate::choreo::perform::{Performer, PerformerSettings};
use crate::choreo::timeline::Timeline;
use crate::engine::{ClockSource, Command, Engine, StatsSnapshot, TriggerId};
use crate::midi::keymap::KeyMap;
use crate::model::file::Model;
use crate::physics::wind::Wind;
use crate::pose::Pose;

pub use self::plan::timeline_path_for;
pub use self::song::{Song, TimeSpan};
pub use self::start::{AudioMode, AudioState, scaled_timeline};

/// Scales on every joint's stiffness and damping, applied live (the physics panel's global
/// sliders; the mod wheel and CC 74 move the engine's on from there, see
/// [`crate::engine::LiveControls`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LiveScales {
    /// Stiffness × this.
    pub stiffness: f64,
    /// Damping × this.
    pub damping: f64,
}

impl LiveScales {
    /// The model's own stiffness and damping.
    pub const NONE: LiveScales = LiveScales {
        stiffness: 1.0,
        damping: 1.0,
    };
}

impl Default for LiveScales {
    fn default() -> Self {
        Self::NONE
    }
}

/// The document and the engine playing it.
pub struct Session {
    /// The model name or file it was loaded from.
    model_source: String,
    /// The model (skeleton, dynamics, pool with the user's postures merged in).
    model: Arc<Model>,
    /// Its built-in form (to reset dynamics to).
    model_defaults: Arc<Model>,
    /// The song, if one is open.
    song: Option<Song>,
    /// The dance.
    timeline: Timeline,
    /// The rules the dance was made from.
    rules: MappingRules,
    /// Where the dance is saved (`SONG.dance.toml`).
    dance_path: Option<PathBuf>,
    /// The mapping file the rules came from (`SONG.map.toml`).
    rules_path: Option<PathBuf>,
    /// Where edits are saved instead of beside the song (a bundled song's: the data folder).
    edits_dir: Option<PathBuf>,
    /// Unsaved edits to the dance.
    dance_unsaved: bool,
    /// Unsaved edits to the rules.
    rules_unsaved: bool,
    /// How the dance is performed.
    settings: PerformerSettings,
    /// The key map (MIDI keys → postures).
    keymap: KeyMap,
    /// Folder of the user's posture pools.
    user_dir: PathBuf,
    /// The user's data folder (see [`Session::data_dir`]).
    data_dir: PathBuf,
    /// Sound on or off.
    audio_mode: AudioMode,
    /// The SoundFont asked for (`--soundfont`), if any.
    soundfont: Option<PathBuf>,
    /// The MIDI output port the song and the keys go to (an external synth), if any.
    midi_out: Option<String>,
    /// Output gain, 0–2.
    volume: f32,
    /// Loop range, song seconds.
    loop_range: Option<TimeSpan>,
    /// Wind on the dancer.
    wind: Wind,
    /// Live stiffness and damping scales.
    live_scales: LiveScales,
    /// Playback tempo relative to the song's (0.25–2; see [`Session::set_tempo_scale`]).
    tempo_scale: f64,
    /// Waiting for a sound device: the one playing went away and has not been reopened yet,
    /// or the host had none at the start (a JACK server not started yet).
    awaiting_device: bool,
    engine: Engine,
    audio_state: AudioState,
    playing: bool,
    /// A pose held instead of the dance (posing).
    holding: bool,
    /// The floor plan of the dance as last performed, and what it was made from.
    floor_plan: steps::FloorPlanCache,
}

impl std::fmt::Debug for Session {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Session")
            .field("model", &self.model_source)
            .field("song", &self.song.as_ref().map(|s| &s.path))
            .finish_non_exhaustive()
    }
}

impl Session {
    /// Opens `model_source` dancing `song` (none: posing only), the song's sound from
    /// `soundfont` (none: the first found, see [`crate::audio::synth::find_soundfont`]), the
    /// user's data folder beside `user_dir`.
    pub fn new(
        model_source: &str,
        song: Option<&Path>,
        user_dir: PathBuf,
        audio_mode: AudioMode,
        soundfont: Option<PathBuf>,
    ) -> anyhow::Result<Session> {
        let data_dir = user_dir.parent().unwrap_or(&user_dir).to_path_buf();
        Self::with_data_dir(
            model_source,
            song,
            user_dir,
            data_dir,
            audio_mode,
            soundfont,
        )
    }

    /// [`Session::new`] with the user's data folder (takes, recovery copies, bundled songs'
    /// edits) in `data_dir`.
    pub fn with_data_dir(
        model_source: &str,
        song: Option<&Path>,
        user_dir: PathBuf,
        data_dir: PathBuf,
        audio_mode: AudioMode,
        soundfont: Option<PathBuf>,
    ) -> anyhow::Result<Session> {
        let model = Arc::new(load_model(model_source, &user_dir)?);
        let model_defaults = Arc::clone(&model);
        let song = song.map(Song::load).transpose()?;
        let keymap = load_keymap(&model);
        let plan = plan_for(&model, song.as_ref(), &data_dir)?;
        let settings = PerformerSettings::default();
        let StartedEngine {
            engine,
            audio_state,
        } = start_engine(
            EnginePlan {
                model: &model,
                timeline: &plan.timeline,
                settings,
                keymap: &keymap,
                sequence: song_sequence(song.as_ref(), 1.0),
            },
            audio_mode,
            soundfont.as_deref(),
        )?;
        let awaiting_device = audio_mode == AudioMode::Device
            && matches!(audio_state, AudioState::Wall(_))
            && !output::device_available();
        Ok(Session {
            model_source: model_source.to_owned(),
            model,
            model_defaults,
            song,
            timeline: plan.timeline,
            rules: plan.rules,
            dance_path: plan.dance_path,
            rules_path: plan.rules_path,
            edits_dir: plan.edits_dir,
            dance_unsaved: false,
            rules_unsaved: false,
            settings,
            keymap,
            data_dir,
            user_dir,
            audio_mode,
            soundfont,
            midi_out: None,
            volume: 1.0,
            loop_range: None,
            wind: Wind::default(),
            live_scales: LiveScales::NONE,
            tempo_scale: 1.0,
            awaiting_device,
            engine,
            audio_state,
            playing: false,
            holding: false,
            floor_plan: steps::FloorPlanCache::default(),
        })
    }

    /// The model name or file the session was opened with.
    pub fn model_source(&self) -> &str {
        &self.model_source
    }

    /// The model danced: skeleton, dynamics as edited, and the pool with the user's postures.
    pub fn model(&self) -> &Arc<Model> {
        &self.model
    }

    /// The song, if one is open.
    pub fn song(&self) -> Option<&Song> {
        self.song.as_ref()
    }

    /// The dance as edited.
    pub fn timeline(&self) -> &Timeline {
        &self.timeline
    }

    /// The mapping rules as edited.
    pub fn rules(&self) -> &MappingRules {
        &self.rules
    }

    /// Where the dance is saved (`SONG.dance.toml`), if there is a song.
    pub fn dance_path(&self) -> Option<&Path> {
        self.dance_path.as_deref()
    }

    /// The mapping file the rules came from and are saved to (`None`: the auto-choreographer's).
    pub fn rules_path(&self) -> Option<&Path> {
        self.rules_path.as_deref()
    }

    /// Whether the dance has edits that are not saved.
    pub fn dance_unsaved(&self) -> bool {
        self.dance_unsaved
    }

    /// Whether the rules have edits that are not saved.
    pub fn rules_unsaved(&self) -> bool {
        self.rules_unsaved
    }

    /// Whether the dance or the rules have unsaved edits.
    pub fn has_unsaved_edits(&self) -> bool {
        self.dance_unsaved || self.rules_unsaved
    }

    /// Lets the unsaved edits go: nothing asks about them any more (the user chose to discard
    /// them, or to quit without saving).
    pub fn forget_unsaved_edits(&mut self) {
        self.dance_unsaved = false;
        self.rules_unsaved = false;
    }

    /// How the dance is performed (rate, tempo fit, wind, ground).
    pub fn performer_settings(&self) -> PerformerSettings {
        self.settings
    }

    /// MIDI keys → postures.
    pub fn keymap(&self) -> &KeyMap {
        &self.keymap
    }

    /// The folder of the user's posture pools (its parent holds key maps and takes).
    pub fn user_dir(&self) -> &Path {
        &self.user_dir
    }

    /// The user's data folder, which holds takes, recovery copies and the edits of bundled
    /// songs (see [`Session::with_data_dir`]).
    pub fn data_dir(&self) -> &Path {
        &self.data_dir
    }

    /// The MIDI output port the song and the keys go to, if any.
    pub fn midi_out(&self) -> Option<&str> {
        self.midi_out.as_deref()
    }

    /// Output gain, 0–2.
    pub fn volume(&self) -> f32 {
        self.volume
    }

    /// The looped range, song seconds.
    pub fn loop_range(&self) -> Option<TimeSpan> {
        self.loop_range
    }

    /// Playback tempo relative to the song's.
    pub fn tempo_scale(&self) -> f64 {
        self.tempo_scale
    }

    /// The engine (latest pose, stats, clock).
    pub fn engine(&mut self) -> &mut Engine {
        &mut self.engine
    }

    /// The instant the engine's clock counts from: live messages stamped against it are on the
    /// engine's time line.
    pub fn clock_origin(&self) -> std::time::Instant {
        self.engine.clock().origin()
    }

    /// The engine's counters.
    pub fn stats(&self) -> StatsSnapshot {
        self.engine.stats()
    }

    /// Sound device or wall clock.
    pub fn audio_state(&self) -> &AudioState {
        &self.audio_state
    }

    /// The song position the listener hears now, seconds.
    pub fn position_s(&self) -> f64 {
        self.engine.clock().read().position_s * self.tempo_scale
    }

    /// Length of the song (0 without one), seconds.
    pub fn song_end_s(&self) -> f64 {
        self.song.as_ref().map_or(0.0, |s| s.score.end_time_s())
    }

    /// Whether the song plays.
    pub fn is_playing(&self) -> bool {
        self.playing
    }

    /// Starts or pauses the song.
    pub fn set_playing(&mut self, playing: bool) {
        self.playing = playing;
        self.engine.send(Command::SetPlaying(playing));
    }

    /// Jumps to `time_s` (pose and sound together).
    pub fn seek(&mut self, time_s: f64) {
        let end = self.song_end_s().max(0.0);
        self.engine
            .seek(time_s.clamp(0.0, end.max(time_s.max(0.0))));
    }

    /// Loops `range` (song seconds) or stops looping.
    pub fn set_loop(&mut self, range: Option<TimeSpan>) {
        self.loop_range = range;
        let s = self.tempo_scale;
        self.engine.set_loop(range.map(|r| {
            let r = r.scaled(s);
            (r.start_s, r.end_s)
        }));
    }

    /// Output gain 0–2.
    pub fn set_volume(&mut self, volume: f32) {
        self.volume = volume.clamp(0.0, 2.0);
        self.engine.send(Command::Volume(self.volume));
    }

    /// Reopens the sound device when the one playing went away (unplugged, its server stopped),
    /// or when one is back after that or appears after a start without one (a JACK server
    /// started after the studio): the engine restarts on it at the same song position, playing
    /// on. Returns what happened, for the status bar. Call it every second or so.
    pub fn check_audio(&mut self) -> Option<String> {
        if self.audio_mode != AudioMode::Device {
            return None;
        }
        let lost = matches!(self.engine.source(), ClockSource::Audio(out) if out.is_lost());
        if lost {
            self.awaiting_device = true;
            let restarted = self.restart_engine();
            return Some(match (restarted, &self.audio_state) {
                (Ok(()), AudioState::Device(d)) => format!("audio device lost; reconnected: {d}"),
                _ => "audio device lost: playing on silently, reconnecting when it is back".into(),
            });
        }
        if self.awaiting_device
            && matches!(self.audio_state, AudioState::Wall(_))
            && output::device_available()
        {
            let restarted = self.restart_engine();
            if restarted.is_ok()
                && let AudioState::Device(d) = &self.audio_state
            {
                self.awaiting_device = false;
                return Some(format!("audio device found: {d}"));
            }
        }
        None
    }

    /// Plays the song at `scale` times its tempo (0.25–2), from where it is: the synth plays the
    /// notes that much sooner or later (same pitch) and the dance is performed to the scaled
    /// timeline, so the moves still land on the beats — with the physics in real time, they
    /// are fitted to the longer or shorter beats. Song times everywhere else stay the song's own.
    pub fn set_tempo_scale(&mut self, scale: f64) -> anyhow::Result<()> {
        let scale = if scale.is_finite() {
            scale.clamp(0.25, 2.0)
        } else {
            1.0
        };
        if scale != self.tempo_scale {
            let position_s = self.position_s();
            self.tempo_scale = scale;
            self.restart_engine_at(position_s)?;
        }
        Ok(())
    }

    /// Holds `pose` instead of the dance (posing), or dances again.
    pub fn hold_pose(&mut self, pose: Option<&Pose>) {
        self.holding = pose.is_some();
        self.engine
            .send(Command::HoldPose(pose.map(|p| Box::new(p.clone()))));
    }

    /// Whether a pose is held.
    pub fn is_holding(&self) -> bool {
        self.holding
    }

    /// Layers posture `index` of the pool live (the computer keyboard, a click) until released.
    pub fn trigger(&self, id: u16, posture: usize, extent: f32) {
        self.engine.send(Command::Trigger {
            id: TriggerId::Other(id),
            posture,
            extent,
        });
    }

    /// Releases what [`Session::trigger`] layered as `id`.
    pub fn release(&self, id: u16) {
        self.engine.send(Command::Release(TriggerId::Other(id)));
    }

    /// Sends a live MIDI message (from an input port or the computer keyboard).
    pub fn live_message(&self, bytes: [u8; 3]) {
        let t = self.engine.clock().origin().elapsed().as_secs_f64();
        if let Some(m) = crate::midi::live::message(t, &bytes) {
            self.engine.sender().live(m);
        }
    }

    /// Sends the song and the keys to the first MIDI output port whose name contains `wanted`
    /// (an external synth), muting the internal synth; `None` stops and unmutes it.
    pub fn set_midi_out(&mut self, wanted: Option<&str>) -> anyhow::Result<()> {
        match wanted {
            Some(wanted) => {
                let out = crate::midi::out::MidiOut::connect(wanted)?;
                self.midi_out = Some(out.port().to_owned());
                self.engine
                    .attach_midi_out(out)
                    .context("cannot start the MIDI-out thread")?;
                self.set_volume(0.0);
            }
            None => {
                self.engine.detach_midi_out();
                if self.midi_out.take().is_some() && self.volume == 0.0 {
                    self.set_volume(1.0);
                }
            }
        }
        Ok(())
    }

    /// Rebuilds the performer from the timeline, model and settings and hands it to the engine
    /// (no jump: it takes over where the song is).
    pub fn reload_performer(&mut self) -> anyhow::Result<()> {
        let timeline = scaled_timeline(&self.timeline, self.tempo_scale);
        let performer = Performer::new(&self.model, &timeline, self.settings)?;
        self.engine.load_performer(performer);
        Ok(())
    }

    /// Restarts the engine on the current model, song and dance, at the same position and with
    /// the same transport state.
    pub fn restart_engine(&mut self) -> anyhow::Result<()> {
        let position_s = self.position_s();
        self.restart_engine_at(position_s)
    }

    /// Restarts the engine at song time `position_s`.
    fn restart_engine_at(&mut self, position_s: f64) -> anyhow::Result<()> {
        let StartedEngine {
            engine,
            audio_state,
        } = start_engine(
            EnginePlan {
                model: &self.model,
                timeline: &scaled_timeline(&self.timeline, self.tempo_scale),
                settings: self.settings,
                keymap: &self.keymap,
                sequence: song_sequence(self.song.as_ref(), self.tempo_scale),
            },
            self.audio_mode,
            self.soundfont.as_deref(),
        )?;
        let old = std::mem::replace(&mut self.engine, engine);
        old.stop();
        self.audio_state = audio_state;
        self.engine.send(Command::Volume(self.volume));
        let LiveScales { stiffness, damping } = self.live_scales;
        if stiffness != 1.0 {
            self.engine.send(Command::LiveStiffness(stiffness));
        }
        if damping != 1.0 {
            self.engine.send(Command::LiveDamping(damping));
        }
        if position_s > 0.0 {
            self.engine.seek(position_s / self.tempo_scale);
        }
        if let Some(range) = self.loop_range {
            let r = range.scaled(self.tempo_scale);
            self.engine.set_loop(Some((r.start_s, r.end_s)));
        }
        if self.playing {
            self.engine.send(Command::SetPlaying(true));
        }
        // The external synth follows the new engine (the port it was on, if it is still there).
        if let Some(port) = self.midi_out.clone()
            && let Ok(out) = crate::midi::out::MidiOut::connect(&port)
        {
            self.engine
                .attach_midi_out(out)
                .context("cannot start the MIDI-out thread")?;
        }
        Ok(())
    }

    /// Opens another song: its saved dance and rules if it has them, else a new plan.
    pub fn open_song(&mut self, path: &Path) -> anyhow::Result<()> {
        let song = Song::load(path)?;
        let plan = plan_for(&self.model, Some(&song), &self.data_dir)?;
        self.song = Some(song);
        self.take_plan(plan);
        self.loop_range = None;
        self.playing = false;
        self.restart_engine_at(0.0)
    }

    /// Switches to another model: its own plan for the song (the dance names postures of the
    /// old pool), same position.
    pub fn set_model(&mut self, source: &str) -> anyhow::Result<()> {
        let model = Arc::new(load_model(source, &self.user_dir)?);
        let plan = plan_for(&model, self.song.as_ref(), &self.data_dir)?;
        self.model_source = source.to_owned();
        self.model_defaults = Arc::clone(&model);
        self.model = model;
        self.keymap = load_keymap(&self.model);
        self.take_plan(plan);
        self.holding = false;
        self.restart_engine()
    }

    /// A fresh dance and its rules, with nothing unsaved.
    fn take_plan(&mut self, plan: Plan) {
        self.timeline = plan.timeline;
        self.rules = plan.rules;
        self.dance_path = plan.dance_path;
        self.rules_path = plan.rules_path;
        self.edits_dir = plan.edits_dir;
        self.dance_unsaved = false;
        self.rules_unsaved = false;
    }
}
