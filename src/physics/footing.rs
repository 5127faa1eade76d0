//! Footing: a dancer stood on its feet. [`Footing::place`] takes the body as the elastic model posed
//! it and a [`Stance`] (where each foot is, where the body stands and faces, how much it dips or
//! rises) and gives the root's position and rotation and every leg's joint rotations, solved by
//! leg IK ([`super::legs`]); the upper body keeps its elastic rotations.
//!
//! Touch this to change how the body rides over its feet. The rules:
//!
//! * **Facing.** The root's world rotation is the stance's yaw times the root's own (elastic)
//!   rotation, so the whole dancer turns and its own sway and tilt ride on top.
//! * **Over the support.** The root stands where it stands at rest relative to the stance centre,
//!   turned with the yaw (the human's hips over the centre of its feet, the dog's pelvis behind it).
//! * **Height.** The root goes where the posed body stands on its lowest contact (so a crouch
//!   posture lowers it) plus the stance's lift, but never higher than lets every foot reach its
//!   target with the knee bent at least [`FootingSettings::knee_margin_rad`] (a soft knee, never
//!   locked straight). The heights meet in a soft minimum over [`FootingSettings::softness_m`], so
//!   the root's height is smooth as the limiting leg changes; the soft minimum is never above the
//!   true one, so a planted foot is always within reach.
//! * **Legs.** Each leg is solved for its foot's target from the hip's new place; the joints of
//!   the legs are the only rotations replaced.
//!
//! Without legs (a plant) the body is left where it stands. Nothing allocates after
//! [`Footing::new`]; a placement is a few square roots and exponentials and one solve per leg.

use glam::{Quat, Vec2, Vec3};

use super::legs::{FootTarget, Leg, LegReport};
use crate::pose::Pose;
use crate::skeleton::limits::rotation_vector;
use crate::skeleton::{JointId, Skeleton};

/// How footing places a body. Defaults suit every built-in model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FootingSettings {
    /// Height of the floor, metres.
    pub floor_y_m: f32,
    /// Least knee bend a foot's reach allows, radians: a locked knee is where leg IK turns jumpy
    /// (a millimetre of height is degrees of knee), so the body stands with soft knees. 0.15 rad
    /// (9°) lowers the human's hips by 2.3 mm.
    pub knee_margin_rad: f32,
    /// Width of the soft minimum between the posed height and the legs' reach, metres.
    pub softness_m: f32,
}

impl Default for FootingSettings {
    /// Floor at `y = 0`, knees bent at least 0.15 rad, heights blended over 2 mm.
    fn default() -> Self {
        Self {
            floor_y_m: 0.0,
            knee_margin_rad: 0.15,
            softness_m: 0.002,
        }
    }
}

/// One foot's place in a [`Stance`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FootState {
    /// Where the foot joint goes and how it is turned.
    pub target: FootTarget,
    /// Whether the foot stands on the floor (a swing or a hop is not planted).
    pub planted: bool,
}

/// Where a dancer's feet and body are at one instant: what a floor plan gives the footing.
#[derive(Clone, Debug, PartialEq)]
pub struct Stance {
    /// The body's centre over the floor (`x`, `z`), metres: where the stance centre of the rest
    /// pose has moved to.
    pub centre: Vec2,
    /// Facing, radians about +Y (0: facing +Z; positive turns towards +X, the dancer's left).
    pub yaw_rad: f32,
    /// Height added to the posed body: a knee flex (negative) or a hop's rise (positive), metres.
    pub lift_m: f32,
    /// One per leg, in the footing's leg order.
    pub feet: Vec<FootState>,
}

impl Stance {
    /// The rest stance of `footing`: centred where the rest pose stands, facing +Z, feet at home.
    pub fn rest(footing: &Footing) -> Self {
        Self {
            centre: footing.rest_centre(),
            yaw_rad: 0.0,
            lift_m: 0.0,
            feet: footing
                .legs()
                .iter()
                .map(|l| FootState {
                    target: FootTarget {
                        position: l.home(),
                        rotation: Quat::IDENTITY,
                    },
                    planted: true,
                })
                .collect(),
        }
    }
}

