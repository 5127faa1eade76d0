//! The studio window: menu bar, the panels around the viewport, the transport and timeline at the
//! bottom, the status bar, keyboard shortcuts, the help window, persisted settings and the
//! recovery copy. [`StudioApp::ui`] is the whole frame, so `egui_kittest` drives it headless.
//!
//! Touch this to move panels around or add a shortcut (and list it in [`SHORTCUTS`]).

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use egui::{Color32, RichText};
use glam::{Quat, Vec3};
use serde::{Deserialize, Serialize};

use super::midi_ui::MidiPanel;
use super::posing::PoseEditor;
use super::session::{AudioMode, AudioState, Session};
use super::viewport::{Thumbnails, ViewEvent, ViewScene, Viewport};
use super::{mapping_ui, panels, timeline_ui};
use crate::midi::keymap::KeyMap;
use crate::pose::Pose;

/// Every keyboard shortcut, for the help window.
pub const SHORTCUTS: &[(&str, &str)] = &[
    ("Space", "play / pause"),
    ("Home", "frame the model"),
    ("Ctrl+S", "save the dance and the rules"),
    ("Ctrl+O", "open a MIDI file"),
    ("Ctrl+Z / Ctrl+Shift+Z (Ctrl+Y)", "undo / redo posing"),
    ("Tab", "switch between dancing and posing"),
    ("F (pose mode, over a joint)", "fix / unfix the joint"),
    ("1 2 3 (pose mode)", "springs across 1, 2 or 3 bones"),
    ("Left / Right arrow", "seek 5 s back / forward"),
    (
        "L",
        "loop the bar range selected in the timeline (again: stop looping)",
    ),
    ("F1", "this help"),
    (
        "A W S E D F T G Y H U J K (dance mode)",
        "play postures like a MIDI keyboard from middle C",
    ),
    (
        "Left-drag a joint",
        "pose it (the spring model moves the rest)",
    ),
    ("Left-drag empty space", "orbit"),
    ("Right/middle-drag, Shift+left-drag", "pan"),
    ("Scroll", "zoom (over the timeline: zoom the timeline)"),
];

/// The computer keyboard as a MIDI keyboard: key → semitones above middle C (C4 = 60).
pub const KEYBOARD_NOTES: &[(egui::Key, u8)] = &[
    (egui::Key::A, 0),
    (egui::Key::W, 1),
    (egui::Key::S, 2),
    (egui::Key::E, 3),
    (egui::Key::D, 4),
    (egui::Key::F, 5),
    (egui::Key::T, 6),
    (egui::Key::G, 7),
    (egui::Key::Y, 8),
    (egui::Key::H, 9),
    (egui::Key::U, 10),
    (egui::Key::J, 11),
    (egui::Key::K, 12),
];

/// Seconds between recovery copies of unsaved edits.
pub const AUTOSAVE_INTERVAL_S: f64 = 30.0;

/// The eframe storage key of [`Settings`].
pub const SETTINGS_KEY: &str = "pirouette-studio";

/// What the studio remembers between runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Settings {
    /// The last model.
    pub model: String,
    /// The last song.
    pub song: Option<PathBuf>,
    /// Output gain.
    pub volume: f32,
    /// MSAA samples of the viewport.
    pub samples: u32,
    /// Resolution of the 3-D view relative to the screen (`None`: full).
    pub render_scale: Option<f32>,
    /// Springs across this many bones.
    pub hops: u8,
    /// Left panel tab.
    pub left_tab: LeftTab,
    /// Right panel tab.
    pub right_tab: RightTab,
    /// The computer keyboard plays postures even with a MIDI device connected.
    pub keyboard_always: bool,
    /// Camera yaw, radians.
    pub camera_yaw_rad: f32,
    /// glTF characters opened before (offered in the model pool).
    pub characters: Vec<String>,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            model: "human".into(),
            song: None,
            volume: 0.8,
            samples: 1,
            render_scale: None,
            hops: 3,
            left_tab: LeftTab::Postures,
            right_tab: RightTab::Mapping,
            keyboard_always: false,
            camera_yaw_rad: 0.5,
            characters: Vec::new(),
        }
    }
}

/// Tabs of the left panel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum LeftTab {
    /// The model pool.
    Models,
    /// The posture pool.
    Postures,
    /// The physics.
    Physics,
}

/// Tabs of the right panel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum RightTab {
    /// The mapping rules.
    Mapping,
    /// MIDI input, key map, recording.
    Midi,
}

/// Whether the viewport shows the dance or the pose being edited.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// The engine's dancer.
    Dance,
    /// The pose editor (the engine holds the same pose).
    Pose,
}

