//! The spring model over the longest drag the README vouches for: half a million frames of the
//! benchmark's hand circle, followed every frame.
//!
//! Touch this when the spring model's relaxation, its pull towards the start or its limit
//! projection change. It runs only in an optimised build, where it takes seconds (unoptimised it
//! takes minutes): `cargo test --release --test long_drag`. In a debug `cargo test` the file holds
//! no test.
#![cfg(not(debug_assertions))]

use glam::Vec3;

use pirouette::model::builtin;
use pirouette::physics::spring::{SpringModel, SpringSettings, settle};
use pirouette::pose::Pose;

/// Frames the drag is held for: a little more than a whole `cargo bench` run holds the same drag.
const FRAMES: u32 = 520_000;

/// How far the hand may be from its target after any frame, metres: a frame's own step is 1 mm.
const FOLLOWED_M: f32 = 2e-3;

/// The benchmark's drag with limits on (the human's hips fixed, its left hand round a 2 cm circle
/// just in front of it, 1 mm a frame) held for 520 000 frames: after every frame the hand is
/// within 2 mm of its target, within the frame's `N + 1` rounds.
#[test]
fn a_half_million_frame_drag_stays_followed() {
    let model = builtin::load("human").unwrap();
    let s = &model.skeleton;
    let hand = s.find("left_hand").unwrap();
    let centre = s.rest_positions()[hand.index()] + Vec3::new(-0.05, 0.0, 0.05);
    let settings = SpringSettings::default();
    let mut springs = SpringModel::new(s, &Pose::rest(s.len()), settings);
    springs.set_fixed(s.find("hips").unwrap(), true);
    settle(
        &mut springs,
        s,
        &[(hand, centre + Vec3::new(0.02, 0.0, 0.0))],
        500,
    );
    let mut angle = 0.0f32;
    let mut worst_m = 0.0f32;
    for frame in 0..FRAMES {
        angle += 0.05;
        let target = centre + 0.02 * Vec3::new(angle.cos(), angle.sin(), 0.0);
        let report = springs.drag(s, hand, target);
        let off = springs.positions()[hand.index()].distance(target);
        assert!(
            off < FOLLOWED_M && report.rounds <= settings.elongation_rounds + 1,
            "frame {frame}: the hand {off:.4} m off its target after {} rounds",
            report.rounds
        );
        worst_m = worst_m.max(off);
    }
    println!("{FRAMES} frames followed, the hand at most {worst_m:.2e} m off its target");
}
