//! Measures of footwork: the foot-skate ratio, PFC (EDGE's physical foot contact score) and foot
//! travel, and which joints of a motion are its feet.
//!
//! Touch this to add a foot measure, if EDGE's protocol changes, or when a rig names its feet in
//! a way [`Feet::find`] does not know. Every measure takes joint positions at a fixed frame rate,
//! `frames × joints` flattened frame by frame (metres, Y up, the floor at `y = 0` as Pirouette's
//! exports stand), as [`super`] does, and the indices of the joints to judge.
//!
//! * **Foot-skate ratio**: of the (frame, foot joint) pairs where the joint is within
//!   [`NEAR_FLOOR_M`] (3 cm) of the floor, the share in which it moves faster than
//!   [`SKATE_SPEED_M_S`] (5 cm/s) horizontally, the speed taken from frame `i` to `i + 1`.
//! * **PFC**, exactly as EDGE's `eval/eval_pfc.py` (Tseng et al. 2023) with Y up: the root's
//!   acceleration by second differences (`(P_{i+2} − 2P_{i+1} + P_i)·fps²`), its downward part
//!   clamped to 0, its length divided by its largest over the motion; each foot's horizontal speed
//!   as the distance per frame from `i + 1` to `i + 2` of its ankle and of its toe, the smaller of
//!   the two; the mean over frames of `left · right · root acceleration`, times 10⁴. EDGE samples
//!   at 30 fps (distances per frame depend on it, so [`resample`] first) and takes SMPL's ankles
//!   and feet (joints 7, 10, 8, 11): here the ankles and toes. A root that never accelerates
//!   scores 0 (EDGE divides 0 by 0). Normalised by its own maximum, the root's acceleration
//!   weighs the frames by when the root jolts, not by how hard: a root that barely moves (even by
//!   rounding) weighs its frames as fully as a leaping one.
//! * **Foot travel**: the horizontal path length of the ankles (both, on a biped), summed, per
//!   minute.
//! * **Touchdowns**: a foot is down in a frame when its lowest joint is within [`DOWN_HEIGHT_M`]
//!   of the floor and none of its joints moves faster than [`DOWN_SPEED_M_S`]; a touchdown is
//!   the first frame down after at least [`AIRBORNE_S`] up. [`share_near_beats`] says how many
//!   land on the beat.

use glam::{DVec3, Vec3};

/// A foot joint this near the floor (metres) counts for the foot-skate ratio.
pub const NEAR_FLOOR_M: f64 = 0.03;
/// A foot joint near the floor moving faster than this horizontally (m/s) skates.
pub const SKATE_SPEED_M_S: f64 = 0.05;
/// A foot whose lowest joint is this near the floor (metres), and still, is down.
pub const DOWN_HEIGHT_M: f64 = 0.02;
/// A foot with a joint moving faster than this (m/s) is not down.
pub const DOWN_SPEED_M_S: f64 = 0.25;
/// A foot must have been up this long (seconds) for its next frame down to be a touchdown.
pub const AIRBORNE_S: f64 = 0.08;
/// EDGE's frame rate for PFC, frames per second.
pub const PFC_FPS: f64 = 30.0;

/// The joints PFC judges: the root and, on each side, the ankle and the toe (SMPL's pelvis and
/// joints 7, 10 on the left, 8, 11 on the right).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PfcJoints {
    /// The root (SMPL joint 0, the pelvis).
    pub root: usize,
    /// Left ankle and left toe.
    pub left: [usize; 2],
    /// Right ankle and right toe.
    pub right: [usize; 2],
}

/// Which joints of a motion are its feet, found by name.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Feet {
    /// Every foot joint (heels, toes, ankles, paws, feet), for the foot-skate ratio.
    pub contacts: Vec<usize>,
    /// The joint at the top of each foot (ankles; a dog's paws, a centipede's feet), for travel.
    pub ankles: Vec<usize>,
    /// The joints PFC judges, where the motion has one ankle and one toe on each side.
    pub pfc: Option<PfcJoints>,
}

/// The name words that make a joint a foot joint.
const FOOT_WORDS: [&str; 6] = ["heel", "toe", "ankle", "foot", "feet", "paw"];

/// Which side a (lower-case) joint name puts it on: `Some(true)` left, `Some(false)` right, from
/// `left`/`right` anywhere in it or an `l`/`r` word (`l_ankle`, `foot.r`).
fn side(lower: &str) -> Option<bool> {
    let word = |w: &str| {
        lower
            .split(|c: char| !c.is_ascii_alphanumeric())
            .any(|t| t == w)
    };
    let left = lower.contains("left") || word("l");
    let right = lower.contains("right") || word("r");
    match (left, right) {
        (true, false) => Some(true),
        (false, true) => Some(false),
        _ => None,
    }
}

