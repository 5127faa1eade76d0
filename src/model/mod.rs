//! Models: a skeleton together with its posture pool, elastic parameters and (for an imported
//! character) its own skinned mesh, as the built-in model files, your own model files and skinned
//! glTF characters provide them.
//!
//! Touch this to change how models are found, read or written. It sits above `skeleton`, `pose`
//! and `physics` (a model bundles their data) and below everything that dances a model.

pub mod builtin;
mod error;
pub mod file;
pub mod footwork;
pub mod gltf_import;
mod skinned_mesh;
pub mod user_pool;

pub use file::Model;
pub use skinned_mesh::SkinnedMesh;
