//! Tests of the handedness witnesses, and that no drag turns a body inside out.

use glam::Vec3;

use super::*;
use crate::model::builtin;
use crate::physics::spring::{SpringModel, SpringSettings, settle};

/// The determinant's sign of every witness, times its start sign: the frames' orientations.
fn orientations(witnesses: &[Witness], positions: &[Vec3]) -> Vec<f32> {
    witnesses
        .iter()
        .map(|w| w.orientation(positions).signum())
        .collect()
}

/// A small deterministic generator (xorshift) for the random drags.
fn next(state: &mut u64) -> f32 {
    *state ^= *state << 13;
    *state ^= *state >> 7;
    *state ^= *state << 17;
    (*state >> 40) as f32 / (1u64 << 24) as f32
}

/// The human's head (three children spanning space) has a triple and the flat pelvis none; the
/// rest pose breaks none.
#[test]
fn the_human_head_has_a_triple_and_the_flat_pelvis_none() {
    let model = builtin::load("human").unwrap();
    let s = &model.skeleton;
    let w = witnesses(s, s.rest_positions());
    let head = s.find("head").unwrap();
    let hips = s.find("hips").unwrap();
    assert!(w.iter().any(|w| w.joint == head));
    assert!(w.iter().all(|w| w.joint != hips));
    assert!(!any_broken(&w, s.rest_positions()));
}

/// Turning everything above the waist far round (a bend and a twist no limit allows) breaks no
/// witness: a rotation is not a reflection, however the chain bends.
#[test]
fn a_turned_upper_body_breaks_none() {
    let model = builtin::load("human").unwrap();
    let s = &model.skeleton;
    let w = witnesses(s, s.rest_positions());
    let waist = s.find("spine1").unwrap();
    let pivot = s.rest_positions()[waist.index()];
    let turn = glam::Quat::from_euler(glam::EulerRot::XYZ, 1.9, -0.7, 2.6);
    let below = |mut id: JointId| loop {
        if id == waist {
            return true;
        }
        match s.parent(id) {
            Some(p) => id = p,
            None => return false,
        }
    };
    let turned: Vec<Vec3> = s
        .ids()
        .map(|id| {
            let p = s.rest_positions()[id.index()];
            if below(id) {
                pivot + turn * (p - pivot)
            } else {
                p
            }
        })
        .collect();
    assert!(
        w.iter().any(|w| below(w.joint)),
        "the upper body has no witness"
    );
    assert!(!any_broken(&w, &turned));
}

/// The grounded human with `fixed` held, `joint` dragged to `target` by `hops`-hop springs for up
/// to 500 frames: how far it ends from the target, metres, and whether a frame turned over.
fn drag_grounded_human(hops: u8, fixed: &[&str], joint: &str, target: Vec3) -> (f32, bool) {
    use crate::physics::ground::{GroundSettings, ground_pose};
    let model = builtin::load("human").unwrap();
    let s = &model.skeleton;
    let mut pose = crate::pose::Pose::rest(s.len());
    ground_pose(s, &GroundSettings::default(), &mut pose);
    let settings = SpringSettings {
        hops,
        ..SpringSettings::default()
    };
    let mut m = SpringModel::new(s, &pose, settings);
    for f in fixed {
        m.set_fixed(s.find(f).unwrap(), true);
    }
    let joint = s.find(joint).unwrap();
    settle(&mut m, s, &[(joint, target)], 500);
    let off = m.positions()[joint.index()].distance(target);
    (off, m.turned_over())
}

/// `pose human --drag left_hand=0.2,0.9,0.2 --fix left_shoulder --fix hips --hops 1` reaches
/// its target, as it did before handedness was kept: bending the arm is no reflection.
#[test]
fn a_one_hop_hand_drag_reaches_its_target() {
    let (off_m, turned) = drag_grounded_human(
        1,
        &["left_shoulder", "hips"],
        "left_hand",
        Vec3::new(0.2, 0.9, 0.2),
    );
    assert!(off_m < 1e-3, "{:.1} mm short", off_m * 1e3);
    assert!(!turned);
}