/// How the studio starts.
#[derive(Clone, Debug)]
pub struct StudioOptions {
    /// The song (default: the last one, else the bundled groove).
    pub song: Option<PathBuf>,
    /// The model (default: the last one, else the human).
    pub model: Option<String>,
    /// Start playing at once.
    pub play: bool,
    /// Sound through the default device, or off.
    pub audio: AudioMode,
    /// Folder of the user's postures (default: the user data folder).
    pub user_dir: Option<PathBuf>,
    /// Connect to MIDI inputs.
    pub midi: bool,
    /// Only MIDI inputs whose name contains this (case-insensitive); `None`: every input.
    pub midi_port: Option<String>,
    /// Opened by `pirouette live`: the MIDI panel in front and playing at once; without a song
    /// (none given) the keys drive the dancer alone.
    pub live: bool,
    /// The key map for the first model (a `--keymap` file), instead of the user's own.
    pub keymap: Option<KeyMap>,
    /// The SoundFont for the song's sound (default: the first found).
    pub soundfont: Option<PathBuf>,
    /// Send the song and the keys to the first MIDI output port whose name contains this.
    pub midi_out: Option<String>,
    /// Measure frame times for this many seconds (playing), print them and close.
    pub measure_s: Option<f64>,
    /// When the studio was asked for (the first frame is timed from here).
    pub started: Option<Instant>,
    /// The depth format of the window's egui pass, if it has one: [`super::run`] asks eframe
    /// for [`super::viewport::window_depth_format`], so that the 3-D view draws straight into
    /// the window ([`Viewport::window_depth`]); a test harness's pass has none.
    pub window_depth: Option<wgpu::TextureFormat>,
}

impl Default for StudioOptions {
    fn default() -> Self {
        Self {
            song: None,
            model: None,
            play: false,
            audio: AudioMode::Device,
            user_dir: None,
            midi: true,
            midi_port: None,
            live: false,
            keymap: None,
            soundfont: None,
            midi_out: None,
            measure_s: None,
            started: None,
            window_depth: None,
        }
    }
}

/// A message for the status bar.
#[derive(Clone, Debug)]
struct Notice {
    text: String,
    error: bool,
    at: Instant,
}

/// The bundled song the studio opens first.
pub fn bundled_song() -> PathBuf {
    let here = Path::new(env!("CARGO_MANIFEST_DIR")).join("songs/groove_44.mid");
    if here.is_file() {
        here
    } else {
        PathBuf::from("songs/groove_44.mid")
    }
}

/// The studio.
pub struct StudioApp {
    /// The document and engine.
    pub session: Session,
    /// The pose editor.
    pub editor: PoseEditor,
    /// Dance or pose.
    pub mode: Mode,
    /// The viewport.
    pub viewport: Viewport,
    /// Remembered settings.
    pub settings: Settings,
    /// The timeline's view and selection.
    pub timeline: timeline_ui::TimelineView,
    /// The posture panel's state.
    pub postures: panels::PosturePanel,
    /// The physics panel's state.
    pub physics: panels::PhysicsPanel,
    /// The model pool's entries.
    pub models: panels::ModelPanel,
    /// The mapping panel's state.
    pub mapping: mapping_ui::MappingPanel,
    /// The MIDI panel's state.
    pub midi: MidiPanel,
    /// Thumbnails of postures and models.
    pub thumbnails: Thumbnails,
    /// Last frame's time, milliseconds (UI + 3-D view).
    pub frame_ms: f32,
    /// Whether the help window is open.
    pub show_help: bool,
    /// A question before discarding unsaved edits: what to do on "discard".
    pub confirm: Option<Pending>,
    render_state: Option<eframe::egui_wgpu::RenderState>,
    notice: Option<Notice>,
    frame_started: Instant,
    last_autosave: Instant,
    started: Instant,
    first_frame_s: Option<f64>,
    keys_down: Vec<u8>,
    dance_pose: Pose,
    dance_positions: Vec<Vec3>,
    dance_rotations: Vec<Quat>,
    quit_requested: bool,
    measure: Option<Measure>,
    next_audio_check: Instant,
}

/// Frame times gathered for `--measure`.
#[derive(Clone, Debug)]
struct Measure {
    seconds: f64,
    start: Option<Instant>,
    last: Option<Instant>,
    intervals_ms: Vec<f64>,
    work_ms: Vec<f64>,
}

/// What `--measure` found: frame intervals (vsync off, so the time a whole frame takes), the
/// CPU time of the UI and 3-D view per frame, and the time to the first frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameFigures {
    /// Frames measured.
    pub frames: usize,
    /// Mean frame interval, ms.
    pub mean_ms: f64,
    /// 95th percentile frame interval, ms.
    pub p95_ms: f64,
    /// Mean CPU time in the studio's own code per frame, ms.
    pub work_ms: f64,
    /// From start to the first frame, s.
    pub first_frame_s: f64,
}

impl Measure {
    fn figures(&self, first_frame_s: f64) -> FrameFigures {
        let mut v = self.intervals_ms.clone();
        v.sort_by(f64::total_cmp);
        let mean = v.iter().sum::<f64>() / v.len().max(1) as f64;
        let p95 = v
            .get(((v.len() as f64 - 1.0) * 0.95).round() as usize)
            .copied()
            .unwrap_or(0.0);
        FrameFigures {
            frames: v.len(),
            mean_ms: mean,
            p95_ms: p95,
            work_ms: self.work_ms.iter().sum::<f64>() / self.work_ms.len().max(1) as f64,
            first_frame_s,
        }
    }
}