impl Feet {
    /// The feet of a motion whose joints (root first) are named `names`: a foot joint is one
    /// whose name holds `heel`, `toe`, `ankle`, `foot`, `feet` or `paw` (any case); the top of a
    /// foot is an `ankle`, else a `paw` or `foot` that is no toe or heel; PFC's toe on a side is
    /// its first `toe` that is no toe's end or tip. `None` when no joint is a foot (a plant).
    pub fn find(names: &[&str]) -> Option<Feet> {
        let lower: Vec<String> = names.iter().map(|n| n.to_ascii_lowercase()).collect();
        let contacts: Vec<usize> = (0..names.len())
            .filter(|&i| FOOT_WORDS.iter().any(|w| lower[i].contains(w)))
            .collect();
        if contacts.is_empty() {
            return None;
        }
        let is = |i: usize, w: &str| lower[i].contains(w);
        let toe_or_heel = |i: usize| is(i, "toe") || is(i, "heel");
        let mut ankles: Vec<usize> = contacts
            .iter()
            .copied()
            .filter(|&i| is(i, "ankle"))
            .collect();
        if ankles.is_empty() {
            ankles = contacts
                .iter()
                .copied()
                .filter(|&i| !toe_or_heel(i) && (is(i, "paw") || is(i, "foot") || is(i, "feet")))
                .collect();
        }
        let pfc_side = |left: bool| -> Option<[usize; 2]> {
            let on_side = |i: &&usize| side(&lower[**i]) == Some(left);
            let mut side_ankles = ankles.iter().filter(on_side);
            let ankle = *side_ankles.next()?;
            if side_ankles.next().is_some() {
                return None;
            }
            let toe = *contacts
                .iter()
                .filter(on_side)
                .find(|&&i| is(i, "toe") && !is(i, "end") && !is(i, "tip") && !is(i, "nub"))?;
            Some([ankle, toe])
        };
        let pfc = match (pfc_side(true), pfc_side(false)) {
            (Some(left), Some(right)) => Some(PfcJoints {
                root: 0,
                left,
                right,
            }),
            _ => None,
        };
        Some(Feet {
            contacts,
            ankles,
            pfc,
        })
    }
}

fn at(positions: &[Vec3], joint_count: usize, frame: usize, joint: usize) -> DVec3 {
    positions[frame * joint_count + joint].as_dvec3()
}

/// Horizontal distance between two points, metres.
fn flat(a: DVec3, b: DVec3) -> f64 {
    ((b.x - a.x).powi(2) + (b.z - a.z).powi(2)).sqrt()
}

/// The foot-skate ratio of `feet` (joint indices) over a motion at `fps`, in `[0, 1]`; `None`
/// when no foot joint comes near the floor.
pub fn skate_ratio(
    positions: &[Vec3],
    joint_count: usize,
    fps: f64,
    feet: &[usize],
) -> Option<f64> {
    let frames = positions.len() / joint_count;
    let (mut near, mut skating) = (0usize, 0usize);
    for f in 0..frames.saturating_sub(1) {
        for &j in feet {
            let p = at(positions, joint_count, f, j);
            if p.y > NEAR_FLOOR_M {
                continue;
            }
            near += 1;
            if flat(p, at(positions, joint_count, f + 1, j)) * fps > SKATE_SPEED_M_S {
                skating += 1;
            }
        }
    }
    (near > 0).then(|| skating as f64 / near as f64)
}

/// EDGE's PFC of a motion sampled at [`PFC_FPS`] (see the module docs); 0 for fewer than three
/// frames.
pub fn pfc(positions: &[Vec3], joint_count: usize, joints: PfcJoints) -> f64 {
    let frames = positions.len() / joint_count;
    if frames < 3 {
        return 0.0;
    }
    let fps = PFC_FPS;
    let p = |f: usize, j: usize| at(positions, joint_count, f, j);
    let root_a: Vec<f64> = (0..frames - 2)
        .map(|i| {
            let v0 = (p(i + 1, joints.root) - p(i, joints.root)) * fps;
            let v1 = (p(i + 2, joints.root) - p(i + 1, joints.root)) * fps;
            let mut a = (v1 - v0) * fps;
            a.y = a.y.max(0.0);
            a.length()
        })
        .collect();
    let scaling = root_a.iter().copied().fold(0.0f64, f64::max);
    if scaling <= 0.0 {
        return 0.0;
    }
    let speed = |i: usize, j: usize| flat(p(i + 1, j), p(i + 2, j));
    let total: f64 = root_a
        .iter()
        .enumerate()
        .map(|(i, a)| {
            let l = speed(i, joints.left[0]).min(speed(i, joints.left[1]));
            let r = speed(i, joints.right[0]).min(speed(i, joints.right[1]));
            l * r * a / scaling
        })
        .sum();
    total / (frames - 2) as f64 * 10_000.0
}