/// What [`Footing::place`] gives: the root's world position and rotation, and the legs' local
/// rotations.
#[derive(Clone, Debug, PartialEq)]
pub struct Placement {
    /// World position of the root joint, metres.
    pub root_position: Vec3,
    /// World rotation of the root joint (its local rotation: the root has no parent).
    pub root_rotation: Quat,
    /// Local rotations indexed by joint; only the legs' joints are written.
    pub locals: Vec<Quat>,
    /// How each leg's solve went, in the footing's leg order.
    pub reports: Vec<LegReport>,
}

/// Places one body on its feet; built once per skeleton.
#[derive(Clone, Debug)]
pub struct Footing {
    settings: FootingSettings,
    legs: Vec<Leg>,
    /// Each leg's reach with a soft knee, metres.
    reach_m: Vec<f32>,
    /// Each leg's hip's parent.
    hip_parents: Vec<usize>,
    /// Whether footing owns a joint's rotation (a leg joint).
    owned: Vec<bool>,
    contacts: Vec<JointId>,
    root_rest: Vec3,
    centre_rest: Vec2,
}

impl Footing {
    /// Footing for `skeleton` standing on `legs` (none: a plant, left where it stands).
    pub fn new(skeleton: &Skeleton, legs: Vec<Leg>, settings: FootingSettings) -> Self {
        let mut owned = vec![false; skeleton.len()];
        for leg in &legs {
            for j in leg.chain().iter().chain(leg.below()) {
                owned[j.index()] = true;
            }
        }
        let reach_m = legs
            .iter()
            .map(|l| l.reach_m(settings.knee_margin_rad))
            .collect();
        let hip_parents = legs
            .iter()
            .map(|l| skeleton.parent(l.hip()).map_or(0, JointId::index))
            .collect();
        let centre_rest = if legs.is_empty() {
            xz(skeleton.rest_positions()[0])
        } else {
            legs.iter().map(|l| xz(l.home())).sum::<Vec2>() / legs.len() as f32
        };
        Self {
            settings,
            legs,
            reach_m,
            hip_parents,
            owned,
            contacts: skeleton.contacts().collect(),
            root_rest: skeleton.rest_positions()[0],
            centre_rest,
        }
    }

    /// The settings in force.
    pub fn settings(&self) -> &FootingSettings {
        &self.settings
    }

    /// The legs, in the order a [`Stance`] lists their feet.
    pub fn legs(&self) -> &[Leg] {
        &self.legs
    }

    /// The centre of the feet at rest (`x`, `z`), metres: the point [`Stance::centre`] moves.
    pub fn rest_centre(&self) -> Vec2 {
        self.centre_rest
    }

    /// Whether footing sets `joint`'s rotation (it belongs to a leg).
    pub fn owns(&self, joint: usize) -> bool {
        self.owned[joint]
    }

    /// A placement buffer for this footing's skeleton of `joint_count` joints.
    pub fn placement(&self, joint_count: usize) -> Placement {
        Placement {
            root_position: self.root_rest,
            root_rotation: Quat::IDENTITY,
            locals: vec![Quat::IDENTITY; joint_count],
            reports: vec![LegReport::default(); self.legs.len()],
        }
    }

