//! The joints as balls, for posing in the studio: one unit sphere drawn once per joint
//! (instanced), each at its joint with its own radius and colour, showing through the body.
//!
//! Touch this to change how joints are marked (their shape, or whether the body hides them);
//! which colour marks what is the studio's, through
//! [`crate::render::Renderer::set_joint_color`].

use glam::Vec3;

use super::{PipelineSpec, Shared, index_buffer, vertex_buffer};

/// One ball as the vertex shader reads it (`BallIn`'s instance attributes).
#[repr(C)]
#[derive(Copy, Clone, Debug, bytemuck::Pod, bytemuck::Zeroable)]
struct BallInstance {
    centre_radius: [f32; 4],
    color: [f32; 4],
}

/// The balls' pipeline, the unit sphere, and one instance per joint.
pub struct JointBalls {
    pipeline: wgpu::RenderPipeline,
    vertex_buffer: wgpu::Buffer,
    index_buffer: wgpu::Buffer,
    index_count: u32,
    instance_buffer: wgpu::Buffer,
    /// Scratch for the instances, one per joint.
    instances: Vec<BallInstance>,
}

impl JointBalls {
    /// The pipeline for `shared`'s targets and buffers for `joint_count` balls.
    pub fn new(device: &wgpu::Device, shared: &Shared, joint_count: usize) -> Self {
        let vertex_attributes = wgpu::vertex_attr_array![0 => Float32x3];
        let instance_attributes = wgpu::vertex_attr_array![5 => Float32x4, 6 => Float32x4];
        let buffers = [
            Some(wgpu::VertexBufferLayout {
                array_stride: 12,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &vertex_attributes,
            }),
            Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<BallInstance>() as u64,
                step_mode: wgpu::VertexStepMode::Instance,
                attributes: &instance_attributes,
            }),
        ];
        let pipeline = shared.pipeline(
            device,
            PipelineSpec {
                label: "joint balls",
                layout: &shared.scene_pipeline_layout,
                vs: "vs_ball",
                fs: "fs_surface",
                buffers: &buffers,
                cull: Some(wgpu::Face::Back),
                // Always in front: a ball inside the body is still there to grab.
                depth_compare: Some(wgpu::CompareFunction::Always),
                samples: shared.sample_count,
            },
        );
        let (vertices, indices) = unit_ball(10, 6);
        Self {
            pipeline,
            vertex_buffer: vertex_buffer(device, "ball vertices", &vertices),
            index_buffer: index_buffer(device, "ball indices", &indices),
            index_count: indices.len() as u32,
            instance_buffer: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("ball instances"),
                size: (joint_count * std::mem::size_of::<BallInstance>()) as u64,
                usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            instances: Vec::with_capacity(joint_count),
        }
    }

    /// Writes a ball at each of `positions`, of the radius `radius_m` gives its joint index and
    /// of the colour (linear RGB) in `colors`.
    pub fn update(
        &mut self,
        queue: &wgpu::Queue,
        positions: &[Vec3],
        radius_m: impl Fn(usize) -> f32,
        colors: &[[f32; 3]],
    ) {
        self.instances.clear();
        for (i, (p, &[r, g, b])) in positions.iter().zip(colors).enumerate() {
            self.instances.push(BallInstance {
                centre_radius: [p.x, p.y, p.z, radius_m(i)],
                color: [r, g, b, 0.0],
            });
        }
        queue.write_buffer(
            &self.instance_buffer,
            0,
            bytemuck::cast_slice(&self.instances),
        );
    }

    /// Records the balls of the last update into `pass` with `scene` as group 0.
    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>, scene: &wgpu::BindGroup) {
        pass.set_bind_group(0, scene, &[]);
        pass.set_pipeline(&self.pipeline);
        pass.set_vertex_buffer(0, self.vertex_buffer.slice(..));
        pass.set_vertex_buffer(1, self.instance_buffer.slice(..));
        pass.set_index_buffer(self.index_buffer.slice(..), wgpu::IndexFormat::Uint32);
        pass.draw_indexed(0..self.index_count, 0, 0..self.instances.len() as u32);
    }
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
