//! Handedness of a dragged body: springs keep distances only, so a mirror image of a joint's
//! children (a pelvis turned inside out about the spine) satisfies them as well as the real pose.
//! These witnesses say when a frame of the spring model has turned some joint's frame over.
//!
//! Touch this to change what counts as a reflected frame. The witness, built once from the
//! positions an interaction starts with, is a joint with three children whose offsets span
//! space: the sign of the determinant of the three offsets. Those offsets are rigid in the
//! joint's frame, so the sign flips only when the frame is reflected, never by a rotation however
//! far the chain bends or twists (twist is the limit projection's business). A fixed joint also
//! keeps its spread within a quarter turn of where it started ([`fixed_spread_turned`]), so a
//! drag cannot spin the body round the joint it is held by.
//!
//! A frame whose relaxation would break a witness is refused like one that over-stretches
//! (`SpringModel::drag_many`), so the body stops rather than turn inside out.

use glam::Vec3;

use crate::skeleton::{JointId, Skeleton};

/// Spreads or triples this flat (sine of the angle, or the normalised determinant) give no
/// direction to keep.
const MIN_SPREAD: f32 = 0.2;

/// One witness of a joint frame's orientation: `det[c1 − j, c2 − j, c3 − j]` keeps its sign.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Witness {
    /// The joint.
    pub joint: JointId,
    /// Three of its children.
    pub children: [JointId; 3],
    /// The determinant's sign when the interaction started.
    pub sign: f32,
}

impl Witness {
    /// The determinant's sign at `positions` (0 when flat), times the sign it started with:
    /// positive while the frame keeps its orientation.
    pub fn orientation(&self, positions: &[Vec3]) -> f32 {
        let p = positions[self.joint.index()];
        let [a, b, c] = self.children.map(|c| positions[c.index()] - p);
        a.dot(b.cross(c)) * self.sign
    }
}

/// The normal of joint `s[0]`'s spread to `s[1]` and `s[2]`.
fn normal(positions: &[Vec3], s: [JointId; 3]) -> Vec3 {
    let p = positions[s[0].index()];
    (positions[s[1].index()] - p).cross(positions[s[2].index()] - p)
}

/// How far (radians, a quarter turn) the spread of a fixed joint may turn from where it started: fixing a
/// joint holds where it is and, loosely, which way it faces, so a drag cannot spin the body
/// around it (a pelvis turned round to reach across with a leg).
pub const FIXED_TURN_RAD: f32 = std::f32::consts::FRAC_PI_2;

/// Whether the spread `s` (a joint and two of its children) at `positions` has turned more than
/// [`FIXED_TURN_RAD`] from where it was at `start` (or collapsed).
pub fn fixed_spread_turned(s: [JointId; 3], positions: &[Vec3], start: &[Vec3]) -> bool {
    let now = normal(positions, s);
    let then = normal(start, s);
    now.dot(then) <= FIXED_TURN_RAD.cos() * now.length() * then.length()
}

/// The children pair of `id` with the widest spread at `positions` (`None` below [`MIN_SPREAD`]).
pub fn spread(skeleton: &Skeleton, positions: &[Vec3], id: JointId) -> Option<[JointId; 3]> {
    let children = skeleton.children(id);
    let p = positions[id.index()];
    let mut best: Option<([JointId; 3], f32)> = None;
    for (k, &a) in children.iter().enumerate() {
        for &b in &children[k + 1..] {
            let u = positions[a.index()] - p;
            let v = positions[b.index()] - p;
            let sin = u.cross(v).length() / (u.length() * v.length()).max(1e-12);
            if sin > MIN_SPREAD && best.is_none_or(|(_, s)| sin > s) {
                best = Some(([id, a, b], sin));
            }
        }
    }
    best.map(|(s, _)| s)
}

/// The witnesses of `skeleton` posed at `positions` (where an interaction starts): for every
/// joint whose children span space, its most nearly orthogonal triple of them.
pub fn witnesses(skeleton: &Skeleton, positions: &[Vec3]) -> Vec<Witness> {
    let mut out = Vec::new();
    for id in skeleton.ids() {
        let children = skeleton.children(id);
        let p = positions[id.index()];
        let mut best: Option<([JointId; 3], f32)> = None;
        for (x, &a) in children.iter().enumerate() {
            for (y, &b) in children.iter().enumerate().skip(x + 1) {
                for &c in &children[y + 1..] {
                    let (u, v, w) = (
                        positions[a.index()] - p,
                        positions[b.index()] - p,
                        positions[c.index()] - p,
                    );
                    let det = u.dot(v.cross(w));
                    let scale = (u.length() * v.length() * w.length()).max(1e-12);
                    if (det / scale).abs() > MIN_SPREAD
                        && best.is_none_or(|(_, d)| (det / scale).abs() > d.abs())
                    {
                        best = Some(([a, b, c], det / scale));
                    }
                }
            }
        }
        if let Some((children, det)) = best {
            out.push(Witness {
                joint: id,
                children,
                sign: det.signum(),
            });
        }
    }
    out
}

/// Whether `positions` break any of `witnesses`: some triple's determinant changed sign (or went
/// flat), its joint's frame reflected.
pub fn any_broken(witnesses: &[Witness], positions: &[Vec3]) -> bool {
    witnesses.iter().any(|w| w.orientation(positions) <= 0.0)
}

#[cfg(test)]
mod tests;
