//! Pirouette turns music into dance.
//!
//! A MIDI file (or a keyboard played live) drives an articulated character through postures taken
//! from a posture pool, and a per-joint elastic model makes every transition smooth and physical.
//! The crate follows the flow of the design (`docs/design.md`), one module per stage, from the
//! bottom layer up:
//!
//! * [`skeleton`] — joint trees: topology, rest pose, joint limits, forward kinematics.
//! * [`pose`] — poses as local rotation vectors; postures and pools (extent, layering, mirroring).
//! * [`physics`] — the spring model for drag posing, the elastic joint integrator, wind,
//!   grounding, and the [`physics::Body`] that steps them for one dancer.
//! * [`model`] — models: a skeleton with its posture pool and elastic defaults; model files, the
//!   built-in model pool, the user's own pools, glTF character import, [`model::SkinnedMesh`].
//! * [`midi`] — MIDI files read into an owned, tempo-resolved [`midi::Score`] and its analysis;
//!   key maps, live input and MIDI out.
//! * [`recording`] — audio files (WAV, FLAC, OGG Vorbis, MP3) decoded, and their beats, meter,
//!   onsets, energy, sections and drum hits tracked.
//! * [`audio`] — the synthesizer, the song player, the audio output and the playback clock.
//! * [`choreo`] — mapping rules, the auto-choreographer and scheduler, the keyframe timeline, the
//!   performer that plays it, live takes, and the metrics that judge a dance.
//! * [`engine`] — the real-time thread that performs a dance on the audio clock (the only module
//!   that knows about threads).
//! * [`render`] — wgpu bodies, camera and picking, offscreen and texture targets.
//! * [`export`] — the dance taken elsewhere: BVH (and its reader), joint positions as JSON, glTF,
//!   video.
//! * [`mmd`] — MikuMikuDance's bones, VMD motions and PMX models.
//! * [`motion`] — BVH and VMD motions taken in as postures and dances.
//! * [`studio`] — the eframe window: the session, the pose editor, the viewport and the panels.
//! * [`fsutil`] — atomic saves, line and column of an offset, "did you mean" suggestions.
//!
//! The `pirouette` binary (`src/main.rs`, `src/cli/`) parses the command line and calls these.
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
pub mod mmd;
pub mod model;
pub mod motion;
pub mod physics;
pub mod pose;
pub mod recording;
pub mod render;
pub mod skeleton;
pub mod studio;
