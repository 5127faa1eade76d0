//! The studio window: the panels laid out around the 3-D view, the transport and timeline at the
//! bottom, the menu and status bars, and the one place where what they ask for is done
//! ([`StudioApp::apply`]). [`StudioApp::ui`] is the whole frame, so `egui_kittest` drives it
//! headless.
//!
//! Touch this to move panels around or to make a new [`Action`] do something. The panels are
//! rooms of their own ([`super::panels`]); settings, the recovery copy, `--measure` and the
//! keyboard have files of their own too, and the file dialogs, dropped files and the windows
//! that ask (unsaved edits, a recovery copy) are in `app/dialogs.rs`.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use egui::Color32;

use super::action::{Action, Mode, Pending};
use super::import_motion::MotionImport;
use super::keys::{Keyboard, SHORTCUTS};
use super::measure::Measure;
use super::menu;
use super::panels::{
    MappingPanel, MidiPanel, ModelPanel, PanelContext, PhysicsPanel, PosturePanel, TimelinePanel,
};
use super::posing::{PoseEditor, WorldPose};
use super::recovery::{self, Recovery};
use super::session::Session;
use super::settings::{LeftTab, RightTab, Settings, StudioOptions, bundled_song};
use super::status::{self, Notices};
use super::viewport::{Thumbnails, ViewEvent, ViewScene, Viewport};
use crate::pose::{Layer, Pose};

mod dialogs;

/// A dancer that turned less than this since the last frame is still, radians.
const STILL_RAD: f32 = 1e-4;

/// A drag step that got less than this fraction of the way is blocked.
const BLOCKED_FRACTION: f32 = 0.05;

/// How often a paused, still studio draws, for live input and the sound-device check.
const IDLE_REPAINT: Duration = Duration::from_millis(200);

/// What the user chose in "discard unsaved edits?".
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum UnsavedChoice {
    /// Save the edits, then go on.
    SaveFirst,
    /// Let the edits go and go on.
    Discard,
    /// Do nothing.
    Cancel,
}

