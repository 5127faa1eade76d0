//! The scene's bind group (group 0), read by every pipeline: the frame uniform (camera, lights,
//! floor, fog, crop) and the bone matrices that move the skin.
//!
//! Touch this to light the scene differently or to hand the shaders something new each frame
//! (keep [`FrameUniform`] and `shader.wgsl`'s `Frame` in step). The uniform comes twice: as the
//! picture sees it, and as the body's pass sees it when the floor is drawn apart (cropped to the
//! body's own target, [`FrameBindings::write_crop`]).

use glam::{IVec2, Mat4, UVec2, Vec2, Vec3, Vec4};

use super::Shared;
use crate::render::camera::Camera;
use crate::render::gpu::BACKGROUND;

/// `shader.wgsl`'s `Frame`, field for field.
#[repr(C)]
#[derive(Copy, Clone, Debug, bytemuck::Pod, bytemuck::Zeroable)]
struct FrameUniform {
    view_proj: [f32; 16],
    eye: [f32; 4],
    key_dir: [f32; 4],
    fill_dir: [f32; 4],
    rim_dir: [f32; 4],
    ground: [f32; 4],
    ground_centre: [f32; 4],
    fog: [f32; 4],
    crop: [f32; 4],
    facing: [f32; 4],
}

/// Where the floor is this frame, as the uniform hands it to the ground's shaders.
#[derive(Clone, Copy, Debug)]
pub struct FloorPlacement {
    /// Height of the drawn floor, metres.
    pub floor_y_m: f32,
    /// The point (x, z) the floor fades around and its shadow map is centred on, metres.
    pub centre: Vec2,
    /// Spacing of the grid's thin lines, metres.
    pub grid_step_m: f32,
    /// Distance ahead of the centre, along the view, at which the floor has faded into the
    /// background (its far edge), metres.
    pub fade_radius_m: f32,
    /// Distance from the centre at which the floor has faded at the sides, metres.
    pub side_fade_m: f32,
    /// Half the side of the floor's inner square (the shadow map's extent), metres.
    pub inner_m: f32,
}

/// The frame uniforms, the bone matrices, and the two bind groups of group 0 over them.
pub struct FrameBindings {
    /// The uniform as last written for the picture.
    uniform: FrameUniform,
    frame_buffer: wgpu::Buffer,
    /// The uniform as the body's own pass sees it with the floor apart.
    body_frame_buffer: wgpu::Buffer,
    bone_buffer: wgpu::Buffer,
    picture_group: wgpu::BindGroup,
    body_group: wgpu::BindGroup,
}

