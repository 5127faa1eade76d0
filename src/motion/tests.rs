use glam::Vec3;

use super::cluster::{cluster, name};
use super::import::face_forward;
use super::keyposes::{beat_frames, kinematic_beats};
use crate::model::builtin;
use crate::pose::Pose;

/// Poses within the merge angle join one cluster whose medoid is its most central member; a pose
/// beyond it starts another.
#[test]
fn near_duplicates_merge() {
    let n = 3;
    let pose = |x: f32| Pose {
        root_translation: Vec3::ZERO,
        rotations: vec![Vec3::new(x, 0.0, 0.0); n],
    };
    let poses = [pose(0.0), pose(0.04), pose(0.08), pose(1.0)];
    let clusters = cluster(&poses, 0.1);
    assert_eq!(clusters.len(), 2);
    assert_eq!(clusters[0].members, vec![0, 1, 2]);
    assert_eq!(clusters[0].medoid, 1);
    assert_eq!(clusters[1].members, vec![3]);
}

/// Names come from the two joints turned most, and never take a name already used.
#[test]
fn names_follow_the_joints_that_move_most() {
    let human = builtin::load("human").unwrap();
    let s = &human.skeleton;
    let mut pose = Pose::rest(s.len());
    pose.rotations[s.find("left_knee").unwrap().index()] = Vec3::new(1.0, 0.0, 0.0);
    pose.rotations[s.find("spine").unwrap().index()] = Vec3::new(0.3, 0.0, 0.0);
    pose.rotations[s.find("head").unwrap().index()] = Vec3::new(0.1, 0.0, 0.0);
    assert_eq!(name("jig", &pose, s, |_| false), "jig_left_knee_spine");
    assert_eq!(
        name("jig", &pose, s, |n| n == "jig_left_knee_spine"),
        "jig_left_knee_spine_2"
    );
    assert_eq!(name("jig", &Pose::rest(s.len()), s, |_| false), "jig_rest");
}

/// Facing forward takes out the hips' turn about the vertical and keeps their tilt.
#[test]
fn face_forward_keeps_the_tilt() {
    let human = builtin::load("human").unwrap();
    let s = &human.skeleton;
    let mut pose = Pose::rest(s.len());
    let tilt = glam::Quat::from_rotation_x(0.3);
    pose.rotations[0] = (glam::Quat::from_rotation_y(1.2) * tilt).to_scaled_axis();
    let forward = face_forward(&pose, s);
    assert!(
        forward.rotations[0].abs_diff_eq(tilt.to_scaled_axis(), 1e-5),
        "{}",
        forward.rotations[0]
    );
}

/// Beats map to their nearest frames, those outside the motion left out; a joint whose speed
/// `1 − cos 2πt` dips at 1 s and 2 s has kinematic beats there.
#[test]
fn key_pose_frames() {
    assert_eq!(
        beat_frames(&[0.0, 0.51, 1.0, 9.0], 31, 30.0),
        vec![(0, 0.0), (15, 0.51), (30, 1.0)]
    );
    let fps = 30.0;
    let tau = std::f64::consts::TAU;
    let positions: Vec<Vec3> = (0..=90)
        .map(|f| {
            let t = f as f64 / fps;
            Vec3::new((t - (tau * t).sin() / tau) as f32, 0.0, 0.0)
        })
        .collect();
    let beats = kinematic_beats(&positions, 1, fps);
    assert_eq!(beats.len(), 2, "{beats:?}");
    assert!(
        beats[0].abs_diff(30) <= 1 && beats[1].abs_diff(60) <= 1,
        "{beats:?}"
    );
}
