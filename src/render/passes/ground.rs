//! The ground: a floor around the body with a grid, fading into the background, darkened near
//! the body by a soft contact shadow (a small map [`crate::render::shadow`] computes each frame
//! and the floor's shader samples). The floor fades with the distance ahead of its centre along
//! the view, so that its far edge is a level line across the picture (a fade by the distance
//! from the centre would end in a circle, which perspective draws as an arch peaking behind the
//! model); a second, radial fade far out ends it at the sides.
//!
//! Touch this to change the floor's extent, its grid or how finely its shadow is sampled; the
//! shadow's look is `shadow.rs`, the floor's shading `shader.wgsl`'s `fs_ground`.

use glam::{Vec2, Vec3};

use super::frame::FloorPlacement;
use super::{PipelineSpec, Shared, fragment_texture, index_buffer, vertex_buffer};
use crate::render::gpu::texture_2d;
use crate::render::mesh::BodyMesh;
use crate::render::shadow::{self, Caster};
use crate::skeleton::Skeleton;

/// Format of the contact-shadow map: the floor's light factor (1 lit … 0.2 fully shadowed),
/// renderable and filterable everywhere, OpenGL ES included.
const SHADOW_MAP_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R8Unorm;

/// Sides of the polygon the floor ends in (a multiple of 8, so that rays to the inner square's
/// corners are among its spokes).
const GROUND_SIDES: u32 = 32;

/// How much further out than the far edge the floor fades at the sides: beyond the corners of
/// what a framed view sees of the floor short of its far edge (about 1.4 times as far, from a
/// camera the framing puts as far behind the centre as the edge lies ahead), so that the far
/// edge stays level.
const SIDE_FADE: f32 = 2.5;

/// The floor's pipeline, mesh and contact-shadow map, and the floor's measures for one skeleton.
pub struct GroundPass {
    pipeline: wgpu::RenderPipeline,
    vertex_buffer: wgpu::Buffer,
    index_buffer: wgpu::Buffer,
    index_count: u32,
    /// The contact-shadow map [`GroundPass::update`] writes and the floor samples (group 1).
    shadow_texture: wgpu::Texture,
    shadow_bind_group: wgpu::BindGroup,
    /// The shadow map's side, texels, its occlusion sums (scratch) and its bytes.
    shadow_px: u32,
    shadow_occlusion: Vec<f32>,
    shadow_texels: Vec<u8>,
    /// The bones casting the shadow this frame, and the scratch they are chosen in.
    casters: Vec<Caster>,
    caster_candidates: Vec<(f32, Caster)>,
    /// Spacing of the grid's thin lines, metres.
    grid_step_m: f32,
    /// Distance ahead of the centre, along the view, at which the floor has faded, metres.
    fade_radius_m: f32,
    /// Distance from the centre at which the floor has faded at the sides, metres.
    side_fade_m: f32,
    /// Half the side of the floor's inner square (the shadow map's extent), metres.
    inner_m: f32,
    /// Where the floor lies this frame.
    placement: FloorPlacement,
}

