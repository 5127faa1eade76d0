//! A user's skinned character (`.glb` / `.gltf` with a skin) as a model: the skeleton from the
//! skin's joints, the mesh with its weights (for the renderer and glTF export), and a posture pool
//! created beside the file (`postures/<name>.toml`) with the human presets mapped onto the rig by
//! joint names, where they match a common rig: Mixamo (`mixamorig:LeftForeArm`), Blender Rigify
//! deform bones (`DEF-forearm.L`), VRM (`J_Bip_L_LowerArm`, or the humanoid names
//! `leftLowerArm`), and names like the built-in human's (`left_elbow`).
//!
//! Touch this to recognise another rig's names ([`human_joint_for`]) or to read more of a file.
//! The bind pose is the rest pose: each joint's rest position is its inverse bind matrix inverted
//! (in the skinned mesh node's frame), so a character posed in its file still imports at rest.
//! Joints keep their order in the skin where it is parents-first. A pool file already beside the
//! character is read instead of made, so a user's edits stay.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use glam::{Mat4, Quat, Vec3};

use super::SkinnedMesh;
use super::file::{Model, ModelFileError};
use super::user_pool;
use crate::physics::elastic::JointDynamics;
use crate::pose::{Posture, PosturePool};
use crate::skeleton::limits::rotation_vector;
use crate::skeleton::{Joint, JointId, Skeleton};

/// Why a glTF character could not be imported.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    /// The file could not be read or is not glTF.
    #[error("{}: {reason}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// What the glTF reader said.
        reason: String,
    },
    /// The file has no skin (no joints to dance with).
    #[error("{}: no skin: a character needs an armature (a glTF skin) to dance", path.display())]
    NoSkin {
        /// The file.
        path: PathBuf,
    },
    /// The skin's joints do not form a usable skeleton.
    #[error("{}: {reason}", path.display())]
    BadSkeleton {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// The pool file beside it is broken.
    #[error(transparent)]
    Pool(#[from] ModelFileError),
}

/// An imported character.
#[derive(Clone, Debug)]
pub struct ImportedCharacter {
    /// Skeleton, default dynamics, posture pool.
    pub model: Model,
    /// The skinned mesh in the bind pose, joint indices in the skeleton's order.
    pub mesh: SkinnedMesh,
    /// The pool file beside the character (read, or made now).
    pub pool_path: PathBuf,
    /// How many of the human's joints the rig's names matched.
    pub matched_human_joints: usize,
}

/// Whether `path` names a glTF file (by its extension).
pub fn is_gltf_path(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("glb") || e.eq_ignore_ascii_case("gltf"))
}

/// Where the posture pool of the character at `path` lives: `postures/<stem>.toml` beside it.
pub fn pool_path_for(path: &Path) -> PathBuf {
    let stem = path
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("character");
    path.parent()
        .unwrap_or_else(|| Path::new("."))
        .join("postures")
        .join(format!("{stem}.toml"))
}

/// One line on why `gltf::import` refused a file, in the user's terms (the crate's own messages
/// for garbage, such as "expected value at line 1 column 1", do not say that the file is not glTF).
fn describe_gltf_error(e: &gltf::Error) -> String {
    use gltf::binary::Error as Glb;
    match e {
        gltf::Error::Deserialize(e) => {
            format!("not glTF: neither binary glTF (`.glb`, starting `glTF`) nor glTF JSON ({e})")
        }
        gltf::Error::Binary(Glb::Io(e)) => format!("truncated binary glTF (`.glb`): {e}"),
        gltf::Error::Binary(e) => format!("broken binary glTF (`.glb`): {e}"),
        gltf::Error::Io(e) => format!("cannot read: {e}"),
        e => e.to_string(),
    }
}

