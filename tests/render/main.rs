//! Tests of rendering on a real GPU adapter (Mesa's lavapipe in CI; a machine without any adapter
//! fails here with a message saying what to install):
//! - `snapshots`: fixed poses seen by fixed cameras, compared with stored images, and a test that
//!   the comparison notices a hand moved 5 cm;
//! - `follow`: the film's camera keeps a travelling dancer in the middle (no GPU needed);
//! - `horizon`: the floor's far edge is level across the picture;
//! - `offscreen`: the contact shadow, and the pipelined read-back the video export uses;
//! - `video`: filming a dance to frames and to MP4 (needs ffmpeg);
//! - `window`: the studio's view drawn into egui's window pass against the same view as an image.
//!
//! This file holds what they share: the image size, loading a model with its body, posing it,
//! the groove dance the follow and video tests film.

mod follow;
mod horizon;
mod offscreen;
mod snapshots;
mod video;
mod window;

use std::path::PathBuf;

use glam::UVec2;
use pirouette::model::file::Model;
use pirouette::model::{builtin, gltf_import};
use pirouette::pose::Layer;
use pirouette::render::PosedJoints;
use pirouette::render::mesh::BodyMesh;
use pirouette::skeleton::Skeleton;

/// Size of the pictures the snapshot and window tests draw, pixels.
const SIZE: UVec2 = UVec2::new(400, 300);

/// The human snapshot's pose: arms raised halfway, knees bent, torso twisted.
const HUMAN_POSE: &[(&str, f32)] = &[
    ("raise_arms", 0.6),
    ("bend_knees", 0.5),
    ("twist_torso", 0.4),
];

/// The human and its dance to `songs/groove_44.mid` as `pirouette render` plans it, with the
/// song's score: what the follow and video tests film.
fn groove_dance() -> (
    pirouette::midi::Score,
    Model,
    pirouette::choreo::timeline::Timeline,
) {
    let song = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("songs/groove_44.mid");
    let score = pirouette::midi::load_score(&song).unwrap();
    let model = builtin::load("human").unwrap();
    let timeline = pirouette::choreo::plan::plan(&score, &model, Some(&song), None)
        .unwrap()
        .timeline;
    (score, model, timeline)
}

/// A built-in model with its procedural body, or a test rig (`*.glb` in `tests/data/rigs/`,
/// imported from a copy in a temporary folder) with its own skinned mesh.
fn load(model: &str) -> (Model, BodyMesh) {
    if model.ends_with(".glb") {
        let dir = std::env::temp_dir().join(format!("pirouette-snap-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let copy = dir.join(model);
        std::fs::copy(
            PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                .join("tests/data/rigs")
                .join(model),
            &copy,
        )
        .unwrap();
        let human = builtin::load("human").unwrap();
        let c = gltf_import::load(&copy, &human).unwrap();
        let body = BodyMesh::from_skinned(&c.model.skeleton, &c.mesh);
        (c.model, body)
    } else {
        let m = builtin::load(model).unwrap();
        let body = BodyMesh::new(&m.skeleton);
        (m, body)
    }
}

/// `model`'s joints in its postures layered at their extents.
fn posed(model: &Model, postures: &[(&str, f32)]) -> PosedJoints {
    let layers: Vec<Layer> = postures
        .iter()
        .map(|&(posture, extent)| Layer {
            posture: posture.to_owned(),
            extent,
        })
        .collect();
    PosedJoints::new(
        &model.skeleton,
        &model.pool.mix(&model.skeleton, &layers).unwrap(),
    )
}

/// The floor height that stands `posed` on its lowest contact joint, as grounding would.
fn standing_floor_y_m(skeleton: &Skeleton, posed: &PosedJoints) -> f32 {
    skeleton
        .contacts()
        .map(|c| posed.positions[c.index()].y)
        .fold(f32::INFINITY, f32::min)
}

/// The bytes of a 2-D texture of 4-byte texels, rows top first.
fn read_texture(device: &wgpu::Device, queue: &wgpu::Queue, texture: &wgpu::Texture) -> Vec<u8> {
    let size = texture.size();
    let row = (size.width * 4).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT)
        * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: u64::from(row * size.height),
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    encoder.copy_texture_to_buffer(
        texture.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(row),
                rows_per_image: None,
            },
        },
        size,
    );
    queue.submit([encoder.finish()]);
    buffer
        .slice(..)
        .map_async(wgpu::MapMode::Read, |r| r.unwrap());
    device.poll(wgpu::PollType::wait_indefinitely()).unwrap();
    let mapped = buffer.slice(..).get_mapped_range().unwrap();
    mapped
        .chunks_exact(row as usize)
        .flat_map(|r| &r[..(size.width * 4) as usize])
        .copied()
        .collect()
}