    /// Places the body: `positions` and `world` are its forward kinematics as the elastic model
    /// posed it (any root translation), `stance` where it stands. Writes `out`. Allocates nothing.
    pub fn place(&self, positions: &[Vec3], world: &[Quat], stance: &Stance, out: &mut Placement) {
        let s = self.settings;
        let turn = Quat::from_rotation_y(stance.yaw_rad);
        let posed_root = positions[0];
        out.root_rotation = (turn * world[0]).normalize();
        if self.legs.is_empty() {
            out.root_position = posed_root;
            return;
        }
        let offset = turn
            * Vec3::new(
                self.root_rest.x - self.centre_rest.x,
                0.0,
                self.root_rest.z - self.centre_rest.y,
            );
        let root_x = stance.centre.x + offset.x;
        let root_z = stance.centre.y + offset.z;

        // The posed body's own height: its lowest contact on the floor (a soft lowest point that
        // is the lowest exactly when several contacts lie level, as a flat sole's do).
        let softness = s.softness_m.max(1e-6);
        let lowest = soft_lowest(
            self.contacts
                .iter()
                .map(|c| positions[c.index()].y - posed_root.y),
            softness,
        );
        let posed_y = s.floor_y_m - lowest + stance.lift_m;

        // The highest the root may be for each foot to stay within a soft knee's reach.
        let reach_y = self.legs.iter().enumerate().map(|(i, leg)| {
            let hip = turn * (positions[leg.hip().index()] - posed_root);
            let end = leg.end_target(&stance.feet[i].target);
            let dx = end.x - (root_x + hip.x);
            let dz = end.z - (root_z + hip.z);
            let r = self.reach_m[i];
            let horizontal_sq = dx * dx + dz * dz;
            let rise = if horizontal_sq < r * r {
                (r * r - horizontal_sq).sqrt()
            } else {
                0.0
            };
            end.y + rise - hip.y
        });
        let root_y = soft_min(std::iter::once(posed_y).chain(reach_y), softness);
        let root = Vec3::new(root_x, root_y, root_z);
        out.root_position = root;

        for (i, leg) in self.legs.iter().enumerate() {
            let hip = root + turn * (positions[leg.hip().index()] - posed_root);
            let parent_world = turn * world[self.hip_parents[i]];
            out.reports[i] = leg.solve(parent_world, hip, &stance.feet[i].target, &mut out.locals);
        }
    }

    /// World positions and rotations of every joint of `skeleton` once placed: the root and the
    /// legs from `placement`, every other joint's local rotation from `elastic`. Allocates nothing.
    pub fn forward_kinematics(
        &self,
        skeleton: &Skeleton,
        elastic: impl Fn(usize) -> Quat,
        placement: &Placement,
        positions: &mut [Vec3],
        world: &mut [Quat],
    ) {
        let root_translation = placement.root_position - skeleton.joint(JointId(0)).rest_offset;
        skeleton.forward_kinematics_with(
            |i| {
                if i == 0 {
                    placement.root_rotation
                } else if self.owned[i] {
                    placement.locals[i]
                } else {
                    elastic(i)
                }
            },
            root_translation,
            positions,
            world,
        );
    }

    /// Writes the placement into `pose` (the elastic pose): the root's rotation and translation
    /// and the legs' rotations, as rotation vectors.
    pub fn write_pose(&self, skeleton: &Skeleton, placement: &Placement, pose: &mut Pose) {
        pose.root_translation = placement.root_position - skeleton.joint(JointId(0)).rest_offset;
        pose.rotations[0] = rotation_vector(placement.root_rotation);
        for (j, owned) in self.owned.iter().enumerate() {
            if *owned {
                pose.rotations[j] = rotation_vector(placement.locals[j]);
            }
        }
    }
}

/// `min − σ ln Σ exp(−(x − min)/σ)`: smooth, never above the minimum, at most `σ ln n` below it.
fn soft_min(values: impl Iterator<Item = f32> + Clone, softness: f32) -> f32 {
    let m = values.clone().fold(f32::INFINITY, f32::min);
    if !m.is_finite() {
        return m;
    }
    let sum: f32 = values.map(|v| (-(v - m) / softness).exp()).sum();
    m - softness * sum.ln()
}

/// The mean of `values` weighted by `exp(−(x − min)/σ)`: the minimum when one value is clearly
/// lowest or several are level with it, and smooth as the lowest changes (as grounding does).
fn soft_lowest(values: impl Iterator<Item = f32> + Clone, softness: f32) -> f32 {
    let m = values.clone().fold(f32::INFINITY, f32::min);
    if !m.is_finite() {
        return m;
    }
    let (mut sum_w, mut sum_wy) = (0.0f32, 0.0f32);
    for v in values {
        let w = (-(v - m) / softness).exp();
        sum_w += w;
        sum_wy += w * (v - m);
    }
    m + sum_wy / sum_w
}

fn xz(v: Vec3) -> Vec2 {
    Vec2::new(v.x, v.z)
}

#[cfg(test)]
mod tests;