/// Imports the character at `path` (see the module docs). `human` supplies the presets mapped by
/// joint names (the built-in human's pool).
pub fn load(path: &Path, human: &Model) -> Result<ImportedCharacter, ImportError> {
    let read_err = |reason: String| ImportError::Read {
        path: path.to_owned(),
        reason,
    };
    if path.is_dir() {
        return Err(read_err("is a directory".into()));
    }
    let (doc, buffers, _) = gltf::import(path).map_err(|e| read_err(describe_gltf_error(&e)))?;
    let skin = doc.skins().next().ok_or_else(|| ImportError::NoSkin {
        path: path.to_owned(),
    })?;
    let bad = |reason: String| ImportError::BadSkeleton {
        path: path.to_owned(),
        reason,
    };
    let node_count = doc.nodes().len();
    let mut node_parent = vec![None; node_count];
    for node in doc.nodes() {
        for child in node.children() {
            node_parent[child.index()] = Some(node.index());
        }
    }
    // World matrices of every node in the file's own pose.
    let mut node_world = vec![None; node_count];
    fn world_of(
        i: usize,
        doc: &gltf::Document,
        parent: &[Option<usize>],
        cache: &mut Vec<Option<Mat4>>,
        depth: usize,
    ) -> Mat4 {
        if let Some(m) = cache[i] {
            return m;
        }
        let local = doc.nodes().nth(i).map_or(Mat4::IDENTITY, |n| {
            Mat4::from_cols_array_2d(&n.transform().matrix())
        });
        let m = match parent[i] {
            Some(p) if depth < 10_000 => world_of(p, doc, parent, cache, depth + 1) * local,
            _ => local,
        };
        cache[i] = Some(m);
        m
    }
    let mesh_node = doc
        .nodes()
        .find(|n| n.skin().is_some_and(|s| s.index() == skin.index()) && n.mesh().is_some());
    let mesh_world = mesh_node.as_ref().map_or(Mat4::IDENTITY, |n| {
        world_of(n.index(), &doc, &node_parent, &mut node_world, 0)
    });

    let joint_nodes: Vec<usize> = skin.joints().map(|n| n.index()).collect();
    if joint_nodes.is_empty() {
        return Err(bad("the skin has no joints".into()));
    }
    let reader = skin.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
    let inverse_bind: Option<Vec<Mat4>> = reader
        .read_inverse_bind_matrices()
        .map(|it| it.map(|m| Mat4::from_cols_array_2d(&m)).collect());
    let bind_positions: Vec<Vec3> = joint_nodes
        .iter()
        .enumerate()
        .map(|(k, &node)| {
            let world = match inverse_bind.as_ref().and_then(|ibm| ibm.get(k)) {
                Some(ibm) if ibm.determinant().abs() > 1e-12 => mesh_world * ibm.inverse(),
                _ => world_of(node, &doc, &node_parent, &mut node_world, 0),
            };
            world.w_axis.truncate()
        })
        .collect();
    if let Some(p) = bind_positions.iter().find(|p| !p.is_finite()) {
        return Err(bad(format!("a joint's bind position is not finite ({p})")));
    }

    // Joint names (unique) and parents: the nearest ancestor node that is a joint.
    let slot_of: HashMap<usize, usize> = joint_nodes
        .iter()
        .enumerate()
        .map(|(k, &n)| (n, k))
        .collect();
    let mut names: Vec<String> = Vec::with_capacity(joint_nodes.len());
    for (k, &node) in joint_nodes.iter().enumerate() {
        let base = doc
            .nodes()
            .nth(node)
            .and_then(|n| n.name().map(str::to_owned))
            .filter(|s| !s.trim().is_empty())
            .unwrap_or_else(|| format!("joint_{k}"));
        let mut name = base.clone();
        let mut suffix = 2;
        while names.contains(&name) {
            name = format!("{base}_{suffix}");
            suffix += 1;
        }
        names.push(name);
    }
    let mut parents: Vec<Option<usize>> = Vec::with_capacity(joint_nodes.len());
    for &node in &joint_nodes {
        let mut up = node_parent[node];
        let mut guard = 0;
        while let Some(p) = up {
            if slot_of.contains_key(&p) || guard > node_count {
                break;
            }
            up = node_parent[p];
            guard += 1;
        }
        parents.push(up.and_then(|p| slot_of.get(&p).copied()));
    }
    let roots: Vec<usize> = (0..joint_nodes.len())
        .filter(|&k| parents[k].is_none())
        .collect();
    let mut joints = Vec::with_capacity(joint_nodes.len() + 1);
    let synthetic_root = roots.len() > 1;
    if synthetic_root {
        let mut root_name = "root".to_owned();
        while names.contains(&root_name) {
            root_name.push('_');
        }
        let centre = roots.iter().map(|&k| bind_positions[k]).sum::<Vec3>() / roots.len() as f32;
        joints.push(Joint::new(root_name.clone(), None, centre));
        for &k in &roots {
            parents[k] = None;
        }
        names.insert(0, root_name);
    }
    let offset = usize::from(synthetic_root);
    let lowest = bind_positions
        .iter()
        .map(|p| p.y)
        .fold(f32::INFINITY, f32::min);
    let has_children: Vec<bool> = (0..joint_nodes.len())
        .map(|k| parents.contains(&Some(k)))
        .collect();
    for k in 0..joint_nodes.len() {
        let parent_name = match parents[k] {
            Some(p) => Some(names[p + offset].as_str()),
            None if synthetic_root => Some(names[0].as_str()),
            None => None,
        };
        let rest = match parents[k] {
            Some(p) => bind_positions[k] - bind_positions[p],
            None if synthetic_root => bind_positions[k] - joints[0].rest_offset,
            None => bind_positions[k],
        };
        let mut joint = Joint::new(names[k + offset].clone(), parent_name, rest);
        let bone_m = rest.length();
        joint.radius_m = (0.15 * bone_m).clamp(0.01, 0.06);
        // Feet (or whatever is lowest): leaves within 3 cm of the lowest joint carry weight.
        let human = human_joint_for(&names[k + offset]);
        joint.contact = matches!(human, Some(h) if h.ends_with("_toe") || h.ends_with("_ankle"))
            || (human.is_none() && !has_children[k] && bind_positions[k].y - lowest < 0.03);
        joints.push(joint);
    }
    let name = path
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("character")
        .to_owned();
    let skeleton = Skeleton::new(name.clone(), joints).map_err(|e| bad(e.to_string()))?;

    // The mesh, joints remapped to the skeleton's order.
    let to_skeleton: Vec<u16> = (0..joint_nodes.len())
        .map(|k| skeleton.find(&names[k + offset]).map_or(0, |id| id.0))
        .collect();
    let mut mesh = SkinnedMesh::default();
    if let Some(node) = &mesh_node
        && let Some(m) = node.mesh()
    {
        let normal_matrix = mesh_world.inverse().transpose();
        for prim in m.primitives() {
            if prim.mode() != gltf::mesh::Mode::Triangles {
                continue;
            }
            let r = prim.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
            let Some(positions) = r.read_positions() else {
                continue;
            };
            let base = mesh.positions.len() as u32;
            let positions: Vec<[f32; 3]> = positions.collect();
            let count = positions.len();
            mesh.positions.extend(
                positions
                    .iter()
                    .map(|p| mesh_world.transform_point3(Vec3::from_array(*p)).to_array()),
            );
            match r.read_normals() {
                Some(normals) => mesh.normals.extend(normals.map(|n| {
                    normal_matrix
                        .transform_vector3(Vec3::from_array(n))
                        .normalize_or_zero()
                        .to_array()
                })),
                None => mesh
                    .normals
                    .extend(std::iter::repeat_n([0.0, 1.0, 0.0], count)),
            }
            match r.read_joints(0) {
                Some(j) => mesh.joints.extend(
                    j.into_u16()
                        .map(|j| j.map(|x| to_skeleton.get(usize::from(x)).copied().unwrap_or(0))),
                ),
                None => mesh.joints.extend(std::iter::repeat_n([0, 0, 0, 0], count)),
            }
            match r.read_weights(0) {
                Some(w) => mesh.weights.extend(w.into_f32().map(|w| {
                    let sum: f32 = w.iter().sum();
                    if sum > 1e-6 {
                        w.map(|x| x / sum)
                    } else {
                        [1.0, 0.0, 0.0, 0.0]
                    }
                })),
                None => mesh
                    .weights
                    .extend(std::iter::repeat_n([1.0, 0.0, 0.0, 0.0], count)),
            }
            match r.read_indices() {
                Some(i) => mesh.indices.extend(i.into_u32().map(|i| base + i)),
                None => mesh.indices.extend(base..base + count as u32),
            }
        }
    }

    // The pool: the file beside it, else the human's presets mapped by names (saved there).
    let pool_path = pool_path_for(path);
    let (pool, matched) = if pool_path.is_file() {
        (
            user_pool::load(&pool_path, &skeleton)?,
            count_human_matches(&skeleton),
        )
    } else {
        let (pool, matched) = mapped_pool(&skeleton, human);
        if let Some(dir) = pool_path.parent() {
            let _ = std::fs::create_dir_all(dir);
        }
        // A read-only folder only means the pool is not kept; the character still dances.
        let _ = user_pool::save(&pool_path, &skeleton, &pool);
        (pool, matched)
    };
    let description = format!(
        "imported from {} ({} joints{})",
        path.display(),
        skeleton.len(),
        if matched > 0 {
            format!(", {matched} matched to the human rig")
        } else {
            String::new()
        }
    );
    Ok(ImportedCharacter {
        model: Model {
            skeleton,
            description,
            dynamics: JointDynamics::default(),
            pool,
            footwork: None,
        },
        mesh,
        pool_path,
        matched_human_joints: matched,
    })
}