/// Something waiting for "discard unsaved edits?".
#[derive(Clone, Debug, PartialEq)]
pub enum Pending {
    /// Open this song.
    OpenSong(PathBuf),
    /// Switch to this model.
    SetModel(String),
    /// Reload the saved dance.
    ReloadDance,
    /// Quit.
    Quit,
}

impl StudioApp {
    /// The studio on `options`, with remembered `settings` and eframe's wgpu device if any.
    pub fn new(
        options: StudioOptions,
        mut settings: Settings,
        render_state: Option<eframe::egui_wgpu::RenderState>,
    ) -> anyhow::Result<Self> {
        // A device the 3-D renderer cannot run on gets the stick-figure view instead.
        let render_state = render_state.filter(|rs| {
            let ok = crate::render::Renderer::supported_by(&rs.device);
            if !ok {
                eprintln!(
                    "pirouette: the GPU device lacks storage buffers in vertex shaders; \
                     the studio draws stick figures"
                );
            }
            ok
        });
        let model = options
            .model
            .clone()
            .unwrap_or_else(|| settings.model.clone());
        // `live` without a song dances to the keys alone; otherwise the last song, else the groove.
        let song = match (&options.song, options.live) {
            (Some(song), _) => Some(song.clone()),
            (None, true) => None,
            (None, false) => Some(
                settings
                    .song
                    .clone()
                    .filter(|p| p.is_file())
                    .unwrap_or_else(bundled_song),
            ),
        };
        let user_dir = options
            .user_dir
            .clone()
            .unwrap_or_else(crate::model::user_pool::default_dir);
        let mut session = match Session::new(
            &model,
            song.as_deref(),
            user_dir.clone(),
            options.audio,
            options.soundfont.clone(),
        ) {
            Ok(s) => s,
            // A remembered model or song that no longer loads: start on the defaults.
            Err(_) if options.model.is_none() && options.song.is_none() => {
                settings = Settings::default();
                Session::new(
                    "human",
                    Some(&bundled_song()),
                    user_dir,
                    options.audio,
                    options.soundfont.clone(),
                )?
            }
            Err(e) => return Err(e),
        };
        settings.model = session.model_source.clone();
        if !options.live || session.song.is_some() {
            settings.song = session.song.as_ref().map(|s| s.path.clone());
        }
        if let Some(keymap) = options.keymap.clone() {
            session.use_keymap(keymap);
        }

        if options.live {
            settings.right_tab = RightTab::Midi;
        }
        session.set_volume(settings.volume);
        if let Some(port) = &options.midi_out {
            // Mutes the internal synth for this run (the remembered volume stays).
            session.set_midi_out(Some(port))?;
        }
        let mut editor = PoseEditor::new(&session.model.skeleton);
        editor.hops = settings.hops;
        let mut viewport = Viewport::default();
        viewport.samples = settings.samples;
        viewport.render_scale = settings.render_scale.unwrap_or(1.0);
        viewport.window_depth = options.window_depth;
        viewport.camera.yaw_rad = settings.camera_yaw_rad;
        let n = session.model.skeleton.len();
        let midi = MidiPanel::new(&session, options.midi, options.midi_port.as_deref());
        let mut app = Self {
            editor,
            mode: Mode::Dance,
            viewport,
            timeline: timeline_ui::TimelineView::default(),
            postures: panels::PosturePanel::default(),
            physics: panels::PhysicsPanel::default(),
            models: panels::ModelPanel::default(),
            mapping: mapping_ui::MappingPanel::default(),
            midi,
            thumbnails: Thumbnails::default(),
            frame_ms: 0.0,
            show_help: false,
            confirm: None,
            render_state,
            notice: None,
            frame_started: Instant::now(),
            last_autosave: Instant::now(),
            started: options.started.unwrap_or_else(Instant::now),
            first_frame_s: None,
            keys_down: Vec::new(),
            dance_pose: Pose::rest(n),
            dance_positions: vec![Vec3::ZERO; n],
            dance_rotations: vec![Quat::IDENTITY; n],
            quit_requested: false,
            next_audio_check: Instant::now(),
            measure: options.measure_s.map(|seconds| Measure {
                seconds,
                start: None,
                last: None,
                intervals_ms: Vec::new(),
                work_ms: Vec::new(),
            }),
            settings,
            session,
        };
        // Live: the clock runs from the start, with a song or without (the keys' dancer moves
        // only while it does).
        if options.play || options.measure_s.is_some() || options.live {
            app.session.set_playing(true);
        }
        Ok(app)
    }

    /// Says `text` in the status bar.
    pub fn notify(&mut self, text: impl Into<String>) {
        self.notice = Some(Notice {
            text: text.into(),
            error: false,
            at: Instant::now(),
        });
    }

    /// Reports an error in the status bar.
    pub fn report(&mut self, e: &anyhow::Error) {
        let text = format!("{e:#}");
        self.notice = Some(Notice {
            text,
            error: true,
            at: Instant::now(),
        });
    }

    /// Runs `f` and reports its error, if any.
    pub fn attempt(&mut self, f: impl FnOnce(&mut Self) -> anyhow::Result<()>) {
        if let Err(e) = f(self) {
            self.report(&e);
        }
    }

