//! Marks on the floor: footprints and the stage's edges, flat quads (one instance each) lying on
//! the floor, shaped in the fragment shader (a sole, or a bar), blended over the floor and hidden
//! by the body in front of them.
//!
//! Touch this to change how marks are drawn; what is marked, and in which colour, is the
//! caller's ([`crate::render::Renderer::set_floor_marks`]).

use super::Shared;
use crate::render::scene::{FloorMark, MarkShape};

/// Most marks drawn in one frame; more are left out.
pub const MAX_MARKS: usize = 512;

/// One mark as the vertex shader reads it (`MarkIn`'s instance attributes).
#[repr(C)]
#[derive(Copy, Clone, Debug, bytemuck::Pod, bytemuck::Zeroable)]
struct MarkInstance {
    place: [f32; 4],
    size: [f32; 4],
    color: [f32; 4],
}

/// The marks' pipeline and their instances.
pub struct MarksPass {
    pipeline: wgpu::RenderPipeline,
    instance_buffer: wgpu::Buffer,
    /// Scratch for the instances.
    instances: Vec<MarkInstance>,
    /// How many the buffer holds since the last update.
    count: u32,
}

impl MarksPass {
    /// The pipeline for `shared`'s targets, or with `apart` for the floor's own pass (one
    /// sample, no depth).
    pub fn new(device: &wgpu::Device, shared: &Shared, apart: bool) -> Self {
        let attributes = wgpu::vertex_attr_array![0 => Float32x4, 1 => Float32x4, 2 => Float32x4];
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("floor marks"),
            layout: Some(&shared.scene_pipeline_layout),
            vertex: wgpu::VertexState {
                module: &shared.shader,
                entry_point: Some("vs_mark"),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: std::mem::size_of::<MarkInstance>() as u64,
                    step_mode: wgpu::VertexStepMode::Instance,
                    attributes: &attributes,
                })],
            },
            primitive: wgpu::PrimitiveState {
                topology: wgpu::PrimitiveTopology::TriangleList,
                cull_mode: None,
                ..Default::default()
            },
            // Tested against the body and the floor drawn before, writing no depth of its own.
            depth_stencil: (!apart).then(|| wgpu::DepthStencilState {
                format: shared.depth_format,
                depth_write_enabled: Some(false),
                depth_compare: Some(wgpu::CompareFunction::LessEqual),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: wgpu::MultisampleState {
                count: if apart { 1 } else { shared.sample_count },
                ..Default::default()
            },
            fragment: Some(wgpu::FragmentState {
                module: &shared.shader,
                entry_point: Some("fs_mark"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format: shared.color_format,
                    blend: Some(wgpu::BlendState::ALPHA_BLENDING),
                    write_mask: wgpu::ColorWrites::COLOR,
                })],
            }),
            multiview_mask: None,
            cache: None,
        });
        Self {
            pipeline,
            instance_buffer: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("floor mark instances"),
                size: (MAX_MARKS * std::mem::size_of::<MarkInstance>()) as u64,
                usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            instances: Vec::with_capacity(MAX_MARKS),
            count: 0,
        }
    }

    /// Writes `marks` (the first [`MAX_MARKS`]) for the next draws.
    pub fn update(&mut self, queue: &wgpu::Queue, marks: &[FloorMark]) {
        self.instances.clear();
        self.instances
            .extend(marks.iter().take(MAX_MARKS).map(|m| MarkInstance {
                place: [
                    m.centre_xz.x,
                    m.centre_xz.y,
                    m.yaw_rad,
                    match m.shape {
                        MarkShape::Foot => 0.0,
                        MarkShape::Bar => 1.0,
                    },
                ],
                size: [
                    m.half_size_m.x,
                    m.half_size_m.y,
                    m.alpha.clamp(0.0, 1.0),
                    0.0,
                ],
                color: [m.rgb[0], m.rgb[1], m.rgb[2], 0.0],
            }));
        self.count = self.instances.len() as u32;
        if self.count > 0 {
            queue.write_buffer(
                &self.instance_buffer,
                0,
                bytemuck::cast_slice(&self.instances),
            );
        }
    }

    /// Records the marks of the last update into `pass` with `scene` as group 0.
    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>, scene: &wgpu::BindGroup) {
        if self.count == 0 {
            return;
        }
        pass.set_bind_group(0, scene, &[]);
        pass.set_pipeline(&self.pipeline);
        pass.set_vertex_buffer(0, self.instance_buffer.slice(..));
        pass.draw(0..6, 0..self.count);
    }
}