fn count_human_matches(skeleton: &Skeleton) -> usize {
    skeleton
        .ids()
        .filter(|&id| human_joint_for(&skeleton.joint(id).name).is_some())
        .count()
}

/// The human's presets carried over to `skeleton` through [`human_joint_for`], retargeted to the
/// rig's rest directions (a preset is kept
/// when at least half the joints it moves, and one at least, exist in the rig); with fewer than
/// four matches, generic presets instead (bend, sway and twist of every joint). Returns the pool
/// and the number of the rig's joints matched.
pub fn mapped_pool(skeleton: &Skeleton, human: &Model) -> (PosturePool, usize) {
    let mut to_rig: HashMap<&'static str, JointId> = HashMap::new();
    for id in skeleton.ids() {
        if let Some(h) = human_joint_for(&skeleton.joint(id).name) {
            to_rig.entry(h).or_insert(id);
        }
    }
    let matched = to_rig.len();
    let mut postures = Vec::new();
    if matched >= 4 {
        for preset in human.pool.postures() {
            let mut rotations: Vec<(JointId, Vec3)> = Vec::new();
            for (id, r) in &preset.rotations {
                let name = human.skeleton.joint(*id).name.as_str();
                if let Some(&target) = HUMAN_JOINTS
                    .iter()
                    .find(|h| **h == name)
                    .and_then(|h| to_rig.get(h))
                {
                    // Retarget onto the rig's rest: the rig's bone ends where the human's does
                    // under the preset (`R · arc(rig rest → human rest)`), so a T-posed rig and
                    // the A-posed human raise an arm to the same place.
                    let (from, to) = (skeleton.bone_axis(target), human.skeleton.bone_axis(*id));
                    let q = if from.length_squared() > 0.5 && to.length_squared() > 0.5 {
                        Quat::from_scaled_axis(*r) * Quat::from_rotation_arc(from, to)
                    } else {
                        Quat::from_scaled_axis(*r)
                    };
                    rotations.push((target, rotation_vector(q)));
                }
            }
            if !rotations.is_empty() && rotations.len() * 2 >= preset.rotations.len() {
                rotations.sort_by_key(|(id, _)| *id);
                postures.push(Posture {
                    name: preset.name.clone(),
                    description: preset.description.clone(),
                    rotations,
                });
            }
        }
    }
    if postures.is_empty() {
        let movable: Vec<JointId> = skeleton.ids().skip(1).collect();
        let generic = |name: &str, description: &str, axis: Vec3, angle: f32| Posture {
            name: name.to_owned(),
            description: description.to_owned(),
            rotations: movable.iter().map(|&id| (id, axis * angle)).collect(),
        };
        postures = vec![
            generic("bend", "every joint bends a little forward", Vec3::X, 0.2),
            generic(
                "bend_back",
                "every joint bends a little back",
                Vec3::X,
                -0.2,
            ),
            generic(
                "sway_left",
                "every joint leans a little left",
                Vec3::Z,
                0.15,
            ),
            generic(
                "sway_right",
                "every joint leans a little right",
                Vec3::Z,
                -0.15,
            ),
            generic("twist", "every joint turns a little", Vec3::Y, 0.2),
        ];
    }
    (PosturePool::new(postures), matched)
}

