//! Keyframe reduction: a bone's motion sampled at every frame becomes a few keys whose VMD
//! curves replay it within a tolerance.
//!
//! Touch this to trade file size against accuracy. Greedy: from each key, the next key is the
//! farthest frame such that one segment — the two keys' values, the four curves fitted
//! ([`super::bezier::fit`]) to the samples between — stays within tolerance at every sample. The
//! farthest frame is found by doubling the segment until it fails, then bisecting. A rotation
//! sample's progress is its turn from the first key along the axis of the segment's whole turn,
//! over that turn's angle; a translation axis's progress is its share of the segment's change.
//! The error of a rotation is its angle to the sample, counted both as an angle and as the
//! distance it moves the bone's farthest descendant (`reach`); of a translation, its distance.
//! A bone that stays at its first value gets one key; one that stays at rest gets none.

use glam::{Quat, Vec3};

use super::bezier::{self, Bezier};
use super::vmd::Curves;
use crate::skeleton::limits::rotation_vector;

/// How far a replayed key may stray from the samples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerance {
    /// Largest distance a bone's farthest descendant (or the bone, when it translates) may move
    /// from where the samples put it, in the track's unit.
    pub distance: f32,
    /// Largest angle between a replayed rotation and its sample, radians.
    pub angle_rad: f32,
}

/// One bone's motion sampled at every frame (MMD's frame).
#[derive(Clone, Debug, PartialEq)]
pub struct Track {
    /// Rotation at every frame.
    pub rotations: Vec<Quat>,
    /// Translation at every frame, if the bone translates.
    pub translations: Option<Vec<Vec3>>,
    /// Distance from the bone to its farthest descendant at rest, in the track's unit.
    pub reach: f32,
}

/// A reduced key.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Key {
    /// Frame index.
    pub frame: u32,
    /// Rotation (a sample, signed to follow the key before it).
    pub rotation: Quat,
    /// Translation (a sample; zero for a bone that only turns).
    pub translation: Vec3,
    /// Curves of the segment ending here.
    pub curves: Curves,
}

/// The keys that replay `track` within `tolerance` (see the module docs).
pub fn reduce(track: &Track, tolerance: Tolerance) -> Vec<Key> {
    let n = track.rotations.len();
    if n == 0 {
        return Vec::new();
    }
    // Quaternion signs made continuous, so each segment slerps the short way.
    let mut rotations = track.rotations.clone();
    for i in 1..n {
        if rotations[i].dot(rotations[i - 1]) < 0.0 {
            rotations[i] = -rotations[i];
        }
    }
    let translation = |i: usize| track.translations.as_ref().map_or(Vec3::ZERO, |t| t[i]);
    let key = |i: usize, curves: Curves| Key {
        frame: i as u32,
        rotation: rotations[i],
        translation: translation(i),
        curves,
    };
    let held = |value_rot: Quat, value_t: Vec3| {
        (0..n).all(|i| {
            rotation_error(track, tolerance, value_rot, rotations[i])
                && (translation(i) - value_t).length() <= tolerance.distance
        })
    };
    if held(Quat::IDENTITY, Vec3::ZERO) {
        return Vec::new();
    }
    if held(rotations[0], translation(0)) {
        return vec![key(0, Curves::LINEAR)];
    }
    let mut keys = vec![key(0, Curves::LINEAR)];
    let mut a = 0;
    while a + 1 < n {
        let mut good = (a + 1, Curves::LINEAR);
        let mut bad = None;
        let mut span = 2;
        while a + span < n {
            let b = a + span;
            match fit_segment(track, &rotations, tolerance, a, b) {
                Some(c) => good = (b, c),
                None => {
                    bad = Some(b);
                    break;
                }
            }
            span *= 2;
        }
        if bad.is_none() && good.0 + 1 < n {
            // The doubling overshot the end: try the last frame itself.
            match fit_segment(track, &rotations, tolerance, a, n - 1) {
                Some(c) => good = (n - 1, c),
                None => bad = Some(n - 1),
            }
        }
        if let Some(mut hi) = bad {
            let mut lo = good.0;
            while hi - lo > 1 {
                let mid = (lo + hi) / 2;
                match fit_segment(track, &rotations, tolerance, a, mid) {
                    Some(c) => {
                        good = (mid, c);
                        lo = mid;
                    }
                    None => hi = mid,
                }
            }
        }
        keys.push(key(good.0, good.1));
        a = good.0;
    }
    keys
}

fn rotation_error(track: &Track, tolerance: Tolerance, replayed: Quat, sample: Quat) -> bool {
    let angle = rotation_vector(replayed.inverse() * sample).length();
    angle <= tolerance.angle_rad && angle * track.reach <= tolerance.distance
}

/// The curves of the segment from frame `a` to frame `b`, if one segment replays it within
/// tolerance.
fn fit_segment(
    track: &Track,
    rotations: &[Quat],
    tolerance: Tolerance,
    a: usize,
    b: usize,
) -> Option<Curves> {
    let span = (b - a) as f64;
    let times = |i: usize| (i - a) as f64 / span;
    let (qa, qb) = (rotations[a], rotations[b]);
    let turn = rotation_vector(qa.inverse() * qb);
    let angle = turn.length();
    let rotation = if angle > 1e-6 {
        let axis = turn / angle;
        let samples: Vec<(f64, f64, f64)> = (a + 1..b)
            .map(|i| {
                let r = rotation_vector(qa.inverse() * rotations[i]);
                (times(i), f64::from(r.dot(axis) / angle), 1.0)
            })
            .collect();
        bezier::fit(&samples)
    } else {
        Bezier::LINEAR
    };
    let mut curves = Curves {
        rotation,
        ..Curves::LINEAR
    };
    if let Some(t) = &track.translations {
        let (ta, tb) = (t[a], t[b]);
        let axis_curve = |get: fn(Vec3) -> f32| {
            let change = get(tb) - get(ta);
            if change.abs() < 1e-6 {
                return Bezier::LINEAR;
            }
            let samples: Vec<(f64, f64, f64)> = (a + 1..b)
                .map(|i| {
                    let u = (get(t[i]) - get(ta)) / change;
                    (times(i), f64::from(u), f64::from(change * change))
                })
                .collect();
            bezier::fit(&samples)
        };
        curves.x = axis_curve(|v| v.x);
        curves.y = axis_curve(|v| v.y);
        curves.z = axis_curve(|v| v.z);
    }
    for i in a + 1..b {
        let t = times(i);
        let q = super::replay::slerp(qa, qb, curves.rotation.progress(t) as f32);
        if !rotation_error(track, tolerance, q, rotations[i]) {
            return None;
        }
        if let Some(tr) = &track.translations {
            let (ta, tb) = (tr[a], tr[b]);
            let at = |c: Bezier, x: f32, y: f32| x + (y - x) * c.progress(t) as f32;
            let p = Vec3::new(
                at(curves.x, ta.x, tb.x),
                at(curves.y, ta.y, tb.y),
                at(curves.z, ta.z, tb.z),
            );
            if (p - tr[i]).length() > tolerance.distance {
                return None;
            }
        }
    }
    Some(curves)
}
