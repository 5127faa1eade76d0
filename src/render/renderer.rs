//! The renderer: pipelines and buffers for one skeleton's body, its joint balls and the ground;
//! [`Renderer::prepare`] writes a pose, a camera and the floor's contact-shadow map (computed by
//! [`super::shadow`]) into buffers and textures, and [`Renderer::paint`] records the draws into a
//! render pass that someone else owns.
//!
//! Touch this to draw something new in the scene. It knows nothing about surfaces: the offscreen
//! target ([`super::Offscreen`]) and the studio's view texture ([`super::TextureTarget`]) each
//! bring their own pass, colour format, depth format and sample count. Every pipeline is created
//! once in [`Renderer::new`]; per frame only buffers are written (bone matrices, the shadow map,
//! joint balls, the frame uniform).

use glam::{Quat, Vec3};
use wgpu::util::DeviceExt;

use super::camera::Camera;
use super::mesh::{self, BodyMesh, PartKind, SkinVertex};
use super::shadow::{self, Caster};
use crate::skeleton::{JointId, Skeleton};

/// What the renderer draws into.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RendererSettings {
    /// Colour target format: a plain 8-bit format (`Rgba8Unorm`), which the shaders fill with
    /// sRGB-encoded colour.
    pub color_format: wgpu::TextureFormat,
    /// Depth target format.
    pub depth_format: wgpu::TextureFormat,
    /// Samples per pixel (1, or 4 for MSAA).
    pub sample_count: u32,
    /// Whether joints are drawn as balls over the body (for posing), not hidden inside it.
    pub show_joints: bool,
    /// Whether the floor is drawn apart from the body: in a pass of its own with one sample a
    /// pixel and no depth ([`Renderer::paint_floor`]), the body into a multisampled target just
    /// around it ([`Renderer::paint_body`]), laid over the floor by [`Renderer::paint_composite`].
    /// On a software rasteriser MSAA costs every pixel of the target four samples' depth tests
    /// and stores, so the floor, most of the picture and smooth by itself, is better off without.
    /// Else [`Renderer::paint`] draws everything into one pass of `sample_count` samples.
    pub floor_apart: bool,
}

/// The pose to draw: world joint positions and rotations (as [`crate::physics::Body`] gives them).
#[derive(Clone, Copy, Debug)]
pub struct Scene<'a> {
    /// World position of every joint, metres.
    pub positions: &'a [Vec3],
    /// World rotation of every joint (identity at rest).
    pub rotations: &'a [Quat],
    /// Height of the physics floor, metres (the drawn floor lies a sole's thickness below it).
    pub floor_y_m: f32,
}

/// Colour of a joint's ball (linear RGB): a warm gold that stands out from every body.
pub const JOINT_COLOR: [f32; 3] = [0.95, 0.72, 0.20];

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

/// Most shadow casters drawn (the bones nearest the floor).
const MAX_CASTERS: usize = 16;

/// Side of the contact-shadow map, texels: the smallest power of two, from 32 to 128, whose
/// texels are at most 1.5 times as wide as the sharpest blob the model's lowest joint casts
/// standing (`σ = 1.8·r`). The map covers the floor's inner square (`±0.9·size + 0.6` m), so
/// the human (toes of 3 cm) gets 64 texels of 7 cm, the lily (a stem of 1.2 cm) 128: blurrier
/// than that bilinear sampling shows, sharper costs for nothing. The map is computed per texel
/// (every caster's blob each), and on a software rasteriser 128 texels cost the human 1.5 ms a
/// frame, 64 a quarter of that, with no pixel of its video more than 2 levels apart.
pub(super) fn shadow_map_px(skeleton: &Skeleton, inner_m: f32) -> u32 {
    let rest = skeleton.rest_positions();
    let floor_y = rest.iter().map(|p| p.y).fold(f32::INFINITY, f32::min);
    let reach = 0.05 * skeleton.size_m();
    let r_low = skeleton
        .joints()
        .iter()
        .zip(rest)
        .filter(|(_, p)| p.y <= floor_y + reach)
        .map(|(j, _)| j.radius_m)
        .fold(f32::INFINITY, f32::min)
        .max(1e-3);
    let texels = 2.0 * inner_m / (1.5 * 1.8 * r_low);
    (texels.ceil() as u32).next_power_of_two().clamp(32, 128)
}

/// Format of the contact-shadow map: the floor's light factor (1 lit … 0.2 fully shadowed),
/// renderable and filterable everywhere, OpenGL ES included.
const SHADOW_MAP_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R8Unorm;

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
}

