//! Model files (`postures/<model>.toml`): a skeleton, its default physics and its posture pool, read
//! and validated with errors that name the file and line.
//!
//! Touch this when the file format grows. The format, by example:
//!
//! ```toml
//! name = "human"
//! description = "A dancer, 39 joints."
//!
//! [dynamics]            # the elastic model's defaults for every joint
//! inertia = 1.0         # m, kg·m²
//! damping = 12.0        # c, N·m·s/rad
//! stiffness = 36.0      # k, N·m/rad
//!
//! [[joints]]
//! name = "hips"
//! offset = [0.0, 0.95, 0.0]      # metres from the parent (the root: from the world origin)
//! radius = 0.12                  # body thickness, metres (optional)
//!
//! [[joints]]
//! name = "left_knee"
//! parent = "left_hip"
//! offset = [0.0, -0.42, 0.0]
//! limit = { hinge = [1.0, 0.0, 0.0], bend = [0.0, 150.0], swing = 5.0, twist = [-5.0, 5.0] } # degrees
//! contact = false                # carries weight on the floor (feet, paws, roots)
//!
//! [[postures]]
//! name = "bend_knees"
//! description = "both knees bent"
//! joints = { left_knee = [1.2, 0.0, 0.0], right_knee = [1.2, 0.0, 0.0] } # rotation vectors, radians
//! ```
//!
//! A model that steps adds its footwork: `[footwork]`, `[[legs]]` and `[[steps]]`, as
//! [`super::footwork`] describes them.
//!
//! Limits are in degrees because people write them; rotations are rotation vectors in radians
//! because the physics uses them. Unknown keys are errors (a typo should not silently do nothing).

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

use glam::Vec3;
use serde::Deserialize;
use toml::Spanned;

pub use super::error::ModelFileError;
use super::footwork::{Footwork, FootworkToml, LegToml, SettingsToml, StepToml};
use crate::fsutil::nearest;
use crate::physics::elastic::JointDynamics;
use crate::pose::{Posture, PosturePool};
use crate::skeleton::{Hinge, Joint, JointDynamicsOverride, JointLimit, Skeleton, SkeletonError};

/// A model: skeleton, default elastic parameters, and the posture pool that suits it.
#[derive(Clone, Debug)]
pub struct Model {
    /// The skeleton.
    pub skeleton: Skeleton,
    /// One line for people.
    pub description: String,
    /// Elastic parameters of every joint that does not override them.
    pub dynamics: JointDynamics,
    /// Presets first, then the user's postures once merged in.
    pub pool: PosturePool,
    /// Its legs and step vocabulary (`[footwork]`, `[[legs]]`, `[[steps]]`; see
    /// [`super::footwork`]); `None` for a model without steps, which dances on the spot (a plant
    /// stays rooted).
    pub footwork: Option<Arc<Footwork>>,
}