impl FrameBindings {
    /// Buffers for a skeleton of `joint_count` joints, and their bind groups.
    pub fn new(device: &wgpu::Device, shared: &Shared, joint_count: usize) -> Self {
        let frame_uniform = |label| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: std::mem::size_of::<FrameUniform>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        let frame_buffer = frame_uniform("frame");
        let body_frame_buffer = frame_uniform("frame (body)");
        let bone_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("bones"),
            size: (joint_count * 64) as u64,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let scene_group = |label, frame: &wgpu::Buffer| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(label),
                layout: &shared.scene_layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: frame.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: bone_buffer.as_entire_binding(),
                    },
                ],
            })
        };
        Self {
            picture_group: scene_group("scene", &frame_buffer),
            body_group: scene_group("scene (body)", &body_frame_buffer),
            uniform: bytemuck::Zeroable::zeroed(),
            frame_buffer,
            body_frame_buffer,
            bone_buffer,
        }
    }

    /// Group 0 as the picture sees it.
    pub fn picture_group(&self) -> &wgpu::BindGroup {
        &self.picture_group
    }

    /// Group 0 as the body's own pass sees it (with the floor apart).
    pub fn body_group(&self) -> &wgpu::BindGroup {
        &self.body_group
    }

    /// Writes every joint's bone matrix (column-major), one per joint.
    pub fn write_bones(&self, queue: &wgpu::Queue, bones: &[[f32; 16]]) {
        queue.write_buffer(&self.bone_buffer, 0, bytemuck::cast_slice(bones));
    }

    /// Writes the picture's uniform for `camera` over `floor`, with no crop. The lights follow
    /// the camera: key from its front-left and above, fill from its right, rim from behind.
    pub fn write_view(&mut self, queue: &wgpu::Queue, camera: &Camera, floor: FloorPlacement) {
        let eye = camera.eye();
        let forward = (camera.target - eye).normalize_or(-Vec3::Z);
        let right = forward.cross(Vec3::Y).normalize_or(Vec3::X);
        let key = (-forward * 0.55 - right * 0.6 + Vec3::Y * 0.9).normalize();
        let fill = (-forward * 0.7 + right * 0.8 + Vec3::Y * 0.2).normalize();
        let rim = (forward * 0.9 + right * 0.25 + Vec3::Y * 0.6).normalize();
        let (centre, floor_y) = (floor.centre, floor.floor_y_m);
        // Along the floor, away from the eye: the floor's far edge lies square to it, level in
        // the picture (the camera never rolls).
        let (sin_yaw, cos_yaw) = camera.yaw_rad.sin_cos();
        self.uniform = FrameUniform {
            view_proj: camera.view_projection().to_cols_array(),
            eye: eye.extend(1.0).to_array(),
            key_dir: key.extend(0.0).to_array(),
            fill_dir: fill.extend(0.0).to_array(),
            rim_dir: rim.extend(0.0).to_array(),
            ground: [
                floor_y,
                floor.grid_step_m,
                floor.fade_radius_m,
                floor.side_fade_m,
            ],
            ground_centre: [centre.x, floor_y, centre.y, floor.inner_m],
            fog: [BACKGROUND[0], BACKGROUND[1], BACKGROUND[2], 1.0],
            crop: [0.0; 4],
            facing: [-sin_yaw, -cos_yaw, 0.0, 0.0],
        };
        queue.write_buffer(&self.frame_buffer, 0, bytemuck::bytes_of(&self.uniform));
    }

    /// With the floor apart: makes the body's uniform (from the picture's, as last written) draw
    /// the part of the `viewport_px` picture that starts `origin_px` from its top-left corner and
    /// is `size_px` large — the body's own target — and tells the picture's composite where that
    /// part lies.
    pub fn write_crop(
        &mut self,
        queue: &wgpu::Queue,
        viewport_px: UVec2,
        origin_px: IVec2,
        size_px: UVec2,
    ) {
        // Clip x' = x·W/w + (W − 2·x0 − w)/w·clip w, and y likewise from the top (clip y is up).
        let (big, small, o) = (
            viewport_px.as_vec2(),
            size_px.max(UVec2::ONE).as_vec2(),
            origin_px.as_vec2(),
        );
        let scale = big / small;
        let shift = Vec2::new(
            (big.x - 2.0 * o.x - small.x) / small.x,
            -(big.y - 2.0 * o.y - small.y) / small.y,
        );
        let crop = Mat4::from_cols(
            Vec4::new(scale.x, 0.0, 0.0, 0.0),
            Vec4::new(0.0, scale.y, 0.0, 0.0),
            Vec4::Z,
            Vec4::new(shift.x, shift.y, 0.0, 1.0),
        );
        let mut body = self.uniform;
        body.view_proj = (crop * Mat4::from_cols_array(&self.uniform.view_proj)).to_cols_array();
        self.uniform.crop = [o.x, o.y, 0.0, 0.0];
        body.crop = self.uniform.crop;
        queue.write_buffer(&self.frame_buffer, 0, bytemuck::bytes_of(&self.uniform));
        queue.write_buffer(&self.body_frame_buffer, 0, bytemuck::bytes_of(&body));
    }
}
