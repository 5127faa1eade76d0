//! Rendering with wgpu: procedural bodies for any skeleton, joints as pickable balls, a ground
//! with grid and soft contact shadow, an orbit camera, key/fill/rim lighting and MSAA.
//!
//! Touch this folder to change how dances look. The files, lowest layer first (each uses only
//! those above it):
//! - [`gpu`]: the device, target formats, textures, the start of a pass, sRGB encoding;
//! - [`scene`]: what is drawn ([`Scene`], [`PosedJoints`]);
//! - [`camera`]: framing a model, and turning cursor positions into rays ([`camera::pick`]);
//! - [`mesh`]: a body built from a skeleton's rest pose (capsules, petal and leaf blades),
//!   skinned to its joints;
//! - [`shadow`]: the floor's contact-shadow map, computed on the CPU;
//! - [`footprints`]: a floor plan's footprints and the stage's edges as marks on the floor;
//! - `passes/`: one struct per piece drawn (body, joint balls, ground, composite,
//!   background), each owning its pipelines;
//! - [`renderer`]: the pieces together, drawn into a render pass it is given
//!   ([`Renderer::prepare`] then [`Renderer::paint`], the split an egui-wgpu paint callback
//!   needs);
//! - [`offscreen`] renders into memory (video export, snapshot tests), [`target`] into a texture
//!   on someone else's device (the studio's view). The same [`Renderer`] serves every target.
//!
//! ```no_run
//! use glam::UVec2;
//! use pirouette::render::{Camera, CameraPreset, Offscreen, PosedJoints, Scene};
//! use pirouette::model::builtin;
//!
//! let model = builtin::load("lily").unwrap();
//! let size = UVec2::new(640, 360);
//! let mut target = Offscreen::new(&model.skeleton, size, 4, false).unwrap();
//! let rest = PosedJoints::rest(&model.skeleton);
//! let camera = Camera::preset(CameraPreset::Front, &model.skeleton, size, 0.0);
//! let rgba: &[u8] = target.render(&rest.scene(0.0), &camera).unwrap();
//! assert_eq!(rgba.len(), 640 * 360 * 4);
//! ```

pub mod camera;
pub mod footprints;
pub mod gpu;
pub mod mesh;
pub mod offscreen;
pub(crate) mod passes;
pub mod renderer;
pub mod scene;
pub mod shadow;
pub mod target;
#[cfg(test)]
mod tests;

pub use camera::{Camera, CameraPreset};
pub use gpu::{Gpu, RenderInitError, required_limits};
pub use offscreen::{Offscreen, ReadbackError};
pub use renderer::{JOINT_COLOR, Renderer, RendererSettings};
pub use scene::{FloorMark, MarkShape, PosedJoints, Scene};
pub use target::TextureTarget;