/// The studio.
pub struct StudioApp {
    /// The document and engine.
    pub session: Session,
    /// The pose editor.
    pub editor: PoseEditor,
    /// The viewport.
    pub viewport: Viewport,
    /// Remembered settings.
    pub settings: Settings,
    /// The transport and the timeline.
    pub timeline: TimelinePanel,
    /// The posture pool.
    pub postures: PosturePanel,
    /// The physics panel.
    pub physics: PhysicsPanel,
    /// The model pool.
    pub models: ModelPanel,
    /// The mapping rules.
    pub mapping: MappingPanel,
    /// MIDI input, the key map and takes.
    pub midi: MidiPanel,
    /// Thumbnails of postures and models.
    pub thumbnails: Thumbnails,
    /// Last frame's time, milliseconds (UI + 3-D view).
    pub frame_ms: f32,
    /// Whether the help window is open.
    pub show_help: bool,
    /// A question before discarding unsaved edits: what to do on "discard".
    pub confirm: Option<Pending>,
    /// A recovery copy found for the song opened: offered back (restore or discard).
    pub offer_recovery: Option<PathBuf>,
    /// The import window (File → Import motion…), while open.
    pub motion_import: Option<MotionImport>,
    mode: Mode,
    render_state: Option<eframe::egui_wgpu::RenderState>,
    notices: Notices,
    recovery: Recovery,
    keyboard: Keyboard,
    frame_started: Instant,
    started: Instant,
    first_frame_s: Option<f64>,
    dance_pose: Pose,
    dance: WorldPose,
    /// Whether the dancer moved since the frame before (springing back while paused).
    dance_moving: bool,
    /// Whether this drag's "cannot go further" was said.
    drag_blocked_said: bool,
    quit_requested: bool,
    measure: Option<Measure>,
    next_audio_check: Instant,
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
        // A `--user-dir` given by hand holds everything the studio writes; the default posture
        // folder's parent does otherwise.
        let data_dir = options
            .user_dir
            .clone()
            .unwrap_or_else(|| user_dir.parent().unwrap_or(&user_dir).to_path_buf());
        let mut session = match Session::with_data_dir(
            &model,
            song.as_deref(),
            user_dir.clone(),
            data_dir.clone(),
            options.audio,
            options.soundfont.clone(),
        ) {
            Ok(s) => s,
            // A remembered model or song that no longer loads: start on the defaults.
            Err(_) if options.model.is_none() && options.song.is_none() => {
                settings = Settings::default();
                Session::with_data_dir(
                    "human",
                    Some(&bundled_song()),
                    user_dir,
                    data_dir,
                    options.audio,
                    options.soundfont.clone(),
                )?
            }
            Err(e) => return Err(e),
        };
        settings.model = session.model_source().to_owned();
        if !options.live || session.song().is_some() {
            settings.song = session.song().map(|s| s.path.clone());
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
        let mut editor = PoseEditor::new(&session.model().skeleton);
        editor.hops = settings.hops;
        let mut viewport = Viewport::default();
        viewport.samples = settings.samples;
        viewport.render_scale = settings.render_scale.unwrap_or(1.0);
        viewport.window_depth = options.window_depth;
        viewport.camera.yaw_rad = settings.camera_yaw_rad;
        let n = session.model().skeleton.len();
        let midi = MidiPanel::new(&session, options.midi, options.midi_port.as_deref());
        let mut app = Self {
            editor,
            mode: Mode::Dance,
            viewport,
            timeline: TimelinePanel::default(),
            postures: PosturePanel::default(),
            physics: PhysicsPanel::default(),
            models: ModelPanel::default(),
            mapping: MappingPanel::default(),
            midi,
            thumbnails: Thumbnails::new(render_state.clone()),
            frame_ms: 0.0,
            show_help: false,
            confirm: None,
            offer_recovery: None,
            motion_import: None,
            render_state,
            notices: Notices::default(),
            recovery: Recovery::new(options.clock.clone()),
            keyboard: Keyboard::default(),
            frame_started: Instant::now(),
            started: options.started.unwrap_or_else(Instant::now),
            first_frame_s: None,
            dance_pose: Pose::rest(n),
            dance: rest_world(n),
            dance_moving: true,
            drag_blocked_said: false,
            quit_requested: false,
            next_audio_check: Instant::now(),
            measure: options.measure_s.map(Measure::new),
            settings,
            session,
        };
        app.offer_recovery = recovery::pending(&app.session);
        // Live: the clock runs from the start, with a song or without (the keys' dancer moves
        // only while it does).
        if options.play || options.measure_s.is_some() || options.live {
            app.session.set_playing(true);
        }
        Ok(app)
    }

    /// Says `text` in the status bar.
    pub fn notify(&mut self, text: impl Into<String>) {
        self.notices.notify(text);
    }

    /// Reports an error in the status bar.
    pub fn report(&mut self, e: &anyhow::Error) {
        self.notices.report(e);
    }

    /// Runs `f` and reports its error, if any.
    fn attempt(&mut self, f: impl FnOnce(&mut Self) -> anyhow::Result<()>) {
        if let Err(e) = f(self) {
            self.report(&e);
        }
    }

    /// The last status-bar message.
    pub fn notice(&self) -> Option<&str> {
        self.notices.latest().map(|n| n.text.as_str())
    }

    /// Whether the view shows the dance or the pose being edited.
    pub fn mode(&self) -> Mode {
        self.mode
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
        self.session.has_unsaved_edits()
    }

    /// Does `pending` now, or asks first when there are unsaved edits.
    pub fn request(&mut self, pending: Pending) {
        if self.has_unsaved_edits() {
            self.confirm = Some(pending);
        } else {
            self.perform(pending);
        }
    }

