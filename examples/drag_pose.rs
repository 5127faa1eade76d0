//! Posing by dragging (paper §4.1): fix the hips and the shoulder, drag the left hand 15 cm forward with the
//! spring model, read the result back as rotations, and store it as a posture.
//!
//! Run with `cargo run --example drag_pose`.

use glam::Vec3;
use pirouette::model::builtin;
use pirouette::physics::spring::{SpringModel, SpringSettings, settle};
use pirouette::pose::{Pose, Posture};

fn main() {
    let model = builtin::load("human").expect("the human is built in");
    let skeleton = &model.skeleton;
    let (shoulder, hand) = (
        skeleton.find("left_shoulder").unwrap(),
        skeleton.find("left_hand").unwrap(),
    );
    let mut springs = SpringModel::new(
        skeleton,
        &Pose::rest(skeleton.len()),
        SpringSettings::default(),
    );
    springs.set_fixed(shoulder, true);
    springs.set_fixed(skeleton.root(), true);
    let target = skeleton.rest_positions()[hand.index()] + Vec3::new(0.0, 0.05, 0.15);
    // As if the mouse rested on the target: frames until the body settles.
    let (frames, report) = settle(&mut springs, skeleton, &[(hand, target)], 500);
    println!(
        "settled in {frames} frames; hand {:.1} mm from the target; largest stretch {:.2} %",
        springs.positions()[hand.index()].distance(target) * 1000.0,
        report.max_elongation * 100.0
    );
    let pose = springs.to_pose(skeleton);
    let posture = Posture::from_pose("reach_forward", &pose, 1e-3);
    println!(
        "posture `{}` moves {:?}",
        posture.name,
        posture.joint_names(skeleton)
    );
}
