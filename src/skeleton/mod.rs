//! Skeletons: an arbitrary tree of joints with dense indices (parents before children), rest offsets,
//! joint limits and forward kinematics.
//!
//! Touch this when a model needs something new per joint (a shape hint, a contact flag). Nothing here
//! assumes a human: every algorithm walks the tree through [`Skeleton::parent`] and
//! [`Skeleton::children`]. Coordinates: Y up, metres, radians; a joint's local rotation rotates the
//! bones from it to its children, expressed in its parent's frame (at rest every frame is the world's).

pub mod limits;

use glam::{Quat, Vec3};

pub use limits::{Hinge, JointLimit};

/// Dense index of a joint in its [`Skeleton`]; a parent's index is always smaller than its children's.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct JointId(pub u16);

impl JointId {
    /// The index as a `usize`, for slices.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// One joint of a skeleton, as given to [`Skeleton::new`].
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    /// Unique name, as a rigger would write it (`left_elbow`).
    pub name: String,
    /// Parent joint's name; `None` for the single root.
    pub parent: Option<String>,
    /// Offset from the parent joint at rest, metres, in the parent's frame (for the root: its rest
    /// position in the world).
    pub rest_offset: Vec3,
    /// Range of motion; `None` means free.
    pub limit: Option<JointLimit>,
    /// Whether this joint can carry weight on the floor (feet, paws, a plant's root).
    pub contact: bool,
    /// Body thickness around the bone from the parent to this joint, metres (rendering and wind area).
    pub radius_m: f32,
    /// Per-joint elastic parameters overriding the model's defaults, where given.
    pub dynamics: JointDynamicsOverride,
}

impl Joint {
    /// A free joint with no limit, not a contact, 3 cm thick.
    pub fn new(name: impl Into<String>, parent: Option<&str>, rest_offset: Vec3) -> Self {
        Self {
            name: name.into(),
            parent: parent.map(str::to_owned),
            rest_offset,
            limit: None,
            contact: false,
            radius_m: 0.03,
            dynamics: JointDynamicsOverride::default(),
        }
    }
}

/// Elastic parameters a model file may set for one joint (see [`crate::physics::elastic`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointDynamicsOverride {
    /// Rotational inertia `m`, kg·m².
    pub inertia: Option<f64>,
    /// Damping `c`, N·m·s/rad.
    pub damping: Option<f64>,
    /// Stiffness `k`, N·m/rad.
    pub stiffness: Option<f64>,
}

/// What can be wrong with a set of joints.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SkeletonError {
    /// There are no joints at all.
    #[error("the skeleton has no joints")]
    Empty,
    /// More joints than a [`JointId`] can index.
    #[error("the skeleton has {0} joints; at most 65535 are supported")]
    TooManyJoints(usize),
    /// Two joints share a name.
    #[error("duplicate joint name `{name}`")]
    DuplicateName {
        /// The repeated name.
        name: String,
        /// Index of the second joint with that name, in the order given.
        index: usize,
    },
    /// A joint names a parent that does not exist.
    #[error("joint `{joint}` has unknown parent `{parent}`")]
    UnknownParent {
        /// The joint.
        joint: String,
        /// The missing parent's name.
        parent: String,
        /// Index of the joint, in the order given.
        index: usize,
    },
    /// No joint is without a parent.
    #[error("no root joint: every joint has a parent")]
    NoRoot,
    /// More than one joint is without a parent.
    #[error("more than one root joint: `{first}` and `{second}` both have no parent")]
    SeveralRoots {
        /// The first root.
        first: String,
        /// The second root.
        second: String,
        /// Index of the second root, in the order given.
        index: usize,
    },
    /// Following parents from a joint comes back to it.
    #[error("joint `{joint}` is its own ancestor (a cycle in the parents)")]
    Cycle {
        /// A joint on the cycle.
        joint: String,
        /// Its index, in the order given.
        index: usize,
    },
    /// A number is NaN or infinite.
    #[error("joint `{joint}` has a non-finite {what}")]
    NonFinite {
        /// The joint.
        joint: String,
        /// Which value (`offset`, `radius`, `limit`…).
        what: &'static str,
        /// Its index, in the order given.
        index: usize,
    },
}