    /// Does what `action` asks.
    pub fn apply(&mut self, action: Action) {
        match action {
            Action::Request(pending) => self.request(pending),
            Action::OpenDialog => self.open_dialog(),
            Action::ImportMotionDialog => self.import_motion_dialog(),
            Action::ImportMotion(path) => {
                self.attempt(|app| {
                    app.motion_import = Some(MotionImport::open(&path, &app.session)?);
                    Ok(())
                });
            }
            Action::PreviewPosture(posture) => {
                self.start_posing();
                let skeleton = self.session.model().skeleton.clone();
                self.editor.set_pose(posture.to_pose(&skeleton, 1.0));
                self.pose_edited();
                self.notify(format!(
                    "previewing `{}` (not yet in your postures)",
                    posture.name
                ));
            }
            Action::AddPostures(postures) => {
                self.attempt(|app| {
                    let path = app.session.add_postures(&postures)?;
                    app.notify(format!(
                        "added {} postures to {}",
                        postures.len(),
                        path.display()
                    ));
                    Ok(())
                });
            }
            Action::Save => self.save(),
            Action::TogglePlaying => {
                let playing = !self.session.is_playing();
                // Play dances: a pose held from posing would leave the dancer frozen while
                // the music and the playhead run.
                if playing && self.mode == Mode::Pose {
                    self.start_dancing();
                    self.notify("Dance mode: playing the dance (the pose you edited is let go)");
                }
                self.session.set_playing(playing);
            }
            Action::SeekBy(by_s) => {
                let t = self.session.position_s() + by_s;
                self.session.seek(t.max(0.0));
            }
            Action::ToggleLoop => {
                let mut ctx = PanelContext {
                    session: &mut self.session,
                    notices: &mut self.notices,
                };
                self.timeline.toggle_loop(&mut ctx);
            }
            Action::ShowHelp => self.show_help = true,
            Action::ToggleHelp => self.show_help = !self.show_help,
            Action::SetMode(Mode::Pose) => self.start_posing(),
            Action::SetMode(Mode::Dance) => self.start_dancing(),
            Action::ToggleMode => match self.mode {
                Mode::Dance => self.start_posing(),
                Mode::Pose => self.start_dancing(),
            },
            Action::Undo { to_pose_mode } => {
                if self.editor.undo() && to_pose_mode {
                    self.mode = Mode::Pose;
                }
                self.pose_edited();
            }
            Action::Redo => {
                self.editor.redo();
                self.pose_edited();
            }
            Action::SetHops(hops) => {
                self.editor.hops = hops;
                self.settings.hops = hops;
            }
            Action::SetLimits(on) => self.editor.limits = on,
            Action::ApplyLayers(layers) => self.apply_layers(layers),
            Action::MirrorPose => {
                let skeleton = self.session.model().skeleton.clone();
                self.start_posing();
                self.editor.mirror(&skeleton);
                self.pose_edited();
            }
            Action::RestPose => {
                self.start_posing();
                self.editor.reset();
                self.pose_edited();
            }
            Action::SavePoseAs(name) => self.save_pose_as(&name),
            Action::PlayKey(bytes) => self.session.live_message(bytes),
            Action::SetVolume(volume) => {
                self.session.set_volume(volume);
                self.settings.volume = volume;
            }
            Action::SetKeyboardAlways(on) => self.settings.keyboard_always = on,
            Action::LookFrom(yaw_rad) => {
                let skeleton = self.session.model().skeleton.clone();
                self.viewport.look_from(&skeleton, yaw_rad);
            }
            Action::FrameModel => {
                let skeleton = self.session.model().skeleton.clone();
                self.viewport.frame(&skeleton);
            }
            Action::SetSamples(samples) => {
                self.settings.samples = samples;
                self.viewport.samples = samples;
            }
            Action::SetRenderScale(scale) => {
                self.viewport.render_scale = scale;
                self.settings.render_scale = Some(scale);
            }
        }
    }

    fn apply_all(&mut self, actions: Vec<Action>) {
        for action in actions {
            self.apply(action);
        }
    }

