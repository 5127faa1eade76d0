//! Headless rendering: a GPU device of its own, an MSAA colour target resolved into a texture, and
//! a read-back of every frame as tightly packed sRGB RGBA bytes (video export, snapshot tests).
//!
//! Touch this for anything about getting pixels off the GPU. It finds any adapter wgpu offers,
//! a software one included (Mesa's lavapipe runs it on machines without a GPU); `WGPU_BACKEND`
//! (`vulkan`, `gl`) and `WGPU_POWER_PREF` choose as usual. [`Offscreen::render`] waits for its
//! frame; [`Offscreen::render_pipelined`] keeps one frame in flight (two read-back buffers), so the
//! GPU draws a frame while the caller stores the one before.

use glam::{IVec2, UVec2};

use super::camera::Camera;
use super::gpu::{
    COLOR_FORMAT, DEPTH_FORMAT, Gpu, RenderInitError, SAMPLE_COUNT, background_clear, begin_pass,
    extent, texture_2d,
};
use super::mesh::BodyMesh;
use super::renderer::{Renderer, RendererSettings};
use super::scene::Scene;
use crate::skeleton::Skeleton;

/// Frames [`Offscreen::render_pipelined`] keeps in flight. More than one lets the GPU run further
/// ahead, but on a software rasteriser the frames then compete for the same cores.
pub const FRAMES_IN_FLIGHT: usize = 1;

/// Why a frame could not be read back.
#[derive(Debug, thiserror::Error)]
#[error("reading a frame back from the GPU failed: {0}")]
pub struct ReadbackError(String);

/// Renders frames of one skeleton into memory.
pub struct Offscreen {
    gpu: Gpu,
    renderer: Renderer,
    size_px: UVec2,
    /// The picture (read back), drawn into directly without MSAA.
    resolve: wgpu::Texture,
    resolve_view: wgpu::TextureView,
    /// Without MSAA: the picture's depth.
    depth_view: Option<wgpu::TextureView>,
    /// With MSAA: the body's own targets, as large as it has needed so far.
    body: Option<BodyTargets>,
    /// Read-back buffers: frames in flight are copied into some while another is read.
    readback: [wgpu::Buffer; FRAMES_IN_FLIGHT + 1],
    /// The buffer the next frame is copied into.
    next_slot: usize,
    /// The frames in flight of [`Offscreen::render_pipelined`], oldest first: buffer and
    /// submission.
    in_flight: std::collections::VecDeque<(usize, wgpu::SubmissionIndex)>,
    padded_row_bytes: u32,
    pixels: Vec<u8>,
}

/// With MSAA, the body is drawn into targets just around it (multisampled colour and depth,
/// resolved into `image`), which the picture then gets laid over its floor.
struct BodyTargets {
    size_px: UVec2,
    msaa_view: wgpu::TextureView,
    depth_view: wgpu::TextureView,
    image_view: wgpu::TextureView,
    image: wgpu::BindGroup,
}

/// Sides of the body's targets are multiples of this, pixels, so that they seldom change.
const BODY_TARGET_STEP_PX: u32 = 32;

impl Offscreen {
    /// A target of `size_px` for `skeleton` with `samples` per pixel (1, or [`SAMPLE_COUNT`] for
    /// MSAA, which costs more on a software rasteriser), joints drawn as balls if `show_joints`. The body is
    /// tessellated for the most a framed view of this size shows of it
    /// ([`BodyMesh::for_view`]).
    pub fn new(
        skeleton: &Skeleton,
        size_px: UVec2,
        samples: u32,
        show_joints: bool,
    ) -> Result<Self, RenderInitError> {
        Self::with_mesh(
            skeleton,
            BodyMesh::for_view(skeleton, Camera::framed_px_per_m(skeleton, size_px)),
            size_px,
            samples,
            show_joints,
        )
    }

