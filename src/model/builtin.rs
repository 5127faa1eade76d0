//! The model pool: the built-in models, each a file in `postures/` compiled into the binary.
//!
//! Touch this to add a built-in model (add its file to [`BUILTIN`]). A `--model` argument is either a
//! built-in name or a path to a model file ([`resolve`]).

use std::path::Path;

use super::file::{Model, ModelFileError, load_model_file, parse_model};

/// Name and file text of every built-in model, in the order the model pool lists them.
pub const BUILTIN: [(&str, &str); 6] = [
    ("human", include_str!("../../postures/human.toml")),
    ("lily", include_str!("../../postures/lily.toml")),
    ("rose", include_str!("../../postures/rose.toml")),
    ("quadruped", include_str!("../../postures/quadruped.toml")),
    ("myriapod", include_str!("../../postures/myriapod.toml")),
    ("willow", include_str!("../../postures/willow.toml")),
];

/// Names of the built-in models.
pub fn names() -> impl Iterator<Item = &'static str> {
    BUILTIN.iter().map(|(name, _)| *name)
}

/// Loads a built-in model by name (`None` if there is no such model).
pub fn load(name: &str) -> Option<Model> {
    let (name, text) = BUILTIN.iter().find(|(n, _)| *n == name)?;
    let path = format!("postures/{name}.toml");
    Some(
        parse_model(text, Path::new(&path))
            .unwrap_or_else(|e| panic!("built-in model is valid: {e}")),
    )
}

/// The footwork of built-in model `name` (its steps), for tests and benchmarks; `None` for a
/// model without steps or no such model.
pub fn footwork(name: &str) -> Option<super::footwork::Footwork> {
    load(name)?.footwork.map(|f| (*f).clone())
}

/// Error for a `--model` argument that is neither a built-in name nor a readable model file.
#[derive(Debug, thiserror::Error)]
pub enum ResolveModelError {
    /// Not a built-in name, and no such file.
    #[error("unknown model `{name}`{}; built-in models: {}", suggestion.as_ref().map(|s| format!(" (did you mean `{s}`?)")).unwrap_or_default(), names().collect::<Vec<_>>().join(", "))]
    Unknown {
        /// What was asked for.
        name: String,
        /// The nearest built-in name.
        suggestion: Option<String>,
    },
    /// A model file that failed to load.
    #[error(transparent)]
    File(#[from] ModelFileError),
    /// A glTF character that failed to import.
    #[error(transparent)]
    Import(#[from] super::gltf_import::ImportError),
}

/// Loads `name_or_path`: a built-in model's name, the path of a model file (`.toml`), or a
/// skinned glTF character (`.glb`, `.gltf`; see [`super::gltf_import`]).
pub fn resolve(name_or_path: &str) -> Result<Model, ResolveModelError> {
    if let Some(model) = load(name_or_path) {
        return Ok(model);
    }
    let path = Path::new(name_or_path);
    if super::gltf_import::is_gltf_path(path) {
        let human = load("human").expect("the human is built in");
        return Ok(super::gltf_import::load(path, &human)?.model);
    }
    if path.extension().is_some() || path.exists() {
        return Ok(load_model_file(path)?);
    }
    Err(ResolveModelError::Unknown {
        name: name_or_path.to_owned(),
        suggestion: crate::fsutil::nearest(name_or_path, names()),
    })
}