    /// The last status-bar message.
    pub fn notice(&self) -> Option<&str> {
        self.notice.as_ref().map(|n| n.text.as_str())
    }

    /// Seconds from start to the first frame drawn.
    pub fn first_frame_s(&self) -> Option<f64> {
        self.first_frame_s
    }

    /// The wgpu device, if the studio draws with one.
    pub fn render_state(&self) -> Option<&eframe::egui_wgpu::RenderState> {
        self.render_state.as_ref()
    }

    /// Whether the dance or the rules have unsaved edits.
    pub fn has_unsaved_edits(&self) -> bool {
        self.session.timeline_dirty || self.session.rules_dirty
    }

    /// Does `pending` now, or asks first when there are unsaved edits.
    pub fn request(&mut self, pending: Pending) {
        if self.has_unsaved_edits() {
            self.confirm = Some(pending);
        } else {
            self.perform(pending);
        }
    }

    fn perform(&mut self, pending: Pending) {
        match pending {
            Pending::OpenSong(path) => self.attempt(|app| {
                app.session.open_song(&path)?;
                app.settings.song = Some(path.clone());
                app.timeline = timeline_ui::TimelineView::default();
                app.notify(format!("opened {}", path.display()));
                Ok(())
            }),
            Pending::SetModel(source) => self.attempt(|app| {
                app.session.set_model(&source)?;
                app.settings.model = source.clone();
                if crate::model::gltf_import::is_gltf_path(Path::new(&source))
                    && !app.settings.characters.contains(&source)
                {
                    app.settings.characters.push(source.clone());
                }
                app.editor = PoseEditor::new(&app.session.model.skeleton);
                app.editor.hops = app.settings.hops;
                app.mode = Mode::Dance;
                app.postures = panels::PosturePanel::default();
                app.physics = panels::PhysicsPanel::default();
                app.midi.model_changed(&app.session);
                app.resize_dance_buffers();
                app.notify(format!("model: {source}"));
                Ok(())
            }),
            Pending::ReloadDance => self.attempt(|app| {
                app.session.reload_timeline()?;
                app.notify("dance reloaded from its file");
                Ok(())
            }),
            Pending::Quit => {
                self.session.timeline_dirty = false;
                self.session.rules_dirty = false;
                self.quit_requested = true;
            }
        }
    }

    fn resize_dance_buffers(&mut self) {
        let n = self.session.model.skeleton.len();
        self.dance_pose = Pose::rest(n);
        self.dance_positions = vec![Vec3::ZERO; n];
        self.dance_rotations = vec![Quat::IDENTITY; n];
    }

    /// Saves the dance and the rules.
    pub fn save(&mut self) {
        self.attempt(|app| {
            let dance = app.session.save_timeline()?;
            let rules = app.session.save_rules()?;
            remove_recovery(&app.session);
            app.notify(format!("saved {} and {}", dance.display(), rules.display()));
            Ok(())
        });
    }

    /// Switches to posing, starting from the pose the dancer has now.
    pub fn start_posing(&mut self) {
        if self.mode == Mode::Pose {
            return;
        }
        self.update_dance_pose();
        // Where the dancer stands (a posture saved from it keeps only the rotations).
        self.editor.set_pose(self.dance_pose.clone());
        self.mode = Mode::Pose;
        self.session.hold_pose(Some(&self.editor.pose));
    }

    /// Back to dancing: the dancer springs from the held pose into the dance.
    pub fn start_dancing(&mut self) {
        self.editor.end_drag();
        self.mode = Mode::Dance;
        self.session.hold_pose(None);
    }

    /// The pose editor's pose changed: the engine holds it.
    pub fn pose_edited(&mut self) {
        if self.mode == Mode::Pose {
            self.session.hold_pose(Some(&self.editor.pose));
        }
    }

    /// World joint positions of the dancer as last drawn in dance mode.
    pub fn dance_positions(&self) -> Vec<Vec3> {
        self.dance_positions.clone()
    }

    fn update_dance_pose(&mut self) {
        let model = std::sync::Arc::clone(&self.session.model);
        let skeleton = &model.skeleton;
        let frame = self.session.engine().latest();
        if frame.pose.rotations.len() == skeleton.len() {
            self.dance_pose.clone_from(&frame.pose);
            self.dance_pose.forward_kinematics(
                skeleton,
                &mut self.dance_positions,
                &mut self.dance_rotations,
            );
        }
    }

