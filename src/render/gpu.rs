//! The base layer of rendering: the device ([`Gpu`], [`required_limits`]), the formats every
//! target holds, 2-D textures, the start of a render pass, and the sRGB encoding that the shaders
//! and the clear colour share. Every other file of `render/` may use this one; it uses none of
//! them.
//!
//! Touch this to change how a device is chosen, a target's format, or how passes begin. The
//! colour targets are plain bytes (`Rgba8Unorm`) that the shaders fill with sRGB-encoded colour
//! (see `shader.wgsl`: one encoding a pixel, where a hardware sRGB target would convert every
//! sample), so anything clearing a target to a colour encodes it with [`encode_srgb`] first.

use glam::UVec2;

/// Samples per pixel of a target with MSAA (the other choice is 1).
pub const SAMPLE_COUNT: u32 = 4;
/// Colour format of the targets this crate makes: plain bytes, which the shaders fill with
/// sRGB-encoded colour.
pub const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
/// Depth format of the targets this crate makes.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// Background colour (linear RGB): a dim blue-grey the ground fades into.
pub const BACKGROUND: [f32; 3] = [0.055, 0.062, 0.078];

/// The sRGB encoding of a linear colour channel (clamped to 0…1), as the shaders write it into the
/// colour target: `12.92·c` below 0.0031308, above it Ian Taylor's fit of `1.055·c^(1/2.4) −
/// 0.055` by square roots, `0.662002687·√c + 0.684122060·c^¼ − 0.323583601·c^⅛ − 0.0225411470·c`
/// (within a quarter of an 8-bit step). The clear colour goes through this too, so that the floor
/// fades into exactly the background.
pub fn encode_srgb(linear: f32) -> f32 {
    let c = linear.clamp(0.0, 1.0);
    if c < 0.003_130_8 {
        return 12.92 * c;
    }
    let s1 = c.sqrt();
    let s2 = s1.sqrt();
    let s3 = s2.sqrt();
    0.662_002_7 * s1 + 0.684_122 * s2 - 0.323_583_6 * s3 - 0.022_541_147 * c
}

/// Why rendering could not start.
#[derive(Debug, thiserror::Error)]
pub enum RenderInitError {
    /// wgpu found no adapter at all.
    #[error(
        "no GPU adapter found (wgpu: {0}); on a machine without a GPU install Mesa's software \
         renderer: apt-get install libvulkan1 mesa-vulkan-drivers (or try WGPU_BACKEND=gl)"
    )]
    NoAdapter(String),
    /// The adapter refused to make a device.
    #[error("the GPU adapter `{adapter}` cannot make a device: {reason}")]
    Device {
        /// The adapter's name.
        adapter: String,
        /// wgpu's words.
        reason: String,
    },
    /// A sample count other than 1 or [`SAMPLE_COUNT`].
    #[error("{0} samples per pixel: choose 1 (no MSAA) or 4")]
    BadSamples(u32),
    /// A size of zero or beyond the adapter's largest texture.
    #[error("image size {width}x{height} is not possible (each side 1 to {max} pixels)")]
    BadSize {
        /// Asked width, pixels.
        width: u32,
        /// Asked height, pixels.
        height: u32,
        /// The adapter's largest texture side.
        max: u32,
    },
}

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

/// A GPU device with its queue and the adapter's name.
pub struct Gpu {
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// Adapter name and backend, for the user (`llvmpipe (LLVM 15.0.6, 256 bits) on Vulkan`).
    pub adapter: String,
}

impl Gpu {
    /// Any adapter wgpu offers (honouring `WGPU_BACKEND` and `WGPU_POWER_PREF`), a software one
    /// included (Mesa's lavapipe on machines without a GPU), and a device on it.
    pub fn new() -> Result<Self, RenderInitError> {
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::from_env().unwrap_or_default(),
            ..Default::default()
        }))
        .map_err(|e| RenderInitError::NoAdapter(e.to_string()))?;
        let info = adapter.get_info();
        let name = format!("{} on {:?}", info.name, info.backend);
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("pirouette"),
            required_limits: required_limits(&adapter),
            ..Default::default()
        }))
        .map_err(|e| RenderInitError::Device {
            adapter: name.clone(),
            reason: e.to_string(),
        })?;
        Ok(Self {
            device,
            queue,
            adapter: name,
        })
    }
}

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
