//! MMD's IK, for motions that leave the legs to it: cyclic coordinate descent over a chain's
//! links, each turn at most the chain's limit per iteration, links with Euler limits clamped, and
//! links that may only turn about X (knees) turned in the plane about their X axis.
//!
//! Touch this if imported MMD dances bend their legs wrongly. Positions and rotations are in our
//! frame; a chain moves its links' local rotations and every bone below them.

use glam::{EulerRot, Quat, Vec3};

use super::rig::{IkChain, Rig, RigPose};

/// Solves `chain` on `pose` (world rotations and positions already set by forward kinematics).
pub fn solve(rig: &Rig, chain: &IkChain, pose: &mut RigPose) {
    let goal = pose.positions[chain.bone];
    for _ in 0..chain.loops {
        for &(link, limit) in &chain.links {
            let end = pose.positions[chain.target];
            if end.distance_squared(goal) < 1e-10 {
                return;
            }
            let pivot = pose.positions[link];
            let parent_world = rig.bones[link]
                .parent
                .map_or(Quat::IDENTITY, |p| pose.world[p]);
            let x_only = limit
                .is_some_and(|(lo, hi)| lo.y == 0.0 && hi.y == 0.0 && lo.z == 0.0 && hi.z == 0.0);
            let current = pose.rotations[link];
            let turned = if x_only {
                // The link's X axis in the world (a turn about X keeps it), and the angle that
                // brings the end's projection onto the goal's in the plane across it.
                let axis = parent_world * Vec3::X;
                let (to_end, to_goal) = (end - pivot, goal - pivot);
                let e = (to_end - axis * to_end.dot(axis)).normalize_or_zero();
                let g = (to_goal - axis * to_goal.dot(axis)).normalize_or_zero();
                if e == Vec3::ZERO || g == Vec3::ZERO {
                    continue;
                }
                let angle = e
                    .cross(g)
                    .dot(axis)
                    .atan2(e.dot(g))
                    .clamp(-chain.limit_rad, chain.limit_rad);
                let (x, _, _) = current.to_euler(EulerRot::XYZ);
                let (lo, hi) = limit.expect("x-only links have limits");
                Quat::from_rotation_x((x + angle).clamp(lo.x, hi.x))
            } else {
                let world_link = pose.world[link];
                let to_end = (world_link.inverse() * (end - pivot)).normalize_or_zero();
                let to_goal = (world_link.inverse() * (goal - pivot)).normalize_or_zero();
                if to_end == Vec3::ZERO || to_goal == Vec3::ZERO {
                    continue;
                }
                let angle = to_end
                    .dot(to_goal)
                    .clamp(-1.0, 1.0)
                    .acos()
                    .min(chain.limit_rad);
                let Some(axis) = to_end.cross(to_goal).try_normalize() else {
                    continue;
                };
                let mut q = (current * Quat::from_axis_angle(axis, angle)).normalize();
                if let Some((lo, hi)) = limit {
                    let (x, y, z) = q.to_euler(EulerRot::XYZ);
                    q = Quat::from_euler(
                        EulerRot::XYZ,
                        x.clamp(lo.x, hi.x),
                        y.clamp(lo.y, hi.y),
                        z.clamp(lo.z, hi.z),
                    );
                }
                q
            };
            pose.rotations[link] = turned;
            rig.forward_kinematics(pose);
        }
    }
}
