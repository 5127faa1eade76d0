//! The user's own postures: one TOML file per model, saved atomically, merged over the presets.
//!
//! Touch this when user pools move or gain fields. The file is `<dir>/<model>.toml` with
//! `model = "<name>"` and `[[postures]]` entries in the model file's format; `<dir>` is
//! `$PIROUETTE_USER_DIR/postures`, else `$XDG_DATA_HOME/pirouette/postures`, else
//! `~/.local/share/pirouette/postures`.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use toml::Spanned;

use super::file::{ModelFileError, PostureToml};
use crate::fsutil::write_atomic;
use crate::pose::{Posture, PosturePool};
use crate::skeleton::Skeleton;

/// Directory of the user's pool files.
pub fn default_dir() -> PathBuf {
    if let Some(dir) = std::env::var_os("PIROUETTE_USER_DIR") {
        return PathBuf::from(dir).join("postures");
    }
    let data = std::env::var_os("XDG_DATA_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".local/share")))
        .unwrap_or_else(|| PathBuf::from("."));
    data.join("pirouette").join("postures")
}

/// Path of a model's user pool file in `dir`.
pub fn path_for(dir: &Path, model: &str) -> PathBuf {
    dir.join(format!("{model}.toml"))
}

#[derive(Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct UserPoolToml {
    model: String,
    #[serde(default)]
    postures: Vec<PostureToml>,
}

/// Reads a user pool file; a missing file is an empty pool.
pub fn load(path: &Path, skeleton: &Skeleton) -> Result<PosturePool, ModelFileError> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(PosturePool::default()),
        Err(source) => {
            return Err(ModelFileError::Io {
                path: path.to_owned(),
                source,
            });
        }
    };
    parse(&text, path, skeleton)
}

/// Parses user pool text for `skeleton`; `path` names the file in errors (with line and column).
pub fn parse(text: &str, path: &Path, skeleton: &Skeleton) -> Result<PosturePool, ModelFileError> {
    let file: UserPoolToml =
        toml::from_str(text).map_err(|e| ModelFileError::from_toml(path, text, &e))?;
    let mut pool = PosturePool::default();
    for posture in file.postures {
        pool.insert(posture.resolve(skeleton, path, text)?);
    }
    Ok(pool)
}

/// Writes `pool` as the user pool of `skeleton`'s model, atomically.
pub fn save(path: &Path, skeleton: &Skeleton, pool: &PosturePool) -> std::io::Result<()> {
    let file = UserPoolToml {
        model: skeleton.name().to_owned(),
        postures: pool
            .postures()
            .iter()
            .map(|p| to_toml(skeleton, p))
            .collect(),
    };
    let text = toml::to_string(&file).map_err(std::io::Error::other)?;
    write_atomic(path, text.as_bytes())
}

/// Adds (or replaces) one posture in the user pool file at `path`, atomically.
pub fn save_posture(
    path: &Path,
    skeleton: &Skeleton,
    posture: Posture,
) -> Result<(), ModelFileError> {
    let mut pool = load(path, skeleton)?;
    pool.insert(posture);
    save(path, skeleton, &pool).map_err(|source| ModelFileError::Io {
        path: path.to_owned(),
        source,
    })
}

fn to_toml(skeleton: &Skeleton, posture: &Posture) -> PostureToml {
    PostureToml {
        name: Spanned::new(0..0, posture.name.clone()),
        description: posture.description.clone(),
        joints: posture
            .rotations
            .iter()
            .map(|(id, r)| {
                (
                    Spanned::new(0..0, skeleton.joint(*id).name.clone()),
                    Spanned::new(0..0, r.to_array()),
                )
            })
            .collect(),
    }
}

#[cfg(test)]
mod tests;
