//! What a session opens with: the model with the user's postures merged in, its key map, and
//! the dance for a song (its saved dance if it has one, else a plan from its rules).
//!
//! Touch this to change where a song's files are looked for or what a fresh dance is.

use std::path::{Path, PathBuf};

use super::song::Song;
use crate::choreo::mapping::MappingRules;
use crate::choreo::timeline::Timeline;
use crate::midi::keymap::{self, KeyMap};
use crate::model::builtin;
use crate::model::file::Model;
use crate::model::user_pool;

/// A dance, its rules, and the files they are saved to.
#[derive(Clone, Debug)]
pub struct Plan {
    /// The dance.
    pub timeline: Timeline,
    /// The rules it was made from.
    pub rules: MappingRules,
    /// Where the dance is saved (`SONG.dance.toml`); none without a song.
    pub dance_path: Option<PathBuf>,
    /// Where the rules are saved (`SONG.map.toml`); none for the auto-choreographer's.
    pub rules_path: Option<PathBuf>,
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

/// The dance for `song` on `model`: its saved dance if one exists and suits the model, else a
/// plan from its rules (or the auto-choreographer's).
pub fn plan_for(model: &Model, song: Option<&Song>) -> anyhow::Result<Plan> {
    let Some(song) = song else {
        return Ok(Plan {
            timeline: Timeline {
                model: model.skeleton.name().to_owned(),
                song: None,
                keyframes: Vec::new(),
            },
            rules: MappingRules::default(),
            dance_path: None,
            rules_path: None,
        });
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
    Ok(Plan {
        timeline,
        rules,
        dance_path: Some(dance),
        rules_path,
    })
}

/// The user's key map for `model` if it has one that loads, else the default layout.
pub fn load_keymap(model: &Model) -> KeyMap {
    let own = keymap::user_keymap_path(model.skeleton.name());
    if own.is_file()
        && let Ok(k) = KeyMap::load(&own, &model.pool)
    {
        return k;
    }
    KeyMap::default_for(&model.pool)
}
