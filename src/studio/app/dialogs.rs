//! The studio's dialogs: opening a song or a character from a file dialog or a drop, importing a
//! motion, the help
//! window, and the windows that ask before something is lost (unsaved edits, a recovery copy).
//!
//! Touch this to change what the studio asks or which files it takes. A child of `app.rs`, so
//! these are methods of [`StudioApp`] with its state at hand.

use std::path::{Path, PathBuf};

use egui::RichText;

use super::*;

impl StudioApp {
    /// Opens the file dialog for a MIDI file.
    pub fn open_dialog(&mut self) {
        let start = self
            .session
            .song()
            .and_then(|s| s.path.parent().map(Path::to_path_buf))
            .unwrap_or_else(|| PathBuf::from("."));
        let picked = rfd::FileDialog::new()
            .add_filter(
                "Songs (MIDI, recordings)",
                &[
                    "mid", "midi", "rmi", "kar", "wav", "flac", "ogg", "oga", "mp3",
                ],
            )
            .add_filter("MIDI files", &["mid", "midi", "rmi", "kar"])
            .add_filter("Recordings", &crate::recording::EXTENSIONS)
            .set_directory(start)
            .pick_file();
        if let Some(path) = picked {
            self.request(Pending::OpenSong(path));
        }
    }

    /// Opens the file dialog for a motion to import.
    pub fn import_motion_dialog(&mut self) {
        let picked = rfd::FileDialog::new()
            .add_filter(
                "Motions (BVH, VMD)",
                &super::super::import_motion::EXTENSIONS,
            )
            .pick_file();
        if let Some(path) = picked {
            self.apply(Action::ImportMotion(path));
        }
    }

    /// The import window, while open.
    fn motion_import_window(&mut self, ctx: &egui::Context) {
        let Some(window) = &mut self.motion_import else {
            return;
        };
        let mut open = true;
        let actions = window.ui(ctx, &mut open);
        if !open {
            self.motion_import = None;
        }
        for action in actions {
            self.apply(action);
        }
    }

    pub(super) fn handle_files(&mut self, ctx: &egui::Context) {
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
                "bvh" | "vmd" => self.apply(Action::ImportMotion(path)),
                _ if crate::recording::is_recording_path(&path) => {
                    self.request(Pending::OpenSong(path))
                }
                "glb" | "gltf" => self.request(Pending::SetModel(path.display().to_string())),
                _ => self.report(&anyhow::anyhow!(
                    "{}: not a song (.mid, .wav, .flac, .ogg, .mp3), a motion (.bvh, .vmd) or a glTF \
                     character (.glb, .gltf)",
                    path.display()
                )),
            }
        }
    }

    pub(super) fn dialogs(&mut self, ctx: &egui::Context) {
        self.motion_import_window(ctx);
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
            let mut choice = None;
            egui::Modal::new(egui::Id::unique("discard?")).show(ctx, |ui| {
                ui.heading("Unsaved edits");
                ui.label("The dance or its rules have edits that are not saved.");
                ui.horizontal(|ui| {
                    if ui.button("Save, then go on").clicked() {
                        choice = Some(UnsavedChoice::SaveFirst);
                    }
                    if ui.button("Discard edits").clicked() {
                        choice = Some(UnsavedChoice::Discard);
                    }
                    if ui.button("Cancel").clicked() {
                        choice = Some(UnsavedChoice::Cancel);
                    }
                });
            });
            match choice {
                Some(UnsavedChoice::SaveFirst) => {
                    self.confirm = None;
                    self.save();
                    if !self.has_unsaved_edits() {
                        self.perform(pending);
                    }
                }
                Some(UnsavedChoice::Discard) => {
                    self.confirm = None;
                    self.session.forget_unsaved_edits();
                    recovery::remove(&self.session);
                    self.perform(pending);
                }
                Some(UnsavedChoice::Cancel) => self.confirm = None,
                None => {}
            }
        }
        if self.confirm.is_none() {
            self.recovery_dialog(ctx);
        }
        let mut pctx = PanelContext {
            session: &mut self.session,
            notices: &mut self.notices,
        };
        self.postures.dialogs(ctx, &mut pctx);
    }

    /// Offers back the recovery copy found when the song opened: restore its edits, or discard
    /// it.
    fn recovery_dialog(&mut self, ctx: &egui::Context) {
        let Some(path) = self.offer_recovery.clone() else {
            return;
        };
        let song = self.session.song().map(|s| s.name()).unwrap_or_default();
        let when = std::fs::metadata(&path)
            .and_then(|m| m.modified())
            .ok()
            .and_then(|t| t.elapsed().ok())
            .map_or_else(String::new, |age| {
                format!(" ({} ago)", status::age_text(age))
            });
        let mut restore = None;
        egui::Modal::new(egui::Id::unique("recovery?")).show(ctx, |ui| {
            ui.heading("Unsaved edits found");
            ui.label(format!(
                "An earlier session left unsaved edits to the dance of {song}{when}."
            ));
            ui.horizontal(|ui| {
                if ui.button("Restore the edits").clicked() {
                    restore = Some(true);
                }
                if ui.button("Discard them").clicked() {
                    restore = Some(false);
                }
            });
        });
        match restore {
            Some(true) => {
                self.offer_recovery = None;
                match self.session.restore_dance(&path) {
                    Ok(()) => self.notify("restored the unsaved edits (not saved yet)"),
                    Err(e) => self.report(&e),
                }
            }
            Some(false) => {
                self.offer_recovery = None;
                let _ = std::fs::remove_file(&path);
                self.notify("discarded the unsaved edits of an earlier session");
            }
            None => {}
        }
    }
}