#[repr(C)]
#[derive(Copy, Clone, Debug, bytemuck::Pod, bytemuck::Zeroable)]
struct BallInstance {
    centre_radius: [f32; 4],
    color: [f32; 4],
}

/// Draws one skeleton's body; see the module doc.
pub struct Renderer {
    skeleton: Skeleton,
    mesh: BodyMesh,
    settings: RendererSettings,
    skin_pipeline: wgpu::RenderPipeline,
    blade_pipeline: wgpu::RenderPipeline,
    ball_pipeline: wgpu::RenderPipeline,
    ground_pipeline: wgpu::RenderPipeline,
    /// With [`RendererSettings::floor_apart`]: the pipeline laying the body's image over the
    /// floor, and the layout of its texture's bind group.
    composite: Option<(wgpu::RenderPipeline, wgpu::BindGroupLayout)>,
    background_pipeline: wgpu::RenderPipeline,
    bind_group: wgpu::BindGroup,
    /// The frame uniform as the body's pass sees it (cropped to the body's target, written by
    /// [`Renderer::prepare_crop`]) and its bind group; used only with the floor apart.
    body_frame_buffer: wgpu::Buffer,
    body_bind_group: wgpu::BindGroup,
    uniform: FrameUniform,
    /// The contact-shadow map [`Renderer::prepare`] writes and the floor samples (group 1).
    shadow_texture: wgpu::Texture,
    shadow_bind_group: wgpu::BindGroup,
    frame_buffer: wgpu::Buffer,
    bone_buffer: wgpu::Buffer,
    vertex_buffer: wgpu::Buffer,
    capsule_index_buffer: wgpu::Buffer,
    blade_index_buffer: wgpu::Buffer,
    ball_vertex_buffer: wgpu::Buffer,
    ball_index_buffer: wgpu::Buffer,
    ball_index_count: u32,
    ball_instance_buffer: wgpu::Buffer,
    ground_vertex_buffer: wgpu::Buffer,
    ground_index_buffer: wgpu::Buffer,
    ground_index_count: u32,
    bones: Vec<[f32; 16]>,
    casters: Vec<Caster>,
    /// The shadow map's side, texels, its occlusion sums (scratch) and its bytes.
    shadow_px: u32,
    shadow_occlusion: Vec<f32>,
    shadow_texels: Vec<u8>,
    balls: Vec<BallInstance>,
    positions: Vec<Vec3>,
    joint_colors: Vec<[f32; 3]>,
    ground_step_m: f32,
    fade_radius_m: f32,
    /// Half the side of the floor's inner square (the shadow map's extent), metres.
    inner_m: f32,
}

impl Renderer {
    /// Whether `device` can run the renderer: it reads the bone matrices from a storage buffer
    /// in the vertex stage.
    pub fn supported_by(device: &wgpu::Device) -> bool {
        device.limits().max_storage_buffers_per_shader_stage >= 1
    }

    /// Builds the body of `skeleton` and every pipeline for `settings`.
    pub fn new(device: &wgpu::Device, skeleton: &Skeleton, settings: RendererSettings) -> Self {
        Self::with_mesh(device, skeleton, BodyMesh::new(skeleton), settings)
    }

