//! A drag's answer as a rigid pose: what `pose --drag … --save` stores must give back what it
//! shows. Springs keep distances only approximately and a joint's rotation read off its
//! children's positions is one fit to all of them, so forward kinematics of the read-back
//! rotations strays from the spring model's positions (by centimetres at the fingers). Touch
//! this to change how a settled drag is turned into rotations.

use glam::{Quat, Vec3};

use super::{DragReport, SpringModel, settle};
use crate::pose::Pose;
use crate::skeleton::limits::rotation_vector;
use crate::skeleton::{JointId, Skeleton};

/// Passes of cyclic coordinate descent over a dragged joint's chain, at most.
const POLISH_PASSES: usize = 64;

/// Solves a drag as [`settle`] does, then makes the result rigid. Each round starts the spring
/// model again from the rigid pose (the read-back rotations), with the targets and the fixed
/// joints (where they began) pinned, until forward kinematics puts every joint within
/// `tolerance_m` of the spring model's positions, or after `rounds` rounds. Then each fixed
/// joint is brought back where it began and each target's joint onto its target, by turning
/// the joints of its chain up to the nearest fixed ancestor (or the root) within their limits. Returns the frames run in all, the last report
/// and the pose: its forward kinematics is the answer.
pub fn settle_rigid(
    model: &mut SpringModel,
    skeleton: &Skeleton,
    pins: &[(JointId, Vec3)],
    max_frames: u32,
    tolerance_m: f32,
    rounds: u32,
) -> (u32, DragReport, Pose) {
    let fixed: Vec<JointId> = skeleton.ids().filter(|&id| model.is_fixed(id)).collect();
    let mut all_pins: Vec<(JointId, Vec3)> = pins.to_vec();
    all_pins.extend(fixed.iter().map(|&id| (id, model.start[id.index()])));
    let (mut frames, mut report) = settle(model, skeleton, pins, max_frames);
    let mut pose = model.to_pose(skeleton);
    for _ in 0..rounds {
        let rigid = pose.positions(skeleton);
        let off = rigid
            .iter()
            .zip(model.positions())
            .map(|(a, b)| a.distance(*b))
            .fold(0.0f32, f32::max);
        if off <= tolerance_m {
            break;
        }
        *model = SpringModel::new(skeleton, &pose, model.settings);
        let (more, last) = settle(model, skeleton, &all_pins, max_frames);
        frames += more;
        report = last;
        pose = model.to_pose(skeleton);
    }
    // The fixed joints first, then the targets: a target's chain ends at a fixed joint, so
    // turning it moves no fixed joint again.
    for &(joint, target) in all_pins[pins.len()..].iter().chain(pins) {
        polish(
            skeleton,
            &mut pose,
            joint,
            target,
            &fixed,
            model.settings.limits,
        );
    }
    (frames, report, pose)
}

/// Cyclic coordinate descent: turns each joint from `end`'s parent up to the nearest fixed
/// ancestor (or below the root) so that `end` points at `target` from it, within the joint's
/// limits, until `end` is within a hundredth of a millimetre of it or nothing gets closer; a
/// chain that ends at a root not fixed then moves the body by what is left.
fn polish(
    skeleton: &Skeleton,
    pose: &mut Pose,
    end: JointId,
    target: Vec3,
    fixed: &[JointId],
    limits: bool,
) {
    // A fixed joint with one child turns its bone (a fixed shoulder swings the arm); one with
    // several, and the root, would turn the rest of the body round with it, so they stay.
    let mut chain = Vec::new();
    let mut free_root = false;
    let mut at = skeleton.parent(end);
    while let Some(j) = at {
        if fixed.contains(&j) {
            if skeleton.children(j).len() == 1 {
                chain.push(j);
            }
            break;
        }
        if j == skeleton.root() {
            free_root = true;
            break;
        }
        chain.push(j);
        at = skeleton.parent(j);
    }
    let n = skeleton.len();
    let (mut positions, mut world) = (vec![Vec3::ZERO; n], vec![Quat::IDENTITY; n]);
    pose.forward_kinematics(skeleton, &mut positions, &mut world);
    let mut miss = positions[end.index()].distance(target);
    for _ in 0..POLISH_PASSES {
        if miss < 1e-5 {
            break;
        }
        let before = miss;
        for &j in &chain {
            let from = positions[end.index()] - positions[j.index()];
            let to = target - positions[j.index()];
            let (Some(from), Some(to)) = (from.try_normalize(), to.try_normalize()) else {
                continue;
            };
            let turn = Quat::from_rotation_arc(from, to);
            let parent_world = skeleton
                .parent(j)
                .map_or(Quat::IDENTITY, |p| world[p.index()]);
            let local = Quat::from_scaled_axis(pose.rotations[j.index()]);
            let mut r =
                rotation_vector((parent_world.inverse() * turn * parent_world * local).normalize());
            if limits && let Some(limit) = skeleton.joint(j).limit {
                r = limit.project(skeleton.bone_axis(j), r);
            }
            let kept = pose.rotations[j.index()];
            pose.rotations[j.index()] = r;
            pose.forward_kinematics(skeleton, &mut positions, &mut world);
            let now = positions[end.index()].distance(target);
            if now > miss {
                pose.rotations[j.index()] = kept;
                pose.forward_kinematics(skeleton, &mut positions, &mut world);
            } else {
                miss = now;
            }
        }
        if miss >= before - 1e-7 {
            break;
        }
    }
    // A chain up to a root nobody fixed may move the whole body: what the limits left over.
    if free_root {
        pose.root_translation += target - positions[end.index()];
    }
}
