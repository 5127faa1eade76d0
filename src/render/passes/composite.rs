//! With the floor drawn apart: lays the body's image (drawn multisampled into a target just around
//! it and resolved) over the single-sampled floor, premultiplied, within a scissor of the image's
//! pixels.
//!
//! Touch this with `offscreen.rs`, which owns the body's targets and records the passes in this
//! order: floor, body, composite.

use super::{Shared, fragment_texture};

/// The pipeline laying the body's image over the floor and the layout of the image's bind group.
pub struct CompositePass {
    pipeline: wgpu::RenderPipeline,
    image_layout: wgpu::BindGroupLayout,
}

impl CompositePass {
    /// The pipeline for `shared`'s colour format, one sample a pixel.
    pub fn new(device: &wgpu::Device, shared: &Shared) -> Self {
        let image_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("body image"),
            entries: &[fragment_texture(0, false)],
        });
        let layout = shared.layout_with(device, "body image", &image_layout);
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("body image over the floor"),
            layout: Some(&layout),
            vertex: wgpu::VertexState {
                module: &shared.shader,
                entry_point: Some("vs_composite"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: Default::default(),
            depth_stencil: None,
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &shared.shader,
                entry_point: Some("fs_composite"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format: shared.color_format,
                    // The image is premultiplied: its alpha is the body's coverage.
                    blend: Some(wgpu::BlendState::PREMULTIPLIED_ALPHA_BLENDING),
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        });
        Self {
            pipeline,
            image_layout,
        }
    }

    /// The bind group [`CompositePass::draw`] reads the body's image from (`view`, a
    /// single-sample texture of the colour format).
    pub fn image_bind_group(
        &self,
        device: &wgpu::Device,
        view: &wgpu::TextureView,
    ) -> wgpu::BindGroup {
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("body image"),
            layout: &self.image_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::TextureView(view),
            }],
        })
    }

    /// Records the image (`image`, from [`CompositePass::image_bind_group`]) laid over `pass`
    /// with `scene` (the picture's, which says where the crop lies) as group 0.
    pub fn draw(
        &self,
        pass: &mut wgpu::RenderPass<'_>,
        scene: &wgpu::BindGroup,
        image: &wgpu::BindGroup,
    ) {
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, scene, &[]);
        pass.set_bind_group(1, image, &[]);
        pass.draw(0..3, 0..1);
    }
}
