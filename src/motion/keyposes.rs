//! Where a motion's key poses are: at its kinematic beats (where the body's mean joint speed dips,
//! as viewers and the Beat Alignment Score see beats), or at a song's beats.
//!
//! Touch this to find key poses differently. The speed is smoothed by a Gaussian of
//! [`SMOOTHING_S`] (Bailando's 5 frames at 60 fps, in seconds so every frame rate smooths alike);
//! a dip centred on a frame counts at that frame (its two speed samples are equal, which a strict
//! local minimum would miss); of dips closer than [`MIN_GAP_S`] the slower one stays.

use glam::Vec3;

use crate::choreo::metrics::{gaussian_smooth, kinematic_speed};

/// Gaussian σ of the speed smoothing, seconds.
pub const SMOOTHING_S: f64 = 5.0 / 60.0;
/// Closest two kinematic beats may be, seconds.
pub const MIN_GAP_S: f64 = 0.2;

/// Frames of the kinematic beats of a motion (`frames × joints` world positions at `fps`).
pub fn kinematic_beats(positions: &[Vec3], joint_count: usize, fps: f64) -> Vec<usize> {
    let speed = gaussian_smooth(&kinematic_speed(positions, joint_count), SMOOTHING_S * fps);
    // Speed sample `i` spans frames `i` to `i + 1`. A dip is a sample below the next and not above
    // the one before (so a dip centred on a frame, whose two samples are equal, counts, at that
    // frame); the pose at frame `i` is the dip's.
    let dips = (1..speed.len().saturating_sub(1))
        .filter(|&i| speed[i] <= speed[i - 1] && speed[i] < speed[i + 1]);
    let mut beats: Vec<usize> = Vec::new();
    for i in dips {
        match beats.last() {
            Some(&last) if ((i - last) as f64) < MIN_GAP_S * fps => {
                if speed[i] < speed[last] {
                    *beats.last_mut().expect("a last beat") = i;
                }
            }
            _ => beats.push(i),
        }
    }
    beats
}

/// Each beat (seconds) that falls within a motion of `frames` frames at `fps`, with the frame
/// nearest it.
pub fn beat_frames(beats_s: &[f64], frames: usize, fps: f64) -> Vec<(usize, f64)> {
    beats_s
        .iter()
        .map(|&t| ((t * fps).round(), t))
        .filter(|(f, _)| *f >= 0.0 && (*f as usize) < frames)
        .map(|(f, t)| (f as usize, t))
        .collect()
}
