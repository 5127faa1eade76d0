//! File → Import motion…: a BVH or VMD motion's key poses found (at the open song's beats, else at
//! the motion's own kinematic beats), shown for the user to preview one by one on the dancer and
//! choose, then added to the user's pool, ready for mapping rules and the timeline.
//!
//! Touch this to change what the window shows or asks. The finding is the library's
//! ([`crate::motion::import`], as `pirouette postures import` does it); this is a window over it
//! that returns actions, as the panels do.

use std::path::{Path, PathBuf};

use super::action::Action;
use super::session::Session;
use crate::model::builtin;
use crate::motion::{clip, import};
use crate::pose::Posture;

/// Motion file extensions the window takes (compared without regard to case).
pub const EXTENSIONS: [&str; 2] = ["bvh", "vmd"];

/// Whether `path` names a motion the window can import.
pub fn is_motion_path(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| EXTENSIONS.iter().any(|x| x.eq_ignore_ascii_case(e)))
}

/// The window's state: what a motion became, and which of its postures are chosen.
#[derive(Debug)]
pub struct MotionImport {
    path: PathBuf,
    postures: Vec<Posture>,
    /// Key poses each posture stands for.
    key_poses: Vec<usize>,
    chosen: Vec<bool>,
    /// Where the key poses were taken ("at the song's beats" or "at the motion's beats").
    found_at: &'static str,
    /// How many of the motion's joints drive the model, and of how many.
    matched: usize,
    unknown: usize,
}

impl MotionImport {
    /// Reads the motion at `path` onto the session's model and finds its key poses.
    pub fn open(path: &Path, session: &Session) -> anyhow::Result<Self> {
        let model = session.model();
        let skeleton = &model.skeleton;
        let clip = clip::load(path, skeleton)?;
        let beats_s = session.song().map(|s| s.score.beats_s().to_vec());
        let found_at = if beats_s.is_some() {
            "at the song's beats"
        } else {
            "at the motion's kinematic beats"
        };
        // New postures must not take a preset's name.
        let presets = builtin::resolve(skeleton.name())
            .map(|m| m.pool)
            .unwrap_or_else(|_| model.pool.clone());
        let settings = import::ImportSettings {
            beats_s,
            ..import::ImportSettings::default()
        };
        let found = import::import(&clip, skeleton, &presets, &settings);
        if found.postures.is_empty() {
            anyhow::bail!(
                "{}: no key poses found in {:.2} s of motion",
                path.display(),
                clip.duration_s()
            );
        }
        let key_poses = (0..found.postures.len())
            .map(|i| found.key_poses.iter().filter(|k| k.posture == i).count())
            .collect();
        Ok(Self {
            path: path.to_owned(),
            chosen: vec![true; found.postures.len()],
            postures: found.postures,
            key_poses,
            found_at,
            matched: clip.matched.len(),
            unknown: clip.unknown.len(),
        })
    }

    /// The postures found.
    pub fn postures(&self) -> &[Posture] {
        &self.postures
    }

    /// Draws the window; `open` turns false when it is closed. Returns what the app should do: a
    /// posture previewed on the dancer, or the chosen ones added to the user's pool.
    pub fn ui(&mut self, ctx: &egui::Context, open: &mut bool) -> Vec<Action> {
        let mut actions = Vec::new();
        let name = self
            .path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let mut still_open = *open;
        egui::Window::new("Import motion")
            .open(&mut still_open)
            .resizable(true)
            .default_width(420.0)
            .show(ctx, |ui| {
                ui.label(format!(
                    "{name}: {} postures from its key poses, {}; {} of its joints drive the \
                     model, {} left out.",
                    self.postures.len(),
                    self.found_at,
                    self.matched,
                    self.unknown
                ));
                ui.label("Preview shows a posture on the dancer (Pose mode).");
                ui.separator();
                egui::ScrollArea::vertical()
                    .max_height(320.0)
                    .show(ui, |ui| {
                        for (i, posture) in self.postures.iter().enumerate() {
                            ui.horizontal(|ui| {
                                ui.checkbox(&mut self.chosen[i], &posture.name);
                                ui.weak(format!("{} key poses", self.key_poses[i]));
                                if ui.small_button("Preview").clicked() {
                                    actions.push(Action::PreviewPosture(Box::new(posture.clone())));
                                }
                            });
                        }
                    });
                ui.separator();
                let count = self.chosen.iter().filter(|&&c| c).count();
                ui.horizontal(|ui| {
                    let add = ui.add_enabled(
                        count > 0,
                        egui::Button::new(format!("Add {count} to my postures")),
                    );
                    if add.clicked() {
                        let chosen = self
                            .postures
                            .iter()
                            .zip(&self.chosen)
                            .filter(|(_, c)| **c)
                            .map(|(p, _)| p.clone())
                            .collect();
                        actions.push(Action::AddPostures(chosen));
                        *open = false;
                    }
                    if ui.button("Cancel").clicked() {
                        *open = false;
                    }
                });
            });
        if !still_open {
            *open = false;
        }
        actions
    }
}

#[cfg(test)]
mod tests;
