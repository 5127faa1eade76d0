//! The left panel's tabs: the model pool (built-in models and glTF characters, with thumbnails),
//! the posture pool (thumbnails, extent, layers, mirror, save/rename/delete) and the physics
//! (inertia, damping, stiffness globally and per joint, the paper's styles, wind).
//!
//! Touch this to change what these panels offer. They edit the [`super::session::Session`] and the
//! [`super::posing::PoseEditor`] through [`StudioApp`]; nothing here talks to the engine directly.

use egui::{Color32, RichText};
use glam::Vec3;

use super::app::{Mode, Pending, StudioApp};
use crate::model::builtin;
use crate::physics::elastic::{
    DAMPING_RANGE, INERTIA_RANGE, JointDynamics, STIFFNESS_RANGE, Style,
};
use crate::physics::wind::Wind;
use crate::pose::Layer;
use crate::pose::pool::MAX_EXTENT;
use crate::skeleton::JointId;

/// The posture panel's state.
#[derive(Clone, Debug)]
pub struct PosturePanel {
    /// Extent of the next posture applied, 0–2.
    pub extent: f32,
    /// The posture selected (pool name): key-map assignment, rename, delete.
    pub selected: Option<String>,
    /// Name typed for "save pose as".
    pub new_name: String,
    /// A rename in progress: (from, typed name).
    pub renaming: Option<(String, String)>,
    /// A delete waiting for confirmation.
    pub deleting: Option<String>,
    /// Filter typed over the list.
    pub filter: String,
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

/// The physics panel's state.
#[derive(Clone, Debug, Default)]
pub struct PhysicsPanel {
    /// The joint whose own dynamics are shown.
    pub joint: Option<JointId>,
    /// The style preset last applied (`None`: the model's own).
    pub style: Option<Style>,
}

/// glTF characters offered in the model pool: those opened before, and any `.glb`/`.gltf` in
/// the user's `characters/` folder (beside `postures/`).
pub fn gltf_characters(app: &StudioApp) -> Vec<String> {
    let mut found = app.settings.characters.clone();
    if let Some(dir) = app.session.user_dir.parent().map(|d| d.join("characters"))
        && let Ok(entries) = std::fs::read_dir(&dir)
    {
        let mut here: Vec<String> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| crate::model::gltf_import::is_gltf_path(p))
            .map(|p| p.display().to_string())
            .collect();
        here.sort();
        found.extend(
            here.into_iter()
                .filter(|h| !app.settings.characters.contains(h)),
        );
    }
    found
}

/// One entry of the model pool, loaded once.
#[derive(Clone, Debug)]
pub struct ModelEntry {
    /// Built-in name or file.
    pub source: String,
    /// For people.
    pub name: String,
    /// The skeleton (for the thumbnail).
    pub skeleton: crate::skeleton::Skeleton,
    /// Postures in its pool.
    pub postures: usize,
}

/// The model pool's entries, loaded once (a character that no longer loads is left out).
#[derive(Clone, Debug, Default)]
pub struct ModelPanel {
    entries: Vec<ModelEntry>,
    loaded_for: Vec<String>,
    /// The last look into the `characters/` folder, and what it found.
    scanned: Option<(std::time::Instant, Vec<String>)>,
}

/// Seconds between looks into the `characters/` folder while the model pool is shown.
pub const CHARACTER_RESCAN_S: f64 = 2.0;