    /// The same drawing `mesh` as the body (an imported character's own).
    pub fn with_mesh(
        skeleton: &Skeleton,
        mesh: BodyMesh,
        size_px: UVec2,
        samples: u32,
        show_joints: bool,
    ) -> Result<Self, RenderInitError> {
        let gpu = Gpu::new()?;
        if samples != 1 && samples != SAMPLE_COUNT {
            return Err(RenderInitError::BadSamples(samples));
        }
        let max = gpu.device.limits().max_texture_dimension_2d;
        if size_px.x == 0 || size_px.y == 0 || size_px.x > max || size_px.y > max {
            return Err(RenderInitError::BadSize {
                width: size_px.x,
                height: size_px.y,
                max,
            });
        }
        let device = &gpu.device;
        let texture = |label, format, samples, usage| {
            texture_2d(device, label, extent(size_px), format, samples, usage)
        };
        let resolve = texture(
            "colour",
            COLOR_FORMAT,
            1,
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        );
        let depth = (samples == 1).then(|| {
            texture(
                "depth",
                DEPTH_FORMAT,
                1,
                wgpu::TextureUsages::RENDER_ATTACHMENT,
            )
            .create_view(&Default::default())
        });
        let padded_row_bytes = (size_px.x * 4).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT)
            * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let readback = [(); FRAMES_IN_FLIGHT + 1].map(|()| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("read-back"),
                size: u64::from(padded_row_bytes) * u64::from(size_px.y),
                usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                mapped_at_creation: false,
            })
        });
        let renderer = Renderer::with_mesh(
            device,
            skeleton,
            mesh,
            RendererSettings {
                color_format: COLOR_FORMAT,
                depth_format: DEPTH_FORMAT,
                sample_count: samples,
                show_joints,
                // With MSAA only the body is multisampled, in a target just around it.
                floor_apart: samples > 1,
            },
        );
        Ok(Self {
            resolve_view: resolve.create_view(&Default::default()),
            depth_view: depth,
            body: None,
            resolve,
            readback,
            next_slot: 0,
            in_flight: std::collections::VecDeque::with_capacity(FRAMES_IN_FLIGHT + 1),
            padded_row_bytes,
            pixels: vec![0; (size_px.x * size_px.y * 4) as usize],
            size_px,
            renderer,
            gpu,
        })
    }

    /// The adapter rendering, for the user.
    pub fn adapter(&self) -> &str {
        &self.gpu.adapter
    }

    /// Image size, pixels.
    pub fn size_px(&self) -> UVec2 {
        self.size_px
    }

    /// The renderer (for picking against the last frame).
    pub fn renderer(&self) -> &Renderer {
        &self.renderer
    }

    /// Draws `marks` on the floor from the next frame on ([`Renderer::set_floor_marks`]).
    pub fn set_floor_marks(&mut self, marks: &[crate::render::FloorMark]) {
        self.renderer.set_floor_marks(marks);
    }

    /// Renders `scene` from `camera` and returns the image: rows top to bottom, 4 bytes a pixel
    /// (sRGB red, green, blue, alpha). A frame left in flight by [`Offscreen::render_pipelined`]
    /// is dropped.
    pub fn render(&mut self, scene: &Scene<'_>, camera: &Camera) -> Result<&[u8], ReadbackError> {
        self.in_flight.clear();
        let (slot, index) = self.submit(scene, camera);
        self.read(slot, index)
    }

    /// Starts rendering `scene` from `camera` and returns the frame started by the call before
    /// (`None` on the first call): the GPU draws this frame while the caller stores that one.
    /// [`Offscreen::finish_pipelined`] returns the last frame.
    pub fn render_pipelined(
        &mut self,
        scene: &Scene<'_>,
        camera: &Camera,
    ) -> Result<Option<&[u8]>, ReadbackError> {
        let started = self.submit(scene, camera);
        self.in_flight.push_back(started);
        if self.in_flight.len() <= FRAMES_IN_FLIGHT {
            return Ok(None);
        }
        self.finish_pipelined()
    }

    /// The oldest frame left in flight by [`Offscreen::render_pipelined`], if any: call until
    /// `None` to have them all.
    pub fn finish_pipelined(&mut self) -> Result<Option<&[u8]>, ReadbackError> {
        match self.in_flight.pop_front() {
            Some((slot, index)) => self.read(slot, index).map(Some),
            None => Ok(None),
        }
    }

    /// Records and submits one frame, copied into the next read-back buffer; returns the buffer
    /// and the submission.
    fn submit(&mut self, scene: &Scene<'_>, camera: &Camera) -> (usize, wgpu::SubmissionIndex) {
        let mut camera = *camera;
        camera.viewport_px = self.size_px;
        self.renderer.prepare(&self.gpu.queue, scene, &camera);
        let mut encoder = self
            .gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("frame"),
            });
        match &self.depth_view {
            // Without MSAA one pass draws straight into the read-back texture.
            Some(depth) => {
                self.renderer
                    .paint_cleared(&mut encoder, &self.resolve_view, None, depth)
            }
            None => self.paint_apart(&mut encoder, &camera),
        }
        let slot = self.next_slot;
        self.next_slot = (slot + 1) % self.readback.len();
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &self.resolve,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.readback[slot],
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(self.padded_row_bytes),
                    rows_per_image: Some(self.size_px.y),
                },
            },
            wgpu::Extent3d {
                width: self.size_px.x,
                height: self.size_px.y,
                depth_or_array_layers: 1,
            },
        );
        let index = self.gpu.queue.submit([encoder.finish()]);
        (slot, index)
    }

    /// With MSAA: the floor in one pass straight into the picture, the body in a multisampled
    /// pass of its own just around it, then its image laid over the floor.
    fn paint_apart(&mut self, encoder: &mut wgpu::CommandEncoder, camera: &Camera) {
        let picture = self.size_px.as_ivec2();
        let rect = self.renderer.body_rect_px(camera).and_then(|(lo, hi)| {
            let (lo, hi) = (lo.max(IVec2::ZERO), hi.min(picture));
            (hi.x > lo.x && hi.y > lo.y).then_some((lo, hi))
        });
        let mut floor = begin_pass(
            encoder,
            "floor",
            &self.resolve_view,
            None,
            background_clear(),
            None,
        );
        self.renderer.paint_floor(&mut floor);
        drop(floor);
        let Some((lo, hi)) = rect else {
            return;
        };
        let need = (hi - lo).as_uvec2();
        if self
            .body
            .as_ref()
            .is_none_or(|b| b.size_px.cmplt(need).any())
        {
            let grown = self
                .body
                .as_ref()
                .map_or(UVec2::ZERO, |b| b.size_px)
                .max(need);
            let step = BODY_TARGET_STEP_PX;
            let rounded = UVec2::new(grown.x.div_ceil(step), grown.y.div_ceil(step)) * step;
            self.body = Some(self.body_targets(rounded));
        }
        let body = self.body.as_ref().expect("made above");
        self.renderer
            .prepare_crop(&self.gpu.queue, self.size_px, lo, body.size_px);
        let mut pass = begin_pass(
            encoder,
            "body",
            &body.msaa_view,
            Some(&body.image_view),
            wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
            Some(&body.depth_view),
        );
        self.renderer.paint_body(&mut pass);
        drop(pass);
        let mut over = begin_pass(
            encoder,
            "body over the floor",
            &self.resolve_view,
            None,
            wgpu::LoadOp::Load,
            None,
        );
        let size = (hi - lo).as_uvec2();
        over.set_scissor_rect(lo.x as u32, lo.y as u32, size.x, size.y);
        self.renderer.paint_composite(&mut over, &body.image);
    }

    /// The body's targets at `size_px`.
    fn body_targets(&self, size_px: UVec2) -> BodyTargets {
        let device = &self.gpu.device;
        let texture = |label, format, samples, usage| {
            texture_2d(device, label, extent(size_px), format, samples, usage)
                .create_view(&Default::default())
        };
        let attachment = wgpu::TextureUsages::RENDER_ATTACHMENT;
        let samples = self.renderer.settings().sample_count;
        let image_view = texture(
            "body image",
            COLOR_FORMAT,
            1,
            attachment | wgpu::TextureUsages::TEXTURE_BINDING,
        );
        BodyTargets {
            size_px,
            msaa_view: texture("body colour (MSAA)", COLOR_FORMAT, samples, attachment),
            depth_view: texture("body depth", DEPTH_FORMAT, samples, attachment),
            image: self
                .renderer
                .composite_bind_group(device, &image_view)
                .expect("the floor is apart with MSAA"),
            image_view,
        }
    }

    /// Waits for submission `index` and copies read-back buffer `slot` into the packed image.
    fn read(&mut self, slot: usize, index: wgpu::SubmissionIndex) -> Result<&[u8], ReadbackError> {
        let buffer = &self.readback[slot];
        let (sender, receiver) = std::sync::mpsc::channel();
        buffer.map_async(wgpu::MapMode::Read, .., move |result| {
            let _ = sender.send(result);
        });
        self.gpu
            .device
            .poll(wgpu::PollType::Wait {
                submission_index: Some(index),
                timeout: None,
            })
            .map_err(|e| ReadbackError(e.to_string()))?;
        receiver
            .recv()
            .map_err(|e| ReadbackError(e.to_string()))?
            .map_err(|e| ReadbackError(e.to_string()))?;
        {
            let mapped = buffer
                .get_mapped_range(..)
                .map_err(|e| ReadbackError(e.to_string()))?;
            let row = (self.size_px.x * 4) as usize;
            for (y, out) in self.pixels.chunks_exact_mut(row).enumerate() {
                let start = y * self.padded_row_bytes as usize;
                out.copy_from_slice(&mapped[start..start + row]);
            }
        }
        buffer.unmap();
        Ok(&self.pixels)
    }
}
