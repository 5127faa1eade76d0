//! Tests of the handedness witnesses, and that no drag turns a body inside out.

use glam::Vec3;

use super::*;
use crate::model::builtin;
use crate::physics::spring::{SpringModel, SpringSettings, settle};

/// The determinant of every joint with three children spanning space, and the sign of the dot
/// product of every spread's normal with its nearest spread ancestor's (seen along the chain),
/// where the chain's twist limits keep it under a quarter turn: the frames' orientations.
fn orientations(witnesses: &[Witness], positions: &[Vec3]) -> Vec<f32> {
    witnesses
        .iter()
        .map(|w| match *w {
            Witness::Triple {
                joint, children, ..
            } => {
                let p = positions[joint.index()];
                let [a, b, c] = children.map(|c| positions[c.index()] - p);
                a.dot(b.cross(c)).signum()
            }
            Witness::Twist {
                upper,
                lower,
                start_rad,
                ..
            } => {
                twist_angle(positions, upper, lower).map_or(0.0, |a| (a - start_rad).cos().signum())
            }
        })
        .collect()
}

/// A small deterministic generator (xorshift) for the random drags.
fn next(state: &mut u64) -> f32 {
    *state ^= *state << 13;
    *state ^= *state >> 7;
    *state ^= *state << 17;
    (*state >> 40) as f32 / (1u64 << 24) as f32
}

/// The human's pelvis (a flat spread, no triple) and chest get a twist witness, and the head
/// (three children spanning space) a triple.
#[test]
fn the_human_has_witnesses_for_pelvis_chest_and_head() {
    let model = builtin::load("human").unwrap();
    let s = &model.skeleton;
    let w = witnesses(s, s.rest_positions(), true);
    let hips = s.find("hips").unwrap();
    let spine2 = s.find("spine2").unwrap();
    let head = s.find("head").unwrap();
    assert!(
        w.iter()
            .any(|w| matches!(w, Witness::Twist { upper, lower, .. }
        if upper[0] == hips && lower[0] == spine2))
    );
    assert!(
        w.iter()
            .any(|w| matches!(w, Witness::Triple { joint, .. } if *joint == head))
    );
    assert!(!any_broken(&w, s.rest_positions()));
}

/// A mirror image of the rest pose breaks the witnesses: they see what springs cannot.
#[test]
fn a_mirror_image_breaks_them() {
    let model = builtin::load("human").unwrap();
    let s = &model.skeleton;
    let w = witnesses(s, s.rest_positions(), true);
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
