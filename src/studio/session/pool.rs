//! The session's edits to the user's own postures (save, rename, delete, each written to the
//! user's pool file at once) and to the key map (bind a MIDI key, play a given map).
//!
//! Touch this for what a posture or key-map edit changes on disk and in the dance.

use std::path::PathBuf;
use std::sync::Arc;

use anyhow::Context as _;

use super::Session;
use super::plan::{load_keymap, load_model};
use crate::engine::Command;
use crate::midi::keymap::{KeyBinding, KeyMap};
use crate::model::user_pool;
use crate::pose::{Pose, Posture, PosturePool};

impl Session {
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

    /// Adds `postures` to the user's pool (one atomic save; a name already there is replaced) and
    /// to the model's pool at once. Returns the pool file.
    pub fn add_postures(&mut self, postures: &[Posture]) -> anyhow::Result<PathBuf> {
        let path = user_pool::path_for(&self.user_dir, self.model.skeleton.name());
        self.edit_user_pool(|pool| {
            for p in postures {
                pool.insert(p.clone());
            }
            Ok(())
        })?;
        let mut model = (*self.model).clone();
        let mut defaults = (*self.model_defaults).clone();
        for p in postures {
            model.pool.insert(p.clone());
            defaults.pool.insert(p.clone());
        }
        self.model = Arc::new(model);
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
            self.dance_unsaved = true;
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
                    self.dance_unsaved = true;
                }
            }
        }
        self.reload_model_pool()
    }

    fn edit_user_pool(
        &mut self,
        edit: impl FnOnce(&mut PosturePool) -> anyhow::Result<()>,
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
            posture.map(|p| KeyBinding {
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
}