/// The model pool.
pub fn models(app: &mut StudioApp, ui: &mut egui::Ui) {
    ui.label("Pick a dancer. Drop a .glb/.gltf file on the window to add your own character.");
    let rs = app.render_state().cloned();
    let current = app.session.model_source.clone();
    let mut choice = None;
    let mut sources: Vec<String> = builtin::names().map(str::to_owned).collect();
    let fresh = app.models.scanned.as_ref().is_some_and(|(at, found)| {
        // Rescanned now and then, and at once when a character was opened.
        at.elapsed().as_secs_f64() < CHARACTER_RESCAN_S
            && app.settings.characters.iter().all(|c| found.contains(c))
    });
    if !fresh {
        app.models.scanned = Some((std::time::Instant::now(), gltf_characters(app)));
        ui.ctx()
            .request_repaint_after(std::time::Duration::from_secs_f64(CHARACTER_RESCAN_S));
    }
    if let Some((_, found)) = &app.models.scanned {
        sources.extend(found.iter().cloned());
    }
    if app.models.loaded_for != sources {
        app.models.entries = sources
            .iter()
            .filter_map(|source| {
                let model = builtin::resolve(source).ok()?;
                Some(ModelEntry {
                    source: source.clone(),
                    name: std::path::Path::new(source)
                        .file_name()
                        .map_or(source.clone(), |n| n.to_string_lossy().into_owned()),
                    postures: model.pool.len(),
                    skeleton: model.skeleton,
                })
            })
            .collect();
        app.models.loaded_for = sources;
    }
    if ui.button("Open a character (.glb, .gltf)…").clicked()
        && let Some(path) = rfd::FileDialog::new()
            .add_filter("glTF characters", &["glb", "gltf"])
            .pick_file()
    {
        choice = Some(path.display().to_string());
    }
    let entries = app.models.entries.clone();
    egui::ScrollArea::vertical().show(ui, |ui| {
        egui::Grid::new("models").num_columns(2).show(ui, |ui| {
            for entry in entries {
                let (source, name) = (entry.source.clone(), entry.name.clone());
                let pose = crate::pose::Pose::rest(entry.skeleton.len());
                let key = format!("model:{source}");
                let r = app
                    .thumbnails
                    .show(ui, rs.as_ref(), &key, &entry.skeleton, &pose, 72.0);
                let selected = source == current;
                let label = ui.vertical(|ui| {
                    let text = RichText::new(&name).strong();
                    let l = ui.selectable_label(selected, text);
                    ui.label(
                        RichText::new(format!(
                            "{} joints, {} postures",
                            entry.skeleton.len(),
                            entry.postures
                        ))
                        .small()
                        .weak(),
                    );
                    l
                });
                if (r.clicked() || label.inner.clicked()) && !selected {
                    choice = Some(source.clone());
                }
                ui.end_row();
            }
        });
    });
    if let Some(source) = choice {
        app.request(Pending::SetModel(source));
    }
}

