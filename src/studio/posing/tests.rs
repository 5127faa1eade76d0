//! Unit tests of the pose editor: drags, fixed joints, undo, and the drag plane.

use super::*;
use crate::model::builtin;

/// A dragged hand reaches its target with the root held, and undo/redo restore either pose.
#[test]
fn a_dragged_hand_follows_and_undo_restores_the_pose() {
    let model = builtin::load("human").unwrap();
    let sk = &model.skeleton;
    let hand = sk.find("left_hand").unwrap();
    let mut editor = PoseEditor::new(sk);
    let before = editor.pose.clone();
    let start = editor.world(sk).positions[hand.index()];
    let target = start + Vec3::new(0.0, 0.1, 0.15);
    editor.begin_drag(sk, hand);
    for _ in 0..200 {
        editor.drag_to(sk, target);
    }
    editor.end_drag();
    let positions = editor.world(sk).positions;
    assert!(
        positions[hand.index()].distance(target) < 0.02,
        "hand {} m from the target",
        positions[hand.index()].distance(target)
    );
    // The fixed root stayed.
    assert!(positions[0].distance(sk.rest_positions()[0]) < 1e-3);
    assert!(editor.undo());
    assert_eq!(editor.pose, before);
    assert!(editor.redo());
    assert!(editor.world(sk).positions[hand.index()].distance(target) < 0.02);
}

/// A fixed elbow stays within 1 cm while the hand below it is dragged.
#[test]
fn a_fixed_joint_stays_put_while_another_is_dragged() {
    let model = builtin::load("human").unwrap();
    let sk = &model.skeleton;
    let (hand, elbow) = (
        sk.find("left_hand").unwrap(),
        sk.find("left_elbow").unwrap(),
    );
    let mut editor = PoseEditor::new(sk);
    editor.toggle_fixed(elbow);
    assert!(editor.is_fixed(elbow));
    let elbow_at = editor.world(sk).positions[elbow.index()];
    let target = editor.world(sk).positions[hand.index()] + Vec3::new(0.0, 0.12, 0.1);
    editor.begin_drag(sk, hand);
    for _ in 0..100 {
        editor.drag_to(sk, target);
    }
    let moved = editor.world(sk).positions[elbow.index()].distance(elbow_at);
    assert!(moved < 0.01, "the fixed elbow moved {moved} m");
}

/// A straight hanging arm pulled up and out follows (the drag falls back to springs along the bones).
#[test]
fn a_hanging_arm_is_raised_sideways() {
    let model = builtin::load("human").unwrap();
    let sk = &model.skeleton;
    let wrist = sk.find("left_wrist").unwrap();
    let mut editor = PoseEditor::new(sk);
    let target = editor.world(sk).positions[wrist.index()] + Vec3::new(0.3, 0.4, 0.0);
    editor.begin_drag(sk, wrist);
    for _ in 0..200 {
        editor.drag_to(sk, target);
    }
    let at = editor.world(sk).positions[wrist.index()];
    assert!(
        at.distance(target) < 0.05,
        "wrist {} m from the target",
        at.distance(target)
    );
}

/// A ray meets a plane facing it at the right point, and misses one it runs along.
#[test]
fn ray_meets_plane() {
    let hit = ray_plane(Vec3::new(0.0, 0.0, 5.0), -Vec3::Z, Vec3::ZERO, Vec3::Z).unwrap();
    assert!(hit.distance(Vec3::ZERO) < 1e-6);
    assert!(ray_plane(Vec3::ZERO, Vec3::X, Vec3::Z, Vec3::Z).is_none());
}