    /// One frame of the whole studio.
    pub fn ui(&mut self, ui: &mut egui::Ui) {
        self.frame_started = Instant::now();
        let ctx = ui.ctx().clone();
        self.thumbnails.new_frame(4);
        self.midi.poll(&mut self.session);
        if Instant::now() >= self.next_audio_check {
            self.next_audio_check = Instant::now() + Duration::from_secs(1);
            if let Some(what) = self.session.check_audio() {
                self.notify(what);
            }
        }
        self.handle_files(&ctx);
        self.handle_keys(&ctx);
        // Closing the window with unsaved edits asks first.
        if ctx.input(|i| i.viewport().close_requested())
            && self.has_unsaved_edits()
            && !self.quit_requested
        {
            ctx.send_viewport_cmd(egui::ViewportCommand::CancelClose);
            self.confirm = Some(Pending::Quit);
        }

        egui::Panel::top("menu").show(ui, |ui| self.menu_bar(ui));
        egui::Panel::bottom("status").show(ui, |ui| self.status_bar(ui));
        egui::Panel::bottom("timeline")
            .resizable(true)
            .default_size(230.0)
            .show(ui, |ui| {
                timeline_ui::transport(self, ui);
                ui.separator();
                timeline_ui::timeline(self, ui);
            });
        egui::Panel::left("left")
            .resizable(true)
            .default_size(300.0)
            .show(ui, |ui| {
                ui.horizontal(|ui| {
                    ui.selectable_value(&mut self.settings.left_tab, LeftTab::Models, "Models");
                    ui.selectable_value(&mut self.settings.left_tab, LeftTab::Postures, "Postures");
                    ui.selectable_value(&mut self.settings.left_tab, LeftTab::Physics, "Physics");
                });
                ui.separator();
                match self.settings.left_tab {
                    LeftTab::Models => panels::models(self, ui),
                    LeftTab::Postures => panels::postures(self, ui),
                    LeftTab::Physics => panels::physics(self, ui),
                }
            });
        egui::Panel::right("right")
            .resizable(true)
            .default_size(300.0)
            .show(ui, |ui| {
                ui.horizontal(|ui| {
                    ui.selectable_value(
                        &mut self.settings.right_tab,
                        RightTab::Mapping,
                        "Mapping rules",
                    );
                    ui.selectable_value(&mut self.settings.right_tab, RightTab::Midi, "MIDI");
                });
                ui.separator();
                match self.settings.right_tab {
                    RightTab::Mapping => mapping_ui::panel(self, ui),
                    RightTab::Midi => {
                        egui::ScrollArea::vertical()
                            .id_salt("midi panel")
                            .show(ui, |ui| super::midi_ui::panel(self, ui));
                    }
                }
            });
        egui::CentralPanel::no_frame().show(ui, |ui| self.central(ui));

        self.dialogs(&ctx);
        self.autosave();
        if self.session.is_playing() || self.mode == Mode::Dance {
            // The dancer moves (and springs back) even while paused after an edit.
            ctx.request_repaint();
        }
        self.frame_ms = self.frame_started.elapsed().as_secs_f32() * 1000.0;
        if self.first_frame_s.is_none() {
            self.first_frame_s = Some(self.started.elapsed().as_secs_f64());
        }
        self.measure_frame(&ctx);
        if self.quit_requested {
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
    }

    fn menu_bar(&mut self, ui: &mut egui::Ui) {
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| {
                if ui.button("Open MIDI file…  (Ctrl+O)").clicked() {
                    self.open_dialog();
                    ui.close();
                }
                ui.menu_button("Bundled songs", |ui| {
                    for song in bundled_songs() {
                        let name = song
                            .file_name()
                            .map(|n| n.to_string_lossy().into_owned())
                            .unwrap_or_default();
                        if ui.button(name).clicked() {
                            self.request(Pending::OpenSong(song));
                            ui.close();
                        }
                    }
                });
                ui.separator();
                if ui.button("Save dance and rules  (Ctrl+S)").clicked() {
                    self.save();
                    ui.close();
                }
                if ui.button("Reload dance from file").clicked() {
                    self.request(Pending::ReloadDance);
                    ui.close();
                }
                ui.separator();
                if ui.button("Quit").clicked() {
                    self.request(Pending::Quit);
                    ui.close();
                }
            });
            ui.menu_button("Edit", |ui| {
                if ui
                    .add_enabled(
                        self.editor.can_undo(),
                        egui::Button::new("Undo pose  (Ctrl+Z)"),
                    )
                    .clicked()
                {
                    self.editor.undo();
                    self.pose_edited();
                }
                if ui
                    .add_enabled(
                        self.editor.can_redo(),
                        egui::Button::new("Redo pose  (Ctrl+Y)"),
                    )
                    .clicked()
                {
                    self.editor.redo();
                    self.pose_edited();
                }
            });
            ui.menu_button("View", |ui| {
                let skeleton = self.session.model.skeleton.clone();
                if ui.button("Front").clicked() {
                    self.viewport.look_from(&skeleton, 0.0);
                }
                if ui.button("Side").clicked() {
                    self.viewport
                        .look_from(&skeleton, std::f32::consts::FRAC_PI_2);
                }
                if ui.button("Three-quarter").clicked() {
                    self.viewport.look_from(&skeleton, 0.5);
                }
                if ui.button("Frame the model  (Home)").clicked() {
                    self.viewport.frame(&skeleton);
                }
                ui.separator();
                ui.label("Smoothing (MSAA)");
                ui.radio_value(&mut self.settings.samples, 1, "off (fastest)");
                ui.radio_value(&mut self.settings.samples, 4, "4× (smooth edges)");
                self.viewport.samples = self.settings.samples;
                ui.label("3-D resolution");
                let mut scale = self.viewport.render_scale;
                ui.radio_value(&mut scale, 1.0, "full");
                ui.radio_value(&mut scale, 0.5, "half (fast on software renderers)");
                if scale != self.viewport.render_scale {
                    self.viewport.render_scale = scale;
                    self.settings.render_scale = Some(scale);
                }
            });
            ui.menu_button("Help", |ui| {
                if ui.button("Keyboard shortcuts  (F1)").clicked() {
                    self.show_help = true;
                    ui.close();
                }
            });
            ui.separator();
            let title = format!(
                "{} — {}{}",
                self.session.model.skeleton.name(),
                self.session
                    .song
                    .as_ref()
                    .map_or_else(|| "no song".to_owned(), |s| s.name()),
                if self.has_unsaved_edits() { " •" } else { "" }
            );
            ui.label(RichText::new(title).strong());
        });
    }

    fn status_bar(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            let stats = self.session.stats();
            let audio = match self.session.audio_state() {
                AudioState::Device(d) => format!("audio: {d}"),
                AudioState::Wall(why) => format!("audio: {why}; wall clock"),
            };
            ui.label(format!(
                "engine: step {:.1} µs (max {:.0}), {} late of {}, {} dropped{}",
                stats.last_step_us,
                stats.max_step_us,
                stats.late_steps,
                stats.steps,
                stats.dropped,
                if stats.realtime { ", real-time" } else { "" }
            ));
            ui.separator();
            ui.label(audio);
            ui.separator();
            ui.label(format!("frame {:.1} ms", self.frame_ms));
            if let Some(n) = &self.notice
                && n.at.elapsed() < Duration::from_secs(12)
            {
                ui.separator();
                let color = if n.error {
                    Color32::from_rgb(255, 120, 100)
                } else {
                    Color32::from_rgb(150, 220, 150)
                };
                ui.label(RichText::new(&n.text).color(color));
            }
        });
    }

    fn central(&mut self, ui: &mut egui::Ui) {
        // Toolbar over the view.
        egui::Frame::new()
            .inner_margin(egui::Margin::symmetric(8, 4))
            .show(ui, |ui| {
                ui.horizontal(|ui| {
                    let mut mode = self.mode;
                    ui.selectable_value(&mut mode, Mode::Dance, "💃 Dance");
                    ui.selectable_value(&mut mode, Mode::Pose, "✋ Pose");
                    if mode != self.mode {
                        match mode {
                            Mode::Pose => self.start_posing(),
                            Mode::Dance => self.start_dancing(),
                        }
                    }
                    ui.separator();
                    ui.label("Springs across");
                    for h in 1..=3u8 {
                        ui.selectable_value(&mut self.editor.hops, h, format!("{h}"))
                            .on_hover_text(format!("springs join joints up to {h} bones apart"));
                    }
                    ui.label("bones");
                    self.settings.hops = self.editor.hops;
                    ui.checkbox(&mut self.editor.limits, "limits")
                        .on_hover_text(
                            "joint limits hold while dragging (off: any rotation, e.g. to raise an \
                         arm past what the skeleton file allows)",
                        );
                    ui.separator();
                    if ui
                        .add_enabled(self.editor.can_undo(), egui::Button::new("⟲ Undo"))
                        .clicked()
                    {
                        self.editor.undo();
                        self.pose_edited();
                    }
                    if ui
                        .add_enabled(self.editor.can_redo(), egui::Button::new("⟳ Redo"))
                        .clicked()
                    {
                        self.editor.redo();
                        self.pose_edited();
                    }
                    if ui.button("Rest pose").clicked() {
                        self.start_posing();
                        self.editor.reset();
                        self.pose_edited();
                    }
                });
            });
        let skeleton = self.session.model.skeleton.clone();
        let floor_y_m = self.session.settings.ground.map_or(0.0, |g| g.floor_y_m);
        let (positions, rotations) = match self.mode {
            Mode::Dance => {
                self.update_dance_pose();
                (self.dance_positions.clone(), self.dance_rotations.clone())
            }
            Mode::Pose => self.editor.world(&skeleton),
        };
        let fixed: Vec<_> = self.editor.fixed().collect();
        let scene = ViewScene {
            skeleton: &skeleton,
            positions: &positions,
            rotations: &rotations,
            floor_y_m,
            fixed: &fixed,
            dragging: self.editor.dragging(),
            interactive: true,
            fix_key: self.mode == Mode::Pose,
        };
        let rs = self.render_state.clone();
        let events = self.viewport.show(ui, rs.as_ref(), &scene);
        let names: Vec<&str> = fixed
            .iter()
            .map(|j| skeleton.joint(*j).name.as_str())
            .collect();
        let hint = match self.mode {
            Mode::Dance => "drag a joint to pose · click a joint to fix it".to_owned(),
            Mode::Pose => "drag a joint to pose · click (or F) to fix/free · Tab: dance".to_owned(),
        };
        let corner = self.viewport.rect.left_bottom() + egui::vec2(10.0, -10.0);
        ui.painter().text(
            corner,
            egui::Align2::LEFT_BOTTOM,
            format!(
                "fixed (red): {}\n{hint}",
                if names.is_empty() {
                    "none".to_owned()
                } else {
                    names.join(", ")
                }
            ),
            egui::FontId::proportional(12.0),
            Color32::from_rgb(235, 150, 140),
        );
        self.settings.camera_yaw_rad = self.viewport.camera.yaw_rad;
        for event in events {
            match event {
                ViewEvent::BeginDrag(j) => {
                    self.start_posing();
                    self.editor.begin_drag(&skeleton, j);
                }
                ViewEvent::DragTo(target) => {
                    self.editor.drag_to(&skeleton, target);
                    self.pose_edited();
                }
                ViewEvent::EndDrag => self.editor.end_drag(),
                ViewEvent::ToggleFix(j) => {
                    self.editor.toggle_fixed(j);
                    let name = &skeleton.joint(j).name;
                    let state = if self.editor.is_fixed(j) {
                        "fixed"
                    } else {
                        "free"
                    };
                    self.notify(format!("{name} {state}"));
                }
            }
        }
    }

    fn handle_keys(&mut self, ctx: &egui::Context) {
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        let events = ctx.input(|i| i.events.clone());
        let modifiers = ctx.input(|i| i.modifiers);
        for event in events {
            let egui::Event::Key {
                key,
                pressed,
                repeat,
                modifiers: m,
                ..
            } = event
            else {
                continue;
            };
            if repeat {
                continue;
            }
            if m.command && pressed {
                match key {
                    egui::Key::S => self.save(),
                    egui::Key::O => self.open_dialog(),
                    egui::Key::Z if m.shift => {
                        self.editor.redo();
                        self.pose_edited();
                    }
                    egui::Key::Z => {
                        if self.editor.undo() {
                            self.start_posing_keep();
                        }
                        self.pose_edited();
                    }
                    egui::Key::Y => {
                        self.editor.redo();
                        self.pose_edited();
                    }
                    _ => {}
                }
                continue;
            }
            // The computer keyboard as a MIDI keyboard while dancing.
            if self.mode == Mode::Dance
                && !modifiers.any()
                && (self.settings.keyboard_always || self.midi.connected_count() == 0)
                && let Some(&(_, semis)) = KEYBOARD_NOTES.iter().find(|(k, _)| *k == key)
            {
                let note = 60 + semis;
                if pressed && !self.keys_down.contains(&note) {
                    self.keys_down.push(note);
                    self.session.live_message([0x90, note, 100]);
                } else if !pressed {
                    self.keys_down.retain(|&n| n != note);
                    self.session.live_message([0x80, note, 0]);
                }
                continue;
            }
            if !pressed {
                continue;
            }
            match key {
                egui::Key::Space => {
                    let playing = !self.session.is_playing();
                    self.session.set_playing(playing);
                }
                egui::Key::Tab => match self.mode {
                    Mode::Dance => self.start_posing(),
                    Mode::Pose => self.start_dancing(),
                },
                egui::Key::F1 => self.show_help = !self.show_help,
                egui::Key::ArrowLeft => {
                    let t = self.session.position_s() - 5.0;
                    self.session.seek(t.max(0.0));
                }
                egui::Key::ArrowRight => {
                    let t = self.session.position_s() + 5.0;
                    self.session.seek(t);
                }
                egui::Key::L => timeline_ui::toggle_loop(self),
                egui::Key::Num1 | egui::Key::Num2 | egui::Key::Num3 if self.mode == Mode::Pose => {
                    self.editor.hops = match key {
                        egui::Key::Num1 => 1,
                        egui::Key::Num2 => 2,
                        _ => 3,
                    };
                }
                _ => {}
            }
        }
    }

    fn start_posing_keep(&mut self) {
        if self.mode != Mode::Pose {
            self.mode = Mode::Pose;
        }
    }

    fn measure_frame(&mut self, ctx: &egui::Context) {
        let first = self.first_frame_s.unwrap_or(0.0);
        let work_ms = f64::from(self.frame_ms);
        let Some(m) = &mut self.measure else {
            return;
        };
        let now = Instant::now();
        // The first second warms up (shader compilation, thumbnails).
        let start = *m.start.get_or_insert(now + Duration::from_secs(1));
        if now >= start {
            if let Some(last) = m.last {
                m.intervals_ms.push((now - last).as_secs_f64() * 1000.0);
                m.work_ms.push(work_ms);
            }
            m.last = Some(now);
        }
        if now >= start + Duration::from_secs_f64(m.seconds) {
            let f = m.figures(first);
            println!(
                "{} frames at {}: frame interval mean {:.2} ms, p95 {:.2} ms ({:.0} fps); \
                 studio CPU work {:.2} ms a frame; first frame {:.2} s after start",
                f.frames,
                self.viewport.rect.size().round(),
                f.mean_ms,
                f.p95_ms,
                1000.0 / f.mean_ms.max(1e-6),
                f.work_ms,
                f.first_frame_s
            );
            self.measure = None;
            self.quit_requested = true;
        }
        ctx.request_repaint();
    }

    /// Opens the file dialog for a MIDI file.
    pub fn open_dialog(&mut self) {
        let start = self
            .session
            .song
            .as_ref()
            .and_then(|s| s.path.parent().map(Path::to_path_buf))
            .unwrap_or_else(|| PathBuf::from("."));
        let picked = rfd::FileDialog::new()
            .add_filter("MIDI files", &["mid", "midi", "rmi", "kar"])
            .set_directory(start)
            .pick_file();
        if let Some(path) = picked {
            self.request(Pending::OpenSong(path));
        }
    }

    fn handle_files(&mut self, ctx: &egui::Context) {
        let dropped: Vec<PathBuf> = ctx.input(|i| {
            i.raw
                .dropped_files
                .iter()
                .map(|f| f.path().to_path_buf())
                .filter(|p| !p.as_os_str().is_empty())
                .collect()
        });
        for path in dropped {
            let ext = path
                .extension()
                .map(|e| e.to_string_lossy().to_lowercase())
                .unwrap_or_default();
            match ext.as_str() {
                "mid" | "midi" | "rmi" | "kar" => self.request(Pending::OpenSong(path)),
                "glb" | "gltf" => self.request(Pending::SetModel(path.display().to_string())),
                _ => self.report(&anyhow::anyhow!(
                    "{}: not a MIDI file (.mid) or a glTF character (.glb, .gltf)",
                    path.display()
                )),
            }
        }
    }

    fn dialogs(&mut self, ctx: &egui::Context) {
        if self.show_help {
            let mut open = true;
            egui::Window::new("Keyboard shortcuts")
                .open(&mut open)
                .resizable(false)
                .show(ctx, |ui| {
                    egui::Grid::new("shortcuts").striped(true).show(ui, |ui| {
                        for (keys, what) in SHORTCUTS {
                            ui.label(RichText::new(*keys).monospace().strong());
                            ui.label(*what);
                            ui.end_row();
                        }
                    });
                });
            self.show_help = open;
        }
        if let Some(pending) = self.confirm.clone() {
            let mut decision = None;
            egui::Modal::new(egui::Id::unique("discard?")).show(ctx, |ui| {
                ui.heading("Unsaved edits");
                ui.label("The dance or its rules have edits that are not saved.");
                ui.horizontal(|ui| {
                    if ui.button("Save, then go on").clicked() {
                        decision = Some(1);
                    }
                    if ui.button("Discard edits").clicked() {
                        decision = Some(2);
                    }
                    if ui.button("Cancel").clicked() {
                        decision = Some(0);
                    }
                });
            });
            match decision {
                Some(1) => {
                    self.confirm = None;
                    self.save();
                    if !self.has_unsaved_edits() {
                        self.perform(pending);
                    }
                }
                Some(2) => {
                    self.confirm = None;
                    self.session.timeline_dirty = false;
                    self.session.rules_dirty = false;
                    remove_recovery(&self.session);
                    self.perform(pending);
                }
                Some(_) => self.confirm = None,
                None => {}
            }
        }
        panels::dialogs(self, ctx);
    }

    fn autosave(&mut self) {
        if self.has_unsaved_edits()
            && self.last_autosave.elapsed().as_secs_f64() >= AUTOSAVE_INTERVAL_S
        {
            self.last_autosave = Instant::now();
            if let Err(e) = write_recovery(&self.session) {
                self.report(&e);
            }
        }
    }

    /// Writes the recovery copy now (what autosave does every [`AUTOSAVE_INTERVAL_S`]).
    pub fn autosave_now(&mut self) -> anyhow::Result<PathBuf> {
        write_recovery(&self.session)
    }
}

