//! The studio's document: the model, the song and its analysis, the dance (timeline) and its
//! mapping rules, the performer settings, and the running [`Engine`] that plays them — everything
//! the panels edit, with no UI in it, so tests drive it directly.
//!
//! Touch this when an edit needs to reach the engine. Edits that change what the dancer does
//! (keyframes, rules, dynamics, settings) rebuild the performer and hand it over with
//! [`Engine::load_performer`], which takes over where the song is without a jump; edits that
//! change the model's pool or the song restart the engine at the same position.

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::Context as _;

use crate::audio::clock::PlaybackClock;
use crate::audio::output;
use crate::audio::sequence::Sequence;
use crate::choreo::mapping::{MappingRules, OVERRIDE_SOURCE, mapping_path_for};
use crate::choreo::perform::{Performer, PerformerSettings};
use crate::choreo::schedule;
use crate::choreo::send::assign_send_times;
use crate::choreo::timeline::{Keyframe, Timeline};
use crate::engine::{ClockSource, Command, Engine, EngineCore, EngineSetup, StatsSnapshot};
use crate::midi::keymap::{self, KeyMap};
use crate::midi::{self, Score};
use crate::model::builtin;
use crate::model::file::Model;
use crate::model::user_pool;
use crate::physics::elastic::{JointDynamics, Style};
use crate::physics::wind::Wind;
use crate::pose::{Layer, Pose, Posture};
use crate::skeleton::{JointId, Skeleton};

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

/// The song being danced: its file, analysis and what the synth plays.
#[derive(Clone, Debug)]
pub struct Song {
    /// Where it was read from.
    pub path: PathBuf,
    /// Tempo, meter, beats, notes.
    pub score: Arc<Score>,
    /// The messages the synth plays.
    pub sequence: Arc<Sequence>,
}

impl Song {
    /// Reads and analyses the MIDI file at `path`.
    pub fn load(path: &Path) -> anyhow::Result<Song> {
        let bytes =
            std::fs::read(path).with_context(|| format!("{}: cannot read", path.display()))?;
        let score = midi::parse_score(&bytes, path)?;
        let sequence = Arc::new(Sequence::from_midi(&bytes, &score));
        Ok(Song {
            path: path.to_owned(),
            score: Arc::new(score),
            sequence,
        })
    }

    /// The song's name for people (file stem).
    pub fn name(&self) -> String {
        self.path
            .file_stem()
            .map_or_else(|| "song".into(), |s| s.to_string_lossy().into_owned())
    }
}

/// Where the engine's time comes from, for the status bar.
#[derive(Clone, Debug, PartialEq)]
pub enum AudioState {
    /// A device plays the song.
    Device(String),
    /// No device (or sound off): the monotonic clock.
    Wall(String),
}

/// The document and the engine playing it.
pub struct Session {
    /// The model name or file it was loaded from.
    pub model_source: String,
    /// The model (skeleton, dynamics, pool with the user's postures merged in).
    pub model: Arc<Model>,
    /// Its built-in form (to reset dynamics to).
    pub model_defaults: Arc<Model>,
    /// The song, if one is open.
    pub song: Option<Song>,
    /// The dance.
    pub timeline: Timeline,
    /// The rules the dance was made from.
    pub rules: MappingRules,
    /// Where the dance is saved (`SONG.dance.toml`).
    pub timeline_path: Option<PathBuf>,
    /// Where the rules are saved (`SONG.map.toml`).
    pub rules_path: Option<PathBuf>,
    /// Unsaved edits to the dance.
    pub timeline_dirty: bool,
    /// Unsaved edits to the rules.
    pub rules_dirty: bool,
    /// How the dance is performed.
    pub settings: PerformerSettings,
    /// The key map (MIDI keys → postures).
    pub keymap: KeyMap,
    /// Folder of the user's posture pools.
    pub user_dir: PathBuf,
    /// Sound on or off.
    pub audio_mode: AudioMode,
    /// The SoundFont asked for (`--soundfont`), if any.
    pub soundfont: Option<PathBuf>,
    /// The MIDI output port the song and the keys go to (an external synth), if any.
    pub midi_out: Option<String>,
    /// Output gain, 0–2.
    pub volume: f32,
    /// Loop range, seconds.
    pub loop_range: Option<(f64, f64)>,
    /// Wind on the dancer.
    pub wind: Wind,
    /// Live stiffness and damping scales (the physics panel's global sliders).
    pub live_scales: (f64, f64),
    /// Playback tempo relative to the song's (0.25–2; see [`Session::set_tempo_scale`]).
    pub tempo_scale: f64,
    /// Waiting for a sound device: the one playing went away and has not been reopened yet,
    /// or the host had none at the start (a JACK server not started yet).
    awaiting_device: bool,
    engine: Engine,
    audio_state: AudioState,
    playing: bool,
    /// A pose held instead of the dance (posing).
    holding: bool,
}

