//! MikuMikuDance interop: MMD's frame and unit, its standard bone names (Shift-JIS), the VMD
//! motion format (read and write), PMX models' bones (read), VMD's Bézier interpolation curves,
//! the rig a motion is written for, keyframe reduction, and the replay of a VMD on a rig (with
//! MMD's leg IK where a motion leaves it on).
//!
//! Touch this when MMD files are read or written differently. What the rest of the crate uses:
//! [`rig::Rig`] (which MMD bone follows which of our joints, and each bone's rest), [`vmd::Vmd`]
//! (a motion as a file holds it), [`reduce`] (dense tracks → keys with fitted curves) and
//! [`replay`] (keys → pose of every bone at every frame, as MMD plays them). `export::vmd`
//! writes a dance with these; `motion` reads VMD motions into postures.
//!
//! Conventions, fixed once: MMD is **left-handed, Y up**, a character faces **−Z** and its left is
//! **+X**; we are right-handed, Y up, facing +Z with the left at +X, so a point maps as
//! `(x, y, z) ↦ (x, y, −z)` and a rotation quaternion as `(x, y, z, w) ↦ (−x, −y, z, w)`
//! ([`frame`]). One MMD unit is 8 cm ([`frame::METRES_PER_UNIT`]); MMD counts time in frames of
//! 1/30 s ([`frame::FPS`]). A bone's rotation in a VMD is relative to its rest, in its parent's
//! frame, and its translation is added to its rest offset before the parent's rotation — the same
//! forward kinematics as ours.

pub mod bezier;
pub mod bones;
pub mod frame;
pub mod ik;
pub mod names;
pub mod pmx;
pub mod reduce;
pub mod replay;
pub mod rig;
pub mod vmd;

#[cfg(test)]
mod tests;
