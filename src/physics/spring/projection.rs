//! The spring model's joint-limit projection: after a round, every joint whose rotation (read off
//! the positions) lies outside its range turns its subtree back towards it, by a bounded amount.
//!
//! Touch this to change how a drag respects joint limits. A subtree holding one pinned joint turns
//! only about the line from the joint to that pin, which keeps the pin where it is (and every
//! distance inside the subtree): on the chain from a fixed joint to a dragged one this is the
//! swivel the springs leave free (an elbow about the shoulder–hand line, the chest about the line
//! to the hand), the very motion that drifts over a long drag. A subtree with two or more pins is
//! left alone. The ranges themselves are `skeleton::limits`.

use glam::{Quat, Vec3};

use super::rotations::{Rotations, renormalize};
use crate::skeleton::limits::LimitTest;
use crate::skeleton::{JointId, Skeleton};

/// How far outside its range (radians) a joint may read while the spring model still counts the
/// pose as within limits: a projection that turned no joint further lets the next rounds skip it.
pub const LIMIT_TOLERANCE_RAD: f32 = 0.01;

/// How far outside its range (radians, in swing, twist or bend) a joint may read before a round's
/// limit projection turns it back. Joints resting on a bound — a straight knee or elbow, whose
/// hinge stops at zero bend — read a hair outside it after nearly every round (1e-8–1e-7 rad of
/// rounding), and projecting them costs inverse trigonometry for nothing visible; a twentieth of a
/// degree is a tenth of [`LIMIT_TOLERANCE_RAD`].
pub const PROJECTION_SLACK_RAD: f32 = 1e-3;

/// Largest turn (radians) the limit projection gives one joint in one round (at most 0.05, where
/// the series of `small_turn` hold to `f32` rounding; a compile-time assertion checks it).
pub const MAX_LIMIT_CORRECTION_RAD: f32 = 0.05;

/// [`LimitProjection`]'s `pin_below` for a joint with no pinned joint below it.
const NO_PIN: u32 = u32::MAX;
/// [`LimitProjection`]'s `pin_below` for a joint with two or more pinned joints below it.
const MANY_PINS: u32 = u32::MAX - 1;

/// The limit projection of one interaction: each joint's limit prepared for fast tests, where the
/// pins lie this frame, and counts of the work done (for tests).
#[derive(Clone, Debug)]
pub(super) struct LimitProjection {
    /// Each joint's limit prepared for fast tests (`None` where the joint has none).
    tests: Vec<Option<LimitTest>>,
    /// The same limits opened by [`PROJECTION_SLACK_RAD`]: a joint these allow is left alone.
    screens: Vec<Option<LimitTest>>,
    /// The pinned joints strictly below each joint, this frame: [`NO_PIN`], [`MANY_PINS`], or the
    /// index of the one.
    pin_below: Vec<u32>,
    /// Projections run since the interaction started (for tests of how often rounds skip them).
    pub(super) projections: u64,
    /// Subtrees turned since the interaction started (a projection that turned none moved no
    /// joint).
    pub(super) subtree_turns: u64,
}

impl LimitProjection {
    /// The projection onto `skeleton`'s limits.
    pub(super) fn new(skeleton: &Skeleton) -> Self {
        Self {
            tests: skeleton
                .ids()
                .map(|id| {
                    skeleton
                        .joint(id)
                        .limit
                        .map(|l| LimitTest::new(l, skeleton.bone_axis(id)))
                })
                .collect(),
            screens: skeleton
                .ids()
                .map(|id| {
                    skeleton.joint(id).limit.map(|l| {
                        LimitTest::new(l.widened(PROJECTION_SLACK_RAD), skeleton.bone_axis(id))
                    })
                })
                .collect(),
            pin_below: vec![NO_PIN; skeleton.len()],
            projections: 0,
            subtree_turns: 0,
        }
    }

    /// Notes, for this frame, which pinned joints lie below each joint.
    pub(super) fn find_pins(&mut self, skeleton: &Skeleton, pinned: &[bool]) {
        self.pin_below.fill(NO_PIN);
        for id in skeleton.ids().skip(1).rev() {
            let i = id.index();
            let here = match (pinned[i], self.pin_below[i]) {
                (false, below) => below,
                (true, NO_PIN) => i as u32,
                (true, _) => MANY_PINS,
            };
            if here != NO_PIN {
                let p = skeleton.parent(id).expect("non-root has a parent").index();
                self.pin_below[p] = if self.pin_below[p] == NO_PIN {
                    here
                } else {
                    MANY_PINS
                };
            }
        }
    }