impl std::fmt::Debug for Session {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Session")
            .field("model", &self.model_source)
            .field("song", &self.song.as_ref().map(|s| &s.path))
            .finish_non_exhaustive()
    }
}

/// Loads a model (built-in name, model file or glTF) with the user's postures from `user_dir`.
pub fn load_model(source: &str, user_dir: &Path) -> anyhow::Result<Model> {
    let mut model = builtin::resolve(source)?;
    let path = user_pool::path_for(user_dir, model.skeleton.name());
    let user = user_pool::load(&path, &model.skeleton)?;
    for posture in user.postures() {
        model.pool.insert(posture.clone());
    }
    Ok(model)
}

/// The dance file beside a song: `songs/x.mid` → `songs/x.dance.toml`.
pub fn timeline_path_for(song: &Path) -> PathBuf {
    let stem = song
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    song.with_file_name(format!("{stem}.dance.toml"))
}

impl Session {
    /// Opens `model_source` dancing `song` (none: posing only), the song's sound from
    /// `soundfont` (none: the first found, see [`crate::audio::synth::find_soundfont`]).
    pub fn new(
        model_source: &str,
        song: Option<&Path>,
        user_dir: PathBuf,
        audio_mode: AudioMode,
        soundfont: Option<PathBuf>,
    ) -> anyhow::Result<Session> {
        let model = Arc::new(load_model(model_source, &user_dir)?);
        let model_defaults = Arc::clone(&model);
        let song = song.map(Song::load).transpose()?;
        let keymap = load_keymap(&model);
        let (timeline, rules, timeline_path, rules_path) = plan_for(&model, song.as_ref())?;
        let settings = PerformerSettings::default();
        let (engine, audio_state) = start_engine(
            &model,
            &timeline,
            settings,
            &keymap,
            song_sequence(song.as_ref(), 1.0),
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
            timeline,
            rules,
            timeline_path,
            rules_path,
            timeline_dirty: false,
            rules_dirty: false,
            settings,
            keymap,
            user_dir,
            audio_mode,
            soundfont,
            midi_out: None,
            volume: 1.0,
            loop_range: None,
            wind: Wind::default(),
            live_scales: (1.0, 1.0),
            tempo_scale: 1.0,
            awaiting_device,
            engine,
            audio_state,
            playing: false,
            holding: false,
        })
    }

    /// The engine (latest pose, stats, clock).
    pub fn engine(&mut self) -> &mut Engine {
        &mut self.engine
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

    /// Loops `[a, b)` or stops looping.
    pub fn set_loop(&mut self, range: Option<(f64, f64)>) {
        self.loop_range = range;
        let s = self.tempo_scale;
        self.engine.set_loop(range.map(|(a, b)| (a / s, b / s)));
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

    /// Wind from now on.
    pub fn set_wind(&mut self, wind: Wind) {
        self.wind = wind;
        self.settings.wind = wind;
        self.engine.send(Command::Wind(wind));
    }

    /// Scales every joint's stiffness and damping live.
    pub fn set_live_scales(&mut self, stiffness: f64, damping: f64) {
        self.live_scales = (stiffness, damping);
        self.engine.send(Command::LiveDynamics(stiffness, damping));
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
            id: crate::engine::TriggerId::Other(id),
            posture,
            extent,
        });
    }

    /// Releases what [`Session::trigger`] layered as `id`.
    pub fn release(&self, id: u16) {
        self.engine
            .send(Command::Release(crate::engine::TriggerId::Other(id)));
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
        let (engine, audio_state) = start_engine(
            &self.model,
            &scaled_timeline(&self.timeline, self.tempo_scale),
            self.settings,
            &self.keymap,
            song_sequence(self.song.as_ref(), self.tempo_scale),
            self.audio_mode,
            self.soundfont.as_deref(),
        )?;
        let old = std::mem::replace(&mut self.engine, engine);
        old.stop();
        self.audio_state = audio_state;
        self.engine.send(Command::Volume(self.volume));
        let (k, c) = self.live_scales;
        if (k, c) != (1.0, 1.0) {
            self.engine.send(Command::LiveDynamics(k, c));
        }
        if position_s > 0.0 {
            self.engine.seek(position_s / self.tempo_scale);
        }
        if let Some((a, b)) = self.loop_range {
            let s = self.tempo_scale;
            self.engine.set_loop(Some((a / s, b / s)));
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
        let plan = plan_for(&self.model, Some(&song))?;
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
        let plan = plan_for(&model, self.song.as_ref())?;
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
        let (timeline, rules, timeline_path, rules_path) = plan;
        self.timeline = timeline;
        self.rules = rules;
        self.timeline_path = timeline_path;
        self.rules_path = rules_path;
        self.timeline_dirty = false;
        self.rules_dirty = false;
    }

    /// The model's default dynamics (every joint without an override).
    pub fn dynamics(&self) -> JointDynamics {
        self.model.dynamics
    }

    /// A joint's dynamics (its override over the default).
    pub fn joint_dynamics(&self, joint: JointId) -> JointDynamics {
        self.model
            .dynamics
            .with_override(&self.model.skeleton.joint(joint).dynamics)
    }

    /// Sets the model's default dynamics (clamped into the UI's ranges) and reloads the dance.
    pub fn set_dynamics(&mut self, dynamics: JointDynamics) -> anyhow::Result<()> {
        let mut model = (*self.model).clone();
        model.dynamics = dynamics.clamped();
        self.model = Arc::new(model);
        self.reload_performer()
    }

    /// Sets one joint's dynamics (an override; `None` clears it) and reloads the dance.
    pub fn set_joint_dynamics(
        &mut self,
        joint: JointId,
        dynamics: Option<JointDynamics>,
    ) -> anyhow::Result<()> {
        let mut joints = self.model.skeleton.joints().to_vec();
        let o = &mut joints[joint.index()].dynamics;
        match dynamics.map(|d| d.clamped()) {
            Some(d) => {
                o.inertia = Some(d.inertia);
                o.damping = Some(d.damping);
                o.stiffness = Some(d.stiffness);
            }
            None => *o = Default::default(),
        }
        let mut model = (*self.model).clone();
        model.skeleton = Skeleton::new(self.model.skeleton.name(), joints)?;
        self.model = Arc::new(model);
        self.reload_performer()
    }

    /// Restyles every joint's dynamics from the model's defaults (the paper's §5.2 styles;
    /// `None`: the defaults) and reloads the dance.
    pub fn apply_style(&mut self, style: Option<Style>) -> anyhow::Result<()> {
        let defaults = Arc::clone(&self.model_defaults);
        let mut joints = defaults.skeleton.joints().to_vec();
        if let Some(s) = style {
            for j in &mut joints {
                if j.dynamics != Default::default() {
                    let d = defaults
                        .dynamics
                        .with_override(&j.dynamics)
                        .styled(s)
                        .clamped();
                    j.dynamics.inertia = Some(d.inertia);
                    j.dynamics.damping = Some(d.damping);
                    j.dynamics.stiffness = Some(d.stiffness);
                }
            }
        }
        let mut model = (*defaults).clone();
        model.dynamics = style.map_or(defaults.dynamics, |s| defaults.dynamics.styled(s).clamped());
        model.skeleton = Skeleton::new(defaults.skeleton.name(), joints)?;
        self.model = Arc::new(model);
        self.reload_performer()
    }

    /// Whether the stiffness is fitted to the tempo (see [`PerformerSettings::tempo_fit`]).
    pub fn set_tempo_fit(&mut self, on: bool) -> anyhow::Result<()> {
        self.settings.tempo_fit = on.then_some(crate::choreo::perform::DEFAULT_TEMPO_FIT);
        self.reload_performer()
    }

    /// Puts a keyframe of `layers` landing at `time_s` (a manual override: regenerating keeps it),
    /// replacing one within 10 ms of it; returns its index in the timeline.
    pub fn assign(
        &mut self,
        time_s: f64,
        layers: Vec<Layer>,
        style: Option<Style>,
    ) -> anyhow::Result<usize> {
        self.timeline
            .keyframes
            .retain(|k| (k.time_s - time_s).abs() >= 0.01);
        let keyframe = Keyframe {
            time_s,
            send_s: time_s,
            layers,
            style,
            source: OVERRIDE_SOURCE.to_owned(),
        };
        self.timeline.keyframes.push(keyframe);
        let index = self.resort_and_send(time_s);
        self.edited()?;
        Ok(index)
    }

    /// Moves keyframe `index` to land at `time_s` (it becomes an override); returns its new index.
    pub fn move_keyframe(&mut self, index: usize, time_s: f64) -> anyhow::Result<usize> {
        let Some(k) = self.timeline.keyframes.get_mut(index) else {
            anyhow::bail!("no keyframe {index}");
        };
        let time_s = time_s.max(0.0);
        k.time_s = time_s;
        k.source = OVERRIDE_SOURCE.to_owned();
        let index = self.resort_and_send(time_s);
        self.edited()?;
        Ok(index)
    }

    /// Deletes keyframe `index`.
    pub fn delete_keyframe(&mut self, index: usize) -> anyhow::Result<()> {
        if index < self.timeline.keyframes.len() {
            self.timeline.keyframes.remove(index);
            self.edited()?;
        }
        Ok(())
    }

    /// Replaces the dance for keyframes landing in `range_s` with a fresh plan from the rules,
    /// keeping manual overrides (see [`schedule::regenerate`]).
    pub fn regenerate(&mut self, range_s: Range<f64>) -> anyhow::Result<()> {
        let Some(song) = &self.song else {
            anyhow::bail!("open a song first");
        };
        self.timeline = schedule::regenerate(
            &self.timeline,
            range_s,
            &song.score,
            &self.model,
            Some(&self.rules),
        )?;
        self.edited()
    }

    /// The rules were edited: plan the whole song again from them, keeping manual overrides.
    pub fn rules_edited(&mut self) -> anyhow::Result<()> {
        self.rules_dirty = true;
        self.rules.check_postures(&self.model.pool)?;
        let end = self.song_end_s() + 1.0;
        self.regenerate(0.0..end)
    }

    /// Saves the dance (atomically) beside the song.
    pub fn save_timeline(&mut self) -> anyhow::Result<PathBuf> {
        let path = self
            .timeline_path
            .clone()
            .or_else(|| self.song.as_ref().map(|s| timeline_path_for(&s.path)))
            .context("no song open: nowhere to save the dance")?;
        self.timeline
            .save(&path)
            .with_context(|| format!("{}: cannot save", path.display()))?;
        self.timeline_path = Some(path.clone());
        self.timeline_dirty = false;
        Ok(path)
    }

    /// Saves the rules (atomically) beside the song.
    pub fn save_rules(&mut self) -> anyhow::Result<PathBuf> {
        let path = self
            .rules_path
            .clone()
            .or_else(|| self.song.as_ref().map(|s| mapping_path_for(&s.path)))
            .context("no song open: nowhere to save the rules")?;
        let mut rules = self.rules.clone();
        rules.model = Some(self.model.skeleton.name().to_owned());
        rules
            .save(&path)
            .with_context(|| format!("{}: cannot save", path.display()))?;
        self.rules_path = Some(path.clone());
        self.rules_dirty = false;
        Ok(path)
    }

    /// Reads the saved dance back (discarding unsaved edits).
    pub fn reload_timeline(&mut self) -> anyhow::Result<()> {
        let path = self
            .timeline_path
            .clone()
            .context("the dance has not been saved yet")?;
        let timeline = Timeline::load(&path)?;
        timeline
            .check_postures(&self.model.pool)
            .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        self.timeline = timeline;
        self.timeline_dirty = false;
        self.reload_performer()
    }

    /// Saves the pose as a new user posture `name` (atomically, in the user's pool file) and puts
    /// it in the pool at once.
    pub fn save_posture(&mut self, name: &str, pose: &Pose) -> anyhow::Result<PathBuf> {
        let name = name.trim();
        if name.is_empty() || name.contains(char::is_whitespace) {
            anyhow::bail!("a posture name is one word (letters, digits, _): `{name}`");
        }
        let posture = Posture::from_pose(name, pose, 1e-3);
        let path = user_pool::path_for(&self.user_dir, self.model.skeleton.name());
        user_pool::save_posture(&path, &self.model.skeleton, posture.clone())?;
        let mut model = (*self.model).clone();
        model.pool.insert(posture.clone());
        self.model = Arc::new(model);
        let mut defaults = (*self.model_defaults).clone();
        defaults.pool.insert(posture);
        self.model_defaults = Arc::new(defaults);
        self.restart_engine()?;
        Ok(path)
    }

    /// Whether posture `name` is the user's own (presets cannot be renamed or deleted).
    pub fn is_user_posture(&self, name: &str) -> bool {
        let path = user_pool::path_for(&self.user_dir, self.model.skeleton.name());
        user_pool::load(&path, &self.model.skeleton)
            .map(|p| p.get(name).is_some())
            .unwrap_or(false)
    }

    /// Deletes the user's posture `name` (its file saved atomically). Keyframes using it are
    /// dropped from the dance.
    pub fn delete_posture(&mut self, name: &str) -> anyhow::Result<()> {
        self.edit_user_pool(|pool| {
            pool.remove(name)
                .map(|_| ())
                .with_context(|| format!("`{name}` is not one of your postures"))
        })?;
        let before = self.timeline.keyframes.len();
        self.timeline
            .keyframes
            .retain(|k| k.layers.iter().all(|l| l.posture != name));
        if self.timeline.keyframes.len() != before {
            self.timeline_dirty = true;
        }
        self.reload_model_pool()
    }

    /// Renames the user's posture `from` to `to`, in its file and in the dance.
    pub fn rename_posture(&mut self, from: &str, to: &str) -> anyhow::Result<()> {
        let to = to.trim();
        if to.is_empty() || to.contains(char::is_whitespace) {
            anyhow::bail!("a posture name is one word (letters, digits, _): `{to}`");
        }
        if self.model.pool.get(to).is_some() {
            anyhow::bail!("there is already a posture `{to}`");
        }
        self.edit_user_pool(|pool| {
            if pool.rename(from, to) {
                Ok(())
            } else {
                anyhow::bail!("`{from}` is not one of your postures")
            }
        })?;
        for k in &mut self.timeline.keyframes {
            for l in &mut k.layers {
                if l.posture == from {
                    l.posture = to.to_owned();
                    self.timeline_dirty = true;
                }
            }
        }
        self.reload_model_pool()
    }

    fn edit_user_pool(
        &mut self,
        edit: impl FnOnce(&mut crate::pose::PosturePool) -> anyhow::Result<()>,
    ) -> anyhow::Result<()> {
        let path = user_pool::path_for(&self.user_dir, self.model.skeleton.name());
        let mut pool = user_pool::load(&path, &self.model.skeleton)?;
        edit(&mut pool)?;
        user_pool::save(&path, &self.model.skeleton, &pool)
            .with_context(|| format!("{}: cannot save", path.display()))?;
        Ok(())
    }

    fn reload_model_pool(&mut self) -> anyhow::Result<()> {
        let fresh = load_model(&self.model_source, &self.user_dir)?;
        let mut model = (*self.model).clone();
        model.pool = fresh.pool.clone();
        self.model = Arc::new(model);
        let mut defaults = (*self.model_defaults).clone();
        defaults.pool = fresh.pool;
        self.model_defaults = Arc::new(defaults);
        self.keymap = load_keymap(&self.model);
        self.restart_engine()
    }

    /// Binds MIDI `key` to posture `posture` (pool index) with the velocity's extent and saves
    /// the key map (atomically) in the user folder.
    pub fn bind_key(&mut self, key: u8, posture: Option<usize>) -> anyhow::Result<PathBuf> {
        self.keymap.bind(
            key,
            posture.map(|p| keymap::KeyBinding {
                posture: p,
                extent: None,
            }),
        );
        self.engine
            .send(Command::KeyMap(Box::new(self.keymap.clone())));
        let path = self.keymap_path();
        self.keymap
            .save(&path, &self.model.pool)
            .with_context(|| format!("{}: cannot save", path.display()))?;
        Ok(path)
    }

    /// Plays the keys through `keymap` (a `--keymap` file) from now on, without saving it.
    pub fn use_keymap(&mut self, keymap: KeyMap) {
        self.keymap = keymap;
        self.engine
            .send(Command::KeyMap(Box::new(self.keymap.clone())));
    }

    /// Where this model's key map is saved.
    pub fn keymap_path(&self) -> PathBuf {
        self.user_dir
            .parent()
            .map_or_else(|| PathBuf::from("keymaps"), |d| d.join("keymaps"))
            .join(format!("{}.toml", self.model.skeleton.name()))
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

    /// Sends a live MIDI message (from an input port or the computer keyboard).
    pub fn live_message(&self, bytes: [u8; 3]) {
        let t = self.engine.clock().origin().elapsed().as_secs_f64();
        if let Some(m) = crate::midi::live::message(t, &bytes) {
            self.engine.sender().live(m);
        }
    }

    /// Keyframes sorted by landing time, the send time of the one landing at `time_s`
    /// recomputed (the others keep theirs); returns its index in the timeline.
    fn resort_and_send(&mut self, time_s: f64) -> usize {
        let keyframes = &mut self.timeline.keyframes;
        keyframes.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
        let recompute: Vec<bool> = keyframes.iter().map(|k| k.time_s == time_s).collect();
        assign_send_times(keyframes, &self.model, &recompute);
        self.timeline.sort();
        self.timeline
            .keyframes
            .iter()
            .position(|k| k.time_s == time_s)
            .unwrap_or(0)
    }

    fn edited(&mut self) -> anyhow::Result<()> {
        self.timeline_dirty = true;
        self.reload_performer()
    }
}

/// A dance, its rules, and the files they are saved to.
type Plan = (Timeline, MappingRules, Option<PathBuf>, Option<PathBuf>);

/// The dance for `song` on `model`: its saved dance if one exists and suits the model, else a
/// plan from its rules (or the auto-choreographer's).
fn plan_for(model: &Model, song: Option<&Song>) -> anyhow::Result<Plan> {
    let Some(song) = song else {
        return Ok((
            Timeline {
                model: model.skeleton.name().to_owned(),
                song: None,
                keyframes: Vec::new(),
            },
            MappingRules::default(),
            None,
            None,
        ));
    };
    let crate::choreo::plan::Plan {
        mut timeline,
        rules,
        mapping: rules_path,
    } = crate::choreo::plan::plan(&song.score, model, Some(&song.path), None)?;
    let dance = timeline_path_for(&song.path);
    if dance.is_file()
        && let Ok(saved) = Timeline::load(&dance)
        && saved.model == model.skeleton.name()
        && saved.check_postures(&model.pool).is_ok()
    {
        timeline = saved;
    }
    Ok((timeline, rules, Some(dance), rules_path))
}

/// The song's messages at `scale` times its tempo (none without a song).
fn song_sequence(song: Option<&Song>, scale: f64) -> Arc<Sequence> {
    match song {
        None => Arc::new(Sequence::empty()),
        Some(s) if scale == 1.0 => Arc::clone(&s.sequence),
        Some(s) => {
            let messages = s
                .sequence
                .messages()
                .iter()
                .map(|m| crate::audio::sequence::TimedMessage {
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
    }
    t
}

fn load_keymap(model: &Model) -> KeyMap {
    let own = keymap::user_keymap_path(model.skeleton.name());
    if own.is_file()
        && let Ok(k) = KeyMap::load(&own, &model.pool)
    {
        return k;
    }
    KeyMap::default_for(&model.pool)
}

fn start_engine(
    model: &Arc<Model>,
    timeline: &Timeline,
    settings: PerformerSettings,
    keymap: &KeyMap,
    sequence: Arc<Sequence>,
    audio_mode: AudioMode,
    soundfont: Option<&Path>,
) -> anyhow::Result<(Engine, AudioState)> {
    let performer = Box::new(Performer::new(model, timeline, settings)?);
    let core = EngineCore::new(Arc::clone(model), performer, keymap.clone());
    let clock = Arc::new(PlaybackClock::new(FALLBACK_RATE_HZ));
    let (audio, state) = match audio_mode {
        AudioMode::Off => (None, AudioState::Wall("sound off".into())),
        AudioMode::Device => match output::open_default(Arc::clone(&sequence), soundfont, &clock) {
            Ok((out, tx, synth)) => {
                let state = AudioState::Device(format!(
                    "{} at {} Hz, {synth}",
                    out.description, out.sample_rate_hz
                ));
                (Some((ClockSource::Audio(out), tx)), state)
            }
            Err(e) => (None, AudioState::Wall(format!("no audio device ({e})"))),
        },
    };
    let engine = Engine::start(
        EngineSetup {
            core,
            sequence,
            rate_hz: settings.rate_hz,
        },
        clock,
        audio,
    )
    .context("cannot start the engine thread")?;
    Ok((engine, state))
}
