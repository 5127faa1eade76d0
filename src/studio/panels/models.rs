//! The model pool: the built-in models and the glTF characters the user has (opened before, or
//! in the `characters/` folder beside the postures), each with a thumbnail; a click asks to
//! switch to it.
//!
//! Touch this to change what the model pool offers.

use std::path::Path;
use std::time::{Duration, Instant};

use egui::RichText;

use super::PanelContext;
use crate::model::builtin;
use crate::model::gltf_import::is_gltf_path;
use crate::skeleton::Skeleton;
use crate::studio::action::{Action, Pending};
use crate::studio::viewport::Thumbnails;

/// Seconds between looks into the `characters/` folder while the model pool is shown.
pub const CHARACTER_RESCAN_S: f64 = 2.0;

/// One entry of the model pool, loaded once.
#[derive(Clone, Debug)]
pub struct ModelEntry {
    /// Built-in name or file.
    pub source: String,
    /// For people.
    pub name: String,
    /// The skeleton (for the thumbnail).
    pub skeleton: Skeleton,
    /// Postures in its pool.
    pub postures: usize,
}

/// A look into the `characters/` folder.
#[derive(Clone, Debug)]
struct CharacterScan {
    /// When it was made.
    at: Instant,
    /// The characters offered then (remembered ones first).
    found: Vec<String>,
}

/// The model pool's entries, loaded once (a character that no longer loads is left out).
#[derive(Clone, Debug, Default)]
pub struct ModelPanel {
    entries: Vec<ModelEntry>,
    loaded_for: Vec<String>,
    scanned: Option<CharacterScan>,
}

/// glTF characters offered in the model pool: `remembered` (those opened before), and any
/// `.glb`/`.gltf` in the `characters/` folder beside `user_dir` (the postures' folder).
pub fn gltf_characters(user_dir: &Path, remembered: &[String]) -> Vec<String> {
    let mut found = remembered.to_vec();
    if let Some(dir) = user_dir.parent().map(|d| d.join("characters"))
        && let Ok(entries) = std::fs::read_dir(&dir)
    {
        let mut here: Vec<String> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| is_gltf_path(p))
            .map(|p| p.display().to_string())
            .collect();
        here.sort();
        found.extend(here.into_iter().filter(|h| !remembered.contains(h)));
    }
    found
}

impl ModelPanel {
    /// The model pool; `characters` are the glTF characters opened before.
    pub fn ui(
        &mut self,
        ui: &mut egui::Ui,
        ctx: &mut PanelContext<'_>,
        characters: &[String],
        thumbnails: &mut Thumbnails,
    ) -> Vec<Action> {
        ui.label("Pick a dancer. Drop a .glb/.gltf file on the window to add your own character.");
        let current = ctx.session.model_source().to_owned();
        let mut choice = None;
        let mut sources: Vec<String> = builtin::names().map(str::to_owned).collect();
        let fresh = self.scanned.as_ref().is_some_and(|scan| {
            // Rescanned now and then, and at once when a character was opened.
            scan.at.elapsed().as_secs_f64() < CHARACTER_RESCAN_S
                && characters.iter().all(|c| scan.found.contains(c))
        });
        if !fresh {
            self.scanned = Some(CharacterScan {
                at: Instant::now(),
                found: gltf_characters(ctx.session.user_dir(), characters),
            });
            ui.ctx()
                .request_repaint_after(Duration::from_secs_f64(CHARACTER_RESCAN_S));
        }
        if let Some(scan) = &self.scanned {
            sources.extend(scan.found.iter().cloned());
        }
        if self.loaded_for != sources {
            self.entries = sources
                .iter()
                .filter_map(|source| {
                    let model = builtin::resolve(source).ok()?;
                    Some(ModelEntry {
                        source: source.clone(),
                        name: Path::new(source)
                            .file_name()
                            .map_or(source.clone(), |n| n.to_string_lossy().into_owned()),
                        postures: model.pool.len(),
                        skeleton: model.skeleton,
                    })
                })
                .collect();
            self.loaded_for = sources;
        }
        if ui.button("Open a character (.glb, .gltf)…").clicked()
            && let Some(path) = rfd::FileDialog::new()
                .add_filter("glTF characters", &["glb", "gltf"])
                .pick_file()
        {
            choice = Some(path.display().to_string());
        }
        let entries = &self.entries;
        egui::ScrollArea::vertical().show(ui, |ui| {
            egui::Grid::new("models").num_columns(2).show(ui, |ui| {
                for entry in entries {
                    let pose = crate::pose::Pose::rest(entry.skeleton.len());
                    let key = format!("model:{}", entry.source);
                    let r = thumbnails.show(ui, &key, &entry.skeleton, &pose, 72.0);
                    let selected = entry.source == current;
                    let label = ui.vertical(|ui| {
                        let text = RichText::new(&entry.name).strong();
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
                        choice = Some(entry.source.clone());
                    }
                    ui.end_row();
                }
            });
        });
        choice
            .map(|source| Action::Request(Pending::SetModel(source)))
            .into_iter()
            .collect()
    }
}