/// `pose human --drag left_hand=0.3,0.9,0.15 --fix hips --hops 2`, a reach out and forward with
/// the arm bent, reaches its target too.
#[test]
fn a_two_hop_hand_drag_reaches_its_target() {
    let (off_m, turned) = drag_grounded_human(2, &["hips"], "left_hand", Vec3::new(0.3, 0.9, 0.15));
    assert!(off_m < 1e-3, "{:.1} mm short", off_m * 1e3);
    assert!(!turned);
}

/// A mirror image of the rest pose breaks the witnesses: they see what springs cannot.
#[test]
fn a_mirror_image_breaks_them() {
    let model = builtin::load("human").unwrap();
    let s = &model.skeleton;
    let w = witnesses(s, s.rest_positions());
    let mirrored: Vec<Vec3> = s
        .rest_positions()
        .iter()
        .map(|p| Vec3::new(-p.x, p.y, p.z))
        .collect();
    assert!(any_broken(&w, &mirrored));
}

/// The case: the left ankle dragged forward and up with the hips fixed and 2-hop springs
/// turned the pelvis round (left hip from x = +0.09 to −0.10, 145°); now the fixed hips' spread
/// stays within a quarter turn of where it started and no frame is turned over.
#[test]
fn a_two_hop_ankle_drag_keeps_the_fixed_pelvis_within_a_quarter_turn() {
    let model = builtin::load("human").unwrap();
    let s = &model.skeleton;
    let pose = crate::pose::Pose::rest(s.len());
    let settings = SpringSettings {
        hops: 2,
        ..SpringSettings::default()
    };
    let mut m = SpringModel::new(s, &pose, settings);
    let hips = s.find("hips").unwrap();
    m.set_fixed(hips, true);
    let ankle = s.find("left_ankle").unwrap();
    settle(&mut m, s, &[(ankle, Vec3::new(0.09, 0.3, 0.35))], 500);
    assert!(!m.turned_over());
    let pelvis = spread(s, s.rest_positions(), hips).unwrap();
    let (now, then) = (
        normal(m.positions(), pelvis),
        normal(s.rest_positions(), pelvis),
    );
    assert!(now.dot(then) > 0.0, "pelvis normal {now} from {then}");
}

/// Random drags (a random joint to a random point within a body height, sometimes with a random
/// joint fixed) on every model at every hop count never change the orientation of any joint's
/// frame, checked after every frame.
#[test]
fn random_drags_never_turn_a_frame_over() {
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    for name in builtin::names() {
        let model = builtin::load(name).unwrap();
        let s = &model.skeleton;
        let pose = crate::pose::Pose::rest(s.len());
        let rest = s.rest_positions();
        let (lo, hi) = rest
            .iter()
            .fold((rest[0], rest[0]), |(lo, hi), p| (lo.min(*p), hi.max(*p)));
        let size = (hi - lo).length();
        for hops in 1..=3u8 {
            let settings = SpringSettings {
                hops,
                ..SpringSettings::default()
            };
            for trial in 0..4 {
                let mut m = SpringModel::new(s, &pose, settings);
                let start = orientations(m.handedness(), m.positions());
                let joint = JointId((next(&mut state) * s.len() as f32) as u16 % s.len() as u16);
                if trial % 2 == 1 {
                    let f = JointId((next(&mut state) * s.len() as f32) as u16 % s.len() as u16);
                    if f != joint {
                        m.set_fixed(f, true);
                    }
                }
                let offset = Vec3::new(
                    next(&mut state) - 0.5,
                    next(&mut state) - 0.5,
                    next(&mut state) - 0.5,
                ) * size;
                let target = rest[joint.index()] + offset;
                for frame in 0..80 {
                    m.drag(s, joint, target);
                    let now = orientations(m.handedness(), m.positions());
                    assert_eq!(
                        now,
                        start,
                        "{name}, {hops} hops, trial {trial}: dragging {} turned a frame over \
                         at frame {frame}",
                        s.joint(joint).name
                    );
                }
            }
        }
    }
}
