//! glTF 2.0 export (`.glb`, or `.gltf` with the buffer embedded): the skeleton as a node tree with
//! a skin, a skinned body mesh, and the dance as one animation — a rotation channel per joint and
//! the root's translation — sampled at the recording's frame rate with linear interpolation.
//!
//! Touch this to change what goes into the file. Conventions match glTF's own: metres, Y up,
//! right-handed, characters facing +Z; each node's rest transform is its bone offset (no rest
//! rotation), so a frame's node rotation is the joint's local rotation as the engine has it. The
//! bind pose is the rest pose, so every inverse bind matrix is a translation by minus the joint's
//! rest position. The JSON is built with `gltf-json` and wrapped by `gltf`'s GLB writer; the file
//! is saved atomically.

use std::collections::BTreeMap;
use std::path::Path;

use glam::Quat;
use gltf::json;
use gltf::json::validation::{Checked, USize64};

use super::{ExportError, Recording};
use crate::model::SkinnedMesh;

/// Builds the glTF document and its binary buffer for `recording` with `mesh`.
pub fn build(recording: &Recording, mesh: &SkinnedMesh) -> (json::Root, Vec<u8>) {
    let s = &recording.skeleton;
    let n = s.len();
    let frames = recording.frame_count();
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

    // Animation.
    if frames > 0 {
        let times: Vec<f32> = (0..frames)
            .map(|f| (f as f64 / recording.fps) as f32)
            .collect();
        let times: Vec<[f32; 1]> = times.into_iter().map(|t| [t]).collect();
        let input = bin.array(
            &mut root,
            buffer_index,
            &times,
            F32,
            json::accessor::Type::Scalar,
            true,
            None,
        );
        let mut samplers = Vec::new();
        let mut channels = Vec::new();
        let root_track: Vec<[f32; 3]> = recording
            .root_translations
            .iter()
            .map(|t| (rest[0] + *t).to_array())
            .collect();
        let output = bin.array(
            &mut root,
            buffer_index,
            &root_track,
            F32,
            json::accessor::Type::Vec3,
            false,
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
        for j in 0..n {
            let mut previous = Quat::IDENTITY;
            let track: Vec<[f32; 4]> = (0..frames)
                .map(|f| {
                    let mut q = Quat::from_scaled_axis(recording.rotations[f * n + j]).normalize();
                    if q.dot(previous) < 0.0 {
                        q = -q;
                    }
                    previous = q;
                    q.to_array()
                })
                .collect();
            let output = bin.array(
                &mut root,
                buffer_index,
                &track,
                F32,
                json::accessor::Type::Vec4,
                false,
                None,
            );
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
    }
    root.push(json::Buffer {
        byte_length: USize64::from(bin.bytes.len()),
        name: None,
        uri: None,
        extensions: None,
        extras: Default::default(),
    });
    (root, bin.bytes)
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

/// The binary buffer being filled, with a view and an accessor per array.
#[derive(Default)]
struct Bin {
    bytes: Vec<u8>,
}

impl Bin {
    fn view(
        &mut self,
        root: &mut json::Root,
        buffer: json::Index<json::Buffer>,
        data: &[u8],
        target: Option<json::buffer::Target>,
    ) -> json::Index<json::buffer::View> {
        while !self.bytes.len().is_multiple_of(4) {
            self.bytes.push(0);
        }
        let offset = self.bytes.len();
        self.bytes.extend_from_slice(data);
        root.push(json::buffer::View {
            buffer,
            byte_length: USize64::from(data.len()),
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
        data: &[u8],
        count: usize,
        component: json::accessor::ComponentType,
        type_: json::accessor::Type,
        bounds: Option<(Vec<f32>, Vec<f32>)>,
        target: Option<json::buffer::Target>,
    ) -> json::Index<json::Accessor> {
        let view = self.view(root, buffer, data, target);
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
            bytes,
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
        buffer.uri = Some(format!("data:application/octet-stream;base64,{data}"));
    }
    json::serialize::to_string_pretty(&root).expect("a glTF document serializes")
}

/// Writes `recording` as `.glb` (binary) or `.gltf` (text, buffer embedded), by the extension.
pub fn save_gltf(
    path: &Path,
    recording: &Recording,
    mesh: &SkinnedMesh,
) -> Result<(), ExportError> {
    let text_form = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("gltf"));
    let bytes = if text_form {
        to_gltf_text(recording, mesh).into_bytes()
    } else {
        to_glb(recording, mesh)
    };
    crate::fsutil::write_atomic(path, &bytes).map_err(|source| ExportError::Io {
        path: path.to_owned(),
        source,
    })
}
