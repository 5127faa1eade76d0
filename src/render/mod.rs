//! Rendering with wgpu: procedural bodies for any skeleton, joints as pickable balls, a ground
//! with grid and soft contact shadow, an orbit camera, key/fill/rim lighting and MSAA.
//!
//! Touch this folder to change how dances look. The pieces: [`mesh`] builds a body from a
//! skeleton's rest pose (capsules, petal and leaf blades) skinned to its joints; [`camera`] frames
//! a model and turns cursor positions into rays ([`camera::pick`]); [`renderer`] owns the
//! pipelines and draws into a render pass it is given ([`Renderer::prepare`] then
//! [`Renderer::paint`], the split an egui-wgpu paint callback needs); [`offscreen`] renders into
//! memory (video export, snapshot tests). The same [`Renderer`] serves every target.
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
pub mod mesh;
pub mod offscreen;
pub mod renderer;
pub mod shadow;
pub mod target;
#[cfg(test)]
mod tests;

use glam::{Quat, Vec3};

pub use camera::{Camera, CameraPreset};
pub use offscreen::{Gpu, Offscreen, ReadbackError, RenderInitError};
pub use renderer::{JOINT_COLOR, Renderer, RendererSettings, Scene};
pub use target::TextureTarget;

use crate::pose::Pose;

/// The device limits the renderer asks for on `adapter`: WebGPU's downlevel set (storage buffers
/// in the vertex stage among them, which the GL backend's WebGL2 defaults lack), with textures
/// as large as the adapter allows up to 8192 px (a window's surface on a 4k+ display).
pub fn required_limits(adapter: &wgpu::Adapter) -> wgpu::Limits {
    let supported = adapter.limits();
    wgpu::Limits {
        max_texture_dimension_2d: supported.max_texture_dimension_2d.min(8192),
        ..wgpu::Limits::downlevel_defaults().using_resolution(supported)
    }
}
use crate::skeleton::Skeleton;

/// World positions and rotations of every joint for one pose (what a [`Scene`] borrows), for
/// callers holding a [`Pose`] rather than a running body.
#[derive(Clone, Debug, PartialEq)]
pub struct PosedJoints {
    /// World joint positions, metres.
    pub positions: Vec<Vec3>,
    /// World joint rotations.
    pub rotations: Vec<Quat>,
}

impl PosedJoints {
    /// Forward kinematics of `pose`.
    pub fn new(skeleton: &Skeleton, pose: &Pose) -> Self {
        let n = skeleton.len();
        let mut out = Self {
            positions: vec![Vec3::ZERO; n],
            rotations: vec![Quat::IDENTITY; n],
        };
        pose.forward_kinematics(skeleton, &mut out.positions, &mut out.rotations);
        out
    }

    /// The rest pose.
    pub fn rest(skeleton: &Skeleton) -> Self {
        Self::new(skeleton, &Pose::rest(skeleton.len()))
    }

    /// A scene of these joints over a floor at `floor_y_m`.
    pub fn scene(&self, floor_y_m: f32) -> Scene<'_> {
        Scene {
            positions: &self.positions,
            rotations: &self.rotations,
            floor_y_m,
        }
    }
}