    fn perform(&mut self, pending: Pending) {
        match pending {
            Pending::OpenSong(path) => self.attempt(|app| {
                app.session.open_song(&path)?;
                app.settings.song = Some(path.clone());
                app.timeline = TimelinePanel::default();
                app.offer_recovery = recovery::pending(&app.session);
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
                app.editor = PoseEditor::new(&app.session.model().skeleton);
                app.editor.hops = app.settings.hops;
                app.mode = Mode::Dance;
                app.postures = PosturePanel::default();
                app.physics = PhysicsPanel::default();
                app.midi.model_changed();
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
                self.session.forget_unsaved_edits();
                self.quit_requested = true;
            }
        }
    }

    fn resize_dance_buffers(&mut self) {
        let n = self.session.model().skeleton.len();
        self.dance_pose = Pose::rest(n);
        self.dance = rest_world(n);
    }

    /// Saves the dance and the rules.
    pub fn save(&mut self) {
        self.attempt(|app| {
            let dance = app.session.save_timeline()?;
            let rules = app.session.save_rules()?;
            recovery::remove(&app.session);
            app.notify(format!("saved {} and {}", dance.display(), rules.display()));
            Ok(())
        });
    }

    /// Writes the recovery copy now (what the recovery timer does every
    /// [`recovery::AUTOSAVE_INTERVAL_S`] while there are unsaved edits).
    pub fn autosave_now(&mut self) -> anyhow::Result<PathBuf> {
        recovery::write(&self.session)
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
        self.notify("Pose mode: the dancer holds the pose you edit (Tab or Play: dance again)");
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

    /// Poses the mix of `layers`, from the pose the dancer has now.
    fn apply_layers(&mut self, layers: Vec<Layer>) {
        self.start_posing();
        let model = self.session.model().clone();
        match self
            .editor
            .apply_layers(&model.skeleton, &model.pool, layers)
        {
            Ok(()) => self.pose_edited(),
            Err(e) => self.report(&anyhow::anyhow!("{e}")),
        }
    }

    /// Saves the pose being edited (the dancer's, if not posing) as the user's posture `name`.
    fn save_pose_as(&mut self, name: &str) {
        if self.mode != Mode::Pose {
            self.start_posing();
        }
        let pose = self.editor.pose.clone();
        self.attempt(|app| {
            if app.session.model().pool.get(name).is_some() && !app.session.is_user_posture(name) {
                anyhow::bail!("`{name}` is a preset: choose another name");
            }
            let path = app.session.save_posture(name, &pose)?;
            let skeleton = app.session.model().skeleton.name().to_owned();
            app.thumbnails.forget(&format!("posture:{skeleton}:{name}"));
            app.postures.posture_saved(name);
            app.notify(format!("saved posture `{name}` in {}", path.display()));
            Ok(())
        });
    }

    /// World joint positions of the dancer as last drawn in dance mode.
    pub fn dance_positions(&self) -> Vec<glam::Vec3> {
        self.dance.positions.clone()
    }

    fn update_dance_pose(&mut self) {
        let model = std::sync::Arc::clone(self.session.model());
        let skeleton = &model.skeleton;
        let frame = self.session.engine().latest();
        if frame.pose.rotations.len() == skeleton.len() {
            self.dance_moving = frame.pose.max_angle_to(&self.dance_pose) > STILL_RAD;
            self.dance_pose.clone_from(&frame.pose);
            self.dance_pose.forward_kinematics(
                skeleton,
                &mut self.dance.positions,
                &mut self.dance.rotations,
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
        let piano = self.settings.keyboard_always || self.midi.connected_count() == 0;
        let keys = self.keyboard.read(&ctx, self.mode, piano);
        self.apply_all(keys);
        // Closing the window with unsaved edits asks first.
        if ctx.input(|i| i.viewport().close_requested())
            && self.has_unsaved_edits()
            && !self.quit_requested
        {
            ctx.send_viewport_cmd(egui::ViewportCommand::CancelClose);
            self.confirm = Some(Pending::Quit);
        }

        let actions = egui::Panel::top("menu")
            .show(ui, |ui| {
                menu::menu_bar(
                    ui,
                    &self.session,
                    &self.editor,
                    &self.settings,
                    self.viewport.render_scale,
                )
            })
            .inner;
        self.apply_all(actions);
        egui::Panel::bottom("status").show(ui, |ui| {
            status::status_bar(ui, &self.session, self.frame_ms, &self.notices);
        });
        let pick = self.postures.pick();
        let actions = egui::Panel::bottom("timeline")
            .resizable(true)
            .default_size(230.0)
            .show(ui, |ui| {
                let mut ctx = PanelContext {
                    session: &mut self.session,
                    notices: &mut self.notices,
                };
                self.timeline.ui(ui, &mut ctx, &pick)
            })
            .inner;
        self.apply_all(actions);
        let actions = egui::Panel::left("left")
            .resizable(true)
            .default_size(300.0)
            .show(ui, |ui| self.left_panel(ui))
            .inner;
        self.apply_all(actions);
        let pick = self.postures.pick();
        let actions = egui::Panel::right("right")
            .resizable(true)
            .default_size(300.0)
            .show(ui, |ui| self.right_panel(ui, &pick))
            .inner;
        self.apply_all(actions);
        egui::CentralPanel::no_frame().show(ui, |ui| self.central(ui));

        self.dialogs(&ctx);
        if let Some(Err(e)) = self.recovery.tick(&self.session) {
            self.report(&e);
        }
        if self.session.is_playing() || (self.mode == Mode::Dance && self.dance_moving) {
            // The dancer moves (and springs back) even while paused after an edit.
            ctx.request_repaint();
        } else {
            // Paused and still: a few frames a second, for live input and the device check.
            ctx.request_repaint_after(IDLE_REPAINT);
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

    /// The left panel's tabs: models, postures, physics.
    fn left_panel(&mut self, ui: &mut egui::Ui) -> Vec<Action> {
        ui.horizontal(|ui| {
            ui.selectable_value(&mut self.settings.left_tab, LeftTab::Models, "Models");
            ui.selectable_value(&mut self.settings.left_tab, LeftTab::Postures, "Postures");
            ui.selectable_value(&mut self.settings.left_tab, LeftTab::Physics, "Physics");
        });
        ui.separator();
        let mut ctx = PanelContext {
            session: &mut self.session,
            notices: &mut self.notices,
        };
        match self.settings.left_tab {
            LeftTab::Models => self.models.ui(
                ui,
                &mut ctx,
                &self.settings.characters,
                &mut self.thumbnails,
            ),
            LeftTab::Postures => self
                .postures
                .ui(ui, &mut ctx, &self.editor, &mut self.thumbnails),
            LeftTab::Physics => {
                self.physics.ui(ui, &mut ctx, self.viewport.hovered);
                Vec::new()
            }
        }
    }

    /// The right panel's tabs: mapping rules, MIDI.
    fn right_panel(&mut self, ui: &mut egui::Ui, pick: &super::panels::PosturePick) -> Vec<Action> {
        ui.horizontal(|ui| {
            ui.selectable_value(
                &mut self.settings.right_tab,
                RightTab::Mapping,
                "Mapping rules",
            );
            ui.selectable_value(&mut self.settings.right_tab, RightTab::Midi, "MIDI");
        });
        ui.separator();
        let mut ctx = PanelContext {
            session: &mut self.session,
            notices: &mut self.notices,
        };
        match self.settings.right_tab {
            RightTab::Mapping => {
                self.mapping.ui(ui, &mut ctx);
                Vec::new()
            }
            RightTab::Midi => {
                let keyboard_always = self.settings.keyboard_always;
                egui::ScrollArea::vertical()
                    .id_salt("midi panel")
                    .show(ui, |ui| self.midi.ui(ui, &mut ctx, pick, keyboard_always))
                    .inner
            }
        }
    }

    /// The toolbar and the 3-D view, and what the mouse does in it.
    fn central(&mut self, ui: &mut egui::Ui) {
        let actions = menu::toolbar(ui, self.mode, &self.editor);
        self.apply_all(actions);
        let skeleton = self.session.model().skeleton.clone();
        let floor_y_m = self
            .session
            .performer_settings()
            .ground
            .map_or(0.0, |g| g.floor_y_m);
        let world = match self.mode {
            Mode::Dance => {
                self.update_dance_pose();
                self.dance.clone()
            }
            Mode::Pose => self.editor.world(&skeleton),
        };
        let fixed: Vec<_> = self.editor.fixed().collect();
        ui.horizontal(|ui| {
            ui.checkbox(&mut self.viewport.follow_dancer, "follow dancer")
                .on_hover_text("the camera follows the dancer over the floor");
            ui.checkbox(&mut self.viewport.show_marks, "stage and footprints")
                .on_hover_text(
                    "the stage's edges and the footprints of the last and next two seconds \
                     (left foot blue, right orange)",
                );
        });
        let dancing = self.mode == Mode::Dance;
        let time_s = self.session.position_s();
        let mut marks = Vec::new();
        if dancing && self.viewport.show_marks {
            crate::render::footprints::stage_marks(&self.session.stage(), &mut marks);
            if let Some(plan) = self.session.floor_plan() {
                crate::render::footprints::FootprintMarks::new(plan, &skeleton)
                    .marks_at(time_s, &mut marks);
            }
        }
        let scene = ViewScene {
            skeleton: &skeleton,
            positions: &world.positions,
            rotations: &world.rotations,
            floor_y_m,
            fixed: &fixed,
            dragging: self.editor.dragging(),
            interactive: true,
            fix_key: self.mode == Mode::Pose,
            time_s: dancing.then_some(time_s),
            marks: &marks,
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
                    self.drag_blocked_said = false;
                }
                ViewEvent::DragTo(target) => {
                    let report = self.editor.drag_to(&skeleton, target);
                    self.pose_edited();
                    self.say_if_blocked(&skeleton, report, target);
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

    /// Says once per drag when the grabbed joint cannot follow the pointer: a limit or a fixed
    /// joint holds it.
    fn say_if_blocked(
        &mut self,
        skeleton: &crate::skeleton::Skeleton,
        report: Option<crate::physics::spring::DragReport>,
        target: glam::Vec3,
    ) {
        let (Some(report), Some(j)) = (report, self.editor.dragging()) else {
            return;
        };
        let world = self.editor.world(skeleton);
        let short_m = world.positions[j.index()].distance(target);
        if self.drag_blocked_said || report.reached_fraction > BLOCKED_FRACTION || short_m < 0.03 {
            return;
        }
        self.drag_blocked_said = true;
        let name = &skeleton.joint(j).name;
        let why = if self.editor.fixed().next().is_some() {
            "a joint limit or a fixed joint (red) holds it: free one, or turn Limits off"
        } else {
            "a joint limit holds it: turn Limits off to go further"
        };
        self.report(&anyhow::anyhow!("{name} cannot go further: {why}"));
    }

    fn measure_frame(&mut self, ctx: &egui::Context) {
        let first = self.first_frame_s.unwrap_or(0.0);
        let work_ms = f64::from(self.frame_ms);
        let Some(m) = &mut self.measure else {
            return;
        };
        if let Some(figures) = m.frame(Instant::now(), work_ms, first) {
            println!("{}", figures.summary(self.viewport.rect.size().round()));
            self.measure = None;
            self.quit_requested = true;
        }
        ctx.request_repaint();
    }
}

/// Every joint of an `n`-joint body at the origin, unrotated (filled in by the first frame).
fn rest_world(n: usize) -> WorldPose {
    WorldPose {
        positions: vec![glam::Vec3::ZERO; n],
        rotations: vec![glam::Quat::IDENTITY; n],
    }
}

impl eframe::App for StudioApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        StudioApp::ui(self, ui);
    }

    fn clear_color(&self, _visuals: &egui::Visuals) -> [f32; 4] {
        super::look::panel_colour().to_normalized_gamma_f32()
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        eframe::set_value(storage, super::settings::SETTINGS_KEY, &self.settings);
        if self.has_unsaved_edits() {
            let _ = recovery::write(&self.session);
        }
    }
}