/// The built-in human's joints that rigs commonly have.
const HUMAN_JOINTS: &[&str] = &[
    "hips",
    "spine",
    "spine1",
    "spine2",
    "neck",
    "head",
    "left_clavicle",
    "left_shoulder",
    "left_elbow",
    "left_wrist",
    "right_clavicle",
    "right_shoulder",
    "right_elbow",
    "right_wrist",
    "left_hip",
    "left_knee",
    "left_ankle",
    "left_toe",
    "right_hip",
    "right_knee",
    "right_ankle",
    "right_toe",
];

/// The built-in human's joint that a rig's joint of this name is, if the name is one of a common
/// rig's (see the module docs). The rig's joint sits where the human's does: at the head of the
/// bone it turns (Mixamo's `LeftArm` and Rigify's `upper_arm.L` are the human's `left_shoulder`).
pub fn human_joint_for(name: &str) -> Option<&'static str> {
    // Drop namespaces (`mixamorig:`, `Armature|`) and deform/original prefixes.
    let mut s = name.rsplit([':', '|']).next().unwrap_or(name).to_owned();
    let mut rigify = false;
    for prefix in ["DEF-", "ORG-", "DEF_", "def-"] {
        if let Some(rest) = s.strip_prefix(prefix) {
            s = rest.to_owned();
            rigify = true;
        }
    }
    let lower = s.to_lowercase();
    // Side: Mixamo/VRM humanoid `Left…`, Rigify `.L`/`_L`, VRM `J_Bip_L_`, ours `left_`.
    let (side, core) = if let Some(rest) = lower.strip_prefix("j_bip_l_") {
        (Some("left"), rest.to_owned())
    } else if let Some(rest) = lower.strip_prefix("j_bip_r_") {
        (Some("right"), rest.to_owned())
    } else if let Some(rest) = lower.strip_prefix("j_bip_c_") {
        (None, rest.to_owned())
    } else if let Some(rest) = lower.strip_prefix("left") {
        (
            Some("left"),
            rest.trim_start_matches(['_', '.', ' ']).to_owned(),
        )
    } else if let Some(rest) = lower.strip_prefix("right") {
        (
            Some("right"),
            rest.trim_start_matches(['_', '.', ' ']).to_owned(),
        )
    } else if let Some(rest) = lower
        .strip_suffix(".l")
        .or_else(|| lower.strip_suffix("_l"))
    {
        (Some("left"), rest.to_owned())
    } else if let Some(rest) = lower
        .strip_suffix(".r")
        .or_else(|| lower.strip_suffix("_r"))
    {
        (Some("right"), rest.to_owned())
    } else {
        (None, lower.clone())
    };
    let core: String = core
        .chars()
        .filter(|c| c.is_ascii_alphanumeric() || *c == '.')
        .collect();
    let centre = match core.as_str() {
        "hips" | "pelvis" => Some("hips"),
        // Rigify's deform chain calls the hips bone `spine` (`DEF-spine`), the next `spine.001`.
        "spine" if rigify => Some("hips"),
        "spine" | "spine.001" | "spine01" => Some("spine"),
        "spine1" | "spine.002" | "chest" | "spine02" => Some("spine1"),
        "spine2" | "spine.003" | "upperchest" | "spine03" => Some("spine2"),
        "neck" | "spine.004" => Some("neck"),
        "head" | "spine.006" => Some("head"),
        _ => None,
    };
    if side.is_none() {
        return centre;
    }
    let part = match core.as_str() {
        "shoulder" | "clavicle" | "collar" => "clavicle",
        "arm" | "upperarm" | "upper_arm" | "uparm" => "shoulder",
        "forearm" | "lowerarm" | "elbow" => "elbow",
        "hand" | "wrist" => "wrist",
        "upleg" | "upperleg" | "thigh" | "hip" => "hip",
        "leg" | "lowerleg" | "shin" | "calf" | "knee" => "knee",
        "foot" | "ankle" => "ankle",
        "toebase" | "toe" | "toes" => "toe",
        _ => return None,
    };
    let full = format!("{}_{part}", side.unwrap_or("left"));
    HUMAN_JOINTS.iter().find(|h| **h == full).copied()
}

#[cfg(test)]
mod tests;