impl SkeletonError {
    /// Index (in the order given to [`Skeleton::new`]) of the joint the error is about, if any.
    pub fn joint_index(&self) -> Option<usize> {
        match self {
            Self::DuplicateName { index, .. }
            | Self::UnknownParent { index, .. }
            | Self::SeveralRoots { index, .. }
            | Self::Cycle { index, .. }
            | Self::NonFinite { index, .. } => Some(*index),
            Self::Empty | Self::TooManyJoints(_) | Self::NoRoot => None,
        }
    }
}

/// A validated tree of joints, indexed densely with parents before children.
#[derive(Clone, Debug, PartialEq)]
pub struct Skeleton {
    name: String,
    joints: Vec<Joint>,
    parents: Vec<Option<JointId>>,
    children: Vec<Vec<JointId>>,
    rest_positions: Vec<Vec3>,
    /// Unit bone direction at rest from each joint towards its children (the twist axis of limits).
    bone_axes: Vec<Vec3>,
    depths: Vec<u16>,
    /// Per joint, its rest offset, its parent's index (the root: its own, 0) and its own index,
    /// packed for forward kinematics, which reads nothing else of the joints; in the order of
    /// [`Skeleton::ids_by_depth`], so one limb's chain of products overlaps another's.
    links: Vec<(Vec3, u32, u32)>,
}

impl Skeleton {
    /// Validates `joints` (unique names, known parents, one root, no cycle, finite numbers) and
    /// orders them parents-first. Joints keep their given order wherever it already is parents-first.
    pub fn new(name: impl Into<String>, joints: Vec<Joint>) -> Result<Self, SkeletonError> {
        if joints.is_empty() {
            return Err(SkeletonError::Empty);
        }
        if joints.len() > u16::MAX as usize {
            return Err(SkeletonError::TooManyJoints(joints.len()));
        }
        let mut by_name = std::collections::HashMap::with_capacity(joints.len());
        for (index, joint) in joints.iter().enumerate() {
            if by_name.insert(joint.name.as_str(), index).is_some() {
                return Err(SkeletonError::DuplicateName {
                    name: joint.name.clone(),
                    index,
                });
            }
            let finite_limit = joint.limit.as_ref().is_none_or(JointLimit::is_finite);
            let bad = if !joint.rest_offset.is_finite() {
                Some("offset")
            } else if !joint.radius_m.is_finite() {
                Some("radius")
            } else if !finite_limit {
                Some("limit")
            } else if [
                joint.dynamics.inertia,
                joint.dynamics.damping,
                joint.dynamics.stiffness,
            ]
            .iter()
            .flatten()
            .any(|v| !v.is_finite())
            {
                Some("dynamics value")
            } else {
                None
            };
            if let Some(what) = bad {
                return Err(SkeletonError::NonFinite {
                    joint: joint.name.clone(),
                    what,
                    index,
                });
            }
        }
        let mut parent_of = Vec::with_capacity(joints.len());
        let mut root: Option<usize> = None;
        for (index, joint) in joints.iter().enumerate() {
            match &joint.parent {
                None => {
                    if let Some(first) = root {
                        return Err(SkeletonError::SeveralRoots {
                            first: joints[first].name.clone(),
                            second: joint.name.clone(),
                            index,
                        });
                    }
                    root = Some(index);
                    parent_of.push(None);
                }
                Some(parent) => match by_name.get(parent.as_str()) {
                    Some(&p) => parent_of.push(Some(p)),
                    None => {
                        return Err(SkeletonError::UnknownParent {
                            joint: joint.name.clone(),
                            parent: parent.clone(),
                            index,
                        });
                    }
                },
            }
        }
        // Any joint whose ancestry does not reach the root lies on (or hangs off) a cycle.
        let Some(root) = root else {
            return Err(SkeletonError::NoRoot);
        };
        let n = joints.len();
        let mut state = vec![0u8; n]; // 0 unknown, 1 on the current path, 2 reaches the root
        state[root] = 2;
        for start in 0..n {
            let mut path = Vec::new();
            let mut at = start;
            while state[at] == 0 {
                state[at] = 1;
                path.push(at);
                at = parent_of[at].expect("only the root has no parent");
            }
            if state[at] == 1 {
                return Err(SkeletonError::Cycle {
                    joint: joints[at].name.clone(),
                    index: at,
                });
            }
            for p in path {
                state[p] = 2;
            }
        }
        // Parents-first order: a stable depth-first walk from the root, children in given order.
        let mut kids: Vec<Vec<usize>> = vec![Vec::new(); n];
        for (i, p) in parent_of.iter().enumerate() {
            if let Some(p) = p {
                kids[*p].push(i);
            }
        }
        let mut order = Vec::with_capacity(n);
        let mut stack = vec![root];
        while let Some(i) = stack.pop() {
            order.push(i);
            stack.extend(kids[i].iter().rev());
        }
        let mut new_index = vec![0usize; n];
        for (new, &old) in order.iter().enumerate() {
            new_index[old] = new;
        }
        let mut joints_in = joints.into_iter().map(Some).collect::<Vec<_>>();
        let joints: Vec<Joint> = order
            .iter()
            .map(|&old| joints_in[old].take().expect("each joint once"))
            .collect();
        let parents: Vec<Option<JointId>> = order
            .iter()
            .map(|&old| parent_of[old].map(|p| JointId(new_index[p] as u16)))
            .collect();
        Ok(Self::from_ordered(name.into(), joints, parents))
    }

