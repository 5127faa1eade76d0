//! Procedural bodies: a skin built once per skeleton from its rest pose, skinned to the joints.
//!
//! Touch this to change how a model looks: which bones become what ([`PartKind`], decided per joint
//! from its name and thickness by [`part_kind`]), their colours ([`palette`]) or tessellation.
//! Every bone (parent → joint) becomes either a **capsule** — tapered, with spherical ends of the
//! bone's radius at both joints, so that neighbouring capsules meet in a smooth ball whatever the
//! joints' rotations (bodies, limbs, stems, branches, strands) — or a **blade**: a thin, slightly
//! cupped, double-sided surface (petals and leaves). Capsules follow one joint rigidly; blade
//! vertices blend between the bone's two joints, so a petal or leaf of several bones bends as one
//! surface. Positions are world positions at rest; [`super::Renderer`] moves them with the bone
//! matrices on the GPU. Limits: no self-intersection handling, one skin weight pair per vertex.

use glam::{Quat, Vec3};

use crate::model::SkinnedMesh;
use crate::skeleton::{JointId, Skeleton};

/// What the bone from a joint's parent to the joint is drawn as.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum PartKind {
    /// A tapered capsule: torsos, limbs, stems, trunks, strands, thorns.
    Capsule,
    /// A thin double-sided surface: petals and leaves.
    Blade,
}

/// Thinnest bone drawn as a blade, metres: a petiole or a rachis below it stays a stalk.
pub const MIN_BLADE_RADIUS_M: f32 = 0.01;

/// How the bone into `id` is drawn: a blade where the joint is named like a petal or leaf
/// (`petal`, `leaf`, `leaflet`, `sepal`, `frond`) and is at least [`MIN_BLADE_RADIUS_M`] wide, or
/// where it continues a blade; else a capsule. The root has no bone (it is drawn as a ball).
pub fn part_kind(skeleton: &Skeleton, id: JointId) -> PartKind {
    let Some(parent) = skeleton.parent(id) else {
        return PartKind::Capsule;
    };
    let joint = skeleton.joint(id);
    if is_blade_name(&joint.name)
        && (joint.radius_m >= MIN_BLADE_RADIUS_M || part_kind(skeleton, parent) == PartKind::Blade)
    {
        PartKind::Blade
    } else {
        PartKind::Capsule
    }
}

fn is_blade_name(name: &str) -> bool {
    ["petal", "leaf", "sepal", "frond"]
        .iter()
        .any(|w| name.contains(w))
}

/// Whether the model is a plant (its joints are named like stems, trunks and boughs).
pub fn is_plant(skeleton: &Skeleton) -> bool {
    skeleton.joints().iter().any(|j| {
        ["stem", "trunk", "bough"]
            .iter()
            .any(|w| j.name.contains(w))
    })
}

/// Linear RGB colour of the part ending at `id`, from the model's and the joint's names.
pub fn palette(skeleton: &Skeleton, id: JointId) -> [f32; 3] {
    let name = skeleton.joint(id).name.as_str();
    let model = skeleton.name();
    let has = |w: &str| name.contains(w);
    if is_plant(skeleton) {
        if has("petal") {
            if model.contains("rose") {
                [0.62, 0.03, 0.06]
            } else {
                [0.92, 0.80, 0.78]
            }
        } else if has("pistil") || has("stamen") {
            [0.85, 0.50, 0.06]
        } else if has("bud") || has("receptacle") {
            if model.contains("rose") {
                [0.45, 0.02, 0.05]
            } else {
                [0.25, 0.42, 0.10]
            }
        } else if has("thorn") {
            [0.30, 0.10, 0.05]
        } else if has("trunk") || has("bough") || has("crown") {
            [0.22, 0.13, 0.07]
        } else if has("strand") {
            [0.30, 0.50, 0.12]
        } else if has("leaf") {
            [0.12, 0.38, 0.06]
        } else {
            [0.16, 0.36, 0.08]
        }
    } else if has("eye") {
        [0.02, 0.02, 0.025]
    } else if model.contains("quadruped") || model.contains("dog") {
        if has("ear") || has("tail_tip") || has("snout") || has("toes") {
            [0.20, 0.11, 0.06]
        } else {
            [0.55, 0.33, 0.16]
        }
    } else if model.contains("myriapod") {
        if has("leg") || has("antenna") || has("mandible") {
            [0.50, 0.28, 0.08]
        } else {
            [0.35, 0.08, 0.04]
        }
    } else {
        // A clay mannequin: warm enough to read as a body, dark enough to keep its shading on video.
        [0.50, 0.34, 0.26]
    }
}