    /// The same with a given body (an imported character's own, see [`BodyMesh::from_skinned`]).
    pub fn with_mesh(
        device: &wgpu::Device,
        skeleton: &Skeleton,
        mesh: BodyMesh,
        settings: RendererSettings,
    ) -> Self {
        let n = skeleton.len();
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("pirouette shader"),
            source: wgpu::ShaderSource::Wgsl(include_str!("shader.wgsl").into()),
        });
        // The frame uniform twice: as the picture sees it, and as the body's pass does (cropped
        // to its own target when the floor is apart).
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
            size: (n * 64) as u64,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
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
        let scene_group = |label, frame: &wgpu::Buffer| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(label),
                layout: &layout,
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
        let bind_group = scene_group("scene", &frame_buffer);
        let body_bind_group = scene_group("scene (body)", &body_frame_buffer);
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("scene"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let skin_attributes = wgpu::vertex_attr_array![
            0 => Float32x3, 1 => Float32x3, 2 => Float32x4, 3 => Uint32x2, 4 => Float32
        ];
        let skin_layout = wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<SkinVertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &skin_attributes,
        };
        let ball_vertex_attributes = wgpu::vertex_attr_array![0 => Float32x3];
        let ball_instance_attributes = wgpu::vertex_attr_array![5 => Float32x4, 6 => Float32x4];
        let ball_layouts = [
            Some(wgpu::VertexBufferLayout {
                array_stride: 12,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &ball_vertex_attributes,
            }),
            Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<BallInstance>() as u64,
                step_mode: wgpu::VertexStepMode::Instance,
                attributes: &ball_instance_attributes,
            }),
        ];
        let skin_layouts = [Some(skin_layout)];
        let pipeline = |label: &str,
                        layout: &wgpu::PipelineLayout,
                        vs: &str,
                        fs: &str,
                        buffers: &[Option<wgpu::VertexBufferLayout<'_>>],
                        cull: Option<wgpu::Face>,
                        depth_compare: Option<wgpu::CompareFunction>,
                        samples: u32| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(layout),
                vertex: wgpu::VertexState {
                    module: &shader,
                    entry_point: Some(vs),
                    compilation_options: Default::default(),
                    buffers,
                },
                primitive: wgpu::PrimitiveState {
                    topology: wgpu::PrimitiveTopology::TriangleList,
                    front_face: wgpu::FrontFace::Ccw,
                    cull_mode: cull,
                    ..Default::default()
                },
                depth_stencil: depth_compare.map(|compare| wgpu::DepthStencilState {
                    format: settings.depth_format,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(compare),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: wgpu::MultisampleState {
                    count: samples,
                    ..Default::default()
                },
                fragment: Some(wgpu::FragmentState {
                    module: &shader,
                    entry_point: Some(fs),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: settings.color_format,
                        blend: None,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let less = Some(wgpu::CompareFunction::Less);
        let samples = settings.sample_count;
        let skin_pipeline = pipeline(
            "capsules",
            &pipeline_layout,
            "vs_skin",
            "fs_surface",
            &skin_layouts,
            Some(wgpu::Face::Back),
            less,
            samples,
        );
        let blade_pipeline = pipeline(
            "blades",
            &pipeline_layout,
            "vs_skin",
            "fs_surface",
            &skin_layouts,
            None,
            less,
            samples,
        );
        // Joint balls for posing show through the body.
        let ball_pipeline = pipeline(
            "joint balls",
            &pipeline_layout,
            "vs_ball",
            "fs_surface",
            &ball_layouts,
            Some(wgpu::Face::Back),
            Some(wgpu::CompareFunction::Always),
            samples,
        );
        let ground_attributes = wgpu::vertex_attr_array![0 => Float32x3];
        let ground_layouts = [Some(wgpu::VertexBufferLayout {
            array_stride: 12,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &ground_attributes,
        })];
        let size = skeleton.size_m().max(0.1);
        let fade_radius_m = 2.5 * size + 1.0;
        let inner_m = 0.9 * size + 0.6;
        let shadow_px = shadow_map_px(skeleton, inner_m);
        // The contact shadow: a small map written once per frame, sampled by the floor.
        let shadow_texture = super::target::texture_2d(
            device,
            "contact shadow",
            wgpu::Extent3d {
                width: shadow_px,
                height: shadow_px,
                depth_or_array_layers: 1,
            },
            SHADOW_MAP_FORMAT,
            1,
            wgpu::TextureUsages::COPY_DST | wgpu::TextureUsages::TEXTURE_BINDING,
        );
        let shadow_view = shadow_texture.create_view(&Default::default());
        let shadow_sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("contact shadow"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        let shadow_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("contact shadow"),
            entries: &[
                fragment_texture(0, true),
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        let shadow_bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("contact shadow"),
            layout: &shadow_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&shadow_view),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::Sampler(&shadow_sampler),
                },
            ],
        });
        let ground_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("ground"),
            bind_group_layouts: &[Some(&layout), Some(&shadow_layout)],
            immediate_size: 0,
        });
        let ground_pipeline = pipeline(
            "ground",
            &ground_layout,
            "vs_ground",
            "fs_ground",
            &ground_layouts,
            None,
            // Apart, the floor has its pass to itself: one sample, nothing to hide behind.
            if settings.floor_apart { None } else { less },
            if settings.floor_apart { 1 } else { samples },
        );
        let composite = settings.floor_apart.then(|| {
            let texture_layout =
                device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                    label: Some("body image"),
                    entries: &[fragment_texture(0, false)],
                });
            let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("body image"),
                bind_group_layouts: &[Some(&layout), Some(&texture_layout)],
                immediate_size: 0,
            });
            let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("body image over the floor"),
                layout: Some(&layout),
                vertex: wgpu::VertexState {
                    module: &shader,
                    entry_point: Some("vs_composite"),
                    compilation_options: Default::default(),
                    buffers: &[],
                },
                primitive: Default::default(),
                depth_stencil: None,
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &shader,
                    entry_point: Some("fs_composite"),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: settings.color_format,
                        // The image is premultiplied: its alpha is the body's coverage.
                        blend: Some(wgpu::BlendState::PREMULTIPLIED_ALPHA_BLENDING),
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            });
            (pipeline, texture_layout)
        });

        // A triangle over the picture at every pixel, depth reset to far: it stands in for a
        // clear of the view's rectangle.
        let background_pipeline = pipeline(
            "background",
            &pipeline_layout,
            "vs_background",
            "fs_background",
            &[],
            None,
            Some(wgpu::CompareFunction::Always),
            samples,
        );

        let [vertex_buffer, capsule_index_buffer, blade_index_buffer] = mesh_buffers(device, &mesh);
        let index_buffer = |label, indices: &[u32]| index_buffer(device, label, indices);
        let (ball_vertices, ball_indices) = unit_ball(10, 6);
        let ball_vertex_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("ball vertices"),
            contents: bytemuck::cast_slice(&ball_vertices),
            usage: wgpu::BufferUsages::VERTEX,
        });
        let ball_index_buffer = index_buffer("ball indices", &ball_indices);
        let ball_instance_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("ball instances"),
            size: (n * std::mem::size_of::<BallInstance>()) as u64,
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let (ground_vertices, ground_indices) = ground_mesh(inner_m, fade_radius_m);
        let ground_vertex_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("ground vertices"),
            contents: bytemuck::cast_slice(&ground_vertices),
            usage: wgpu::BufferUsages::VERTEX,
        });
        let ground_index_buffer = index_buffer("ground indices", &ground_indices);
        Self {
            ground_vertex_buffer,
            ground_index_buffer,
            ground_index_count: ground_indices.len() as u32,
            skeleton: skeleton.clone(),
            settings,
            skin_pipeline,
            blade_pipeline,
            ball_pipeline,
            ground_pipeline,
            composite,
            background_pipeline,
            bind_group,
            body_frame_buffer,
            body_bind_group,
            uniform: bytemuck::Zeroable::zeroed(),
            shadow_texture,
            shadow_bind_group,
            frame_buffer,
            bone_buffer,
            vertex_buffer,
            capsule_index_buffer,
            blade_index_buffer,
            ball_vertex_buffer,
            ball_index_buffer,
            ball_index_count: ball_indices.len() as u32,
            ball_instance_buffer,
            bones: vec![[0.0; 16]; n],
            casters: Vec::with_capacity(MAX_CASTERS),
            shadow_px,
            shadow_occlusion: vec![0.0; (shadow_px * shadow_px) as usize],
            shadow_texels: vec![255; (shadow_px * shadow_px) as usize],
            balls: Vec::with_capacity(n),
            positions: skeleton.rest_positions().to_vec(),
            joint_colors: vec![JOINT_COLOR; n],
            ground_step_m: grid_step_m(size),
            fade_radius_m,
            inner_m,
            mesh,
        }
    }

    /// The skeleton drawn.
    pub fn skeleton(&self) -> &Skeleton {
        &self.skeleton
    }

    /// The settings the pipelines were made for.
    pub fn settings(&self) -> &RendererSettings {
        &self.settings
    }

    /// The body's skin (as built at rest).
    pub fn mesh(&self) -> &BodyMesh {
        &self.mesh
    }

    /// Draws `mesh`, a skin of the same skeleton (tessellated for another view, say), from now
    /// on; pipelines and everything else stay.
    pub fn set_mesh(&mut self, device: &wgpu::Device, mesh: BodyMesh) {
        [
            self.vertex_buffer,
            self.capsule_index_buffer,
            self.blade_index_buffer,
        ] = mesh_buffers(device, &mesh);
        self.mesh = mesh;
    }

    /// Radius of the ball drawn (and picked) at each joint, metres.
    pub fn joint_ball_radius_m(&self, id: JointId) -> f32 {
        (0.45 * self.mesh.joint_radii_m[id.index()]).clamp(0.008, 0.03)
    }

    /// Colours joint `id`'s ball (linear RGB) from the next [`Renderer::prepare`] on: the studio
    /// marks hovered, dragged and fixed joints.
    pub fn set_joint_color(&mut self, id: JointId, rgb: [f32; 3]) {
        self.joint_colors[id.index()] = rgb;
    }

    /// Every joint's ball back to [`JOINT_COLOR`].
    pub fn reset_joint_colors(&mut self) {
        self.joint_colors.fill(JOINT_COLOR);
    }

    /// Writes `scene` seen by `camera` into the buffers [`Renderer::paint`] draws from.
    ///
    /// # Panics
    /// If the scene's joint count is not the skeleton's.
    pub fn prepare(&mut self, queue: &wgpu::Queue, scene: &Scene<'_>, camera: &Camera) {
        let n = self.skeleton.len();
        assert_eq!(scene.positions.len(), n, "one position per joint");
        assert_eq!(scene.rotations.len(), n, "one rotation per joint");
        self.positions.copy_from_slice(scene.positions);
        mesh::bone_matrices(
            self.skeleton.rest_positions(),
            scene.positions,
            scene.rotations,
            &mut self.bones,
        );
        queue.write_buffer(&self.bone_buffer, 0, bytemuck::cast_slice(&self.bones));

        let floor_y = scene.floor_y_m - self.mesh.sole_m(&self.skeleton);
        self.write_casters(scene.positions, floor_y);
        let centre = self.positions[0];
        shadow::shade_map(
            &self.casters,
            glam::Vec2::new(centre.x, centre.z),
            floor_y,
            self.inner_m,
            self.shadow_px as usize,
            &mut self.shadow_occlusion,
            &mut self.shadow_texels,
        );
        queue.write_texture(
            self.shadow_texture.as_image_copy(),
            &self.shadow_texels,
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(self.shadow_px),
                rows_per_image: None,
            },
            self.shadow_texture.size(),
        );

        if self.settings.show_joints {
            self.balls.clear();
            for id in self.skeleton.ids() {
                let p = scene.positions[id.index()];
                self.balls.push(BallInstance {
                    centre_radius: [p.x, p.y, p.z, self.joint_ball_radius_m(id)],
                    color: {
                        let [r, g, b] = self.joint_colors[id.index()];
                        [r, g, b, 0.0]
                    },
                });
            }
            queue.write_buffer(
                &self.ball_instance_buffer,
                0,
                bytemuck::cast_slice(&self.balls),
            );
        }

        let eye = camera.eye();
        // Key from the camera's front-left and above, fill from its right, rim from behind.
        let forward = (camera.target - eye).normalize_or(-Vec3::Z);
        let right = forward.cross(Vec3::Y).normalize_or(Vec3::X);
        let key = (-forward * 0.55 - right * 0.6 + Vec3::Y * 0.9).normalize();
        let fill = (-forward * 0.7 + right * 0.8 + Vec3::Y * 0.2).normalize();
        let rim = (forward * 0.9 + right * 0.25 + Vec3::Y * 0.6).normalize();
        let uniform = FrameUniform {
            view_proj: camera.view_projection().to_cols_array(),
            eye: eye.extend(1.0).to_array(),
            key_dir: key.extend(0.0).to_array(),
            fill_dir: fill.extend(0.0).to_array(),
            rim_dir: rim.extend(0.0).to_array(),
            ground: [floor_y, self.ground_step_m, self.fade_radius_m, 0.0],
            ground_centre: [centre.x, floor_y, centre.z, self.inner_m],
            fog: [BACKGROUND[0], BACKGROUND[1], BACKGROUND[2], 1.0],
            crop: [0.0; 4],
        };
        self.uniform = uniform;
        queue.write_buffer(&self.frame_buffer, 0, bytemuck::bytes_of(&uniform));
    }

    /// With the floor apart: makes the body's pass (as last prepared) draw the part of the
    /// `viewport_px` picture that starts `origin_px` from its top-left corner and is `size_px`
    /// large — the body's own target — and the composite lay it there.
    pub fn prepare_crop(
        &mut self,
        queue: &wgpu::Queue,
        viewport_px: glam::UVec2,
        origin_px: glam::IVec2,
        size_px: glam::UVec2,
    ) {
        // Clip x' = x·W/w + (W − 2·x0 − w)/w·clip w, and y likewise from the top (clip y is up).
        let (big, small, o) = (
            viewport_px.as_vec2(),
            size_px.max(glam::UVec2::ONE).as_vec2(),
            origin_px.as_vec2(),
        );
        let scale = big / small;
        let shift = glam::Vec2::new(
            (big.x - 2.0 * o.x - small.x) / small.x,
            -(big.y - 2.0 * o.y - small.y) / small.y,
        );
        let crop = glam::Mat4::from_cols(
            glam::Vec4::new(scale.x, 0.0, 0.0, 0.0),
            glam::Vec4::new(0.0, scale.y, 0.0, 0.0),
            glam::Vec4::Z,
            glam::Vec4::new(shift.x, shift.y, 0.0, 1.0),
        );
        let mut body = self.uniform;
        body.view_proj =
            (crop * glam::Mat4::from_cols_array(&self.uniform.view_proj)).to_cols_array();
        self.uniform.crop = [o.x, o.y, 0.0, 0.0];
        body.crop = self.uniform.crop;
        queue.write_buffer(&self.frame_buffer, 0, bytemuck::bytes_of(&self.uniform));
        queue.write_buffer(&self.body_frame_buffer, 0, bytemuck::bytes_of(&body));
    }

    /// The pixels of a `camera` picture the body (as last prepared) may cover: top-left corner
    /// and bottom-right corner (exclusive), each joint's ball of its drawn radius (and the
    /// skeleton's, for blades) grown by a quarter and two pixels; `None` if it lies behind the
    /// camera.
    pub fn body_rect_px(&self, camera: &Camera) -> Option<(glam::IVec2, glam::IVec2)> {
        let eye = camera.eye();
        let forward = (camera.target - eye).normalize_or(-Vec3::Z);
        let mut lo = glam::Vec2::splat(f32::INFINITY);
        let mut hi = glam::Vec2::splat(f32::NEG_INFINITY);
        for id in self.skeleton.ids() {
            let p = self.positions[id.index()];
            let r = self.mesh.joint_radii_m[id.index()].max(self.skeleton.joint(id).radius_m);
            let depth = (p - eye).dot(forward);
            if depth <= r {
                // Reaching round the eye: the whole picture, or nothing if it is all behind.
                return (depth > -r).then_some((glam::IVec2::ZERO, camera.viewport_px.as_ivec2()));
            }
            let c = camera.project(p)?;
            // The ball's nearest point is the largest on screen.
            let reach = 1.25 * r * camera.px_per_m_at(depth - r) + 2.0;
            lo = lo.min(c - reach);
            hi = hi.max(c + reach);
        }
        Some((lo.floor().as_ivec2(), hi.ceil().as_ivec2()))
    }

    /// The bind group [`Renderer::paint_composite`] reads the body's image from (`view`, a
    /// single-sample texture of the colour format); `None` unless the floor is apart.
    pub fn composite_bind_group(
        &self,
        device: &wgpu::Device,
        view: &wgpu::TextureView,
    ) -> Option<wgpu::BindGroup> {
        let (_, layout) = self.composite.as_ref()?;
        Some(device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("body image"),
            layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::TextureView(view),
            }],
        }))
    }

    /// The bones nearest the floor, as capsules, for the contact shadow.
    fn write_casters(&mut self, positions: &[Vec3], floor_y: f32) {
        self.casters.clear();
        let mut candidates: Vec<(f32, Caster)> = Vec::new();
        let root = self.skeleton.root();
        let r_root = self.mesh.joint_radii_m[root.index()];
        let p = positions[root.index()];
        candidates.push((
            p.y - r_root,
            Caster {
                a: p,
                r_a: r_root,
                b: p,
                r_b: r_root,
            },
        ));
        for id in self.skeleton.ids().skip(1) {
            let parent = self.skeleton.parent(id).expect("not the root");
            let [r0, r1] = match mesh::part_kind(&self.skeleton, id) {
                PartKind::Capsule => self.mesh.bone_radii_m[id.index()],
                PartKind::Blade => {
                    let r = 0.5 * self.skeleton.joint(id).radius_m;
                    [r, r]
                }
            };
            let (a, b) = (positions[parent.index()], positions[id.index()]);
            let low = (a.y - r0).min(b.y - r1);
            // Bones far above the floor (relative to their thickness) cast next to nothing.
            if low - floor_y < 8.0 * r0.max(r1) + 0.05 {
                let caster = Caster {
                    a,
                    r_a: r0,
                    b,
                    r_b: r1,
                };
                candidates.push((low, caster));
            }
        }
        candidates.sort_by(|x, y| x.0.total_cmp(&y.0));
        self.casters
            .extend(candidates.into_iter().take(MAX_CASTERS).map(|(_, c)| c));
    }

    /// Records the scene's draws (as last prepared) into `pass`, whose targets match the
    /// [`RendererSettings`] (not floor apart).
    pub fn paint(&self, pass: &mut wgpu::RenderPass<'_>) {
        self.paint_body_with(pass, &self.bind_group, false);
        // The floor after the body, so the body hides it early (cheap on software rasterisers).
        self.paint_floor(pass);
        self.paint_balls(pass, &self.bind_group);
    }

    /// Fills `pass`'s viewport with the background and resets its depth to far, as clearing a
    /// target of its own would: for a pass that was not cleared for the scene, such as the
    /// studio's window, whose egui pass neither clears nor tests its depth. Record it before
    /// [`Renderer::paint`].
    pub fn paint_background(&self, pass: &mut wgpu::RenderPass<'_>) {
        pass.set_bind_group(0, &self.bind_group, &[]);
        pass.set_pipeline(&self.background_pipeline);
        pass.draw(0..3, 0..1);
    }

    /// With the floor apart: records the floor (as last prepared) into `pass`, one sample a
    /// pixel, no depth.
    pub fn paint_floor(&self, pass: &mut wgpu::RenderPass<'_>) {
        pass.set_bind_group(0, &self.bind_group, &[]);
        pass.set_pipeline(&self.ground_pipeline);
        pass.set_bind_group(1, &self.shadow_bind_group, &[]);
        pass.set_vertex_buffer(0, self.ground_vertex_buffer.slice(..));
        pass.set_index_buffer(
            self.ground_index_buffer.slice(..),
            wgpu::IndexFormat::Uint32,
        );
        pass.draw_indexed(0..self.ground_index_count, 0, 0..1);
    }

    /// With the floor apart: records the body (and joint balls) into `pass`, whose targets are
    /// the body's own, cropped as [`Renderer::prepare_crop`] said.
    pub fn paint_body(&self, pass: &mut wgpu::RenderPass<'_>) {
        self.paint_body_with(pass, &self.body_bind_group, true);
    }

    /// With the floor apart: lays the body's image (`image`, from
    /// [`Renderer::composite_bind_group`]) over the floor in `pass`, within the crop.
    pub fn paint_composite(&self, pass: &mut wgpu::RenderPass<'_>, image: &wgpu::BindGroup) {
        let Some((pipeline, _)) = &self.composite else {
            return;
        };
        pass.set_pipeline(pipeline);
        pass.set_bind_group(0, &self.bind_group, &[]);
        pass.set_bind_group(1, image, &[]);
        pass.draw(0..3, 0..1);
    }

    fn paint_body_with(
        &self,
        pass: &mut wgpu::RenderPass<'_>,
        group: &wgpu::BindGroup,
        balls: bool,
    ) {
        pass.set_bind_group(0, group, &[]);
        pass.set_vertex_buffer(0, self.vertex_buffer.slice(..));
        if !self.mesh.capsule_indices.is_empty() {
            pass.set_pipeline(&self.skin_pipeline);
            pass.set_index_buffer(
                self.capsule_index_buffer.slice(..),
                wgpu::IndexFormat::Uint32,
            );
            pass.draw_indexed(0..self.mesh.capsule_indices.len() as u32, 0, 0..1);
        }
        if !self.mesh.blade_indices.is_empty() {
            pass.set_pipeline(&self.blade_pipeline);
            pass.set_index_buffer(self.blade_index_buffer.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..self.mesh.blade_indices.len() as u32, 0, 0..1);
        }
        if balls {
            self.paint_balls(pass, group);
        }
    }

    fn paint_balls(&self, pass: &mut wgpu::RenderPass<'_>, group: &wgpu::BindGroup) {
        if self.settings.show_joints {
            pass.set_bind_group(0, group, &[]);
            pass.set_pipeline(&self.ball_pipeline);
            pass.set_vertex_buffer(0, self.ball_vertex_buffer.slice(..));
            pass.set_vertex_buffer(1, self.ball_instance_buffer.slice(..));
            pass.set_index_buffer(self.ball_index_buffer.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..self.ball_index_count, 0, 0..self.skeleton.len() as u32);
        }
    }

    /// The joint under the pixel `cursor_px` in the last prepared pose (its drawn ball, at least
    /// a couple of centimetres), nearest the camera.
    pub fn pick(&self, camera: &Camera, cursor_px: glam::Vec2) -> Option<JointId> {
        let radii: Vec<f32> = self
            .skeleton
            .ids()
            .map(|id| self.joint_ball_radius_m(id))
            .collect();
        super::camera::pick(camera, cursor_px, &self.positions, &radii)
    }
}