    fn from_ordered(name: String, joints: Vec<Joint>, parents: Vec<Option<JointId>>) -> Self {
        let n = joints.len();
        let mut children = vec![Vec::new(); n];
        let mut rest_positions = vec![Vec3::ZERO; n];
        let mut depths = vec![0u16; n];
        for i in 0..n {
            match parents[i] {
                Some(p) => {
                    children[p.index()].push(JointId(i as u16));
                    rest_positions[i] = rest_positions[p.index()] + joints[i].rest_offset;
                    depths[i] = depths[p.index()] + 1;
                }
                None => rest_positions[i] = joints[i].rest_offset,
            }
        }
        let bone_axes = (0..n)
            .map(|i| {
                let sum: Vec3 = children[i]
                    .iter()
                    .map(|c| joints[c.index()].rest_offset)
                    .sum();
                let axis = if sum.length() > 1e-6 {
                    sum
                } else if let Some(c) = children[i].first() {
                    joints[c.index()].rest_offset
                } else {
                    joints[i].rest_offset
                };
                axis.try_normalize().unwrap_or(Vec3::Y)
            })
            .collect();
        let mut links: Vec<(Vec3, u32, u32)> = (0..n)
            .map(|i| {
                (
                    joints[i].rest_offset,
                    parents[i].map_or(0, |p| p.index() as u32),
                    i as u32,
                )
            })
            .collect();
        links.sort_by_key(|&(_, _, i)| depths[i as usize]);
        Self {
            name,
            joints,
            parents,
            children,
            rest_positions,
            bone_axes,
            depths,
            links,
        }
    }

    /// The model's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Number of joints.
    pub fn len(&self) -> usize {
        self.joints.len()
    }

    /// Whether there are no joints (never, for a validated skeleton).
    pub fn is_empty(&self) -> bool {
        self.joints.is_empty()
    }

    /// The root joint (always index 0).
    pub fn root(&self) -> JointId {
        JointId(0)
    }

    /// All joints in index order.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// One joint.
    pub fn joint(&self, id: JointId) -> &Joint {
        &self.joints[id.index()]
    }

    /// Ids of all joints, parents first.
    pub fn ids(&self) -> impl DoubleEndedIterator<Item = JointId> + ExactSizeIterator + use<> {
        (0..self.joints.len() as u16).map(JointId)
    }