/// Where the recovery copy of unsaved edits to the dance goes: `SONG.dance.toml.recovery`.
pub fn recovery_path(session: &Session) -> Option<PathBuf> {
    let dance = session.timeline_path.clone()?;
    let mut name = dance.file_name()?.to_os_string();
    name.push(".recovery");
    Some(dance.with_file_name(name))
}

fn write_recovery(session: &Session) -> anyhow::Result<PathBuf> {
    let path = recovery_path(session).ok_or_else(|| anyhow::anyhow!("no song open"))?;
    crate::fsutil::write_atomic(&path, session.timeline.to_toml().as_bytes())
        .map_err(|e| anyhow::anyhow!("{}: cannot write the recovery copy: {e}", path.display()))?;
    Ok(path)
}

fn remove_recovery(session: &Session) {
    if let Some(p) = recovery_path(session) {
        let _ = std::fs::remove_file(p);
    }
}

/// The songs shipped in `songs/`.
pub fn bundled_songs() -> Vec<PathBuf> {
    let dir = bundled_song()
        .parent()
        .map_or_else(|| PathBuf::from("songs"), Path::to_path_buf);
    let mut songs: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|d| {
            d.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|e| e == "mid"))
                .collect()
        })
        .unwrap_or_default();
    songs.sort();
    songs
}

impl eframe::App for StudioApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        StudioApp::ui(self, ui);
    }

    fn clear_color(&self, _visuals: &egui::Visuals) -> [f32; 4] {
        super::panel_colour().to_normalized_gamma_f32()
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        eframe::set_value(storage, SETTINGS_KEY, &self.settings);
        if self.has_unsaved_edits() {
            let _ = write_recovery(&self.session);
        }
    }
}
