//! glTF 2.0 export (`.glb`, or `.gltf` with the buffer embedded): the skeleton as a node tree with
//! a skin, a skinned body mesh, and the dance as one animation — a rotation channel per joint and
//! the root's translation — sampled at the recording's frame rate with linear interpolation.
//!
//! Touch this to change what goes into the file. Conventions match glTF's own: metres, Y up,
//! right-handed, characters facing +Z; each node's rest transform is its bone offset (no rest
//! rotation), so a frame's node rotation is the joint's local rotation as the engine has it. The
//! bind pose is the rest pose, so every inverse bind matrix is a translation by minus the joint's
//! rest position. The JSON is built with `gltf-json`.
//!
//! Streaming: the document depends only on the skeleton, the mesh and the number of frames, so
//! [`GltfWriter`] writes it first and then fills the animation's arrays in the buffer block by
//! block as frames are performed (the buffer holds each joint's track whole, so a block's samples
//! go to one place per track). A `.glb` is filled in place; a `.gltf`, whose buffer is base64
//! text inside the document, has its buffer written to a scratch file beside it first and
//! encoded at the end. Either way the file is saved atomically, and is byte for byte what
//! [`to_glb`] and [`to_gltf_text`] make from a whole [`Recording`].

use std::collections::BTreeMap;
use std::io::{Seek, SeekFrom, Write};

use glam::{Quat, Vec3};
use gltf::json;
use gltf::json::validation::{Checked, USize64};

use super::{FrameSink, Frames, Recording};
use crate::model::SkinnedMesh;
use crate::pose::Pose;
use crate::skeleton::Skeleton;

/// Frames of animation samples held before they are written into the buffer.
const BLOCK_FRAMES: usize = 4096;

/// Where the animation's arrays lie in the binary buffer, bytes from its start: the sample
/// times (`f32`), the root's translations (`[f32; 3]`), then each joint's rotations
/// (`[f32; 4]`), each array whole.
#[derive(Clone, Debug, PartialEq)]
struct AnimationLayout {
    times: usize,
    root: usize,
    tracks: Vec<usize>,
}

/// Builds the glTF document and its binary buffer for `recording` with `mesh`.
pub fn build(recording: &Recording, mesh: &SkinnedMesh) -> (json::Root, Vec<u8>) {
    let (root, bin, animation) = layout(&recording.skeleton, recording.frames(), mesh);
    let mut buffer = std::io::Cursor::new(bin.bytes);
    if let Some(animation) = animation {
        let mut samples = Samples::new(&recording.skeleton, recording.fps, animation);
        recording
            .replay(&mut SamplesInto {
                samples: &mut samples,
                out: &mut buffer,
                base: 0,
            })
            .expect("writing to memory");
        samples.write(&mut buffer, 0).expect("writing to memory");
    }
    let mut bytes = buffer.into_inner();
    bytes.resize(bin.end, 0);
    (root, bytes)
}