impl Model {
    /// Elastic parameters of every joint: the model's defaults with each joint's overrides.
    pub fn joint_dynamics(&self) -> Vec<JointDynamics> {
        self.skeleton
            .joints()
            .iter()
            .map(|j| self.dynamics.with_override(&j.dynamics))
            .collect()
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ModelToml {
    name: Spanned<String>,
    #[serde(default)]
    description: String,
    #[serde(default)]
    dynamics: Option<Spanned<DynamicsToml>>,
    joints: Vec<Spanned<JointToml>>,
    #[serde(default)]
    postures: Vec<Spanned<PostureToml>>,
    #[serde(default)]
    footwork: Option<Spanned<SettingsToml>>,
    #[serde(default)]
    legs: Vec<Spanned<LegToml>>,
    #[serde(default)]
    steps: Vec<Spanned<StepToml>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DynamicsToml {
    inertia: Option<f64>,
    damping: Option<f64>,
    stiffness: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct JointToml {
    name: Spanned<String>,
    parent: Option<Spanned<String>>,
    offset: Spanned<[f32; 3]>,
    radius: Option<f32>,
    #[serde(default)]
    contact: bool,
    limit: Option<Spanned<LimitToml>>,
    inertia: Option<f64>,
    damping: Option<f64>,
    stiffness: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LimitToml {
    /// Degrees.
    swing: Option<f32>,
    /// Degrees, `[min, max]`.
    twist: Option<[f32; 2]>,
    hinge: Option<[f32; 3]>,
    /// Degrees, `[min, max]`.
    bend: Option<[f32; 2]>,
}

/// A posture as files hold it (model files and user pools alike).
#[derive(Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct PostureToml {
    pub name: Spanned<String>,
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    pub joints: BTreeMap<Spanned<String>, Spanned<[f32; 3]>>,
}

impl PostureToml {
    /// Resolves joint names against `skeleton`; errors name the line of the offending entry.
    pub(crate) fn resolve(
        self,
        skeleton: &Skeleton,
        path: &Path,
        text: &str,
    ) -> Result<Posture, ModelFileError> {
        let mut rotations = Vec::with_capacity(self.joints.len());
        for (joint, value) in self.joints {
            let Some(id) = skeleton.find(joint.get_ref()) else {
                let hint = nearest(
                    joint.get_ref(),
                    skeleton.joints().iter().map(|j| j.name.as_str()),
                )
                .map(|s| format!(" (did you mean `{s}`?)"))
                .unwrap_or_default();
                return Err(ModelFileError::at(
                    path,
                    text,
                    joint.span().start,
                    format!(
                        "posture `{}` moves unknown joint `{}`{hint}",
                        self.name.get_ref(),
                        joint.get_ref()
                    ),
                ));
            };
            let r = Vec3::from_array(*value.get_ref());
            if !r.is_finite() {
                return Err(ModelFileError::at(
                    path,
                    text,
                    value.span().start,
                    format!(
                        "posture `{}`: rotation of `{}` is not finite",
                        self.name.get_ref(),
                        joint.get_ref()
                    ),
                ));
            }
            rotations.push((id, r));
        }
        rotations.sort_by_key(|(id, _)| *id);
        Ok(Posture {
            name: self.name.into_inner(),
            description: self.description,
            rotations,
        })
    }
}

/// Reads and validates a model file from disk.
pub fn load_model_file(path: &Path) -> Result<Model, ModelFileError> {
    let text = std::fs::read_to_string(path).map_err(|source| ModelFileError::Io {
        path: path.to_owned(),
        source,
    })?;
    parse_model(&text, path)
}

/// Parses and validates a model file's text; `path` is only used in error messages.
pub fn parse_model(text: &str, path: &Path) -> Result<Model, ModelFileError> {
    let file: ModelToml =
        toml::from_str(text).map_err(|e| ModelFileError::from_toml(path, text, &e))?;
    let mut spans = Vec::with_capacity(file.joints.len());
    let mut joints = Vec::with_capacity(file.joints.len());
    for spanned in file.joints {
        let span = spanned.span();
        let j = spanned.into_inner();
        let limit = match j.limit {
            Some(l) => {
                let span = l.span();
                Some(limit_from_toml(l.into_inner()).map_err(|m| {
                    ModelFileError::at(
                        path,
                        text,
                        span.start,
                        format!("joint `{}`: {m}", j.name.get_ref()),
                    )
                })?)
            }
            None => None,
        };
        let radius_m = j.radius.unwrap_or(0.03);
        if radius_m.is_finite() && radius_m < 0.0 {
            return Err(ModelFileError::at(
                path,
                text,
                span.start,
                format!("joint `{}`: radius must not be negative", j.name.get_ref()),
            ));
        }
        for (what, v) in [
            ("inertia", j.inertia),
            ("stiffness", j.stiffness),
            ("damping", j.damping),
        ] {
            if let Some(v) = v
                && v.is_finite()
                && (v < 0.0 || (what != "damping" && v == 0.0))
            {
                return Err(ModelFileError::at(
                    path,
                    text,
                    span.start,
                    format!("joint `{}`: {what} must be positive", j.name.get_ref()),
                ));
            }
        }
        spans.push((
            span.start,
            j.offset.span().start,
            j.parent.as_ref().map(|p| p.span().start),
        ));
        joints.push(Joint {
            name: j.name.into_inner(),
            parent: j.parent.map(Spanned::into_inner),
            rest_offset: Vec3::from_array(j.offset.into_inner()),
            limit,
            contact: j.contact,
            radius_m,
            dynamics: JointDynamicsOverride {
                inertia: j.inertia,
                damping: j.damping,
                stiffness: j.stiffness,
            },
        });
    }
    let skeleton = Skeleton::new(file.name.get_ref().clone(), joints.clone()).map_err(|e| {
        let offset = match (&e, e.joint_index()) {
            (SkeletonError::UnknownParent { .. }, Some(i)) => spans[i].2.unwrap_or(spans[i].0),
            (SkeletonError::NonFinite { what: "offset", .. }, Some(i)) => spans[i].1,
            (_, Some(i)) => spans[i].0,
            (_, None) => file.name.span().start,
        };
        let mut message = e.to_string();
        if let SkeletonError::UnknownParent { parent, .. } = &e
            && let Some(s) = nearest(parent, joints.iter().map(|j| j.name.as_str()))
        {
            message.push_str(&format!(" (did you mean `{s}`?)"));
        }
        ModelFileError::at(path, text, offset, message)
    })?;
    let mut dynamics = JointDynamics::default();
    if let Some(d) = file.dynamics {
        let span = d.span();
        let d = d.into_inner();
        dynamics = dynamics.with_override(&JointDynamicsOverride {
            inertia: d.inertia,
            damping: d.damping,
            stiffness: d.stiffness,
        });
        dynamics
            .validate()
            .map_err(|m| ModelFileError::at(path, text, span.start, m))?;
    }
    for j in skeleton.joints() {
        dynamics
            .with_override(&j.dynamics)
            .validate()
            .map_err(|m| ModelFileError::at(path, text, 0, format!("joint `{}`: {m}", j.name)))?;
    }
    let mut pool = PosturePool::default();
    for spanned in file.postures {
        let span = spanned.span();
        let posture = spanned.into_inner();
        if pool.get(posture.name.get_ref()).is_some() {
            return Err(ModelFileError::at(
                path,
                text,
                span.start,
                format!("duplicate posture name `{}`", posture.name.get_ref()),
            ));
        }
        pool.insert(posture.resolve(&skeleton, path, text)?);
    }
    let footwork = if file.steps.is_empty() {
        None
    } else {
        let sections = FootworkToml {
            footwork: file.footwork,
            legs: file.legs,
            steps: file.steps,
        };
        Some(Arc::new(sections.resolve(&skeleton, path, text)?))
    };
    Ok(Model {
        skeleton,
        description: file.description,
        dynamics,
        pool,
        footwork,
    })
}

fn limit_from_toml(l: LimitToml) -> Result<JointLimit, String> {
    let deg = |d: f32| d.to_radians();
    let values = [l.swing.unwrap_or(0.0)]
        .into_iter()
        .chain(l.twist.into_iter().flatten())
        .chain(l.hinge.into_iter().flatten())
        .chain(l.bend.into_iter().flatten());
    if values.into_iter().any(|v| !v.is_finite()) {
        return Err("limit has a non-finite value".into());
    }
    let twist = l.twist.unwrap_or([-180.0, 180.0]);
    if twist[0] > twist[1] {
        return Err(format!(
            "limit twist [{}, {}] has min above max",
            twist[0], twist[1]
        ));
    }
    let hinge = match (l.hinge, l.bend) {
        (Some(axis), Some(bend)) => {
            let axis = Vec3::from_array(axis)
                .try_normalize()
                .ok_or("limit hinge axis is zero")?;
            if bend[0] > bend[1] {
                return Err(format!(
                    "limit bend [{}, {}] has min above max",
                    bend[0], bend[1]
                ));
            }
            Some(Hinge {
                axis,
                bend_min_rad: deg(bend[0]),
                bend_max_rad: deg(bend[1]),
            })
        }
        (None, None) => None,
        _ => return Err("limit needs both `hinge` (axis) and `bend` (degrees), or neither".into()),
    };
    let swing_default = if hinge.is_some() { 0.0 } else { 180.0 };
    let swing = l.swing.unwrap_or(swing_default);
    if swing < 0.0 {
        return Err("limit swing must not be negative".into());
    }
    Ok(JointLimit {
        swing_max_rad: deg(swing),
        twist_min_rad: deg(twist[0]),
        twist_max_rad: deg(twist[1]),
        hinge,
    })
}

#[cfg(test)]
mod tests;
