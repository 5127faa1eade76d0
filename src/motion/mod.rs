//! Motion taken in: a BVH or VMD file read onto one of our models ([`clip`]), its key poses found
//! at its kinematic beats or at a song's beats ([`keyposes`]), near-duplicates merged and named
//! after the joints that move most ([`cluster`]), and the result added to the user's pool or
//! laid out as a dance on the song's beats ([`import`]).
//!
//! Touch this to change how motions become postures. Retargeting goes by joint names, through
//! the rigs the glTF import knows ([`crate::mmd::rig::human_joint`]): a BVH's joints onto the
//! model's, a VMD's MMD bones onto the model through MMD's standard rig on that model (the rig the
//! VMD export writes for, so a dance exported and imported comes back as it was).

pub mod clip;
pub mod cluster;
pub mod import;
pub mod keyposes;

pub use clip::{Clip, MotionError};

#[cfg(test)]
mod tests;