/// One vertex of the skin, as the GPU reads it.
#[repr(C)]
#[derive(Copy, Clone, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct SkinVertex {
    /// World position at rest, metres.
    pub position: [f32; 3],
    /// Unit normal at rest.
    pub normal: [f32; 3],
    /// Linear RGB colour and, in `w`, 1 for blades (lit from both sides, translucent) else 0.
    pub color: [f32; 4],
    /// The two joints whose bone matrices move this vertex.
    pub joints: [u32; 2],
    /// Weight of the second joint (the first has `1 - weight`).
    pub weight: f32,
}

/// A skin for one skeleton: capsules (closed, drawn with back faces culled) and blades (open,
/// drawn from both sides), sharing one vertex list.
#[derive(Clone, Debug, Default)]
pub struct BodyMesh {
    /// Every vertex, world positions at rest.
    pub vertices: Vec<SkinVertex>,
    /// Triangles of the capsules (counter-clockwise seen from outside).
    pub capsule_indices: Vec<u32>,
    /// Triangles of the blades.
    pub blade_indices: Vec<u32>,
    /// Radius of the ball drawn at each joint (the thickest capsule end there), metres; 0 where
    /// only blades meet.
    pub joint_radii_m: Vec<f32>,
    /// Per bone (indexed by its child joint): radius at its start and end, metres, for shadows;
    /// 0 for the root and for blades.
    pub bone_radii_m: Vec<[f32; 2]>,
}

impl BodyMesh {
    /// A character's own skinned mesh (an imported glTF's: positions and normals at rest, up to
    /// four joints a vertex) drawn on `skeleton`: each vertex keeps its two heaviest joints,
    /// renormalised; colours come from the joint's palette. The joint and bone radii (balls,
    /// shadows, picking) stay those of the procedural body of the same skeleton.
    pub fn from_skinned(skeleton: &Skeleton, skinned: &SkinnedMesh) -> Self {
        let mut mesh = Self::new(skeleton);
        let n = skeleton.len();
        mesh.vertices = (0..skinned.positions.len())
            .map(|i| {
                let (j, w) = (skinned.joints[i], skinned.weights[i]);
                let mut order = [0usize, 1, 2, 3];
                order.sort_by(|&a, &b| w[b].total_cmp(&w[a]));
                let (a, b) = (order[0], order[1]);
                let (ja, jb) = (usize::from(j[a]).min(n - 1), usize::from(j[b]).min(n - 1));
                let sum = w[a] + w[b];
                let weight = if sum > 1e-6 && ja != jb {
                    w[b] / sum
                } else {
                    0.0
                };
                let c = palette(skeleton, JointId(ja as u16));
                SkinVertex {
                    position: skinned.positions[i],
                    normal: skinned.normals[i],
                    color: [c[0], c[1], c[2], 0.0],
                    joints: [ja as u32, jb as u32],
                    weight,
                }
            })
            .collect();
        mesh.capsule_indices = skinned.indices.clone();
        mesh.blade_indices.clear();
        mesh
    }

    /// Builds the skin of `skeleton` at rest, tessellated for close-ups (capsules of up to 20
    /// sides).
    pub fn new(skeleton: &Skeleton) -> Self {
        Self::build(skeleton, None)
    }

    /// The same skin tessellated for a view that shows at most `px_per_m` pixels a metre: each
    /// capsule gets the fewest sides (at least 6) whose outline stays within
    /// [`SILHOUETTE_TOLERANCE_PX`] of a circle's, and never more than [`BodyMesh::new`] gives.
    /// A software rasteriser shades every 4×4 block a triangle touches, so the human's 12.8 k
    /// triangles, 2 pixels each in a 640×360 video, cost more than the pixels they cover; at
    /// that size it gets half as many.
    pub fn for_view(skeleton: &Skeleton, px_per_m: f32) -> Self {
        Self::build(skeleton, Some(px_per_m))
    }