/// The posture pool.
pub fn postures(app: &mut StudioApp, ui: &mut egui::Ui) {
    let rs = app.render_state().cloned();
    let model = app.session.model.clone();
    let skeleton = &model.skeleton;
    ui.horizontal(|ui| {
        ui.label("Extent");
        ui.add(egui::Slider::new(&mut app.postures.extent, 0.0..=MAX_EXTENT).step_by(0.05))
            .on_hover_text("how far the posture goes: 1 as made, above 1 exaggerates");
    });
    ui.horizontal(|ui| {
        ui.label("Filter");
        ui.text_edit_singleline(&mut app.postures.filter);
    });
    ui.label(
        RichText::new("Click: pose it · Shift+click: add as a layer · right-click: more")
            .small()
            .weak(),
    );
    let mut apply: Option<(String, bool)> = None;
    let filter = app.postures.filter.to_lowercase();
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
                        if !filter.is_empty() && !posture.name.to_lowercase().contains(&filter) {
                            continue;
                        }
                        let selected = app.postures.selected.as_deref() == Some(&posture.name);
                        let inner = ui.vertical(|ui| {
                            let key = format!("posture:{}:{}", skeleton.name(), posture.name);
                            let pose = posture.to_pose(skeleton, 1.0);
                            let r =
                                app.thumbnails
                                    .show(ui, rs.as_ref(), &key, skeleton, &pose, 84.0);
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
                            app.postures.selected = Some(posture.name.clone());
                            apply = Some((posture.name.clone(), shift));
                        }
                        r.context_menu(|ui| {
                            if ui.button("Add as a layer").clicked() {
                                apply = Some((posture.name.clone(), true));
                                ui.close();
                            }
                            let own = app.session.is_user_posture(&posture.name);
                            if ui.add_enabled(own, egui::Button::new("Rename…")).clicked() {
                                app.postures.renaming =
                                    Some((posture.name.clone(), posture.name.clone()));
                                ui.close();
                            }
                            if ui.add_enabled(own, egui::Button::new("Delete…")).clicked() {
                                app.postures.deleting = Some(posture.name.clone());
                                ui.close();
                            }
                            if !own {
                                ui.label(
                                    RichText::new("presets cannot be renamed or deleted").small(),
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
    if let Some((name, add)) = apply {
        let extent = app.postures.extent;
        let mut layers = if add {
            app.editor.layers.clone()
        } else {
            Vec::new()
        };
        layers.push(Layer {
            posture: name,
            extent,
        });
        apply_layers(app, layers);
    }

    ui.separator();
    ui.label(RichText::new("Layers (bottom first)").strong());
    let mut layers = app.editor.layers.clone();
    let mut changed = false;
    let mut remove = None;
    for (i, layer) in layers.iter_mut().enumerate() {
        ui.horizontal(|ui| {
            ui.label(&layer.posture);
            changed |= ui
                .add(egui::Slider::new(&mut layer.extent, 0.0..=MAX_EXTENT).step_by(0.05))
                .changed();
            if ui
                .small_button("✖")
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
        apply_layers(app, layers);
    }
    ui.horizontal(|ui| {
        let mut mirrored = app.editor.mirrored;
        if ui.checkbox(&mut mirrored, "Mirror left/right").changed() {
            let skeleton = app.session.model.skeleton.clone();
            app.start_posing();
            app.editor.mirror(&skeleton);
            app.pose_edited();
        }
        if ui.button("Clear").clicked() {
            app.start_posing();
            app.editor.reset();
            app.pose_edited();
        }
    });

    ui.separator();
    ui.label(RichText::new("Save the pose as a posture").strong());
    ui.horizontal(|ui| {
        ui.add(
            egui::TextEdit::singleline(&mut app.postures.new_name)
                .hint_text("name, e.g. my_reach")
                .desired_width(140.0),
        );
        let ok = !app.postures.new_name.trim().is_empty();
        if ui.add_enabled(ok, egui::Button::new("💾 Save")).clicked() {
            let name = app.postures.new_name.trim().to_owned();
            if app.mode != Mode::Pose {
                app.start_posing();
            }
            let pose = app.editor.pose.clone();
            app.attempt(|app| {
                if app.session.model.pool.get(&name).is_some()
                    && !app.session.is_user_posture(&name)
                {
                    anyhow::bail!("`{name}` is a preset: choose another name");
                }
                let path = app.session.save_posture(&name, &pose)?;
                app.thumbnails.forget(
                    app.render_state().cloned().as_ref(),
                    &format!("posture:{}:{name}", app.session.model.skeleton.name()),
                );
                app.postures.selected = Some(name.clone());
                app.postures.new_name.clear();
                app.notify(format!("saved posture `{name}` in {}", path.display()));
                Ok(())
            });
        }
    });
}

fn apply_layers(app: &mut StudioApp, layers: Vec<Layer>) {
    app.start_posing();
    let model = app.session.model.clone();
    match app
        .editor
        .apply_layers(&model.skeleton, &model.pool, layers)
    {
        Ok(()) => app.pose_edited(),
        Err(e) => app.report(&anyhow::anyhow!("{e}")),
    }
}

/// Confirmation windows of the posture panel.
pub fn dialogs(app: &mut StudioApp, ctx: &egui::Context) {
    if let Some(name) = app.postures.deleting.clone() {
        let mut decision = None;
        egui::Modal::new(egui::Id::unique("delete posture")).show(ctx, |ui| {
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
                app.postures.deleting = None;
                app.attempt(|app| {
                    app.session.delete_posture(&name)?;
                    app.postures.selected = None;
                    app.notify(format!("deleted posture `{name}`"));
                    Ok(())
                });
            }
            Some(false) => app.postures.deleting = None,
            None => {}
        }
    }
    if let Some((from, mut to)) = app.postures.renaming.clone() {
        let mut decision = None;
        egui::Modal::new(egui::Id::unique("rename posture")).show(ctx, |ui| {
            ui.heading(format!("Rename `{from}`"));
            let r = ui.text_edit_singleline(&mut to);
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
                app.postures.renaming = None;
                app.attempt(|app| {
                    app.session.rename_posture(&from, &to)?;
                    app.postures.selected = Some(to.trim().to_owned());
                    app.notify(format!("renamed `{from}` to `{}`", to.trim()));
                    Ok(())
                });
            }
            Some(false) => app.postures.renaming = None,
            None => app.postures.renaming = Some((from, to)),
        }
    }
}

/// Sliders for one set of dynamics; returns the edited set if a slider moved.
fn dynamics_sliders(ui: &mut egui::Ui, id: &str, d: JointDynamics) -> Option<JointDynamics> {
    let mut e = d;
    let mut changed = false;
    egui::Grid::new(id).num_columns(2).show(ui, |ui| {
        ui.label("Inertia m");
        changed |= ui
            .add(
                egui::Slider::new(&mut e.inertia, INERTIA_RANGE.0..=INERTIA_RANGE.1)
                    .logarithmic(true)
                    .suffix(" kg·m²"),
            )
            .on_hover_text("larger: clumsy; smaller: brisk")
            .changed();
        ui.end_row();
        ui.label("Damping c");
        changed |= ui
            .add(
                egui::Slider::new(&mut e.damping, DAMPING_RANGE.0..=DAMPING_RANGE.1)
                    .logarithmic(true)
                    .smallest_positive(0.01)
                    .suffix(" N·m·s/rad"),
            )
            .on_hover_text("smaller: crazier, overshooting")
            .changed();
        ui.end_row();
        ui.label("Stiffness k");
        changed |= ui
            .add(
                egui::Slider::new(&mut e.stiffness, STIFFNESS_RANGE.0..=STIFFNESS_RANGE.1)
                    .logarithmic(true)
                    .suffix(" N·m/rad"),
            )
            .on_hover_text("larger: rigid")
            .changed();
        ui.end_row();
    });
    ui.label(
        RichText::new(format!(
            "natural frequency √(k/m) = {:.2} Hz · damping ratio c/(2√(km)) = {:.2}{}",
            e.natural_frequency_hz(),
            e.damping_ratio(),
            match e.damping_ratio() {
                z if z < 0.95 => " (overshoots)",
                z if z <= 1.05 => " (critical)",
                _ => " (sluggish)",
            }
        ))
        .small(),
    );
    changed.then_some(e)
}

/// The physics panel.
pub fn physics(app: &mut StudioApp, ui: &mut egui::Ui) {
    egui::ScrollArea::vertical()
        .id_salt("physics")
        .show(ui, |ui| {
            ui.label(RichText::new("Style presets (paper §5.2)").strong());
            ui.horizontal_wrapped(|ui| {
                let mut pick = None;
                if ui
                    .selectable_label(app.physics.style.is_none(), "normal")
                    .clicked()
                {
                    pick = Some(None);
                }
                for style in Style::ALL {
                    let name = crate::choreo::timeline::style_name(style);
                    if ui
                        .selectable_label(app.physics.style == Some(style), name)
                        .clicked()
                    {
                        pick = Some(Some(style));
                    }
                }
                if let Some(style) = pick {
                    app.physics.style = style;
                    app.attempt(|app| app.session.apply_style(style));
                }
            });

            ui.separator();
            ui.label(RichText::new("Every joint").strong());
            if let Some(d) = dynamics_sliders(ui, "global dynamics", app.session.dynamics()) {
                app.attempt(|app| app.session.set_dynamics(d));
            }
            let mut fit = app.session.settings.tempo_fit.is_some();
            if ui
                .checkbox(&mut fit, "Fit the stiffness to the tempo")
                .on_hover_text(
                    "scales each joint's frequency per keyframe so moves arrive on the beat \
                 (ratios between joints are kept)",
                )
                .changed()
            {
                app.attempt(|app| app.session.set_tempo_fit(fit));
            }
            ui.label(RichText::new("Live scales (instant, like the mod wheel)").small());
            let (mut k, mut c) = app.session.live_scales;
            let mut live = false;
            ui.horizontal(|ui| {
                ui.label("stiffness ×");
                live |= ui
                    .add(egui::Slider::new(&mut k, 0.25..=4.0).logarithmic(true))
                    .changed();
            });
            ui.horizontal(|ui| {
                ui.label("damping ×");
                live |= ui
                    .add(egui::Slider::new(&mut c, 0.25..=4.0).logarithmic(true))
                    .changed();
            });
            if live {
                app.session.set_live_scales(k, c);
            }

            ui.separator();
            ui.label(RichText::new("One joint").strong());
            let skeleton = app.session.model.skeleton.clone();
            if let Some(h) = app.viewport.hovered {
                app.physics.joint = Some(h);
            }
            let mut joint = app.physics.joint.unwrap_or(skeleton.root());
            egui::ComboBox::from_id_salt("joint")
                .selected_text(skeleton.joint(joint).name.clone())
                .show_ui(ui, |ui| {
                    for id in skeleton.ids() {
                        ui.selectable_value(&mut joint, id, skeleton.joint(id).name.clone());
                    }
                });
            app.physics.joint = Some(joint);
            ui.label(
                RichText::new("(or hover a joint in the view)")
                    .small()
                    .weak(),
            );
            let own = skeleton.joint(joint).dynamics != Default::default();
            let mut overridden = own;
            if ui.checkbox(&mut overridden, "its own parameters").changed() {
                let d = overridden.then(|| app.session.joint_dynamics(joint));
                app.attempt(|app| app.session.set_joint_dynamics(joint, d));
            }
            if overridden
                && let Some(d) =
                    dynamics_sliders(ui, "joint dynamics", app.session.joint_dynamics(joint))
            {
                app.attempt(|app| app.session.set_joint_dynamics(joint, Some(d)));
            }

            ui.separator();
            ui.label(RichText::new("Wind").strong());
            let mut wind = app.session.wind;
            let mut angle_deg = wind.direction.z.atan2(wind.direction.x).to_degrees();
            let mut changed = false;
            changed |= ui
                .add(
                    egui::Slider::new(&mut wind.strength_m_s, 0.0..=20.0)
                        .suffix(" m/s")
                        .text("strength"),
                )
                .changed();
            changed |= ui
                .add(
                    egui::Slider::new(&mut angle_deg, -180.0..=180.0)
                        .text("towards")
                        .custom_formatter(|v, _| {
                            let names = ["+X", "+Z (front)", "−X", "−Z (back)"];
                            let i = (((v + 360.0 + 45.0) % 360.0) / 90.0) as usize % 4;
                            format!("{v:.0}° {}", names[i])
                        }),
                )
                .changed();
            changed |= ui
                .add(egui::Slider::new(&mut wind.gustiness, 0.0..=1.0).text("gusts"))
                .changed();
            if changed {
                let a = angle_deg.to_radians();
                wind = Wind {
                    direction: Vec3::new(a.cos(), 0.0, a.sin()),
                    ..wind
                };
                app.session.set_wind(wind);
            }
        });
}
