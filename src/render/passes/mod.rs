//! The pieces the renderer draws, one struct each, each owning its pipelines and buffers (made
//! once, in `new`), writing its buffers once a frame (`update`) and recording its draws into a
//! render pass someone else began (`draw`), as wgpu's examples split a renderer:
//!
//! - [`frame`]: the uniform every pipeline reads (camera, lights, floor) and the bone matrices,
//!   with the bind group (group 0) that holds them;
//! - [`body`]: the skin, capsules and blades moved by the bone matrices;
//! - [`balls`]: the joints as balls, for posing;
//! - [`ground`]: the floor with its grid and contact-shadow map;
//! - [`marks`]: footprints and the stage's edges on the floor;
//! - [`composite`]: the body's own multisampled image laid over a floor drawn apart;
//! - [`background`]: the background over a pass nobody cleared for the scene.
//!
//! Touch a file here to change how one piece looks or is drawn; this file holds what they share
//! (the shader module, group 0's layout, the target formats, a pipeline builder). The order the
//! pieces are drawn in, and which pass each goes into, is [`super::Renderer`]'s business.

pub mod background;
pub mod balls;
pub mod body;
pub mod composite;
pub mod frame;
pub mod ground;
pub mod marks;

use wgpu::util::DeviceExt;

/// What every piece's pipelines share: the shader module, the layout of the scene's bind group
/// (group 0: the frame uniform and the bone matrices), a pipeline layout of that group alone, and
/// the targets drawn into.
pub struct Shared {
    /// `shader.wgsl`.
    pub shader: wgpu::ShaderModule,
    /// Group 0's layout: binding 0 the frame uniform, binding 1 the bone matrices.
    pub scene_layout: wgpu::BindGroupLayout,
    /// A pipeline layout of group 0 alone.
    pub scene_pipeline_layout: wgpu::PipelineLayout,
    /// Colour target format.
    pub color_format: wgpu::TextureFormat,
    /// Depth target format.
    pub depth_format: wgpu::TextureFormat,
    /// Samples per pixel of the passes the scene is drawn into.
    pub sample_count: u32,
}

impl Shared {
    /// The shader and group 0's layout on `device`, for targets of these formats and samples.
    pub fn new(
        device: &wgpu::Device,
        color_format: wgpu::TextureFormat,
        depth_format: wgpu::TextureFormat,
        sample_count: u32,
    ) -> Self {
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("pirouette shader"),
            source: wgpu::ShaderSource::Wgsl(include_str!("../shader.wgsl").into()),
        });
        let scene_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("scene"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::VERTEX,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Storage { read_only: true },
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
            ],
        });
        let scene_pipeline_layout =
            device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("scene"),
                bind_group_layouts: &[Some(&scene_layout)],
                immediate_size: 0,
            });
        Self {
            shader,
            scene_layout,
            scene_pipeline_layout,
            color_format,
            depth_format,
            sample_count,
        }
    }

    /// A pipeline layout of group 0 and `group_1`.
    pub fn layout_with(
        &self,
        device: &wgpu::Device,
        label: &str,
        group_1: &wgpu::BindGroupLayout,
    ) -> wgpu::PipelineLayout {
        device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some(label),
            bind_group_layouts: &[Some(&self.scene_layout), Some(group_1)],
            immediate_size: 0,
        })
    }

    /// An opaque pipeline of triangle lists (counter-clockwise in front) drawing into the colour
    /// target, described by `spec`.
    pub fn pipeline(&self, device: &wgpu::Device, spec: PipelineSpec<'_>) -> wgpu::RenderPipeline {
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some(spec.label),
            layout: Some(spec.layout),
            vertex: wgpu::VertexState {
                module: &self.shader,
                entry_point: Some(spec.vs),
                compilation_options: Default::default(),
                buffers: spec.buffers,
            },
            primitive: wgpu::PrimitiveState {
                topology: wgpu::PrimitiveTopology::TriangleList,
                front_face: wgpu::FrontFace::Ccw,
                cull_mode: spec.cull,
                ..Default::default()
            },
            depth_stencil: spec.depth_compare.map(|compare| wgpu::DepthStencilState {
                format: self.depth_format,
                depth_write_enabled: Some(true),
                depth_compare: Some(compare),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: wgpu::MultisampleState {
                count: spec.samples,
                ..Default::default()
            },
            fragment: Some(wgpu::FragmentState {
                module: &self.shader,
                entry_point: Some(spec.fs),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format: self.color_format,
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        })
    }
}

/// One pipeline for [`Shared::pipeline`].
pub struct PipelineSpec<'a> {
    /// Its label, for wgpu's messages.
    pub label: &'a str,
    /// Its pipeline layout.
    pub layout: &'a wgpu::PipelineLayout,
    /// Vertex entry point in `shader.wgsl`.
    pub vs: &'a str,
    /// Fragment entry point in `shader.wgsl`.
    pub fs: &'a str,
    /// Vertex buffer layouts.
    pub buffers: &'a [Option<wgpu::VertexBufferLayout<'a>>],
    /// Faces culled (`None`: both drawn).
    pub cull: Option<wgpu::Face>,
    /// Depth test, with depth written (`None`: no depth attachment).
    pub depth_compare: Option<wgpu::CompareFunction>,
    /// Samples per pixel of the pass it draws in.
    pub samples: u32,
}

/// A bind group layout entry: a 2-D float texture the fragment stage reads at `binding`.
pub fn fragment_texture(binding: u32, filterable: bool) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable },
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    }
}

/// A vertex buffer holding `vertices`.
pub fn vertex_buffer<T: bytemuck::Pod>(
    device: &wgpu::Device,
    label: &str,
    vertices: &[T],
) -> wgpu::Buffer {
    device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        contents: bytemuck::cast_slice(vertices),
        usage: wgpu::BufferUsages::VERTEX,
    })
}

/// A buffer of `indices`; a zero-sized buffer cannot be bound, so an empty list gets one unused
/// index.
pub fn index_buffer(device: &wgpu::Device, label: &str, indices: &[u32]) -> wgpu::Buffer {
    let contents: &[u32] = if indices.is_empty() { &[0] } else { indices };
    device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        contents: bytemuck::cast_slice(contents),
        usage: wgpu::BufferUsages::INDEX,
    })
}