/// A grid step that gives a handful of lines across the model: 5 cm, 10, 25, 50 cm, 1 m…
pub fn grid_step_m(size_m: f32) -> f32 {
    let want = size_m / 4.0;
    [0.05, 0.1, 0.25, 0.5, 1.0, 2.0, 5.0]
        .into_iter()
        .find(|&s| s >= want)
        .unwrap_or(10.0)
}

/// A bind group layout entry: a 2-D float texture the fragment stage reads at `binding`.
fn fragment_texture(binding: u32, filterable: bool) -> wgpu::BindGroupLayoutEntry {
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

/// A buffer of `indices`; a zero-sized buffer cannot be bound, so an empty list gets one unused
/// index.
fn index_buffer(device: &wgpu::Device, label: &str, indices: &[u32]) -> wgpu::Buffer {
    let contents: &[u32] = if indices.is_empty() { &[0] } else { indices };
    device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        contents: bytemuck::cast_slice(contents),
        usage: wgpu::BufferUsages::INDEX,
    })
}

/// The skin's vertex buffer and its capsules' and blades' index buffers.
fn mesh_buffers(device: &wgpu::Device, mesh: &BodyMesh) -> [wgpu::Buffer; 3] {
    [
        device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("skin vertices"),
            contents: bytemuck::cast_slice(&mesh.vertices),
            usage: wgpu::BufferUsages::VERTEX,
        }),
        index_buffer(device, "capsule indices", &mesh.capsule_indices),
        index_buffer(device, "blade indices", &mesh.blade_indices),
    ]
}