/// The document for `frames` of `skeleton` with `mesh`, the buffer's bytes before the animation
/// (with its whole length), and where the animation's arrays go.
fn layout(
    s: &Skeleton,
    frames: Frames,
    mesh: &SkinnedMesh,
) -> (json::Root, Bin, Option<AnimationLayout>) {
    let n = s.len();
    let fps = frames.fps;
    let frames = frames.count as usize;
    let mut root = json::Root {
        asset: json::Asset {
            generator: Some(format!("pirouette {}", env!("CARGO_PKG_VERSION"))),
            ..Default::default()
        },
        ..Default::default()
    };
    let mut bin = Bin::default();
    let buffer_index = json::Index::<json::Buffer>::new(0);

    // Nodes: one per joint (same order), then the mesh node.
    let rest = s.rest_positions();
    for id in s.ids() {
        let j = s.joint(id);
        let translation = match s.parent(id) {
            None => rest[id.index()],
            Some(_) => j.rest_offset,
        };
        let children: Vec<json::Index<json::Node>> = s
            .children(id)
            .iter()
            .map(|c| json::Index::new(u32::from(c.0)))
            .collect();
        root.push(json::Node {
            name: Some(j.name.clone()),
            translation: Some(translation.to_array()),
            children: (!children.is_empty()).then_some(children),
            ..Default::default()
        });
    }

    // Mesh.
    let positions = bin.array(
        &mut root,
        buffer_index,
        &mesh.positions,
        F32,
        json::accessor::Type::Vec3,
        true,
        Some(json::buffer::Target::ArrayBuffer),
    );
    let normals = bin.array(
        &mut root,
        buffer_index,
        &mesh.normals,
        F32,
        json::accessor::Type::Vec3,
        false,
        Some(json::buffer::Target::ArrayBuffer),
    );
    let joints = bin.array(
        &mut root,
        buffer_index,
        &mesh.joints,
        json::accessor::ComponentType::U16,
        json::accessor::Type::Vec4,
        false,
        Some(json::buffer::Target::ArrayBuffer),
    );
    let weights = bin.array(
        &mut root,
        buffer_index,
        &mesh.weights,
        F32,
        json::accessor::Type::Vec4,
        false,
        Some(json::buffer::Target::ArrayBuffer),
    );
    let indices = bin.array(
        &mut root,
        buffer_index,
        bytemuck::cast_slice::<u32, [u32; 1]>(&mesh.indices),
        json::accessor::ComponentType::U32,
        json::accessor::Type::Scalar,
        false,
        Some(json::buffer::Target::ElementArrayBuffer),
    );
    let material = root.push(json::Material {
        name: Some("body".into()),
        pbr_metallic_roughness: json::material::PbrMetallicRoughness {
            base_color_factor: json::material::PbrBaseColorFactor([0.82, 0.62, 0.48, 1.0]),
            metallic_factor: json::material::StrengthFactor(0.0),
            roughness_factor: json::material::StrengthFactor(0.7),
            ..Default::default()
        },
        double_sided: true,
        ..Default::default()
    });
    let mut attributes = BTreeMap::new();
    attributes.insert(Checked::Valid(json::mesh::Semantic::Positions), positions);
    attributes.insert(Checked::Valid(json::mesh::Semantic::Normals), normals);
    attributes.insert(Checked::Valid(json::mesh::Semantic::Joints(0)), joints);
    attributes.insert(Checked::Valid(json::mesh::Semantic::Weights(0)), weights);
    let mesh_index = root.push(json::Mesh {
        name: Some(format!("{}_body", s.name())),
        primitives: vec![json::mesh::Primitive {
            attributes,
            indices: Some(indices),
            material: Some(material),
            mode: Checked::Valid(json::mesh::Mode::Triangles),
            extensions: None,
            extras: Default::default(),
            targets: None,
        }],
        weights: None,
        extensions: None,
        extras: Default::default(),
    });

    // Skin: bind pose = rest pose.
    let inverse_bind: Vec<[f32; 16]> = rest
        .iter()
        .map(|p| glam::Mat4::from_translation(-*p).to_cols_array())
        .collect();
    let ibm = bin.array(
        &mut root,
        buffer_index,
        &inverse_bind,
        F32,
        json::accessor::Type::Mat4,
        false,
        None,
    );
    let skin = root.push(json::Skin {
        name: Some(s.name().to_owned()),
        inverse_bind_matrices: Some(ibm),
        joints: (0..n as u32).map(json::Index::new).collect(),
        skeleton: Some(json::Index::new(0)),
        extensions: None,
        extras: Default::default(),
    });
    let mesh_node = root.push(json::Node {
        name: Some(format!("{}_body", s.name())),
        mesh: Some(mesh_index),
        skin: Some(skin),
        ..Default::default()
    });
    root.push(json::Scene {
        name: Some(s.name().to_owned()),
        nodes: vec![json::Index::new(0), mesh_node],
        extensions: None,
        extras: Default::default(),
    });
    root.scene = Some(json::Index::new(0));

    // Animation: the arrays' places only; their samples are written as frames come.
    let mut animation = None;
    if frames > 0 {
        let time = |f: usize| (f as f64 / fps) as f32;
        let (input, times) = bin.reserve(
            &mut root,
            buffer_index,
            4,
            frames,
            json::accessor::Type::Scalar,
            Some((vec![time(0)], vec![time(frames - 1)])),
        );
        let mut samplers = Vec::new();
        let mut channels = Vec::new();
        let (output, root_at) = bin.reserve(
            &mut root,
            buffer_index,
            12,
            frames,
            json::accessor::Type::Vec3,
            None,
        );
        push_channel(
            &mut samplers,
            &mut channels,
            input,
            output,
            0,
            json::animation::Property::Translation,
        );
        let mut tracks = Vec::with_capacity(n);
        for j in 0..n {
            let (output, at) = bin.reserve(
                &mut root,
                buffer_index,
                16,
                frames,
                json::accessor::Type::Vec4,
                None,
            );
            tracks.push(at);
            push_channel(
                &mut samplers,
                &mut channels,
                input,
                output,
                j as u32,
                json::animation::Property::Rotation,
            );
        }
        root.push(json::Animation {
            name: Some("dance".into()),
            channels,
            samplers,
            extensions: None,
            extras: Default::default(),
        });
        animation = Some(AnimationLayout {
            times,
            root: root_at,
            tracks,
        });
    }
    root.push(json::Buffer {
        byte_length: USize64::from(bin.end),
        name: None,
        uri: None,
        extensions: None,
        extras: Default::default(),
    });
    (root, bin, animation)
}

