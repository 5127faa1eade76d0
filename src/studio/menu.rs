//! The menu bar (File, Edit, View, Help, and the title with the unsaved-edits mark) and the
//! toolbar over the 3-D view (dance or pose, springs across, limits, undo, rest pose). Both only
//! read the studio's state and answer with [`Action`]s.
//!
//! Touch this to add a menu item or a toolbar button.

use egui::RichText;

use super::action::{Action, Mode, Pending};
use super::posing::PoseEditor;
use super::session::Session;
use super::settings::{Settings, bundled_songs};

/// The menu bar.
pub fn menu_bar(
    ui: &mut egui::Ui,
    session: &Session,
    editor: &PoseEditor,
    settings: &Settings,
    render_scale: f32,
) -> Vec<Action> {
    let mut actions = Vec::new();
    egui::MenuBar::new().ui(ui, |ui| {
        ui.menu_button("File", |ui| {
            if ui.button("Open song…  (Ctrl+O)").clicked() {
                actions.push(Action::OpenDialog);
                ui.close();
            }
            if ui.button("Import motion… (BVH, VMD)").clicked() {
                actions.push(Action::ImportMotionDialog);
                ui.close();
            }
            ui.menu_button("Bundled songs", |ui| {
                for song in bundled_songs() {
                    let name = song
                        .file_name()
                        .map(|n| n.to_string_lossy().into_owned())
                        .unwrap_or_default();
                    if ui.button(name).clicked() {
                        actions.push(Action::Request(Pending::OpenSong(song)));
                        ui.close();
                    }
                }
            });
            ui.separator();
            if ui.button("Save dance and rules  (Ctrl+S)").clicked() {
                actions.push(Action::Save);
                ui.close();
            }
            if ui.button("Reload dance from file").clicked() {
                actions.push(Action::Request(Pending::ReloadDance));
                ui.close();
            }
            ui.separator();
            if ui.button("Quit").clicked() {
                actions.push(Action::Request(Pending::Quit));
                ui.close();
            }
        });
        ui.menu_button("Edit", |ui| {
            if ui
                .add_enabled(editor.can_undo(), egui::Button::new("Undo pose  (Ctrl+Z)"))
                .clicked()
            {
                actions.push(Action::Undo {
                    to_pose_mode: false,
                });
            }
            if ui
                .add_enabled(editor.can_redo(), egui::Button::new("Redo pose  (Ctrl+Y)"))
                .clicked()
            {
                actions.push(Action::Redo);
            }
        });
        ui.menu_button("View", |ui| {
            if ui.button("Front").clicked() {
                actions.push(Action::LookFrom(0.0));
            }
            if ui.button("Side").clicked() {
                actions.push(Action::LookFrom(std::f32::consts::FRAC_PI_2));
            }
            if ui.button("Three-quarter").clicked() {
                actions.push(Action::LookFrom(0.5));
            }
            if ui.button("Frame the model  (Home)").clicked() {
                actions.push(Action::FrameModel);
            }
            ui.separator();
            ui.label("Smoothing (MSAA)");
            let mut samples = settings.samples;
            ui.radio_value(&mut samples, 1, "off (fastest)");
            ui.radio_value(&mut samples, 4, "4× (smooth edges)");
            if samples != settings.samples {
                actions.push(Action::SetSamples(samples));
            }
            ui.label("3-D resolution");
            let mut scale = render_scale;
            ui.radio_value(&mut scale, 1.0, "full");
            ui.radio_value(&mut scale, 0.5, "half (fast on software renderers)");
            if scale != render_scale {
                actions.push(Action::SetRenderScale(scale));
            }
        });
        ui.menu_button("Help", |ui| {
            if ui.button("Keyboard shortcuts  (F1)").clicked() {
                actions.push(Action::ShowHelp);
                ui.close();
            }
        });
        ui.separator();
        let title = format!(
            "{} — {}{}",
            session.model().skeleton.name(),
            session
                .song()
                .map_or_else(|| "no song".to_owned(), |s| s.name()),
            if session.has_unsaved_edits() {
                " •"
            } else {
                ""
            }
        );
        ui.label(RichText::new(title).strong());
    });
    actions
}

/// The toolbar over the 3-D view.
pub fn toolbar(ui: &mut egui::Ui, mode: Mode, editor: &PoseEditor) -> Vec<Action> {
    let mut actions = Vec::new();
    egui::Frame::new()
        .inner_margin(egui::Margin::symmetric(8, 4))
        .show(ui, |ui| {
            ui.horizontal(|ui| {
                let mut new_mode = mode;
                ui.selectable_value(&mut new_mode, Mode::Dance, "💃 Dance");
                ui.selectable_value(&mut new_mode, Mode::Pose, "✋ Pose");
                if new_mode != mode {
                    actions.push(Action::SetMode(new_mode));
                }
                ui.separator();
                ui.label("Springs across");
                let mut hops = editor.hops;
                for h in 1..=3u8 {
                    ui.selectable_value(&mut hops, h, format!("{h}"))
                        .accessible_name(format!("springs across {h} bones"))
                        .on_hover_text(format!("springs join joints up to {h} bones apart"));
                }
                if hops != editor.hops {
                    actions.push(Action::SetHops(hops));
                }
                ui.label("bones");
                let mut limits = editor.limits;
                ui.checkbox(&mut limits, "limits").on_hover_text(
                    "joint limits hold while dragging (off: any rotation, e.g. to raise an \
                     arm past what the skeleton file allows)",
                );
                if limits != editor.limits {
                    actions.push(Action::SetLimits(limits));
                }
                ui.separator();
                if ui
                    .add_enabled(editor.can_undo(), egui::Button::new("⟲ Undo"))
                    .clicked()
                {
                    actions.push(Action::Undo {
                        to_pose_mode: false,
                    });
                }
                if ui
                    .add_enabled(editor.can_redo(), egui::Button::new("⟳ Redo"))
                    .clicked()
                {
                    actions.push(Action::Redo);
                }
                if ui.button("Rest pose").clicked() {
                    actions.push(Action::RestPose);
                }
            });
        });
    actions
}