/// Sides of the polygon the floor ends in (a multiple of 8, so that rays to the inner square's
/// corners are among its spokes).
const GROUND_SIDES: u32 = 32;

/// The floor: a square of `±inner_m` (where the contact shadow is computed, flag 1) inside a ring
/// (flag 0) out to a polygon around the circle of `fade_m`, where the floor has faded into the
/// background — beyond it a floor would only paint the background over itself, and on a software
/// rasteriser that was a third of the floor's pixels. Few, large triangles, which is what a software
/// rasteriser with MSAA wants. Vertices are (x, z, flag) offsets from the floor's centre, metres.
pub(super) fn ground_mesh(inner_m: f32, fade_m: f32) -> (Vec<[f32; 3]>, Vec<u32>) {
    let mut vertices = vec![
        [-inner_m, -inner_m, 1.0],
        [inner_m, -inner_m, 1.0],
        [inner_m, inner_m, 1.0],
        [-inner_m, inner_m, 1.0],
    ];
    let mut indices = vec![0, 1, 2, 0, 2, 3];
    // The polygon's sides touch the circle.
    let outer_m = fade_m.max(inner_m * std::f32::consts::SQRT_2)
        / (std::f32::consts::PI / GROUND_SIDES as f32).cos();
    for k in 0..GROUND_SIDES {
        let (sin, cos) = (std::f32::consts::TAU * k as f32 / GROUND_SIDES as f32).sin_cos();
        // Where the spoke crosses the inner square, then the polygon.
        let to_square = inner_m / cos.abs().max(sin.abs());
        vertices.push([cos * to_square, sin * to_square, 0.0]);
        vertices.push([cos * outer_m, sin * outer_m, 0.0]);
        let i = 4 + 2 * k;
        let next = 4 + 2 * ((k + 1) % GROUND_SIDES);
        indices.extend_from_slice(&[i, i + 1, next + 1, i, next + 1, next]);
    }
    (vertices, indices)
}

/// A UV sphere of unit radius: positions (also its normals) and counter-clockwise triangles.
fn unit_ball(around: u32, rings: u32) -> (Vec<[f32; 3]>, Vec<u32>) {
    let mut vertices = Vec::new();
    for r in 0..=rings {
        let theta = std::f32::consts::PI * r as f32 / rings as f32;
        for s in 0..around {
            let phi = std::f32::consts::TAU * s as f32 / around as f32;
            vertices.push([
                theta.sin() * phi.cos(),
                -theta.cos(),
                theta.sin() * phi.sin(),
            ]);
        }
    }
    let mut indices = Vec::new();
    for r in 0..rings {
        for s in 0..around {
            let i0 = r * around + s;
            let i1 = r * around + (s + 1) % around;
            let i2 = i0 + around;
            let i3 = i1 + around;
            indices.extend_from_slice(&[i0, i3, i1, i0, i2, i3]);
        }
    }
    (vertices, indices)
}
