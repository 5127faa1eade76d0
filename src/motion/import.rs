//! A motion into postures: key poses found ([`super::keyposes`]), turned to face forward, merged
//! and named ([`super::cluster`]); and the motion as a dance (`DANCE.toml`) of those postures on
//! a song's beats.
//!
//! Touch this to change what an import makes. Postures face forward: the hips' turn about the
//! vertical is where the dancer faces, which belongs to the footwork, so each key pose keeps only
//! the hips' tilt. Names never take a name the model's presets use.

use std::path::Path;

use glam::{Quat, Vec3};

use super::clip::Clip;
use super::cluster::{self, Cluster};
use super::keyposes;
use crate::choreo::send::assign_send_times;
use crate::choreo::timeline::{Keyframe, Timeline};
use crate::model::Model;
use crate::pose::{Layer, Pose, Posture, PosturePool};
use crate::skeleton::Skeleton;
use crate::skeleton::limits::rotation_vector;

/// Default merge angle: key poses no joint of which differs by more are one posture, radians.
pub const DEFAULT_MERGE_RAD: f32 = 0.1;

/// How to import.
#[derive(Clone, Debug, PartialEq)]
pub struct ImportSettings {
    /// Key poses within this angle merge (see [`cluster::cluster`]), radians.
    pub merge_rad: f32,
    /// A song's beats, seconds: key poses there instead of at the kinematic beats.
    pub beats_s: Option<Vec<f64>>,
}

impl Default for ImportSettings {
    fn default() -> Self {
        Self {
            merge_rad: DEFAULT_MERGE_RAD,
            beats_s: None,
        }
    }
}

/// One key pose of the motion.
#[derive(Clone, Debug, PartialEq)]
pub struct KeyPose {
    /// Its frame in the motion.
    pub frame: usize,
    /// Its time, seconds: the song's beat it was taken at, else its frame's time.
    pub time_s: f64,
    /// The posture it became (index into [`Import::postures`]).
    pub posture: usize,
}

/// What a motion became.
#[derive(Clone, Debug)]
pub struct Import {
    /// The postures, in order of first appearance.
    pub postures: Vec<Posture>,
    /// Every key pose, in time order.
    pub key_poses: Vec<KeyPose>,
}

/// The pose with the hips' turn about the vertical taken out (their tilt kept).
pub fn face_forward(pose: &Pose, skeleton: &Skeleton) -> Pose {
    let mut out = pose.clone();
    let root = skeleton.root().index();
    let q = Quat::from_scaled_axis(pose.rotations[root]);
    let heading = Quat::from_xyzw(0.0, q.y, 0.0, q.w).normalize();
    if heading.is_finite() {
        out.rotations[root] = rotation_vector(heading.inverse() * q);
    }
    out.root_translation = Vec3::ZERO;
    out
}

/// The key poses of `clip` as postures of `skeleton` (see the module docs). `presets` holds the
/// names new postures must not take.
pub fn import(
    clip: &Clip,
    skeleton: &Skeleton,
    presets: &PosturePool,
    settings: &ImportSettings,
) -> Import {
    // Key poses at the song's beats land on the beats; at kinematic beats, on their frames.
    let (frames, times_s): (Vec<usize>, Vec<f64>) = match &settings.beats_s {
        Some(beats) => keyposes::beat_frames(beats, clip.poses.len(), clip.fps)
            .into_iter()
            .unzip(),
        None => {
            let positions: Vec<Vec3> = clip
                .poses
                .iter()
                .flat_map(|p| p.positions(skeleton))
                .collect();
            keyposes::kinematic_beats(&positions, skeleton.len(), clip.fps)
                .into_iter()
                .map(|f| (f, f as f64 / clip.fps))
                .unzip()
        }
    };
    let poses: Vec<Pose> = frames
        .iter()
        .map(|&f| face_forward(&clip.poses[f], skeleton))
        .collect();
    let clusters: Vec<Cluster> = cluster::cluster(&poses, settings.merge_rad);
    let stem = clip
        .path
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("motion")
        .to_owned();
    let file = clip
        .path
        .file_name()
        .map_or_else(|| stem.clone(), |f| f.to_string_lossy().into_owned());
    let mut postures: Vec<Posture> = Vec::with_capacity(clusters.len());
    let mut posture_of = vec![0usize; poses.len()];
    for (c, cluster) in clusters.iter().enumerate() {
        let pose = &poses[cluster.medoid];
        let name = cluster::name(&stem, pose, skeleton, |n| {
            presets.get(n).is_some() || postures.iter().any(|p| p.name == n)
        });
        let mut turned: Vec<(f32, &str)> = pose
            .rotations
            .iter()
            .enumerate()
            .map(|(j, r)| (r.length(), skeleton.joints()[j].name.as_str()))
            .filter(|(a, _)| *a > 0.05)
            .collect();
        turned.sort_by(|a, b| b.0.total_cmp(&a.0));
        let most: Vec<String> = turned
            .iter()
            .take(3)
            .map(|(a, n)| format!("{n} {a:.2} rad"))
            .collect();
        let description = format!(
            "key pose of {file} at {:.2} s ({} alike){}{}",
            times_s[cluster.medoid],
            cluster.members.len(),
            if most.is_empty() { "" } else { ": " },
            most.join(", ")
        );
        postures.push(cluster::posture(name, description, pose));
        for &m in &cluster.members {
            posture_of[m] = c;
        }
    }
    let key_poses = frames
        .iter()
        .enumerate()
        .map(|(i, &frame)| KeyPose {
            frame,
            time_s: times_s[i],
            posture: posture_of[i],
        })
        .collect();
    Import {
        postures,
        key_poses,
    }
}

/// The imported motion as a dance on the beats its key poses came from: each key pose's posture
/// landing at its time, sent as the scheduler sends (`model_name` and `song` go in the file).
/// `model`'s pool must hold the imported postures.
pub fn dance(import: &Import, model: &Model, model_name: &str, song: Option<&Path>) -> Timeline {
    let mut keyframes: Vec<Keyframe> = import
        .key_poses
        .iter()
        .map(|k| Keyframe {
            time_s: (k.time_s * 1e6).round() / 1e6,
            send_s: (k.time_s * 1e6).round() / 1e6,
            layers: vec![Layer {
                posture: import.postures[k.posture].name.clone(),
                extent: 1.0,
            }],
            style: None,
            source: "import".to_owned(),
        })
        .collect();
    assign_send_times(&mut keyframes, model, &[]);
    Timeline {
        model: model_name.to_owned(),
        song: song.map(Path::to_path_buf),
        keyframes,
        ..Default::default()
    }
}
