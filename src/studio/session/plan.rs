//! What a session opens with: the model with the user's postures merged in, its key map, and
//! the dance for a song (its saved dance if it has one, else a plan from its rules).
//!
//! Touch this to change where a song's files are looked for or what a fresh dance is. A song of
//! its own the user opens keeps its dance and rules beside it; a bundled song (`songs/`) keeps
//! the user's edits in the data folder's `songs/`, so that saving never overwrites the
//! hand-tuned files shipped with Pirouette.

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
    /// The mapping file the rules came from; none for the auto-choreographer's.
    pub rules_path: Option<PathBuf>,
    /// Where edits are saved when not beside the song: the data folder's `songs/` for a
    /// bundled song.
    pub edits_dir: Option<PathBuf>,
}

/// The folder of the songs shipped with Pirouette.
pub fn bundled_dir() -> PathBuf {
    let here = Path::new(env!("CARGO_MANIFEST_DIR")).join("songs");
    if here.is_dir() {
        here
    } else {
        PathBuf::from("songs")
    }
}

/// Whether `song` is one of the songs shipped with Pirouette.
pub fn is_bundled(song: &Path) -> bool {
    let canon = |p: &Path| std::fs::canonicalize(p).ok();
    match (song.parent().and_then(canon), canon(&bundled_dir())) {
        (Some(a), Some(b)) => a == b,
        _ => false,
    }
}

/// Where the edits of `song` are saved when not beside it: `DATA/songs` for a bundled song.
pub fn edits_dir_for(song: &Path, data_dir: &Path) -> Option<PathBuf> {
    is_bundled(song).then(|| data_dir.join("songs"))
}

/// `path`'s file moved into `dir` when there is one.
pub fn in_dir(path: PathBuf, dir: Option<&Path>) -> PathBuf {
    match (dir, path.file_name()) {
        (Some(dir), Some(name)) => dir.join(name),
        _ => path,
    }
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
/// plan from its rules (or the auto-choreographer's). A bundled song's saved dance and rules are
/// the user's, in `data_dir`'s `songs/`, when there are some.
pub fn plan_for(model: &Model, song: Option<&Song>, data_dir: &Path) -> anyhow::Result<Plan> {
    let Some(song) = song else {
        return Ok(Plan {
            timeline: Timeline {
                model: model.skeleton.name().to_owned(),
                song: None,
                keyframes: Vec::new(),
                ..Default::default()
            },
            rules: MappingRules::default(),
            dance_path: None,
            rules_path: None,
            edits_dir: None,
        });
    };
    let edits_dir = edits_dir_for(&song.path, data_dir);
    let own_rules = edits_dir
        .as_deref()
        .map(|d| {
            in_dir(
                crate::choreo::mapping::mapping_path_for(&song.path),
                Some(d),
            )
        })
        .filter(|p| p.is_file());
    let crate::choreo::plan::Plan {
        mut timeline,
        rules,
        mapping: rules_path,
    } = crate::choreo::plan::plan(&song.score, model, Some(&song.path), own_rules.as_deref())?;
    // A bundled song's dance: the user's if they saved one, else one shipped beside it.
    let dance = in_dir(timeline_path_for(&song.path), edits_dir.as_deref());
    let saved_dance = [dance.clone(), timeline_path_for(&song.path)]
        .into_iter()
        .find(|p| p.is_file());
    if let Some(saved_path) = saved_dance
        && let Ok(saved) = Timeline::load(&saved_path)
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
        edits_dir,
    })
}

/// The user's key map for `model` if it has one that loads, else the default layout.
pub fn load_keymap(model: &Model) -> KeyMap {
    let own = keymap::user_keymap_path(model.skeleton.name());
    if own.is_file()
        && let Ok(k) = KeyMap::load_with(&own, &model.pool, model.footwork.as_deref())
    {
        return k;
    }
    KeyMap::default_for(&model.pool)
}