impl GroundPass {
    /// The floor for `skeleton`, drawn into `shared`'s targets, or with `apart` into a pass of
    /// its own with one sample a pixel and no depth.
    pub fn new(device: &wgpu::Device, shared: &Shared, skeleton: &Skeleton, apart: bool) -> Self {
        let size = skeleton.size_m().max(0.1);
        let fade_radius_m = 2.5 * size + 1.0;
        let side_fade_m = SIDE_FADE * fade_radius_m;
        let inner_m = 0.9 * size + 0.6;
        let shadow_px = shadow_map_px(skeleton, inner_m);
        let shadow_texture = texture_2d(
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
        let attributes = wgpu::vertex_attr_array![0 => Float32x3];
        let buffers = [Some(wgpu::VertexBufferLayout {
            array_stride: 12,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &attributes,
        })];
        let pipeline = shared.pipeline(
            device,
            PipelineSpec {
                label: "ground",
                layout: &shared.layout_with(device, "ground", &shadow_layout),
                vs: "vs_ground",
                fs: "fs_ground",
                buffers: &buffers,
                cull: None,
                // Apart, the floor has its pass to itself: one sample, nothing to hide behind.
                depth_compare: (!apart).then_some(wgpu::CompareFunction::Less),
                samples: if apart { 1 } else { shared.sample_count },
            },
        );
        let (vertices, indices) = ground_mesh(inner_m, side_fade_m);
        let grid_step_m = grid_step_m(size);
        let texels = (shadow_px * shadow_px) as usize;
        Self {
            pipeline,
            vertex_buffer: vertex_buffer(device, "ground vertices", &vertices),
            index_buffer: index_buffer(device, "ground indices", &indices),
            index_count: indices.len() as u32,
            shadow_texture,
            shadow_bind_group,
            shadow_px,
            shadow_occlusion: vec![0.0; texels],
            shadow_texels: vec![255; texels],
            casters: Vec::with_capacity(shadow::MAX_CASTERS),
            caster_candidates: Vec::with_capacity(skeleton.len()),
            grid_step_m,
            fade_radius_m,
            side_fade_m,
            inner_m,
            placement: FloorPlacement {
                floor_y_m: 0.0,
                centre: Vec2::ZERO,
                grid_step_m,
                fade_radius_m,
                side_fade_m,
                inner_m,
            },
        }
    }

    /// Places the floor at `floor_y_m` around the root of `positions` (the pose of `skeleton`,
    /// whose body is `mesh`) and writes the shadow those bones cast on it.
    pub fn update(
        &mut self,
        queue: &wgpu::Queue,
        skeleton: &Skeleton,
        mesh: &BodyMesh,
        positions: &[Vec3],
        floor_y_m: f32,
    ) {
        shadow::nearest_casters(
            skeleton,
            mesh,
            positions,
            floor_y_m,
            &mut self.caster_candidates,
            &mut self.casters,
        );
        let root = positions[skeleton.root().index()];
        let centre = Vec2::new(root.x, root.z);
        shadow::shade_map(
            &self.casters,
            centre,
            floor_y_m,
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
        self.placement = FloorPlacement {
            floor_y_m,
            centre,
            grid_step_m: self.grid_step_m,
            fade_radius_m: self.fade_radius_m,
            side_fade_m: self.side_fade_m,
            inner_m: self.inner_m,
        };
    }

    /// Where the floor lies since the last update, for the frame uniform.
    pub fn placement(&self) -> FloorPlacement {
        self.placement
    }

    /// Records the floor into `pass` with `scene` as group 0.
    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>, scene: &wgpu::BindGroup) {
        pass.set_bind_group(0, scene, &[]);
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(1, &self.shadow_bind_group, &[]);
        pass.set_vertex_buffer(0, self.vertex_buffer.slice(..));
        pass.set_index_buffer(self.index_buffer.slice(..), wgpu::IndexFormat::Uint32);
        pass.draw_indexed(0..self.index_count, 0, 0..1);
    }
}

/// Side of the contact-shadow map, texels: the smallest power of two, from 32 to 128, whose
/// texels are at most 1.5 times as wide as the sharpest blob the model's lowest joint casts
/// standing (`σ = 1.8·r`). The map covers the floor's inner square (`±inner_m`, which is
/// `±(0.9·size + 0.6)` m), so the human (toes of 3 cm) gets 64 texels of 7 cm, the lily (a stem
/// of 1.2 cm) 128. Bilinear sampling blurs finer detail than that away, and the map is computed
/// texel by texel on the CPU, so a finer one costs without showing.
pub(crate) fn shadow_map_px(skeleton: &Skeleton, inner_m: f32) -> u32 {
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

/// A grid step that gives a handful of lines across the model: 5 cm, 10, 25, 50 cm, 1 m…
pub fn grid_step_m(size_m: f32) -> f32 {
    let want = size_m / 4.0;
    [0.05, 0.1, 0.25, 0.5, 1.0, 2.0, 5.0]
        .into_iter()
        .find(|&s| s >= want)
        .unwrap_or(10.0)
}

/// The floor: a square of `±inner_m` (where the contact shadow is computed, flag 1) inside a ring
/// (flag 0) out to a polygon around the circle of `fade_m`, where the floor has faded into the
/// background; beyond it a floor would only paint the background over itself. Few, large
/// triangles, which is what a software rasteriser with MSAA wants. Vertices are (x, z, flag)
/// offsets from the floor's centre, metres.
pub(crate) fn ground_mesh(inner_m: f32, fade_m: f32) -> (Vec<[f32; 3]>, Vec<u32>) {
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
