//! Export: taking a dance elsewhere (BVH and joint positions; later video and glTF).
