//! Pirouette turns music into dance.
//!
//! A MIDI file (or a keyboard played live) drives an articulated character through postures taken
//! from a posture pool, and a per-joint elastic model makes every transition smooth and physical.
//! The crate follows the flow of the design, one module per stage:
//!
//! * [`skeleton`] — topology, rest pose, joint limits, the built-in model pool, forward kinematics.
//! * [`pose`] — poses as local rotation vectors, posture pools (extent, layering, mirroring, files).
//! * [`physics`] — the massless spring model for drag posing, the elastic joint integrator, wind.
//! * [`midi`] — MIDI files read into an owned, tempo-resolved [`midi::Score`].
//! * [`recording`] — audio files (WAV, FLAC, OGG Vorbis, MP3) decoded and their beats, meter and
//!   onsets tracked.
//! * [`choreo`] — mapping rules, the auto-choreographer and scheduler, the keyframe timeline.
//! * [`export`] — the dance taken elsewhere (BVH, joint positions, video).
//! * [`render`] — wgpu bodies, camera and offscreen frames.
//!
//! Conventions, fixed once for the whole crate: right-handed coordinates, **Y up**, characters face
//! **+Z** (their left is +X), lengths in **metres**, angles in **radians**, time in **seconds**.
//!
//! ```
//! use pirouette::physics::elastic::{ElasticModel, JointDynamics};
//! use pirouette::pose::Pose;
//! use pirouette::model::builtin;
//!
//! let model = builtin::load("human").unwrap();
//! let skeleton = &model.skeleton;
//! // The target: the pool's "raise_arms" posture at full extent.
//! let target = model.pool.get("raise_arms").unwrap().to_pose(skeleton, 1.0);
//! let mut elastic = ElasticModel::new(skeleton.len(), JointDynamics::default());
//! for _ in 0..2000 {
//!     elastic.step(1e-3, &target.rotations, None);
//! }
//! // After two seconds the dancer has settled into the posture.
//! let pose = elastic.pose(skeleton);
//! assert!(pose.max_angle_to(&target) < 1e-3);
//! ```

pub mod audio;
pub mod choreo;
pub mod engine;
pub mod export;
pub mod fsutil;
pub mod midi;
pub mod model;
pub mod physics;
pub mod pose;
pub mod recording;
pub mod render;
pub mod skeleton;
pub mod studio;
