//! A texture to render a scene into on someone else's device: the studio's posture thumbnails
//! (and its viewport, with MSAA or at a reduced resolution) draw here with eframe's wgpu device,
//! then egui shows the texture as an image.
//!
//! Touch this for what the studio's images are made of (formats, MSAA). Unlike
//! [`super::Offscreen`] nothing is read back: the colour texture is sampled where it is.

use glam::UVec2;

use super::camera::Camera;
use super::gpu::{COLOR_FORMAT, DEPTH_FORMAT, extent, texture_2d};
use super::renderer::{Renderer, RendererSettings};
use super::scene::Scene;

/// A colour texture (sampled by whoever shows it), with MSAA and depth targets of the same size.
pub struct TextureTarget {
    size_px: UVec2,
    samples: u32,
    msaa_view: Option<wgpu::TextureView>,
    color: wgpu::Texture,
    color_view: wgpu::TextureView,
    depth_view: wgpu::TextureView,
}

impl TextureTarget {
    /// The settings a [`Renderer`] drawing into targets with `samples` per pixel needs.
    pub fn renderer_settings(samples: u32, show_joints: bool) -> RendererSettings {
        RendererSettings {
            color_format: COLOR_FORMAT,
            depth_format: DEPTH_FORMAT,
            sample_count: samples,
            show_joints,
            floor_apart: false,
        }
    }

    /// Targets of `size_px` (each side at least 1) with `samples` per pixel (1 or
    /// [`super::gpu::SAMPLE_COUNT`]), on `device`.
    pub fn new(device: &wgpu::Device, size_px: UVec2, samples: u32) -> Self {
        let size_px = size_px.max(UVec2::ONE);
        let texture = |label, format, samples, usage| {
            texture_2d(device, label, extent(size_px), format, samples, usage)
        };
        // Plain bytes the shaders fill with sRGB-encoded colour: what egui's textures hold.
        let color = texture(
            "view colour",
            COLOR_FORMAT,
            1,
            wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
        );
        let msaa_view = (samples > 1).then(|| {
            texture(
                "view colour (MSAA)",
                COLOR_FORMAT,
                samples,
                wgpu::TextureUsages::RENDER_ATTACHMENT,
            )
            .create_view(&Default::default())
        });
        let depth = texture(
            "view depth",
            DEPTH_FORMAT,
            samples,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
        );
        Self {
            size_px,
            samples,
            msaa_view,
            color_view: color.create_view(&Default::default()),
            color,
            depth_view: depth.create_view(&Default::default()),
        }
    }

    /// Size, pixels.
    pub fn size_px(&self) -> UVec2 {
        self.size_px
    }

    /// Samples per pixel.
    pub fn samples(&self) -> u32 {
        self.samples
    }

    /// The colour texture's view (`Rgba8Unorm` holding sRGB-encoded bytes), for showing it with
    /// something that expects gamma-encoded textures (egui).
    pub fn view(&self) -> &wgpu::TextureView {
        &self.color_view
    }

    /// The colour texture.
    pub fn texture(&self) -> &wgpu::Texture {
        &self.color
    }

    /// Draws `scene` from `camera` with `renderer` (made with [`TextureTarget::renderer_settings`]
    /// for this target's sample count) and submits the work.
    pub fn render(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        renderer: &mut Renderer,
        scene: &Scene<'_>,
        camera: &Camera,
    ) {
        let mut camera = *camera;
        camera.viewport_px = self.size_px;
        renderer.prepare(queue, scene, &camera);
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("studio view"),
        });
        let (color, resolve) = match &self.msaa_view {
            Some(msaa) => (msaa, Some(&self.color_view)),
            None => (&self.color_view, None),
        };
        renderer.paint_cleared(&mut encoder, color, resolve, &self.depth_view);
        queue.submit([encoder.finish()]);
    }
}
