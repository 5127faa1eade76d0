//! Key poses into postures: near-duplicates merged, each posture named after the joints it turns
//! most.
//!
//! Touch this to merge or name differently. Two poses are near-duplicates when no joint's
//! rotations differ by more than the merge angle; clusters grow in time order (each pose joins
//! the first cluster whose first pose is that near, else starts one), and each cluster keeps its
//! medoid (the member whose largest distance to the others is smallest). A posture is the
//! medoid's rotations (joints turned less than [`STILL_RAD`] left out), its name the motion's
//! name and the two joints turned most (`waltz_left_shoulder_right_knee`), made unique.

use crate::pose::{Pose, Posture, angle_between};
use crate::skeleton::Skeleton;

/// Rotations smaller than this are not part of a posture, radians.
pub const STILL_RAD: f32 = 1e-3;

/// A merged key pose.
#[derive(Clone, Debug)]
pub struct Cluster {
    /// Indices (into the key poses given) of its members, in time order.
    pub members: Vec<usize>,
    /// The member that stands for it.
    pub medoid: usize,
}

/// Largest angle between two poses' rotations of any one joint, radians.
pub fn distance(a: &Pose, b: &Pose) -> f32 {
    a.max_angle_to(b)
}

/// Key poses grouped into near-duplicates within `merge_rad` (see the module docs).
pub fn cluster(poses: &[Pose], merge_rad: f32) -> Vec<Cluster> {
    let mut clusters: Vec<Cluster> = Vec::new();
    for (i, pose) in poses.iter().enumerate() {
        match clusters
            .iter_mut()
            .find(|c| distance(&poses[c.members[0]], pose) <= merge_rad)
        {
            Some(c) => c.members.push(i),
            None => clusters.push(Cluster {
                members: vec![i],
                medoid: i,
            }),
        }
    }
    for c in &mut clusters {
        c.medoid = *c
            .members
            .iter()
            .min_by(|&&a, &&b| {
                let spread = |x: usize| {
                    c.members
                        .iter()
                        .map(|&y| distance(&poses[x], &poses[y]))
                        .fold(0.0f32, f32::max)
                };
                spread(a).total_cmp(&spread(b))
            })
            .expect("a cluster has members");
    }
    clusters
}

/// A name for `pose`: `prefix` and the two joints it turns most (`prefix_rest` if none turns),
/// with `_2`, `_3`… added while `taken` says the name is used.
pub fn name(
    prefix: &str,
    pose: &Pose,
    skeleton: &Skeleton,
    taken: impl Fn(&str) -> bool,
) -> String {
    let mut turned: Vec<(f32, usize)> = pose
        .rotations
        .iter()
        .enumerate()
        .map(|(j, r)| (angle_between(glam::Vec3::ZERO, *r), j))
        .filter(|(a, _)| *a > 0.05)
        .collect();
    turned.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    let mut base = prefix.to_owned();
    if turned.is_empty() {
        base.push_str("_rest");
    }
    for (_, j) in turned.iter().take(2) {
        base.push('_');
        base.push_str(&skeleton.joints()[*j].name);
    }
    let base: String = base
        .chars()
        .map(|c| {
            if c.is_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect();
    let mut candidate = base.clone();
    let mut n = 2;
    while taken(&candidate) {
        candidate = format!("{base}_{n}");
        n += 1;
    }
    candidate
}

/// The posture of a key pose: its rotations, joints turned less than [`STILL_RAD`] left out.
pub fn posture(name: String, description: String, pose: &Pose) -> Posture {
    let mut posture = Posture::from_pose(name, pose, STILL_RAD);
    posture.description = description;
    posture
}
