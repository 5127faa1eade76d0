//! The `MODEL` argument every command that loads a model shares: a built-in name or a model
//! file, with the folder of the user's posture pools.
//!
//! Touch this to change how commands find models or the user's postures.

use std::path::PathBuf;

use clap::Args;

use pirouette::model::Model;
use pirouette::model::{builtin, user_pool};

/// Where a command finds a model and the user's postures for it.
#[derive(Args, Debug, Clone)]
pub struct ModelArg {
    /// A built-in model (`human`, `lily`, …) or the path of a model file.
    pub model: String,
    /// Folder of the user's posture pools (default: $PIROUETTE_USER_DIR/postures, else
    /// $XDG_DATA_HOME/pirouette/postures).
    #[arg(long, value_name = "DIR")]
    pub user_dir: Option<PathBuf>,
}

impl ModelArg {
    /// The folder of user pools in force.
    pub fn user_dir(&self) -> PathBuf {
        self.user_dir.clone().unwrap_or_else(user_pool::default_dir)
    }

    /// Loads the model and merges the user's postures over its presets.
    pub fn load(&self) -> anyhow::Result<Model> {
        let mut model = builtin::resolve(&self.model)?;
        let path = user_pool::path_for(&self.user_dir(), model.skeleton.name());
        let user = user_pool::load(&path, &model.skeleton)?;
        for posture in user.postures() {
            model.pool.insert(posture.clone());
        }
        Ok(model)
    }
}