    fn build(skeleton: &Skeleton, px_per_m: Option<f32>) -> Self {
        let n = skeleton.len();
        let rest = skeleton.rest_positions();
        let mut mesh = Self {
            joint_radii_m: vec![0.0; n],
            bone_radii_m: vec![[0.0; 2]; n],
            ..Self::default()
        };
        let sides = |r_m: f32| capsule_sides(r_m, px_per_m);
        // The root: a ball of its radius.
        let root = skeleton.root();
        let root_r = skeleton.joint(root).radius_m.max(0.005);
        let color = palette(skeleton, root);
        mesh.capsule(
            rest[0],
            rest[0],
            [root_r, root_r],
            sides(root_r),
            true,
            root,
            color,
            Vec3::Y,
        );
        mesh.joint_radii_m[0] = root_r;
        // Side directions of blades, propagated along each petal or leaf so that it does not twist.
        let mut blade_side = vec![Vec3::ZERO; n];
        for id in skeleton.ids().skip(1) {
            let parent = skeleton.parent(id).expect("only the root has no parent");
            let (a, b) = (rest[parent.index()], rest[id.index()]);
            if (b - a).length() < 1e-6 {
                continue;
            }
            let color = palette(skeleton, id);
            match part_kind(skeleton, id) {
                PartKind::Capsule => {
                    let (r0, r1) = capsule_radii(skeleton, id);
                    let reference = skeleton
                        .parent(parent)
                        .map_or(Vec3::Y, |g| a - rest[g.index()]);
                    let r_max = r0.max(r1);
                    let start_cap = !mesh.ball_covers(skeleton, parent, r0);
                    mesh.capsule(
                        a,
                        b,
                        [r0, r1],
                        sides(r_max),
                        start_cap,
                        parent,
                        color,
                        reference,
                    );
                    mesh.bone_radii_m[id.index()] = [r0, r1];
                    let p = &mut mesh.joint_radii_m[parent.index()];
                    *p = p.max(r0);
                    let j = &mut mesh.joint_radii_m[id.index()];
                    *j = j.max(r1);
                }
                PartKind::Blade => {
                    let d = (b - a).normalize();
                    let continues = part_kind(skeleton, parent) == PartKind::Blade
                        && blade_side[parent.index()] != Vec3::ZERO;
                    let side = if continues {
                        let s = blade_side[parent.index()];
                        (s - d * s.dot(d)).normalize_or(any_perpendicular(d))
                    } else {
                        let reference = skeleton
                            .parent(parent)
                            .map_or(Vec3::Y, |g| a - rest[g.index()]);
                        side_of(d, reference)
                    };
                    blade_side[id.index()] = side;
                    let w0 = if continues {
                        skeleton.joint(parent).radius_m
                    } else {
                        0.3 * skeleton.joint(id).radius_m
                    };
                    let has_blade_child = skeleton
                        .children(id)
                        .iter()
                        .any(|&c| part_kind(skeleton, c) == PartKind::Blade);
                    // A tip's own rotation moves nothing the physics sees, so the last segment
                    // follows its parent alone.
                    let end_joint = if skeleton.children(id).is_empty() {
                        parent
                    } else {
                        id
                    };
                    mesh.blade(
                        a,
                        b,
                        side,
                        w0,
                        skeleton.joint(id).radius_m,
                        !has_blade_child,
                        [parent, end_joint],
                        color,
                    );
                }
            }
        }
        mesh
    }

    /// Lowest point of the skin below its lowest contact joint at rest, metres (≥ 0): how far the
    /// floor is drawn below the physics floor so that feet stand on it rather than in it.
    pub fn sole_m(&self, skeleton: &Skeleton) -> f32 {
        skeleton
            .contacts()
            .map(|c| self.joint_radii_m[c.index()])
            .fold(0.0, f32::max)
    }

