//! The body: its skin ([`BodyMesh`]) in GPU buffers, drawn by two pipelines, closed capsules
//! with their back faces culled and double-sided blades, both moved by the bone matrices.
//!
//! Touch this to change how the skin is drawn (culling, depth, a new kind of part); how the skin
//! is built is `mesh.rs`, how it is lit `shader.wgsl`.

use glam::{Quat, Vec3};

use super::frame::FrameBindings;
use super::{PipelineSpec, Shared, index_buffer, vertex_buffer};
use crate::render::mesh::{self, BodyMesh, SkinVertex};
use crate::skeleton::Skeleton;

/// The skin's pipelines and buffers, and the bone matrices of the last pose.
pub struct BodyPass {
    mesh: BodyMesh,
    capsule_pipeline: wgpu::RenderPipeline,
    blade_pipeline: wgpu::RenderPipeline,
    vertex_buffer: wgpu::Buffer,
    capsule_index_buffer: wgpu::Buffer,
    blade_index_buffer: wgpu::Buffer,
    /// Per joint, the radius of the balls that with the bones between them hold the skin
    /// ([`BodyMesh::reach_radii_m`]).
    reach_m: Vec<f32>,
    /// Scratch for the bone matrices, one per joint.
    bones: Vec<[f32; 16]>,
}

impl BodyPass {
    /// Pipelines for `shared`'s targets and buffers of `mesh`, a skin of `skeleton`.
    pub fn new(
        device: &wgpu::Device,
        shared: &Shared,
        skeleton: &Skeleton,
        mesh: BodyMesh,
    ) -> Self {
        let attributes = wgpu::vertex_attr_array![
            0 => Float32x3, 1 => Float32x3, 2 => Float32x4, 3 => Uint32x2, 4 => Float32
        ];
        let buffers = [Some(wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<SkinVertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &attributes,
        })];
        let pipeline = |label, cull| {
            shared.pipeline(
                device,
                PipelineSpec {
                    label,
                    layout: &shared.scene_pipeline_layout,
                    vs: "vs_skin",
                    fs: "fs_surface",
                    buffers: &buffers,
                    cull,
                    depth_compare: Some(wgpu::CompareFunction::Less),
                    samples: shared.sample_count,
                },
            )
        };
        let [vertex_buffer, capsule_index_buffer, blade_index_buffer] = mesh_buffers(device, &mesh);
        Self {
            capsule_pipeline: pipeline("capsules", Some(wgpu::Face::Back)),
            blade_pipeline: pipeline("blades", None),
            vertex_buffer,
            capsule_index_buffer,
            blade_index_buffer,
            reach_m: mesh.reach_radii_m(skeleton),
            bones: vec![[0.0; 16]; skeleton.len()],
            mesh,
        }
    }

    /// The skin drawn.
    pub fn mesh(&self) -> &BodyMesh {
        &self.mesh
    }

    /// Per joint, the radius of the balls that with the bones between them hold the skin,
    /// metres.
    pub fn reach_m(&self) -> &[f32] {
        &self.reach_m
    }

    /// Draws `mesh`, another skin of `skeleton` (the one drawn so far), from now on; the
    /// pipelines stay.
    pub fn set_mesh(&mut self, device: &wgpu::Device, skeleton: &Skeleton, mesh: BodyMesh) {
        self.reach_m = mesh.reach_radii_m(skeleton);
        [
            self.vertex_buffer,
            self.capsule_index_buffer,
            self.blade_index_buffer,
        ] = mesh_buffers(device, &mesh);
        self.mesh = mesh;
    }

    /// Writes the bone matrices that move the skin from `rest` to world `positions` and
    /// `rotations` (one of each per joint).
    pub fn update(
        &mut self,
        queue: &wgpu::Queue,
        frame: &FrameBindings,
        rest: &[Vec3],
        positions: &[Vec3],
        rotations: &[Quat],
    ) {
        mesh::bone_matrices(rest, positions, rotations, &mut self.bones);
        frame.write_bones(queue, &self.bones);
    }

    /// Records the capsules, then the blades, into `pass` with `scene` as group 0.
    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>, scene: &wgpu::BindGroup) {
        pass.set_bind_group(0, scene, &[]);
        pass.set_vertex_buffer(0, self.vertex_buffer.slice(..));
        if !self.mesh.capsule_indices.is_empty() {
            pass.set_pipeline(&self.capsule_pipeline);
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
    }
}

/// The skin's vertex buffer and its capsules' and blades' index buffers.
fn mesh_buffers(device: &wgpu::Device, mesh: &BodyMesh) -> [wgpu::Buffer; 3] {
    [
        vertex_buffer(device, "skin vertices", &mesh.vertices),
        index_buffer(device, "capsule indices", &mesh.capsule_indices),
        index_buffer(device, "blade indices", &mesh.blade_indices),
    ]
}
