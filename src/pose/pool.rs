//! Postures and the pool that holds a model's presets and the user's own postures.
//!
//! Touch this to change how postures scale, layer or mirror. A [`Posture`] lists only the joints it
//! moves; applied with extent `e` each rotation vector `r` becomes `e·r` (`e = 0.5` half, `1` as
//! stored, `> 1` exaggerated; the UI allows `0…2`), its angle capped just short of a half turn. Layers combine by composing rotations per joint,
//! each layer on top of those below: `q = q_layer(e·r) · q_below`.

use glam::{Quat, Vec3};

use super::{Pose, mirror_joint, mirror_name, mirror_rotation};
use crate::skeleton::limits::rotation_vector;
use crate::skeleton::{JointId, Skeleton};

/// Highest extent the UI and the files allow.
pub const MAX_EXTENT: f32 = 2.0;

/// Largest angle a scaled posture turns one joint, radians: just short of a half turn. Beyond π a
/// rotation vector names the same orientation as a shorter turn the other way, so an exaggerated
/// raise of the arms (2.6 rad × 1.5) would wrap round to an arm across the body, and a body moving
/// there would pass through every joint limit on the way. Exaggeration saturates here instead.
pub const MAX_JOINT_ANGLE_RAD: f32 = std::f32::consts::PI - 0.01;

/// A named posture: rotations (relative to rest) of the joints it moves.
#[derive(Clone, Debug, PartialEq)]
pub struct Posture {
    /// Unique name within its pool (`raise_arms`).
    pub name: String,
    /// One line for people.
    pub description: String,
    /// The joints it moves and their rotation vectors, radians, in joint order.
    pub rotations: Vec<(JointId, Vec3)>,
}

/// One layer of a mix: a posture at an extent.
#[derive(Clone, Debug, PartialEq)]
pub struct Layer {
    /// Posture name in the pool.
    pub posture: String,
    /// Extent, `0…2`.
    pub extent: f32,
}

impl Posture {
    /// Builds a posture from the rotations of every joint of `pose` that differs from rest by more
    /// than `threshold_rad` (how a dragged pose becomes a stored posture).
    pub fn from_pose(name: impl Into<String>, pose: &Pose, threshold_rad: f32) -> Self {
        let rotations = pose
            .rotations
            .iter()
            .enumerate()
            .filter(|(_, r)| r.length() > threshold_rad)
            .map(|(i, r)| (JointId(i as u16), *r))
            .collect();
        Self {
            name: name.into(),
            description: String::new(),
            rotations,
        }
    }

    /// Names of the joints it moves.
    pub fn joint_names<'s>(&self, skeleton: &'s Skeleton) -> Vec<&'s str> {
        self.rotations
            .iter()
            .map(|(id, _)| skeleton.joint(*id).name.as_str())
            .collect()
    }

    /// The rest pose with this posture applied at `extent`.
    pub fn to_pose(&self, skeleton: &Skeleton, extent: f32) -> Pose {
        let mut pose = Pose::rest(skeleton.len());
        self.apply_layer(&mut pose, extent);
        pose
    }

    /// Applies this posture at `extent` on top of `pose` (`q = q(e·r) · q_pose` per joint moved),
    /// each scaled rotation capped at [`MAX_JOINT_ANGLE_RAD`].
    pub fn apply_layer(&self, pose: &mut Pose, extent: f32) {
        for &(id, r) in &self.rotations {
            let scaled = (r * extent).clamp_length_max(MAX_JOINT_ANGLE_RAD);
            let below = pose.rotations[id.index()];
            pose.rotations[id.index()] = if below == Vec3::ZERO {
                scaled
            } else {
                rotation_vector(Quat::from_scaled_axis(scaled) * Quat::from_scaled_axis(below))
            };
        }
    }

    /// The same posture on the other side of the body (left and right swapped and reflected).
    pub fn mirrored(&self, skeleton: &Skeleton, name: impl Into<String>) -> Posture {
        let mut rotations: Vec<(JointId, Vec3)> = self
            .rotations
            .iter()
            .map(|&(id, r)| (mirror_joint(skeleton, id), mirror_rotation(r)))
            .collect();
        rotations.sort_by_key(|(id, _)| *id);
        Posture {
            name: name.into(),
            description: format!("{} (mirrored)", self.description),
            rotations,
        }
    }
}

