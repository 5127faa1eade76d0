//! Metrics that judge a dance against its music: the Beat Alignment Score and RMS jerk; the foot
//! measures (foot skate, PFC, foot travel) are in [`feet`].
//!
//! Touch this to add a metric, or if a published protocol changes. Both take joint positions
//! sampled at a fixed frame rate, `frames × joints` flattened frame by frame (metres).
//!
//! **Beat Alignment Score** (the Bailando protocol, Li et al. 2022, `utils/metrics_new.py`):
//! the kinematic speed `v_i` = mean over joints of `|P_{i+1} − P_i|` (per frame), smoothed by a
//! Gaussian of σ = 5 frames (scipy's `gaussian_filter1d`: truncated at 4σ, edges mirrored
//! half-sample); kinematic beats are its strict local minima (never the first or last sample);
//! the score is the mean over music beats of `exp(−d² / 2σ²)`, σ = 3 frames, with `d` the distance
//! in frames from the beat (its time × fps, rounded) to the nearest kinematic beat. Music beats
//! outside the motion are left out; with no kinematic beat at all every beat scores 0. Bailando
//! evaluates at 60 fps, so sample at 60 fps to compare with its numbers.
//!
//! **RMS jerk**: the third derivative of every joint's position by the forward difference
//! `(P_{i+3} − 3P_{i+2} + 3P_{i+1} − P_i)·fps³` (m/s³; exact for cubics), its length RMS over
//! joints and frames.

pub mod feet;

use glam::Vec3;

/// Gaussian σ (frames) that smooths the kinematic speed, as in Bailando.
pub const SPEED_SMOOTHING_FRAMES: f64 = 5.0;
/// Gaussian σ (frames) of the per-beat alignment score, as in Bailando.
pub const ALIGNMENT_SIGMA_FRAMES: f64 = 3.0;

/// Mean joint speed between consecutive frames (distance per frame, metres); `frames − 1` values.
pub fn kinematic_speed(positions: &[Vec3], joint_count: usize) -> Vec<f64> {
    assert!(joint_count > 0, "at least one joint");
    let frames = positions.len() / joint_count;
    (1..frames)
        .map(|i| {
            let a = &positions[(i - 1) * joint_count..i * joint_count];
            let b = &positions[i * joint_count..(i + 1) * joint_count];
            a.iter()
                .zip(b)
                .map(|(p, q)| f64::from((*q - *p).length()))
                .sum::<f64>()
                / joint_count as f64
        })
        .collect()
}

/// `signal` smoothed by a Gaussian of `sigma` samples, as scipy's `gaussian_filter1d` does by
/// default: kernel truncated at `4σ` (radius `⌊4σ + 0.5⌋`), normalised, edges reflected
/// half-sample (`d c b a | a b c d | d c b a`).
pub fn gaussian_smooth(signal: &[f64], sigma: f64) -> Vec<f64> {
    let n = signal.len();
    if n == 0 || sigma <= 0.0 {
        return signal.to_vec();
    }
    let radius = (4.0 * sigma + 0.5) as isize;
    let mut kernel: Vec<f64> = (-radius..=radius)
        .map(|x| (-0.5 * (x as f64 / sigma).powi(2)).exp())
        .collect();
    let total: f64 = kernel.iter().sum();
    kernel.iter_mut().for_each(|k| *k /= total);
    let reflect = |mut i: isize| -> usize {
        let n = n as isize;
        let period = 2 * n;
        i = i.rem_euclid(period);
        if i >= n {
            (period - 1 - i) as usize
        } else {
            i as usize
        }
    };
    (0..n as isize)
        .map(|i| {
            kernel
                .iter()
                .zip(-radius..=radius)
                .map(|(k, o)| k * signal[reflect(i + o)])
                .sum()
        })
        .collect()
}

/// Indices of the strict local minima of `signal` (`x[i] < x[i−1]` and `x[i] < x[i+1]`; the ends
/// never count), as scipy's `argrelextrema(x, np.less)`.
pub fn local_minima(signal: &[f64]) -> Vec<usize> {
    (1..signal.len().saturating_sub(1))
        .filter(|&i| signal[i] < signal[i - 1] && signal[i] < signal[i + 1])
        .collect()
}

/// Kinematic beats of a motion: frames where the smoothed mean joint speed has a local minimum.
pub fn kinematic_beats(positions: &[Vec3], joint_count: usize) -> Vec<usize> {
    let speed = gaussian_smooth(
        &kinematic_speed(positions, joint_count),
        SPEED_SMOOTHING_FRAMES,
    );
    local_minima(&speed)
}

/// The Beat Alignment Score of a motion (`frames × joints` positions at `fps`) against music beats
/// (seconds), in `[0, 1]`; see the module docs. `None` when no music beat falls inside the motion.
pub fn beat_alignment_score(
    positions: &[Vec3],
    joint_count: usize,
    fps: f64,
    beats_s: &[f64],
) -> Option<f64> {
    let frames = positions.len() / joint_count;
    let kinematic = kinematic_beats(positions, joint_count);
    let music: Vec<f64> = beats_s
        .iter()
        .map(|t| (t * fps).round())
        .filter(|f| *f >= 0.0 && *f < frames as f64)
        .collect();
    if music.is_empty() {
        return None;
    }
    let two_sigma_sq = 2.0 * ALIGNMENT_SIGMA_FRAMES * ALIGNMENT_SIGMA_FRAMES;
    let total: f64 = music
        .iter()
        .map(|&b| {
            let i = kinematic.partition_point(|&k| (k as f64) < b);
            let mut d = f64::INFINITY;
            if i < kinematic.len() {
                d = d.min(kinematic[i] as f64 - b);
            }
            if i > 0 {
                d = d.min(b - kinematic[i - 1] as f64);
            }
            (-d * d / two_sigma_sq).exp()
        })
        .sum();
    Some(total / music.len() as f64)
}

/// RMS jerk of a motion (`frames × joints` positions at `fps`), m/s³; 0 with fewer than 4 frames.
pub fn rms_jerk(positions: &[Vec3], joint_count: usize, fps: f64) -> f64 {
    let frames = positions.len() / joint_count;
    if frames < 4 {
        return 0.0;
    }
    let fps3 = fps * fps * fps;
    let at = |f: usize, j: usize| positions[f * joint_count + j].as_dvec3();
    let mut sum = 0.0;
    for f in 0..frames - 3 {
        for j in 0..joint_count {
            let d3 = at(f + 3, j) - 3.0 * at(f + 2, j) + 3.0 * at(f + 1, j) - at(f, j);
            sum += (d3 * fps3).length_squared();
        }
    }
    (sum / ((frames - 3) * joint_count) as f64).sqrt()
}

#[cfg(test)]
mod tests;