    /// Radius of a ball around each joint, metres, such that the balls and the bones between
    /// them (the convex hull of a bone's two balls) hold the whole skin, whichever way the joints
    /// turn: the joint's drawn ball or the skeleton's joint radius, whichever is larger, grown to
    /// reach every vertex that lies outside each bone it could move with (a tube a quarter
    /// thicker than the balls it joins, of a bone into or out of one of the vertex's joints),
    /// such as a character's own hand or head reaching past its last joint. What bounds the
    /// body's pixels ([`super::camera::balls_rect_px`]) takes these.
    pub fn reach_radii_m(&self, skeleton: &Skeleton) -> Vec<f32> {
        let rest = skeleton.rest_positions();
        let base: Vec<f32> = skeleton
            .ids()
            .map(|id| self.joint_radii_m[id.index()].max(skeleton.joint(id).radius_m))
            .collect();
        // Whether `p` lies in the tube from joint `a` to joint `b`, its radius growing linearly
        // from a quarter more than `a`'s ball to a quarter more than `b`'s.
        let in_bone = |p: Vec3, a: usize, b: usize| {
            let (pa, pb) = (rest[a], rest[b]);
            let ab = pb - pa;
            let t = ((p - pa).dot(ab) / ab.length_squared().max(1e-12)).clamp(0.0, 1.0);
            let r = 1.25 * (base[a] + (base[b] - base[a]) * t);
            (p - (pa + ab * t)).length() <= r
        };
        let mut reach = base.clone();
        for v in &self.vertices {
            let p = Vec3::from(v.position);
            // The joints that move the vertex.
            let weights = [1.0 - v.weight, v.weight];
            let joints = [0, 1].map(|k| (weights[k] > 0.0).then_some(v.joints[k] as usize));
            let joints = joints.iter().flatten();
            let inside = joints.clone().any(|&j| {
                let id = JointId(j as u16);
                in_bone(p, j, j)
                    || skeleton
                        .parent(id)
                        .is_some_and(|g| in_bone(p, g.index(), j))
                    || skeleton
                        .children(id)
                        .iter()
                        .any(|c| in_bone(p, j, c.index()))
            });
            if !inside {
                for &j in joints {
                    reach[j] = reach[j].max((p - rest[j]).length());
                }
            }
        }
        reach
    }

    /// Whether the skin built so far holds a whole ball of radius `r_m` around `joint`, so that a
    /// bone starting there needs no cap of that radius (it would be drawn and hidden every frame):
    /// the root's ball, or the bone into `joint` when its end cap is at least that wide and the
    /// bone does not widen towards it (its tube then holds the ball's other half) and is at least
    /// as long as the cap's radius. Either moves rigidly with the ball's centre, as the bone
    /// starting there turns about it.
    pub(super) fn ball_covers(&self, skeleton: &Skeleton, joint: JointId, r_m: f32) -> bool {
        let Some(parent) = skeleton.parent(joint) else {
            return r_m <= self.joint_radii_m[joint.index()];
        };
        let [start, end] = self.bone_radii_m[joint.index()];
        let rest = skeleton.rest_positions();
        let length = (rest[joint.index()] - rest[parent.index()]).length();
        r_m <= end && end <= start && end <= length
    }