/// Horizontal path length of `joints`, summed, per minute of motion at `fps` (m/min); 0 for a
/// motion of one frame.
pub fn foot_travel_m_per_min(
    positions: &[Vec3],
    joint_count: usize,
    fps: f64,
    joints: &[usize],
) -> f64 {
    let frames = positions.len() / joint_count;
    if frames < 2 {
        return 0.0;
    }
    let path: f64 = (0..frames - 1)
        .flat_map(|f| joints.iter().map(move |&j| (f, j)))
        .map(|(f, j)| {
            flat(
                at(positions, joint_count, f, j),
                at(positions, joint_count, f + 1, j),
            )
        })
        .sum();
    path / ((frames - 1) as f64 / fps / 60.0)
}

/// The times (seconds) one foot, given as its joints, touches down (see the module docs).
pub fn touchdowns_s(
    positions: &[Vec3],
    joint_count: usize,
    fps: f64,
    foot: &[usize],
    floor_y: f64,
) -> Vec<f64> {
    let frames = positions.len() / joint_count;
    let mut out = Vec::new();
    let airborne = (AIRBORNE_S * fps).ceil() as usize;
    let mut up_frames = 0usize;
    for f in 0..frames.saturating_sub(1) {
        let lowest = foot
            .iter()
            .map(|&j| at(positions, joint_count, f, j).y - floor_y)
            .fold(f64::INFINITY, f64::min);
        let fastest = foot
            .iter()
            .map(|&j| {
                (at(positions, joint_count, f + 1, j) - at(positions, joint_count, f, j)).length()
                    * fps
            })
            .fold(0.0f64, f64::max);
        if lowest <= DOWN_HEIGHT_M && fastest <= DOWN_SPEED_M_S {
            if up_frames >= airborne {
                out.push(f as f64 / fps);
            }
            up_frames = 0;
        } else {
            up_frames += 1;
        }
    }
    out
}

/// The share of `times_s` within `tolerance_s` of a beat of `beats_s` (sorted); `None` for no
/// times.
pub fn share_near_beats(times_s: &[f64], beats_s: &[f64], tolerance_s: f64) -> Option<f64> {
    if times_s.is_empty() {
        return None;
    }
    let near = times_s
        .iter()
        .filter(|&&t| {
            let i = beats_s.partition_point(|&b| b < t);
            let after = beats_s.get(i).map_or(f64::INFINITY, |b| b - t);
            let before = i.checked_sub(1).map_or(f64::INFINITY, |k| t - beats_s[k]);
            after.min(before) <= tolerance_s
        })
        .count();
    Some(near as f64 / times_s.len() as f64)
}

/// The lowest height any of `joints` reaches over the motion, metres.
pub fn lowest_m(positions: &[Vec3], joint_count: usize, joints: &[usize]) -> f64 {
    let frames = positions.len() / joint_count;
    let mut lowest = f64::INFINITY;
    for f in 0..frames {
        for &j in joints {
            lowest = lowest.min(f64::from(positions[f * joint_count + j].y));
        }
    }
    lowest
}

/// A motion at `fps` resampled to `to_fps` by linear interpolation between frames (what PFC's
/// 30 fps asks of a 60 fps export: every other frame), over the same span.
pub fn resample(positions: &[Vec3], joint_count: usize, fps: f64, to_fps: f64) -> Vec<Vec3> {
    let frames = positions.len() / joint_count;
    if frames == 0 {
        return Vec::new();
    }
    let duration_s = (frames - 1) as f64 / fps;
    let count = (duration_s * to_fps + 1e-9).floor() as usize + 1;
    let mut out = Vec::with_capacity(count * joint_count);
    for k in 0..count {
        let x = k as f64 / to_fps * fps;
        let i = (x.floor() as usize).min(frames - 1);
        let t = (x - i as f64) as f32;
        let j = (i + 1).min(frames - 1);
        for n in 0..joint_count {
            let a = positions[i * joint_count + n];
            let b = positions[j * joint_count + n];
            out.push(a.lerp(b, t));
        }
    }
    out
}

#[cfg(test)]
mod tests;