    /// Every joint by depth, then index: parents still come before their children, but
    /// consecutive joints mostly lie in different limbs, so a pass whose work for a joint waits on
    /// its parent's (forward kinematics, reading rotations off positions) overlaps one limb's
    /// chain of dependent quaternion products with another's instead of running down each limb
    /// in turn.
    pub fn ids_by_depth(&self) -> impl Iterator<Item = JointId> + '_ {
        self.links.iter().map(|&(_, _, i)| JointId(i as u16))
    }

    /// Finds a joint by name.
    pub fn find(&self, name: &str) -> Option<JointId> {
        self.joints
            .iter()
            .position(|j| j.name == name)
            .map(|i| JointId(i as u16))
    }

    /// The joint's parent, `None` for the root.
    pub fn parent(&self, id: JointId) -> Option<JointId> {
        self.parents[id.index()]
    }

    /// The joint's children, in file order.
    pub fn children(&self, id: JointId) -> &[JointId] {
        &self.children[id.index()]
    }

    /// Number of bones between the joint and the root.
    pub fn depth(&self, id: JointId) -> usize {
        self.depths[id.index()] as usize
    }

    /// World positions of every joint at rest, metres.
    pub fn rest_positions(&self) -> &[Vec3] {
        &self.rest_positions
    }

    /// Unit direction, at rest and in the parent's frame, from the joint towards (the mean of) its
    /// children — the bone a limit's twist is measured about. Leaves use their own offset.
    pub fn bone_axis(&self, id: JointId) -> Vec3 {
        self.bone_axes[id.index()]
    }

    /// Joints that carry weight on the floor.
    pub fn contacts(&self) -> impl Iterator<Item = JointId> + '_ {
        self.ids().filter(|&id| self.joint(id).contact)
    }

    /// Joints with no children.
    pub fn leaves(&self) -> impl Iterator<Item = JointId> + '_ {
        self.ids().filter(|&id| self.children(id).is_empty())
    }

    /// Largest extent of the rest pose (the diagonal of its bounding box), metres.
    pub fn size_m(&self) -> f32 {
        let (lo, hi) = self.rest_positions.iter().fold(
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(lo, hi), p| (lo.min(*p), hi.max(*p)),
        );
        (hi - lo).length()
    }

    /// Number of bones on the tree path between two joints.
    pub fn hops_between(&self, a: JointId, b: JointId) -> usize {
        let (mut a, mut b) = (a, b);
        let mut hops = 0;
        while a != b {
            if self.depth(a) >= self.depth(b) {
                a = self.parent(a).expect("deeper joint has a parent");
            } else {
                b = self.parent(b).expect("deeper joint has a parent");
            }
            hops += 1;
        }
        hops
    }

    /// Forward kinematics with local rotations given as a function of the joint index (so callers
    /// holding quaternions or `f64` rotation vectors need no intermediate pose).
    pub fn forward_kinematics_with(
        &self,
        local: impl Fn(usize) -> Quat,
        root_translation: Vec3,
        positions: &mut [Vec3],
        world: &mut [Quat],
    ) {
        let n = self.joints.len();
        assert!(
            positions.len() >= n && world.len() >= n,
            "FK buffers too small"
        );
        positions[0] = self.links[0].0 + root_translation;
        world[0] = local(0);
        for &(offset, parent, i) in &self.links[1..] {
            let (i, p) = (i as usize, parent as usize);
            let parent_world = world[p];
            positions[i] = positions[p] + parent_world * offset;
            world[i] = parent_world * local(i);
        }
    }

    /// Forward kinematics of only the joints in `subset` (ascending indices, every listed joint's
    /// parent listed too): what a caller needing a few joints' positions — the feet, for grounding
    /// — pays instead of the whole tree. Other entries of the buffers are left as they were.
    pub fn forward_kinematics_subset(
        &self,
        local: impl Fn(usize) -> Quat,
        root_translation: Vec3,
        subset: &[u16],
        positions: &mut [Vec3],
        world: &mut [Quat],
    ) {
        for &i in subset {
            let i = i as usize;
            match self.parents[i] {
                Some(p) => {
                    let p = p.index();
                    positions[i] = positions[p] + world[p] * self.joints[i].rest_offset;
                    world[i] = world[p] * local(i);
                }
                None => {
                    positions[i] = self.joints[i].rest_offset + root_translation;
                    world[i] = local(i);
                }
            }
        }
    }

    /// The contact joints and all their ancestors, ascending: the subset whose positions grounding
    /// needs.
    pub fn contact_chain(&self) -> Vec<u16> {
        let mut needed = vec![false; self.len()];
        for c in self.contacts() {
            let mut at = Some(c);
            while let Some(j) = at {
                if needed[j.index()] {
                    break;
                }
                needed[j.index()] = true;
                at = self.parent(j);
            }
        }
        (0..self.len() as u16)
            .filter(|&i| needed[i as usize])
            .collect()
    }
}

#[cfg(test)]
mod tests;