    /// A tapered capsule from `a` (radius `r0`) to `b` (radius `r1`) following `joint` rigidly,
    /// with `around` sides and `cap_rings` rings per end cap (none at `a` without `start_cap`:
    /// the tube is open there). `reference` orients the seam (any direction not along the bone).
    #[allow(clippy::too_many_arguments)]
    fn capsule(
        &mut self,
        a: Vec3,
        b: Vec3,
        [r0, r1]: [f32; 2],
        (around, cap_rings): (usize, usize),
        start_cap: bool,
        joint: JointId,
        color: [f32; 3],
        reference: Vec3,
    ) {
        let axis = b - a;
        let length = axis.length();
        let d = if length > 1e-6 {
            axis / length
        } else {
            Vec3::Y
        };
        let u = side_of(d, reference);
        let w = d.cross(u);
        // Rings: (centre, radius, axial part of the normal).
        let mut rings: Vec<(Vec3, f32, f32)> = Vec::new();
        let first = if start_cap { 0 } else { cap_rings };
        for k in first..=cap_rings {
            let theta = -std::f32::consts::FRAC_PI_2 * (1.0 - k as f32 / cap_rings as f32);
            rings.push((a + d * r0 * theta.sin(), r0 * theta.cos(), theta.sin()));
        }
        // A ball (no length) has one equator, not a tube of none between two.
        let ball = length <= 1e-6 && start_cap;
        for k in usize::from(ball)..=cap_rings {
            let theta = std::f32::consts::FRAC_PI_2 * k as f32 / cap_rings as f32;
            rings.push((b + d * r1 * theta.sin(), r1 * theta.cos(), theta.sin()));
        }
        let base = self.vertices.len() as u32;
        let j = u32::from(joint.0);
        for &(centre, radius, axial) in &rings {
            let radial_scale = (1.0 - axial * axial).max(0.0).sqrt();
            for s in 0..around {
                let phi = std::f32::consts::TAU * s as f32 / around as f32;
                let radial = u * phi.cos() + w * phi.sin();
                let normal = (radial * radial_scale + d * axial).normalize_or(radial);
                self.vertices.push(SkinVertex {
                    position: (centre + radial * radius).to_array(),
                    normal: normal.to_array(),
                    color: [color[0], color[1], color[2], 0.0],
                    joints: [j, j],
                    weight: 0.0,
                });
            }
        }
        let around_u = around as u32;
        let bands = rings.len() as u32 - 1;
        for ring in 0..bands {
            for s in 0..around_u {
                let i0 = base + ring * around_u + s;
                let i1 = base + ring * around_u + (s + 1) % around_u;
                let i2 = i0 + around_u;
                let i3 = i1 + around_u;
                // Rings go from a to b and around u → w: counter-clockwise seen from outside.
                // A band ending in a cap's pole (a ring of radius 0) has one triangle a side,
                // the other would have no area.
                if ring == 0 && start_cap {
                    self.capsule_indices.extend_from_slice(&[i0, i3, i2]);
                } else if ring == bands - 1 {
                    self.capsule_indices.extend_from_slice(&[i0, i1, i3]);
                } else {
                    self.capsule_indices
                        .extend_from_slice(&[i0, i1, i3, i0, i3, i2]);
                }
            }
        }
    }

    /// A blade from `a` to `b`, `side` across it, half-width `w0` at `a` growing to `w1`; `tip`
    /// closes it to a point at `b`. Vertices blend from `joints[0]` at `a` to `joints[1]` at `b`.
    fn blade(
        &mut self,
        a: Vec3,
        b: Vec3,
        side: Vec3,
        w0: f32,
        w1: f32,
        tip: bool,
        joints: [JointId; 2],
        color: [f32; 3],
    ) {
        const ALONG: u32 = 8;
        const ACROSS: u32 = 6;
        let d = b - a;
        let normal = side.cross(d.normalize()).normalize();
        // A shallow cup: edges lifted towards the normal, by a share of the width.
        let cup = 0.35;
        let base = self.vertices.len() as u32;
        let start = self.vertices.len();
        for i in 0..=ALONG {
            let t = i as f32 / ALONG as f32;
            let half_width = if tip {
                let grow = smoothstep(0.0, 0.5, t);
                let taper = if t < 0.5 {
                    1.0
                } else {
                    (((t - 0.5) / 0.5) * std::f32::consts::FRAC_PI_2)
                        .cos()
                        .max(0.0)
                        .powf(0.7)
                };
                (w0 + (w1 - w0) * grow) * taper
            } else {
                w0 + (w1 - w0) * t
            };
            for k in 0..=ACROSS {
                let s = 2.0 * k as f32 / ACROSS as f32 - 1.0;
                let p = a + d * t + side * (s * half_width) + normal * (cup * half_width * s * s);
                self.vertices.push(SkinVertex {
                    position: p.to_array(),
                    normal: normal.to_array(),
                    color: [color[0], color[1], color[2], 1.0],
                    joints: [u32::from(joints[0].0), u32::from(joints[1].0)],
                    weight: t,
                });
            }
        }
        let row = ACROSS + 1;
        let first_index = self.blade_indices.len();
        for i in 0..ALONG {
            for k in 0..ACROSS {
                let i0 = base + i * row + k;
                let i1 = i0 + 1;
                let i2 = i0 + row;
                let i3 = i2 + 1;
                self.blade_indices
                    .extend_from_slice(&[i0, i1, i3, i0, i3, i2]);
            }
        }
        // Smooth normals from the cupped surface, oriented like `normal`.
        let mut acc = vec![Vec3::ZERO; self.vertices.len() - start];
        for tri in self.blade_indices[first_index..].chunks_exact(3) {
            let p: [Vec3; 3] =
                std::array::from_fn(|k| Vec3::from(self.vertices[tri[k] as usize].position));
            let n = (p[1] - p[0]).cross(p[2] - p[0]);
            for &i in tri {
                acc[(i - base) as usize] += n;
            }
        }
        for (v, n) in self.vertices[start..].iter_mut().zip(acc) {
            let n = if n.dot(normal) < 0.0 { -n } else { n };
            v.normal = n.normalize_or(normal).to_array();
        }
    }
}

