//! Tests of poses and postures: extent, layering and mirroring.

use super::*;
use crate::model::builtin;

/// Extent scales every rotation vector of a posture linearly (0.5 half, 2 double).
#[test]
fn extent_scales_rotations() {
    let model = builtin::load("human").unwrap();
    let s = &model.skeleton;
    let p = model.pool.get("raise_arms").unwrap();
    let half = p.to_pose(s, 0.5);
    let double = p.to_pose(s, 2.0);
    for &(id, r) in &p.rotations {
        assert!((half.rotations[id.index()] - 0.5 * r).length() < 1e-6);
        // Doubling 2.6 rad would pass a half turn: the angle saturates, the axis stays.
        let expect = (2.0 * r).clamp_length_max(pool::MAX_JOINT_ANGLE_RAD);
        assert!((double.rotations[id.index()] - expect).length() < 1e-6);
    }
    let bow = model.pool.get("bow").unwrap();
    for &(id, r) in &bow.rotations {
        assert!((bow.to_pose(s, 2.0).rotations[id.index()] - 2.0 * r).length() < 1e-6);
    }
    assert_eq!(p.to_pose(s, 0.0), Pose::rest(s.len()));
}

/// Layering composes per joint: disjoint postures add up, and layering onto the same joint
/// composes the rotations (top layer applied after the one below).
#[test]
fn layers_combine() {
    let model = builtin::load("human").unwrap();
    let s = &model.skeleton;
    let mix = model
        .pool
        .mix(
            s,
            &[
                Layer {
                    posture: "raise_arms".into(),
                    extent: 0.5,
                },
                Layer {
                    posture: "bend_knees".into(),
                    extent: 1.0,
                },
            ],
        )
        .unwrap();
    let shoulder = s.find("left_shoulder").unwrap().index();
    let knee = s.find("left_knee").unwrap().index();
    assert!((mix.rotations[shoulder] - Vec3::new(0.0, 0.0, 1.3)).length() < 1e-6);
    assert!((mix.rotations[knee] - Vec3::new(1.2, 0.0, 0.0)).length() < 1e-6);
    let same = model
        .pool
        .mix(
            s,
            &[
                Layer {
                    posture: "arms_out".into(),
                    extent: 1.0,
                },
                Layer {
                    posture: "arms_forward".into(),
                    extent: 1.0,
                },
            ],
        )
        .unwrap();
    let expect = Quat::from_scaled_axis(Vec3::new(-1.5, 0.0, 0.0))
        * Quat::from_scaled_axis(Vec3::new(0.0, 0.0, 1.5));
    assert!(angle_between(same.rotations[shoulder], rotation_vector(expect)) < 1e-5);
    let err = model
        .pool
        .mix(
            s,
            &[Layer {
                posture: "raise_armz".into(),
                extent: 1.0,
            }],
        )
        .unwrap_err();
    assert_eq!(err.suggestion.as_deref(), Some("raise_arms"));
}

/// Mirroring raise_right_arm gives raise_left_arm, positions reflected across x = 0, and mirroring
/// twice gives the posture back.
#[test]
fn mirror_swaps_sides() {
    let model = builtin::load("human").unwrap();
    let s = &model.skeleton;
    let right = model.pool.get("raise_right_arm").unwrap();
    let left = model.pool.get("raise_left_arm").unwrap();
    let mirrored = right.mirrored(s, "m");
    assert_eq!(mirrored.rotations, left.rotations);
    let pose = right.to_pose(s, 1.0);
    let pm = pose.mirrored(s).positions(s);
    let p = pose.positions(s);
    for id in s.ids() {
        let twin = mirror_joint(s, id).index();
        let reflected = p[id.index()] * Vec3::new(-1.0, 1.0, 1.0);
        assert!(pm[twin].distance(reflected) < 1e-3, "{}", s.joint(id).name);
    }
    assert_eq!(mirrored.mirrored(s, "again").rotations, right.rotations);
}

/// Side names swap in every common rig convention.
#[test]
fn mirror_names() {
    assert_eq!(mirror_name("left_elbow").as_deref(), Some("right_elbow"));
    assert_eq!(
        mirror_name("mixamorig:RightArm").as_deref(),
        Some("mixamorig:LeftArm")
    );
    assert_eq!(mirror_name("upper_arm.L").as_deref(), Some("upper_arm.R"));
    assert_eq!(mirror_name("l_foot").as_deref(), Some("r_foot"));
    assert_eq!(mirror_name("thigh_R").as_deref(), Some("thigh_L"));
    assert_eq!(mirror_name("spine"), None);
}
