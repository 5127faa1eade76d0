//! A texture to render a scene into on someone else's device: the studio's posture thumbnails
//! (and its viewport, with MSAA or at a reduced resolution) draw here with eframe's wgpu device,
//! then egui shows the texture as an image.
//!
//! Touch this for what the studio's images are made of (formats, MSAA). Unlike
//! [`super::Offscreen`] nothing is read back: the colour texture is sampled where it is.

use glam::UVec2;

use super::camera::Camera;
use super::offscreen::{COLOR_FORMAT, DEPTH_FORMAT};
use super::renderer::{BACKGROUND, Renderer, RendererSettings, Scene, encode_srgb};

/// A 2-D texture of `extent` with `samples` per pixel, one mip level.
pub(crate) fn texture_2d(
    device: &wgpu::Device,
    label: &str,
    extent: wgpu::Extent3d,
    format: wgpu::TextureFormat,
    samples: u32,
    usage: wgpu::TextureUsages,
) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: extent,
        mip_level_count: 1,
        sample_count: samples,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}

/// The extent of a 2-D texture of `size_px`.
pub(crate) fn extent(size_px: UVec2) -> wgpu::Extent3d {
    wgpu::Extent3d {
        width: size_px.x,
        height: size_px.y,
        depth_or_array_layers: 1,
    }
}

/// Begins a pass drawing into `color` (loaded as `load`; with `resolve`, `color` is multisampled,
/// resolved into it and its own samples discarded, else it is kept) and, if given, `depth`
/// (cleared to far, discarded after).
pub(crate) fn begin_pass<'e>(
    encoder: &'e mut wgpu::CommandEncoder,
    label: &str,
    color: &wgpu::TextureView,
    resolve: Option<&wgpu::TextureView>,
    load: wgpu::LoadOp<wgpu::Color>,
    depth: Option<&wgpu::TextureView>,
) -> wgpu::RenderPass<'e> {
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(label),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view: color,
            depth_slice: None,
            resolve_target: resolve,
            ops: wgpu::Operations {
                load,
                store: if resolve.is_some() {
                    wgpu::StoreOp::Discard
                } else {
                    wgpu::StoreOp::Store
                },
            },
        })],
        depth_stencil_attachment: depth.map(|view| wgpu::RenderPassDepthStencilAttachment {
            view,
            depth_ops: Some(wgpu::Operations {
                load: wgpu::LoadOp::Clear(1.0),
                store: wgpu::StoreOp::Discard,
            }),
            stencil_ops: None,
        }),
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    })
}

/// The background as the clear colour of a target holding encoded bytes (encoded as the shaders
/// encode, so that the floor fades into exactly it).
pub(crate) fn background_clear() -> wgpu::LoadOp<wgpu::Color> {
    let [r, g, b] = BACKGROUND.map(|c| f64::from(encode_srgb(c)));
    wgpu::LoadOp::Clear(wgpu::Color { r, g, b, a: 1.0 })
}

/// Records `renderer`'s draws (as last prepared) into a pass that clears `color` to the
/// background and `depth` to far. With `resolve`, `color` is the multisampled target resolved
/// into it and its own samples are discarded; without, `color` keeps what was drawn.
pub(crate) fn paint_scene(
    encoder: &mut wgpu::CommandEncoder,
    renderer: &Renderer,
    color: &wgpu::TextureView,
    resolve: Option<&wgpu::TextureView>,
    depth: &wgpu::TextureView,
) {
    let mut pass = begin_pass(
        encoder,
        "scene",
        color,
        resolve,
        background_clear(),
        Some(depth),
    );
    renderer.paint(&mut pass);
}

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

    /// Targets of `size_px` (each side at least 1) with `samples` per pixel (1 or 4), on
    /// `device`.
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
        paint_scene(&mut encoder, renderer, color, resolve, &self.depth_view);
        queue.submit([encoder.finish()]);
    }
}