/// Animation samples of a block of frames, in the buffer's types, and where they go.
struct Samples {
    layout: AnimationLayout,
    fps: f64,
    root_rest: Vec3,
    /// Frames already written into the buffer.
    written: usize,
    times: Vec<f32>,
    roots: Vec<[f32; 3]>,
    /// Per joint, the block's rotations; each joint's last rotation written, whose hemisphere the
    /// next keeps (so linear interpolation takes the short way).
    tracks: Vec<Vec<[f32; 4]>>,
    previous: Vec<Quat>,
}

impl Samples {
    fn new(skeleton: &Skeleton, fps: f64, layout: AnimationLayout) -> Self {
        let n = skeleton.len();
        Self {
            layout,
            fps,
            root_rest: skeleton.rest_positions()[0],
            written: 0,
            times: Vec::with_capacity(BLOCK_FRAMES),
            roots: Vec::with_capacity(BLOCK_FRAMES),
            tracks: (0..n).map(|_| Vec::with_capacity(BLOCK_FRAMES)).collect(),
            previous: vec![Quat::IDENTITY; n],
        }
    }

    /// Adds the next frame; true when the block is full.
    fn push(&mut self, pose: &Pose) -> bool {
        let f = self.written + self.times.len();
        self.times.push((f as f64 / self.fps) as f32);
        self.roots
            .push((self.root_rest + pose.root_translation).to_array());
        for ((track, previous), r) in self
            .tracks
            .iter_mut()
            .zip(&mut self.previous)
            .zip(&pose.rotations)
        {
            let mut q = Quat::from_scaled_axis(*r).normalize();
            if q.dot(*previous) < 0.0 {
                q = -q;
            }
            *previous = q;
            track.push(q.to_array());
        }
        self.times.len() == BLOCK_FRAMES
    }

    /// Writes the block into the buffer, which starts at `base` in `out`.
    fn write(&mut self, out: &mut (impl Write + Seek), base: u64) -> std::io::Result<()> {
        let mut put = |at: usize, size: usize, bytes: &[u8]| {
            out.seek(SeekFrom::Start(base + (at + size * self.written) as u64))?;
            out.write_all(bytes)
        };
        put(self.layout.times, 4, bytemuck::cast_slice(&self.times))?;
        put(self.layout.root, 12, bytemuck::cast_slice(&self.roots))?;
        for (track, &at) in self.tracks.iter().zip(&self.layout.tracks) {
            put(at, 16, bytemuck::cast_slice(track))?;
        }
        self.written += self.times.len();
        self.times.clear();
        self.roots.clear();
        for track in &mut self.tracks {
            track.clear();
        }
        Ok(())
    }
}

/// A [`FrameSink`] filling `samples` and writing each full block into `out`.
struct SamplesInto<'a, W: Write + Seek> {
    samples: &'a mut Samples,
    out: &'a mut W,
    base: u64,
}

impl<W: Write + Seek> FrameSink for SamplesInto<'_, W> {
    type Error = std::io::Error;

    fn frame(&mut self, pose: &Pose, _positions: &[Vec3]) -> std::io::Result<()> {
        if self.samples.push(pose) {
            self.samples.write(self.out, self.base)?;
        }
        Ok(())
    }
}

fn push_channel(
    samplers: &mut Vec<json::animation::Sampler>,
    channels: &mut Vec<json::animation::Channel>,
    input: json::Index<json::Accessor>,
    output: json::Index<json::Accessor>,
    node: u32,
    path: json::animation::Property,
) {
    let sampler = json::Index::new(samplers.len() as u32);
    samplers.push(json::animation::Sampler {
        input,
        output,
        interpolation: Checked::Valid(json::animation::Interpolation::Linear),
        extensions: None,
        extras: Default::default(),
    });
    channels.push(json::animation::Channel {
        sampler,
        target: json::animation::Target {
            node: json::Index::new(node),
            path: Checked::Valid(path),
            extensions: None,
            extras: Default::default(),
        },
        extensions: None,
        extras: Default::default(),
    });
}

/// Component type of every float array.
const F32: json::accessor::ComponentType = json::accessor::ComponentType::F32;

/// The binary buffer being laid out, with a view and an accessor per array: the arrays given
/// whole are kept (`bytes`), those reserved (the animation's, after every kept one) only
/// counted, up to `end`.
#[derive(Default)]
struct Bin {
    bytes: Vec<u8>,
    end: usize,
}

