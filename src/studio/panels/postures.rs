//! The posture pool: thumbnails of the model's postures (a click poses it, Shift+click adds it
//! as a layer, the right-click menu renames or deletes the user's own), the extent, the layers
//! the pose is mixed from, mirroring, and saving the pose as a new posture. The posture picked
//! here ([`PosturePick`]) is what the timeline places and what Learn binds.
//!
//! Touch this to change what the posture pool offers. Posing goes through the app (it owns the
//! pose editor): the panel answers with [`Action`]s; renames and deletes edit the session.

use egui::{Color32, RichText};

use super::PanelContext;
use crate::pose::Layer;
use crate::pose::pool::MAX_EXTENT;
use crate::studio::action::Action;
use crate::studio::posing::PoseEditor;
use crate::studio::viewport::Thumbnails;

/// The posture picked in the pool and the extent to use it at: what a click on the timeline's
/// keyframe lane puts there, and what Learn binds a key to.
#[derive(Clone, Debug, PartialEq)]
pub struct PosturePick {
    /// The posture (pool name), if one is picked.
    pub name: Option<String>,
    /// Extent of the next posture applied, 0–2.
    pub extent: f32,
}

/// A rename in progress: the posture and the name typed so far.
#[derive(Clone, Debug, PartialEq)]
struct Rename {
    from: String,
    to: String,
}

/// A click in the pool: the posture and whether it is added as a layer.
struct Applied {
    name: String,
    as_layer: bool,
}

/// The posture panel's state.
#[derive(Clone, Debug)]
pub struct PosturePanel {
    /// Extent of the next posture applied, 0–2.
    extent: f32,
    /// The posture selected (pool name): key-map assignment, rename, delete.
    selected: Option<String>,
    /// Name typed for "save pose as".
    new_name: String,
    renaming: Option<Rename>,
    /// A delete waiting for confirmation.
    deleting: Option<String>,
    /// Filter typed over the list.
    filter: String,
}

impl Default for PosturePanel {
    fn default() -> Self {
        Self {
            extent: 1.0,
            selected: None,
            new_name: String::new(),
            renaming: None,
            deleting: None,
            filter: String::new(),
        }
    }
}

impl PosturePanel {
    /// The posture selected (pool name), if any.
    pub fn selected(&self) -> Option<&str> {
        self.selected.as_deref()
    }

    /// The posture picked and its extent, for the timeline and the key map.
    pub fn pick(&self) -> PosturePick {
        PosturePick {
            name: self.selected.clone(),
            extent: self.extent,
        }
    }

    /// The pose was saved as posture `name`: it is the one selected, the name field empties.
    pub fn posture_saved(&mut self, name: &str) {
        self.selected = Some(name.to_owned());
        self.new_name.clear();
    }