/// Largest distance, pixels, a capsule's outline may lie inside the circle it stands for in a
/// [`BodyMesh::for_view`] mesh (with 4× MSAA a quarter of a pixel is the smallest step shown).
pub const SILHOUETTE_TOLERANCE_PX: f32 = 0.5;

/// Sides around and rings per end cap of a capsule whose thicker end has radius `r_m`: the
/// close-up tessellation (20, 14 or 8 sides from 4 and 1.5 cm; 5 or 3 rings from 3 cm), or with
/// `px_per_m` the fewest sides `n ≥ 6` whose outline departs from the circle by at most
/// [`SILHOUETTE_TOLERANCE_PX`]: `r·(1 − cos(π/n)) ≈ r·π²/(2n²) ≤ tolerance`, so
/// `n = ⌈π·√(r / (2·tolerance))⌉` with `r` in pixels, and `⌈n/4⌉` rings (at least 2) for the caps'
/// quarter circles; never more than close up.
fn capsule_sides(r_m: f32, px_per_m: Option<f32>) -> (usize, usize) {
    let around = if r_m >= 0.04 {
        20
    } else if r_m >= 0.015 {
        14
    } else {
        8
    };
    let cap_rings = if r_m >= 0.03 { 5 } else { 3 };
    let Some(px_per_m) = px_per_m else {
        return (around, cap_rings);
    };
    let r_px = (r_m * px_per_m).max(0.0);
    let fit = (std::f32::consts::PI * (r_px / (2.0 * SILHOUETTE_TOLERANCE_PX)).sqrt()).ceil();
    let n = (fit as usize).clamp(6, around);
    (n, n.div_ceil(4).clamp(2, cap_rings))
}

/// Start and end radius of the capsule into `id`. It starts at the joint's radius — or, where the
/// bone is the trunk's continuation (its parent's thickest child, with children of its own: a
/// chest into the neck), at least 85 % of its parent's, so a trunk narrows gradually instead of in
/// a step. It ends where the trunk's next bone starts, else at the mean radius of its children's
/// bones (between 60 % and 100 % of its own); ends round off to 70 %, thorns to a point. A
/// willow's strands are drawn thinner and taper to a fine tip ([`STRAND_DRAWN_SHARE`]).
pub fn capsule_radii(skeleton: &Skeleton, id: JointId) -> (f32, f32) {
    let joint = skeleton.joint(id);
    if joint.name.contains("strand") {
        return strand_radii(skeleton, id);
    }
    let own = joint.radius_m.max(0.002);
    let children: Vec<JointId> = skeleton
        .children(id)
        .iter()
        .copied()
        .filter(|&c| part_kind(skeleton, c) == PartKind::Capsule)
        .collect();
    let r1 = if joint.name.contains("thorn") {
        0.15 * own
    } else if children.is_empty() {
        0.7 * own
    } else if let Some(&trunk) = children.iter().find(|&&c| is_trunk(skeleton, c)) {
        start_radius(skeleton, trunk).clamp(0.6 * own, own.max(start_radius(skeleton, trunk)))
    } else {
        let mean = children
            .iter()
            .map(|&c| skeleton.joint(c).radius_m)
            .sum::<f32>()
            / children.len() as f32;
        mean.clamp(0.6 * own, own)
    };
    (start_radius(skeleton, id), r1.max(0.0015))
}

/// Share of a strand joint's radius (the width its foliage catches the wind with) drawn as the
/// twig: a strand reads as a hanging twig in leaf, not as a pole.
pub const STRAND_DRAWN_SHARE: f32 = 0.75;