impl Bin {
    /// A view of `len` bytes at the next 4-byte boundary, holding `data` if given.
    fn view(
        &mut self,
        root: &mut json::Root,
        buffer: json::Index<json::Buffer>,
        data: Option<&[u8]>,
        len: usize,
        target: Option<json::buffer::Target>,
    ) -> json::Index<json::buffer::View> {
        while !self.end.is_multiple_of(4) {
            self.end += 1;
        }
        let offset = self.end;
        if let Some(data) = data {
            self.bytes.resize(offset, 0);
            self.bytes.extend_from_slice(data);
        }
        self.end += len;
        root.push(json::buffer::View {
            buffer,
            byte_length: USize64::from(len),
            byte_offset: Some(USize64::from(offset)),
            byte_stride: None,
            name: None,
            target: target.map(Checked::Valid),
            extensions: None,
            extras: Default::default(),
        })
    }

    #[allow(clippy::too_many_arguments)]
    fn accessor(
        &mut self,
        root: &mut json::Root,
        buffer: json::Index<json::Buffer>,
        data: Option<&[u8]>,
        len: usize,
        count: usize,
        component: json::accessor::ComponentType,
        type_: json::accessor::Type,
        bounds: Option<(Vec<f32>, Vec<f32>)>,
        target: Option<json::buffer::Target>,
    ) -> json::Index<json::Accessor> {
        let view = self.view(root, buffer, data, len, target);
        root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: Some(USize64(0)),
            count: USize64::from(count),
            component_type: Checked::Valid(json::accessor::GenericComponentType(component)),
            extensions: None,
            extras: Default::default(),
            type_: Checked::Valid(type_),
            min: bounds.as_ref().map(|b| json::Value::from(b.0.clone())),
            max: bounds.map(|b| json::Value::from(b.1)),
            name: None,
            normalized: false,
            sparse: None,
        })
    }

    /// An accessor over `count` `f32` elements of `size` bytes whose values come later; with
    /// their place in the buffer.
    fn reserve(
        &mut self,
        root: &mut json::Root,
        buffer: json::Index<json::Buffer>,
        size: usize,
        count: usize,
        type_: json::accessor::Type,
        bounds: Option<(Vec<f32>, Vec<f32>)>,
    ) -> (json::Index<json::Accessor>, usize) {
        let accessor = self.accessor(
            root,
            buffer,
            None,
            size * count,
            count,
            F32,
            type_,
            bounds,
            None,
        );
        (accessor, self.end - size * count)
    }

    /// An accessor over `values` (plain `f32`/`u16`/`u32` arrays; glTF's little-endian layout is
    /// the machine's on every target Pirouette builds for), with per-component bounds if asked.
    #[allow(clippy::too_many_arguments)]
    fn array<T: bytemuck::Pod + Into<f64>, const N: usize>(
        &mut self,
        root: &mut json::Root,
        buffer: json::Index<json::Buffer>,
        values: &[[T; N]],
        component: json::accessor::ComponentType,
        type_: json::accessor::Type,
        bounded: bool,
        target: Option<json::buffer::Target>,
    ) -> json::Index<json::Accessor> {
        let bounds = bounded.then(|| {
            let mut lo = vec![f32::INFINITY; N];
            let mut hi = vec![f32::NEG_INFINITY; N];
            for v in values {
                for k in 0..N {
                    let x = v[k].into() as f32;
                    lo[k] = lo[k].min(x);
                    hi[k] = hi[k].max(x);
                }
            }
            (lo, hi)
        });
        let bytes: &[u8] = bytemuck::cast_slice(values);
        self.accessor(
            root,
            buffer,
            Some(bytes),
            bytes.len(),
            values.len(),
            component,
            type_,
            bounds,
            target,
        )
    }
}

/// The binary glTF (`.glb`) bytes of `recording` with `mesh`.
pub fn to_glb(recording: &Recording, mesh: &SkinnedMesh) -> Vec<u8> {
    let (root, bin) = build(recording, mesh);
    let json = json::serialize::to_vec(&root).expect("a glTF document serializes");
    let mut bin = bin;
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let glb = gltf::binary::Glb {
        header: gltf::binary::Header {
            magic: *b"glTF",
            version: 2,
            // Filled in by the writer.
            length: 0,
        },
        json: std::borrow::Cow::Owned(json),
        bin: Some(std::borrow::Cow::Owned(bin)),
    };
    glb.to_vec().expect("a GLB in memory writes")
}

/// The text glTF (`.gltf`) of `recording` with `mesh`, the buffer embedded as a data URI.
pub fn to_gltf_text(recording: &Recording, mesh: &SkinnedMesh) -> String {
    use base64::Engine as _;
    let (mut root, bin) = build(recording, mesh);
    if let Some(buffer) = root.buffers.first_mut() {
        let data = base64::engine::general_purpose::STANDARD.encode(&bin);
        buffer.uri = Some(format!("{DATA_URI}{data}"));
    }
    json::serialize::to_string_pretty(&root).expect("a glTF document serializes")
}

/// How an embedded buffer's data URI starts.
const DATA_URI: &str = "data:application/octet-stream;base64,";

mod writer;
pub use writer::{GltfForm, GltfWriter, export, save_gltf};
