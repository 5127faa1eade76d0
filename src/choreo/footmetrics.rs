//! Measures of footwork: foot skate, PFC (EDGE's physical foot contact score), foot travel, the
//! feet's touchdowns and how near the beats they fall, and how low the feet go.
//!
//! Touch this to add a foot measure, or if EDGE's protocol changes. Every function takes joint
//! positions at a fixed frame rate, `frames × joints` flattened frame by frame (metres, Y up), as
//! [`super::metrics`] does, and the indices of the joints to judge.
//!
//! * **Foot-skate ratio**: of the (frame, foot joint) pairs where the joint is within
//!   [`NEAR_FLOOR_M`] (3 cm) of the floor, the share in which it moves faster than
//!   [`SKATE_SPEED_M_S`] (5 cm/s) horizontally, the speed taken from frame `i` to `i + 1`.
//! * **PFC**, exactly as EDGE's `eval/eval_pfc.py` (Tseng et al. 2023) with Y up: the root's
//!   acceleration by second differences (`(P_{i+2} − 2P_{i+1} + P_i)·fps²`), its downward part
//!   clamped to 0, its length divided by its largest over the motion; each foot's horizontal speed
//!   as the distance per frame from `i + 1` to `i + 2` of its ankle and of its toe, the smaller of
//!   the two; the mean over frames of `left · right · root acceleration`, times 10⁴. EDGE samples
//!   at 30 fps (distances per frame depend on it) and maps SMPL's ankles and feet (joints 7, 10, 8,
//!   11): here ankles and toes. A root that never accelerates scores 0 (EDGE divides 0 by 0).
//! * **Foot travel**: the horizontal path length of the given joints (both ankles), summed, per
//!   minute.
//! * **Touchdowns**: a foot is *down* in a frame when its lowest joint is within
//!   [`DOWN_HEIGHT_M`] of the floor and none of its joints moves faster than [`DOWN_SPEED_M_S`]
//!   to the next frame; a touchdown is a frame down after at least [`AIRBORNE_S`] not down.

use glam::Vec3;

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

fn at(positions: &[Vec3], joint_count: usize, frame: usize, joint: usize) -> glam::DVec3 {
    positions[frame * joint_count + joint].as_dvec3()
}

/// The foot-skate ratio of `feet` (joint indices) over a motion at `fps`, with the floor at
/// `floor_y`; `None` when no foot joint comes near the floor.
pub fn skate_ratio(
    positions: &[Vec3],
    joint_count: usize,
    fps: f64,
    feet: &[usize],
    floor_y: f64,
) -> Option<f64> {
    let frames = positions.len() / joint_count;
    let (mut near, mut skating) = (0usize, 0usize);
    for f in 0..frames.saturating_sub(1) {
        for &j in feet {
            let p = at(positions, joint_count, f, j);
            if p.y - floor_y > NEAR_FLOOR_M {
                continue;
            }
            near += 1;
            let q = at(positions, joint_count, f + 1, j);
            let speed = ((q.x - p.x).powi(2) + (q.z - p.z).powi(2)).sqrt() * fps;
            if speed > SKATE_SPEED_M_S {
                skating += 1;
            }
        }
    }
    (near > 0).then(|| skating as f64 / near as f64)
}

/// EDGE's PFC of a motion sampled at [`PFC_FPS`]: `root` the pelvis, `left` and `right` each an
/// ankle and a toe (see the module docs). 0 for fewer than three frames.
pub fn pfc(
    positions: &[Vec3],
    joint_count: usize,
    root: usize,
    left: [usize; 2],
    right: [usize; 2],
) -> f64 {
    let frames = positions.len() / joint_count;
    if frames < 3 {
        return 0.0;
    }
    let dt = 1.0 / PFC_FPS;
    let p = |f: usize, j: usize| at(positions, joint_count, f, j);
    let root_a: Vec<f64> = (0..frames - 2)
        .map(|i| {
            let v0 = (p(i + 1, root) - p(i, root)) / dt;
            let v1 = (p(i + 2, root) - p(i + 1, root)) / dt;
            let mut a = (v1 - v0) / dt;
            a.y = a.y.max(0.0);
            a.length()
        })
        .collect();
    let scaling = root_a.iter().copied().fold(0.0f64, f64::max);
    if scaling <= 0.0 {
        return 0.0;
    }
    let flat = |f: usize, j: usize| {
        let d = p(f + 2, j) - p(f + 1, j);
        (d.x * d.x + d.z * d.z).sqrt()
    };
    let total: f64 = (0..frames - 2)
        .map(|i| {
            let l = flat(i, left[0]).min(flat(i, left[1]));
            let r = flat(i, right[0]).min(flat(i, right[1]));
            l * r * root_a[i] / scaling
        })
        .sum();
    total / (frames - 2) as f64 * 10_000.0
}

/// PFC as EDGE reports it over many clips: the mean of [`pfc`] over consecutive windows of
/// `window_frames` frames (EDGE's clips are up to 30 s, 900 frames); a last window shorter than
/// half a window joins the one before.
pub fn pfc_windowed(
    positions: &[Vec3],
    joint_count: usize,
    window_frames: usize,
    root: usize,
    left: [usize; 2],
    right: [usize; 2],
) -> f64 {
    let frames = positions.len() / joint_count;
    let window = window_frames.max(3);
    let mut bounds = Vec::new();
    let mut start = 0;
    while start < frames {
        let mut end = (start + window).min(frames);
        if frames - end < window / 2 {
            end = frames;
        }
        bounds.push((start, end));
        start = end;
    }
    if bounds.is_empty() {
        return 0.0;
    }
    let sum: f64 = bounds
        .iter()
        .map(|&(a, b)| {
            pfc(
                &positions[a * joint_count..b * joint_count],
                joint_count,
                root,
                left,
                right,
            )
        })
        .sum();
    sum / bounds.len() as f64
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
    let mut path = 0.0;
    for f in 0..frames - 1 {
        for &j in joints {
            let d = at(positions, joint_count, f + 1, j) - at(positions, joint_count, f, j);
            path += (d.x * d.x + d.z * d.z).sqrt();
        }
    }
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
/// 30 fps asks of a 60 fps export).
pub fn resample(positions: &[Vec3], joint_count: usize, fps: f64, to_fps: f64) -> Vec<Vec3> {
    let frames = positions.len() / joint_count;
    if frames == 0 {
        return Vec::new();
    }
    let duration = (frames - 1) as f64 / fps;
    let count = (duration * to_fps + 1e-9).floor() as usize + 1;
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
