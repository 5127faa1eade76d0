//! The skinned triangle mesh a model may carry (an imported glTF character's own body), in the bind
//! pose: what glTF export writes and what the renderer can draw.
//!
//! Touch this when a mesh needs a new vertex attribute. It lives with the model, below both the
//! renderer (which builds the procedural body as one, see `render::mesh`) and export.

/// A skinned triangle mesh in the bind (rest) pose, ready for export or the GPU.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SkinnedMesh {
    /// Vertex positions, metres, world rest pose.
    pub positions: Vec<[f32; 3]>,
    /// Unit vertex normals.
    pub normals: Vec<[f32; 3]>,
    /// Up to four joints (indices) per vertex.
    pub joints: Vec<[u16; 4]>,
    /// Their weights, summing to 1.
    pub weights: Vec<[f32; 4]>,
    /// Triangles, counter-clockwise seen from outside.
    pub indices: Vec<u32>,
}