/// Start and end radius of the capsule into a strand's joint `id`: [`STRAND_DRAWN_SHARE`] of the
/// joint's radius, ending at the next strand joint's (so a strand narrows evenly along its
/// length) and at its tip at a third of its own, a fine point.
fn strand_radii(skeleton: &Skeleton, id: JointId) -> (f32, f32) {
    let own = STRAND_DRAWN_SHARE * skeleton.joint(id).radius_m.max(0.002);
    let next = skeleton
        .children(id)
        .iter()
        .map(|&c| STRAND_DRAWN_SHARE * skeleton.joint(c).radius_m)
        .fold(0.0, f32::max);
    let end = if next > 0.0 { next.min(own) } else { own / 3.0 };
    (own, end.max(0.0015))
}

/// Whether the bone into `id` continues its parent's trunk: the parent's thickest child, with
/// children of its own.
fn is_trunk(skeleton: &Skeleton, id: JointId) -> bool {
    let Some(parent) = skeleton.parent(id) else {
        return false;
    };
    if skeleton.children(id).is_empty() {
        return false;
    }
    let thickest = skeleton
        .children(parent)
        .iter()
        .map(|&c| skeleton.joint(c).radius_m)
        .fold(0.0, f32::max);
    skeleton.joint(id).radius_m >= thickest
}

fn start_radius(skeleton: &Skeleton, id: JointId) -> f32 {
    let own = skeleton.joint(id).radius_m.max(0.002);
    match skeleton.parent(id) {
        Some(parent) if is_trunk(skeleton, id) => own.max(0.85 * skeleton.joint(parent).radius_m),
        _ => own,
    }
}

/// A unit vector across `d`, perpendicular to `d` and to `reference` where they are not parallel.
fn side_of(d: Vec3, reference: Vec3) -> Vec3 {
    let s = d.cross(reference);
    if s.length_squared() > 1e-6 * reference.length_squared().max(1e-12) {
        s.normalize()
    } else {
        any_perpendicular(d)
    }
}

fn any_perpendicular(d: Vec3) -> Vec3 {
    let other = if d.x.abs() < 0.9 { Vec3::X } else { Vec3::Z };
    d.cross(other).normalize()
}

fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Column-major bone matrices moving rest-pose skin to a pose: for joint `i`,
/// `M_i = T(P_i) · R(W_i) · T(−P_rest_i)`, with `P` the world positions and `W` the world
/// rotations of the pose.
pub fn bone_matrices(rest: &[Vec3], positions: &[Vec3], rotations: &[Quat], out: &mut [[f32; 16]]) {
    for i in 0..out.len() {
        let m = glam::Mat4::from_rotation_translation(
            rotations[i],
            positions[i] - rotations[i] * rest[i],
        );
        out[i] = m.to_cols_array();
    }
}

impl BodyMesh {
    /// This procedural body (capsules and blades, two joints a vertex) as a skinned mesh, for
    /// export.
    pub fn to_skinned(&self) -> SkinnedMesh {
        let v = &self.vertices;
        let mut indices = self.capsule_indices.clone();
        indices.extend_from_slice(&self.blade_indices);
        SkinnedMesh {
            positions: v.iter().map(|v| v.position).collect(),
            normals: v
                .iter()
                .map(|v| {
                    glam::Vec3::from_array(v.normal)
                        .normalize_or(glam::Vec3::Y)
                        .to_array()
                })
                .collect(),
            joints: v.iter().map(|v| skin_slots(v).0).collect(),
            weights: v.iter().map(|v| skin_slots(v).1).collect(),
            indices,
        }
    }
}

/// A render vertex's two joints as glTF's four slots: an unused slot (weight 0, or the same joint
/// twice) names joint 0, as the validator requires.
fn skin_slots(v: &SkinVertex) -> ([u16; 4], [f32; 4]) {
    let (a, b) = (v.joints[0] as u16, v.joints[1] as u16);
    let w = v.weight.clamp(0.0, 1.0);
    if a == b || w == 0.0 {
        ([a, 0, 0, 0], [1.0, 0.0, 0.0, 0.0])
    } else if w == 1.0 {
        ([b, 0, 0, 0], [1.0, 0.0, 0.0, 0.0])
    } else {
        ([a, b, 0, 0], [1.0 - w, w, 0.0, 0.0])
    }
}