/// Error for a name the pool does not hold.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("no posture named `{name}`{}", suggestion.as_ref().map(|s| format!(" (did you mean `{s}`?)")).unwrap_or_default())]
pub struct UnknownPosture {
    /// The name asked for.
    pub name: String,
    /// The nearest name the pool does hold.
    pub suggestion: Option<String>,
}

/// The postures of one model, in a stable order (presets first, then the user's).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PosturePool {
    postures: Vec<Posture>,
}

impl PosturePool {
    /// A pool holding `postures`, in that order.
    pub fn new(postures: Vec<Posture>) -> Self {
        Self { postures }
    }

    /// All postures.
    pub fn postures(&self) -> &[Posture] {
        &self.postures
    }

    /// Number of postures.
    pub fn len(&self) -> usize {
        self.postures.len()
    }

    /// Whether the pool is empty.
    pub fn is_empty(&self) -> bool {
        self.postures.is_empty()
    }

    /// The posture called `name`.
    pub fn get(&self, name: &str) -> Option<&Posture> {
        self.postures.iter().find(|p| p.name == name)
    }

    /// The posture called `name`, or an error that suggests the nearest name.
    pub fn require(&self, name: &str) -> Result<&Posture, UnknownPosture> {
        self.get(name).ok_or_else(|| UnknownPosture {
            name: name.to_owned(),
            suggestion: crate::fsutil::nearest(name, self.postures.iter().map(|p| p.name.as_str())),
        })
    }

    /// Adds a posture, replacing one of the same name in place.
    pub fn insert(&mut self, posture: Posture) {
        match self.postures.iter_mut().find(|p| p.name == posture.name) {
            Some(slot) => *slot = posture,
            None => self.postures.push(posture),
        }
    }

    /// Removes and returns the posture called `name`.
    pub fn remove(&mut self, name: &str) -> Option<Posture> {
        let i = self.postures.iter().position(|p| p.name == name)?;
        Some(self.postures.remove(i))
    }

    /// Renames a posture; `false` if `from` is missing or `to` is taken.
    pub fn rename(&mut self, from: &str, to: &str) -> bool {
        if self.get(to).is_some() {
            return false;
        }
        match self.postures.iter_mut().find(|p| p.name == from) {
            Some(p) => {
                p.name = to.to_owned();
                true
            }
            None => false,
        }
    }

    /// A layered mix of several postures on the rest pose, bottom layer first.
    pub fn mix(&self, skeleton: &Skeleton, layers: &[Layer]) -> Result<Pose, UnknownPosture> {
        let mut pose = Pose::rest(skeleton.len());
        for layer in layers {
            self.require(&layer.posture)?
                .apply_layer(&mut pose, layer.extent);
        }
        Ok(pose)
    }

    /// The posture on the other side of the body: the posture named with left and right swapped
    /// ([`mirror_name`]), else the posture whose rotations are this one's mirrored on `skeleton`;
    /// `None` for a symmetric posture, one without a twin in the pool, or a name the pool does not
    /// hold.
    pub fn mirror_twin(&self, skeleton: &Skeleton, name: &str) -> Option<String> {
        let posture = self.get(name)?;
        if let Some(twin) = mirror_name(name)
            && twin != name
            && self.get(&twin).is_some()
        {
            return Some(twin);
        }
        let mirrored = posture.mirrored(skeleton, String::new());
        if same_rotations(&mirrored, posture) {
            return None;
        }
        self.postures
            .iter()
            .find(|q| q.name != name && same_rotations(q, &mirrored))
            .map(|q| q.name.clone())
    }
}

/// Whether two postures move the same joints by the same rotations, within 1 mrad (joints turned
/// by less count as unmoved).
fn same_rotations(a: &Posture, b: &Posture) -> bool {
    const TOLERANCE_RAD: f32 = 1e-3;
    let moved = |p: &Posture| -> Vec<(JointId, Vec3)> {
        p.rotations
            .iter()
            .filter(|(_, r)| r.length() > TOLERANCE_RAD)
            .copied()
            .collect()
    };
    let (a, b) = (moved(a), moved(b));
    a.len() == b.len()
        && a.iter()
            .zip(&b)
            .all(|((ja, ra), (jb, rb))| ja == jb && (*ra - *rb).length() < TOLERANCE_RAD)
}
