//! Handedness of a dragged body: springs keep distances only, so a mirror image of a joint's
//! children (a pelvis turned inside out about the spine) satisfies them as well as the real pose.
//! These witnesses say when a frame of the spring model has turned some joint's frame over.
//!
//! Touch this to change what counts as a reflected frame. Two kinds of witness, both built once
//! from the positions an interaction starts with:
//! - a joint with three children whose offsets span space: the sign of the determinant of the
//!   three offsets (rigid in the joint's frame, so it flips only by reflection);
//! - a joint with two or more children (a spread whose normal is rigid in its frame) and the
//!   nearest ancestor with one: the angle between their normals about the chain joining them
//!   may differ from where it started by at most the chain's twist limits and [`TWIST_MARGIN_RAD`]
//!   (under 90°, so the sign of the normals' dot product, their frame's determinant, never
//!   flips). A chain through a joint without limits, or allowing a quarter turn, has no witness.
//!
//! A frame whose relaxation would break a witness is refused like one that over-stretches
//! (`SpringModel::drag_many`), so the body stops rather than turn inside out.

use glam::Vec3;

use crate::skeleton::{JointId, Skeleton};

/// How far past the chain's twist limits (radians, about 3°) two frames may turn apart before the
/// spring model refuses the frame: the limit projection turns joints back gradually, so a frame
/// may read a little outside.
pub const TWIST_MARGIN_RAD: f32 = 0.05;

/// Spreads or triples this flat (sine of the angle, or the normalised determinant) give no
/// direction to keep.
const MIN_SPREAD: f32 = 0.2;

/// One witness of a joint frame's orientation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Witness {
    /// `det[c1 − j, c2 − j, c3 − j]` keeps the sign `sign`.
    Triple {
        /// The joint.
        joint: JointId,
        /// Three of its children.
        children: [JointId; 3],
        /// The determinant's sign when the interaction started.
        sign: f32,
    },
    /// The normals of two spreads, `(a − j) × (b − j)` for `upper` and for `lower`, seen along
    /// the chain from `upper` to `lower`, stay within `max_turn_rad` of the angle they started at.
    Twist {
        /// The ancestor's spread: joint and two children.
        upper: [JointId; 3],
        /// The descendant's spread: joint and two children.
        lower: [JointId; 3],
        /// Angle between the projected normals when the interaction started, radians.
        start_rad: f32,
        /// Largest change of that angle allowed, radians (below a quarter turn).
        max_turn_rad: f32,
    },
}

/// The normal of joint `s[0]`'s spread to `s[1]` and `s[2]`.
fn normal(positions: &[Vec3], s: [JointId; 3]) -> Vec3 {
    let p = positions[s[0].index()];
    (positions[s[1].index()] - p).cross(positions[s[2].index()] - p)
}

/// The signed angle from `upper`'s normal to `lower`'s about the axis from `upper` to `lower`,
/// both projected off that axis; `None` when either lies along it.
fn twist_angle(positions: &[Vec3], upper: [JointId; 3], lower: [JointId; 3]) -> Option<f32> {
    let axis = (positions[lower[0].index()] - positions[upper[0].index()]).try_normalize()?;
    let off = |v: Vec3| v - axis * v.dot(axis);
    let a = off(normal(positions, upper)).try_normalize()?;
    let b = off(normal(positions, lower)).try_normalize()?;
    Some(a.cross(b).dot(axis).atan2(a.dot(b)))
}

/// The difference of two angles, wrapped into `[−π, π]`.
fn angle_difference(a: f32, b: f32) -> f32 {
    let d = (a - b).rem_euclid(std::f32::consts::TAU);
    if d > std::f32::consts::PI {
        d - std::f32::consts::TAU
    } else {
        d
    }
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

/// The witnesses of `skeleton` posed at `positions` (where an interaction starts); twist
/// witnesses only with `limits` (without them any twist is allowed).
pub fn witnesses(skeleton: &Skeleton, positions: &[Vec3], limits: bool) -> Vec<Witness> {
    let mut out = Vec::new();
    let spreads: Vec<Option<[JointId; 3]>> = skeleton
        .ids()
        .map(|id| spread(skeleton, positions, id))
        .collect();
    for id in skeleton.ids() {
        let children = skeleton.children(id);
        let p = positions[id.index()];
        // The most nearly orthogonal triple of children.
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
            out.push(Witness::Triple {
                joint: id,
                children,
                sign: det.signum(),
            });
        }
        let Some(lower) = spreads[id.index()].filter(|_| limits) else {
            continue;
        };
        // Up the chain to the nearest ancestor with a spread, summing the twist allowed.
        let mut twist_rad = 0.0f32;
        let mut limited = true;
        let mut at = id;
        let upper = loop {
            match skeleton.joint(at).limit {
                Some(l) => twist_rad += l.twist_max_rad.abs().max(l.twist_min_rad.abs()),
                None => limited = false,
            }
            let Some(parent) = skeleton.parent(at) else {
                break None;
            };
            if let Some(s) = spreads[parent.index()] {
                break Some(s);
            }
            at = parent;
        };
        let Some(upper) = upper else {
            continue;
        };
        let max_turn_rad = twist_rad + TWIST_MARGIN_RAD;
        if !limited || max_turn_rad >= std::f32::consts::FRAC_PI_2 {
            continue;
        }
        if let Some(start_rad) = twist_angle(positions, upper, lower) {
            out.push(Witness::Twist {
                upper,
                lower,
                start_rad,
                max_turn_rad,
            });
        }
    }
    out
}

/// Whether `positions` break any of `witnesses`: a triple's determinant changed sign, or two
/// spreads turned apart by more than allowed (or cannot be compared: a spread collapsed).
pub fn any_broken(witnesses: &[Witness], positions: &[Vec3]) -> bool {
    witnesses.iter().any(|w| match *w {
        Witness::Triple {
            joint,
            children,
            sign,
        } => {
            let p = positions[joint.index()];
            let [a, b, c] = children.map(|c| positions[c.index()] - p);
            a.dot(b.cross(c)) * sign <= 0.0
        }
        Witness::Twist {
            upper,
            lower,
            start_rad,
            max_turn_rad,
        } => twist_angle(positions, upper, lower)
            .is_none_or(|a| angle_difference(a, start_rad).abs() > max_turn_rad),
    })
}

#[cfg(test)]
mod tests;