    /// The posture pool; `editor` is the pose being edited (its layers are listed).
    pub fn ui(
        &mut self,
        ui: &mut egui::Ui,
        ctx: &mut PanelContext<'_>,
        editor: &PoseEditor,
        thumbnails: &mut Thumbnails,
    ) -> Vec<Action> {
        let mut actions = Vec::new();
        ui.horizontal(|ui| {
            let label = ui.label("Extent");
            let moved = ui
                .add(egui::Slider::new(&mut self.extent, 0.0..=MAX_EXTENT).step_by(0.05))
                .labelled_by(label.id)
                .on_hover_text("how far the posture goes: 1 as made, above 1 exaggerates")
                .changed();
            // The pose being edited follows when its top layer is the posture picked here.
            if moved
                && let Some(top) = editor.layers.last()
                && self.selected.as_deref() == Some(top.posture.as_str())
            {
                let mut layers = editor.layers.clone();
                if let Some(top) = layers.last_mut() {
                    top.extent = self.extent;
                }
                actions.push(Action::ApplyLayers(layers));
            }
        });
        ui.horizontal(|ui| {
            let label = ui.label("Filter");
            ui.text_edit_singleline(&mut self.filter)
                .labelled_by(label.id);
        });
        ui.label(
            RichText::new("Click: pose it · Shift+click: add as a layer · right-click: more")
                .small()
                .weak(),
        );
        if let Some(applied) = self.grid(ui, ctx, thumbnails) {
            let mut layers = if applied.as_layer {
                editor.layers.clone()
            } else {
                Vec::new()
            };
            layers.push(Layer {
                posture: applied.name,
                extent: self.extent,
            });
            actions.push(Action::ApplyLayers(layers));
        }

        ui.separator();
        ui.label(RichText::new("Layers (bottom first)").strong());
        let mut layers = editor.layers.clone();
        let mut changed = false;
        let mut remove = None;
        for (i, layer) in layers.iter_mut().enumerate() {
            ui.horizontal(|ui| {
                ui.label(&layer.posture);
                // Named apart from the posture's label: a test or a screen reader asking for
                // the posture by name finds its thumbnail, not this slider.
                changed |= ui
                    .add(egui::Slider::new(&mut layer.extent, 0.0..=MAX_EXTENT).step_by(0.05))
                    .accessible_name(format!("{} extent", layer.posture))
                    .changed();
                if ui
                    .small_button("✖")
                    .accessible_name(format!("remove the {} layer", layer.posture))
                    .on_hover_text("remove this layer")
                    .clicked()
                {
                    remove = Some(i);
                }
            });
        }
        if let Some(i) = remove {
            layers.remove(i);
            changed = true;
        }
        if changed {
            actions.push(Action::ApplyLayers(layers));
        }
        ui.horizontal(|ui| {
            let mut mirrored = editor.mirrored;
            if ui.checkbox(&mut mirrored, "Mirror left/right").changed() {
                actions.push(Action::MirrorPose);
            }
            if ui.button("Clear").clicked() {
                actions.push(Action::RestPose);
            }
        });

        ui.separator();
        ui.label(RichText::new("Save the pose as a posture").strong());
        ui.horizontal(|ui| {
            ui.add(
                egui::TextEdit::singleline(&mut self.new_name)
                    .hint_text("name, e.g. my_reach")
                    .desired_width(140.0),
            )
            .accessible_name("new posture name");
            let ok = !self.new_name.trim().is_empty();
            if ui.add_enabled(ok, egui::Button::new("💾 Save")).clicked() {
                actions.push(Action::SavePoseAs(self.new_name.trim().to_owned()));
            }
        });
        actions
    }

