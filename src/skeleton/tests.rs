//! Tests of skeletons: validation and parents-first ordering, forward kinematics, and the human's
//! rig as its model file promises.

use super::*;
use crate::model::builtin;
use crate::pose::Pose;

fn chain() -> Vec<Joint> {
    vec![
        Joint::new("root", None, Vec3::new(0.0, 1.0, 0.0)),
        Joint::new("a", Some("root"), Vec3::new(0.0, 0.5, 0.0)),
        Joint::new("b", Some("a"), Vec3::new(0.5, 0.0, 0.0)),
    ]
}

/// Joints listed children-first are reordered parents-first, subtrees contiguous.
#[test]
fn orders_parents_first() {
    let mut joints = chain();
    joints.reverse();
    joints.push(Joint::new("c", Some("root"), Vec3::X));
    let s = Skeleton::new("t", joints).unwrap();
    let names: Vec<&str> = s.joints().iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, ["root", "a", "b", "c"]);
    for id in s.ids().skip(1) {
        assert!(s.parent(id).unwrap() < id);
    }
    assert_eq!(
        s.hops_between(s.find("b").unwrap(), s.find("c").unwrap()),
        3
    );
}

/// FK composes rotations down the tree: turning `a` by 90° about Z swings `b` around it.
#[test]
fn forward_kinematics_composes_rotations() {
    let s = Skeleton::new("t", chain()).unwrap();
    let mut pose = Pose::rest(3);
    pose.rotations[1] = Vec3::new(0.0, 0.0, std::f32::consts::FRAC_PI_2);
    pose.root_translation = Vec3::new(1.0, 0.0, 0.0);
    let p = pose.positions(&s);
    assert!((p[1] - Vec3::new(1.0, 1.5, 0.0)).length() < 1e-6);
    assert!(
        (p[2] - Vec3::new(1.0, 2.0, 0.0)).length() < 1e-6,
        "{}",
        p[2]
    );
}

/// Each kind of broken skeleton is rejected with the right error.
#[test]
fn rejects_broken_skeletons() {
    let mut dup = chain();
    dup[2].name = "a".into();
    assert!(matches!(
        Skeleton::new("t", dup),
        Err(SkeletonError::DuplicateName { .. })
    ));
    let mut orphan = chain();
    orphan[2].parent = Some("nope".into());
    assert!(matches!(
        Skeleton::new("t", orphan),
        Err(SkeletonError::UnknownParent { .. })
    ));
    let mut cycle = chain();
    cycle[1].parent = Some("b".into());
    assert!(matches!(
        Skeleton::new("t", cycle),
        Err(SkeletonError::Cycle { .. })
    ));
    let mut nan = chain();
    nan[1].rest_offset.y = f32::NAN;
    assert!(matches!(
        Skeleton::new("t", nan),
        Err(SkeletonError::NonFinite { .. })
    ));
    let mut two_roots = chain();
    two_roots[2].parent = None;
    assert!(matches!(
        Skeleton::new("t", two_roots),
        Err(SkeletonError::SeveralRoots { .. })
    ));
    assert!(matches!(
        Skeleton::new("t", vec![]),
        Err(SkeletonError::Empty)
    ));
}

/// Forward kinematics (run level by level) gives exactly what walking the joints in index order,
/// each from its parent, gives: parents are always placed before their children.
#[test]
fn forward_kinematics_equals_a_walk_from_each_parent() {
    let model = builtin::load("human").unwrap();
    let s = &model.skeleton;
    let mut pose = model.pool.get("jump_ready").unwrap().to_pose(s, 1.2);
    pose.root_translation = Vec3::new(0.1, -0.2, 0.3);
    let got = pose.positions(s);
    let mut positions = vec![Vec3::ZERO; s.len()];
    let mut world = vec![Quat::IDENTITY; s.len()];
    for id in s.ids() {
        let i = id.index();
        let local = Quat::from_scaled_axis(pose.rotations[i]);
        match s.parent(id) {
            Some(p) => {
                let p = p.index();
                positions[i] = positions[p] + world[p] * s.joint(id).rest_offset;
                world[i] = world[p] * local;
            }
            None => {
                positions[i] = s.joint(id).rest_offset + pose.root_translation;
                world[i] = local;
            }
        }
    }
    assert_eq!(got, positions);
}

/// The human has 39 joints with a rigger's names, and its knees and elbows are hinges.
#[test]
fn human_is_rigged_as_promised() {
    let model = builtin::load("human").unwrap();
    let s = &model.skeleton;
    assert_eq!(s.len(), 39);
    for name in [
        "hips",
        "spine",
        "neck",
        "head",
        "left_shoulder",
        "right_elbow",
        "left_wrist",
        "right_hand",
        "left_fingers",
        "right_hip",
        "left_knee",
        "right_ankle",
        "left_toe",
    ] {
        assert!(s.find(name).is_some(), "{name}");
    }
    for name in ["left_knee", "right_knee", "left_elbow", "right_elbow"] {
        assert!(
            s.joint(s.find(name).unwrap())
                .limit
                .unwrap()
                .hinge
                .is_some(),
            "{name}"
        );
    }
    let lowest = s
        .rest_positions()
        .iter()
        .map(|p| p.y)
        .fold(f32::INFINITY, f32::min);
    assert!(lowest.abs() < 1e-6);
    assert!(model.pool.len() >= 12);
}