    /// Projects every joint's local rotation (read off `positions` into `rotations`) onto its
    /// limit, turning the free joints of a violating joint's subtree back into range, at most
    /// [`MAX_LIMIT_CORRECTION_RAD`] a joint. Leaves are skipped: a leaf's rotation is not read off
    /// the positions (it keeps the pose's), and turning it would move no joint. Returns the
    /// largest turn given to one joint, radians.
    pub(super) fn project(
        &mut self,
        skeleton: &Skeleton,
        rotations: &mut Rotations,
        positions: &mut [Vec3],
        pinned: &[bool],
    ) -> f32 {
        self.projections += 1;
        rotations.read(skeleton, positions, false);
        let mut largest_rad = 0.0f32;
        for id in skeleton.ids() {
            let i = id.index();
            let Some(test) = &self.tests[i] else {
                continue;
            };
            if skeleton.children(id).is_empty() {
                continue;
            }
            let below = self.pin_below[i];
            if below == MANY_PINS {
                continue;
            }
            // Most joints are inside their range (or within the slack of it): the quaternion
            // test needs no trigonometry.
            if self.screens[i]
                .as_ref()
                .is_some_and(|screen| screen.contains_quat(rotations.local[i]))
            {
                continue;
            }
            let Some(allowed) = test.project_quat(rotations.local[i]) else {
                continue;
            };
            let parent_world = skeleton
                .parent(id)
                .map_or(Quat::IDENTITY, |p| rotations.world[p.index()]);
            let pivot = positions[i];
            // The whole turn, as a world rotation about the joint, the shorter way round.
            let mut full = (parent_world * allowed) * rotations.world[i].inverse();
            if full.w < 0.0 {
                full = -full;
            }
            let v = Vec3::new(full.x, full.y, full.z);
            let sin_half = v.length();
            if sin_half < 1e-8 {
                continue;
            }
            let dir = v / sin_half;
            let angle = 2.0 * half_angle(sin_half, full.w);
            let (axis, angle) = if below == NO_PIN {
                (dir, angle)
            } else {
                let Some(line) = (positions[below as usize] - pivot).try_normalize() else {
                    continue;
                };
                (line, angle * dir.dot(line))
            };
            // A bounded turn per round: a big correction at once would stretch the springs past
            // what the next round can undo; over rounds and frames the joint comes into range.
            let angle = angle.clamp(-MAX_LIMIT_CORRECTION_RAD, MAX_LIMIT_CORRECTION_RAD);
            largest_rad = largest_rad.max(angle.abs());
            let correction = small_turn(axis, angle);
            self.turn_subtree(skeleton, rotations, positions, pinned, id, correction);
            rotations.local[i] = renormalize(parent_world.inverse() * rotations.world[i]);
        }
        largest_rad
    }

    /// Turns the subtree of `id` by the world rotation `correction` about the joint: its free
    /// descendants move, and the rotations of the joint and its descendants turn with them.
    fn turn_subtree(
        &mut self,
        skeleton: &Skeleton,
        rotations: &mut Rotations,
        positions: &mut [Vec3],
        pinned: &[bool],
        id: JointId,
        correction: Quat,
    ) {
        self.subtree_turns += 1;
        let i = id.index();
        let pivot = positions[i];
        // Descendants follow parents-first, so a contiguous scan from `i` over joints deeper than
        // `i` until the depth falls back covers the subtree.
        let depth = skeleton.depth(id);
        for j in i + 1..skeleton.len() {
            if skeleton.depth(JointId(j as u16)) <= depth {
                break;
            }
            if !pinned[j] {
                positions[j] = pivot + correction * (positions[j] - pivot);
            }
            rotations.world[j] = correction * rotations.world[j];
        }
        rotations.world[i] = renormalize(correction * rotations.world[i]);
    }
}

/// `atan2(sin, cos)` for `sin, cos ≥ 0` (a half-angle of the shorter turn): a series where the
/// tangent `τ` is at most 1/8 (nearly every turn the limit projection gives), truncated past
/// `τ⁷/7`, so the first term left out, `τ⁹/9`, is at most 7e-9 of the angle, below `f32` rounding;
/// else `atan2`.
#[inline]
fn half_angle(sin: f32, cos: f32) -> f32 {
    if sin > 0.125 * cos {
        return sin.atan2(cos);
    }
    let t = sin / cos;
    let t2 = t * t;
    t * (1.0 - t2 * (1.0 / 3.0 - t2 * (1.0 / 5.0 - t2 * (1.0 / 7.0))))
}

// `small_turn`'s series are exact to `f32` rounding for half-angles up to 0.025 rad.
const _: () = assert!(MAX_LIMIT_CORRECTION_RAD <= 0.05);

/// The turn by `angle` (radians, `|angle| ≤ 0.05`) about the unit `axis`, its half-angle `x`'s
/// sine and cosine by the series `x − x³/6` and `1 − x²/2`: the first terms left out, `x⁵/120`
/// and `x⁴/24`, are below 9e-11 and 2e-8 (half an `f32` ulp of 1 is 6e-8).
#[inline]
fn small_turn(axis: Vec3, angle: f32) -> Quat {
    let x = 0.5 * angle;
    let x2 = x * x;
    let sin = x * (1.0 - x2 * (1.0 / 6.0));
    let cos = 1.0 - 0.5 * x2;
    let v = axis * sin;
    Quat::from_xyzw(v.x, v.y, v.z, cos)
}

#[cfg(test)]
mod tests;
