//! Sound: the song synthesized (a SoundFont through rustysynth, or a small built-in synth), played
//! through cpal, and the playback clock the engine follows so picture and sound cannot drift.
//! The same [`player::Player`] renders WAV offline ([`player::render_wav`]).
//!
//! A recording plays instead of the synth through [`backing`] (a ring a feeder fills).
//!
//! Touch [`synth`] for the sound, [`sequence`] for what the synth is fed, [`player`] for
//! transport on the audio side, [`output`] for devices, [`clock`] for how the position is read.

pub mod backing;
pub mod clock;
pub mod output;
pub mod player;
pub mod sequence;
pub mod synth;
