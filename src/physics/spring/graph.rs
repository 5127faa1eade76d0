//! The spring graph of one interaction: which joints the springs join, the order a round visits
//! them in, and how far apart any two joints can be pulled before a spring on the way overstretches.
//!
//! Touch this to change which pairs get springs or how a round orders them. Everything here is
//! built once, when an interaction starts; the round itself is in the parent module.

use glam::Vec3;

use crate::skeleton::{JointId, Skeleton};

/// One spring between two joints.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spring {
    /// One end.
    pub a: JointId,
    /// The other end.
    pub b: JointId,
    /// Rest length, metres.
    pub rest_m: f32,
}

/// A spring between every two joints of `skeleton` at most `max_hops` bones apart, rest length
/// their distance at `positions` (pairs that coincide get none), in the order a round visits them
/// ([`schedule_independent`]).
pub(super) fn build_springs(
    skeleton: &Skeleton,
    positions: &[Vec3],
    max_hops: usize,
) -> Vec<Spring> {
    let mut springs = Vec::new();
    for a in skeleton.ids() {
        for b in skeleton.ids().skip(a.index() + 1) {
            if skeleton.hops_between(a, b) <= max_hops {
                let rest_m = positions[a.index()].distance(positions[b.index()]);
                if rest_m > 1e-6 {
                    springs.push(Spring { a, b, rest_m });
                }
            }
        }
    }
    schedule_independent(skeleton.len(), springs)
}

/// `springs` reordered so that springs sharing no joint come side by side, with the same
/// arithmetic: a Gauss–Seidel round's result depends only on the order in which each joint's
/// springs act on it, so every two springs that share a joint keep their order, and the rest are
/// grouped by their depth in that order (a spring's level is one more than the latest level among
/// the springs before it at either end). Springs of one level share no joint, so the CPU overlaps
/// their square roots and divisions instead of waiting for each spring's move before the next
/// (built joint by joint, each joint's springs formed one chain through its position). Rounds
/// give bit-identical positions to the joint-by-joint order (a test checks it).
fn schedule_independent(n: usize, springs: Vec<Spring>) -> Vec<Spring> {
    let mut joint_level = vec![0u32; n];
    let mut levelled: Vec<(u32, Spring)> = springs
        .into_iter()
        .map(|s| {
            let (a, b) = (s.a.index(), s.b.index());
            let level = joint_level[a].max(joint_level[b]) + 1;
            joint_level[a] = level;
            joint_level[b] = level;
            (level, s)
        })
        .collect();
    // Stable: within a level the springs keep the order they were built in.
    levelled.sort_by_key(|&(level, _)| level);
    levelled.into_iter().map(|(_, s)| s).collect()
}

/// Farthest each two of `n` joints can be apart with no spring stretched beyond `d_max`: all-pairs
/// shortest paths (Floyd–Warshall) over the springs, each `(1 + d_max) · rest` long. Row-major
/// `n × n`, metres.
pub(super) fn spring_reach(n: usize, springs: &[Spring], d_max: f32) -> Vec<f32> {
    let mut d = vec![f32::INFINITY; n * n];
    for i in 0..n {
        d[i * n + i] = 0.0;
    }
    for s in springs {
        let (a, b) = (s.a.index(), s.b.index());
        let len = (1.0 + d_max) * s.rest_m;
        d[a * n + b] = d[a * n + b].min(len);
        d[b * n + a] = d[b * n + a].min(len);
    }
    for k in 0..n {
        for i in 0..n {
            let dik = d[i * n + k];
            if dik.is_infinite() {
                continue;
            }
            for j in 0..n {
                let via = dik + d[k * n + j];
                if via < d[i * n + j] {
                    d[i * n + j] = via;
                }
            }
        }
    }
    d
}

/// The largest `s ∈ [0, 1]` with `from + s·(to − from)` inside the sphere of `radius` around
/// `centre` for all of `[0, s]` (0 when `from` is already outside and moving further out).
pub(super) fn segment_inside_sphere(from: Vec3, to: Vec3, centre: Vec3, radius: f32) -> f32 {
    if to.distance(centre) <= radius {
        return 1.0;
    }
    let d = to - from;
    let f = from - centre;
    let a = d.dot(d);
    if a < 1e-12 {
        return 1.0;
    }
    let b = 2.0 * f.dot(d);
    let c = f.dot(f) - radius * radius;
    if c > 0.0 {
        // Already outside: allow only moves that come back in.
        return if b < 0.0 { 1.0 } else { 0.0 };
    }
    let disc = (b * b - 4.0 * a * c).max(0.0);
    ((-b + disc.sqrt()) / (2.0 * a)).clamp(0.0, 1.0)
}