    /// The grid of thumbnails; returns the posture clicked, if one was.
    fn grid(
        &mut self,
        ui: &mut egui::Ui,
        ctx: &mut PanelContext<'_>,
        thumbnails: &mut Thumbnails,
    ) -> Option<Applied> {
        let model = ctx.session.model().clone();
        let skeleton = &model.skeleton;
        let mut applied = None;
        let filter = self.filter.to_lowercase();
        egui::ScrollArea::vertical()
            .id_salt("postures")
            .max_height(ui.available_height() * 0.55)
            .show(ui, |ui| {
                let columns = ((ui.available_width() / 92.0).floor() as usize).max(1);
                egui::Grid::new("posture grid")
                    .num_columns(columns)
                    .spacing([6.0, 6.0])
                    .show(ui, |ui| {
                        let mut col = 0;
                        for posture in model.pool.postures() {
                            if !filter.is_empty() && !posture.name.to_lowercase().contains(&filter)
                            {
                                continue;
                            }
                            let selected = self.selected.as_deref() == Some(&posture.name);
                            let inner = ui.vertical(|ui| {
                                let key = format!("posture:{}:{}", skeleton.name(), posture.name);
                                let pose = posture.to_pose(skeleton, 1.0);
                                let r = thumbnails.show(ui, &key, skeleton, &pose, 84.0);
                                if selected {
                                    ui.painter().rect_stroke(
                                        r.rect,
                                        3.0,
                                        egui::Stroke::new(2.0, Color32::from_rgb(90, 170, 255)),
                                        egui::StrokeKind::Outside,
                                    );
                                }
                                let name = ui.add(
                                    egui::Label::new(RichText::new(&posture.name).small())
                                        .truncate()
                                        .sense(egui::Sense::click()),
                                );
                                r.union(name)
                            });
                            let r = inner
                                .inner
                                .on_hover_text(if posture.description.is_empty() {
                                    posture.name.clone()
                                } else {
                                    format!("{}: {}", posture.name, posture.description)
                                });
                            if r.clicked() {
                                let shift = ui.input(|i| i.modifiers.shift);
                                self.selected = Some(posture.name.clone());
                                applied = Some(Applied {
                                    name: posture.name.clone(),
                                    as_layer: shift,
                                });
                            }
                            r.context_menu(|ui| {
                                if ui.button("Add as a layer").clicked() {
                                    applied = Some(Applied {
                                        name: posture.name.clone(),
                                        as_layer: true,
                                    });
                                    ui.close();
                                }
                                let own = ctx.session.is_user_posture(&posture.name);
                                if ui.add_enabled(own, egui::Button::new("Rename…")).clicked() {
                                    self.renaming = Some(Rename {
                                        from: posture.name.clone(),
                                        to: posture.name.clone(),
                                    });
                                    ui.close();
                                }
                                if ui.add_enabled(own, egui::Button::new("Delete…")).clicked() {
                                    self.deleting = Some(posture.name.clone());
                                    ui.close();
                                }
                                if !own {
                                    ui.label(
                                        RichText::new("presets cannot be renamed or deleted")
                                            .small(),
                                    );
                                }
                            });
                            col += 1;
                            if col == columns {
                                col = 0;
                                ui.end_row();
                            }
                        }
                    });
            });
        applied
    }

    /// The confirmation windows of a rename or a delete, which edit the user's pool.
    pub fn dialogs(&mut self, egui_ctx: &egui::Context, ctx: &mut PanelContext<'_>) {
        if let Some(name) = self.deleting.clone() {
            let mut decision = None;
            egui::Modal::new(egui::Id::unique("delete posture")).show(egui_ctx, |ui| {
                ui.heading(format!("Delete `{name}`?"));
                ui.label("It goes from your pool file, and keyframes using it leave the dance.");
                ui.horizontal(|ui| {
                    if ui.button("Delete").clicked() {
                        decision = Some(true);
                    }
                    if ui.button("Cancel").clicked() {
                        decision = Some(false);
                    }
                });
            });
            match decision {
                Some(true) => {
                    self.deleting = None;
                    ctx.attempt(|ctx| {
                        ctx.session.delete_posture(&name)?;
                        self.selected = None;
                        ctx.notify(format!("deleted posture `{name}`"));
                        Ok(())
                    });
                }
                Some(false) => self.deleting = None,
                None => {}
            }
        }
        if let Some(Rename { from, mut to }) = self.renaming.clone() {
            let mut decision = None;
            egui::Modal::new(egui::Id::unique("rename posture")).show(egui_ctx, |ui| {
                ui.heading(format!("Rename `{from}`"));
                let r = ui.text_edit_singleline(&mut to).accessible_name("new name");
                if r.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter)) {
                    decision = Some(true);
                }
                ui.horizontal(|ui| {
                    if ui.button("Rename").clicked() {
                        decision = Some(true);
                    }
                    if ui.button("Cancel").clicked() {
                        decision = Some(false);
                    }
                });
            });
            match decision {
                Some(true) => {
                    self.renaming = None;
                    ctx.attempt(|ctx| {
                        ctx.session.rename_posture(&from, &to)?;
                        self.selected = Some(to.trim().to_owned());
                        ctx.notify(format!("renamed `{from}` to `{}`", to.trim()));
                        Ok(())
                    });
                }
                Some(false) => self.renaming = None,
                None => self.renaming = Some(Rename { from, to }),
            }
        }
    }
}
