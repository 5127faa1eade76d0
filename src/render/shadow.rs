//! The floor's soft contact shadow: which bones cast it ([`nearest_casters`]), and the small map
//! of the floor's light factor they make ([`shade_map`]), computed on the CPU each frame and
//! sampled by the floor's shader.
//!
//! Touch this to change how the shadow looks (its blob, its strength) or which bones cast it. It
//! is computed here rather than in a shader pass because a software rasteriser (lavapipe) has to
//! finish a pass that writes a texture before a later pass may sample it, which leaves its cores
//! idle; here each bone touches only the texels its blob reaches, a small cost a frame.

use glam::{Vec2, Vec3};

use super::mesh::{self, BodyMesh, PartKind};
use crate::skeleton::Skeleton;

/// Most shadow casters drawn (the bones nearest the floor).
pub const MAX_CASTERS: usize = 16;

/// A bone casting a shadow: a capsule from `a` (radius `r_a`) to `b` (radius `r_b`), metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Caster {
    /// Start of the bone.
    pub a: Vec3,
    /// Radius at `a`.
    pub r_a: f32,
    /// End of the bone.
    pub b: Vec3,
    /// Radius at `b`.
    pub r_b: f32,
}

impl Caster {
    /// `1 / |b − a|²` (at most 10⁸, for a ball), as [`Caster::shadow_at`] takes it.
    fn inverse_length_sq(&self) -> f32 {
        1.0 / (self.b - self.a).length_squared().max(1e-8)
    }

    /// Darkening of the floor at `p` under the bone: the [`ball_shadow`] of its point nearest
    /// `p` (along the bone), of the radius there. `inverse_len2` is
    /// [`Caster::inverse_length_sq`].
    fn shadow_at(&self, p: Vec3, inverse_len2: f32) -> f32 {
        let ab = self.b - self.a;
        let t = ((p - self.a).dot(ab) * inverse_len2).clamp(0.0, 1.0);
        ball_shadow(p, self.a + ab * t, self.r_a + (self.r_b - self.r_a) * t)
    }
}

/// The floor's light factor as a byte (255 lit) under a blob sum `occlusion`:
/// `1 − 0.8·(1 − e^(−1.6·occlusion))`.
fn light_byte(occlusion: f32) -> u8 {
    let light = 1.0 - 0.8 * (1.0 - (-1.6 * occlusion).exp());
    (light.clamp(0.0, 1.0) * 255.0).round() as u8
}

/// Blobs fainter than `e^(−REACH_SIGMAS²/2)` of their strength (3·10⁻⁴ at 4σ) are not
/// computed: under a twentieth of an 8-bit step of light each.
const REACH_SIGMAS: f32 = 4.0;

/// Darkening of the floor at `p` under a ball at `c` of radius `r`: a blob whose penumbra widens
/// and fades as the ball rises `h` above the floor, strength `r / (r + 0.35·h)`, width
/// `σ = 1.8·r + 0.45·h`: `strength · e^(−ρ²/(2σ²))` at horizontal distance `ρ`, 0 beyond
/// [`REACH_SIGMAS`]·σ. Branch-free, so that the compiler can run several texels at once.
fn ball_shadow(p: Vec3, c: Vec3, r: f32) -> f32 {
    const CUTOFF: f32 = -0.5 * REACH_SIGMAS * REACH_SIGMAS;
    let to = c - p;
    let h = (to.y - r).max(0.0);
    let rho2 = to.x * to.x + to.z * to.z;
    let sigma = 1.8 * r + 0.45 * h;
    // One division for both quotients: 1/(a·b)·b = 1/a.
    let (spread, fade) = (2.0 * sigma * sigma, r + 0.35 * h);
    let inverse = 1.0 / (spread * fade);
    let exponent = -rho2 * fade * inverse;
    let strength = r * spread * inverse;
    let blob = strength * exp_neg(exponent.max(CUTOFF));
    if exponent < CUTOFF { 0.0 } else { blob }
}

/// `e^x` for `−87 ≤ x ≤ 0` within a relative 4·10⁻⁶ (an 8-bit map needs far less; `f32::exp`
/// costs several times as much and cannot be vectorised): `2^(x·log₂e)`, its integer part
/// (towards zero) put in the exponent bits, the rest, `2^f = e^(f·ln 2)` for `−1 < f ≤ 0`, by its
/// Taylor series to the 7th power.
fn exp_neg(x: f32) -> f32 {
    let y = (x * std::f32::consts::LOG2_E).clamp(-125.0, 0.0);
    let whole = y as i32;
    let u = (y - whole as f32) * std::f32::consts::LN_2;
    let p = 1.0
        + u * (1.0
            + u * (1.0 / 2.0
                + u * (1.0 / 6.0
                    + u * (1.0 / 24.0
                        + u * (1.0 / 120.0 + u * (1.0 / 720.0 + u * (1.0 / 5040.0)))))));
    p * f32::from_bits(((whole + 127) as u32) << 23)
}

/// The floor's light factor under `casters`, `1 − 0.8·(1 − e^(−1.6·Σ blob))` (1 lit, 0.2 under
/// a body lying on it), over the square of half side `inner_m` around `centre` (x, z) on the
/// floor at height `floor_y`: `side × side` texels, row `j` at `z = centre.z + ((j + ½)/side −
/// ½)·2·inner_m`, column `i` likewise in x, each the blob sum at its centre. `occlusion` is
/// scratch space of the same size; `texels` gets the factor as bytes (255 lit).
///
/// # Panics
/// If `occlusion` or `texels` does not hold `side²` values.
pub fn shade_map(
    casters: &[Caster],
    centre: Vec2,
    floor_y: f32,
    inner_m: f32,
    side: usize,
    occlusion: &mut [f32],
    texels: &mut [u8],
) {
    assert_eq!(occlusion.len(), side * side, "one value a texel");
    assert_eq!(texels.len(), side * side, "one byte a texel");
    occlusion.fill(0.0);
    let texel_m = 2.0 * inner_m / side as f32;
    let origin = centre - Vec2::splat(inner_m);
    let index_of = |m: f32| ((m / texel_m) - 0.5).clamp(0.0, side as f32 - 1.0);
    for caster in casters {
        let inverse_len2 = caster.inverse_length_sq();
        // The widest blob the bone casts: height and radius vary linearly along it, so at an end.
        let height = |p: Vec3, r: f32| (p.y - floor_y - r).max(0.0);
        let sigma_max = 1.8 * caster.r_a.max(caster.r_b)
            + 0.45 * height(caster.a, caster.r_a).max(height(caster.b, caster.r_b));
        let reach = REACH_SIGMAS * sigma_max;
        let lo = Vec2::new(caster.a.x.min(caster.b.x), caster.a.z.min(caster.b.z)) - reach;
        let hi = Vec2::new(caster.a.x.max(caster.b.x), caster.a.z.max(caster.b.z)) + reach;
        let (lo, hi) = (lo - origin, hi - origin);
        if hi.x < 0.0 || hi.y < 0.0 || lo.x > 2.0 * inner_m || lo.y > 2.0 * inner_m {
            continue;
        }
        let (i0, i1) = (
            index_of(lo.x).floor() as usize,
            index_of(hi.x).ceil() as usize,
        );
        let (j0, j1) = (
            index_of(lo.y).floor() as usize,
            index_of(hi.y).ceil() as usize,
        );
        for j in j0..=j1 {
            let z = origin.y + (j as f32 + 0.5) * texel_m;
            let row = &mut occlusion[j * side..(j + 1) * side];
            for (i, o) in row.iter_mut().enumerate().take(i1 + 1).skip(i0) {
                let p = Vec3::new(origin.x + (i as f32 + 0.5) * texel_m, floor_y, z);
                *o += caster.shadow_at(p, inverse_len2);
            }
        }
    }
    for (texel, &o) in texels.iter_mut().zip(occlusion.iter()) {
        *texel = light_byte(o);
    }
}

/// The bones of `skeleton` nearest the floor at `floor_y` in the pose `positions`, as capsules of
/// the radii `mesh` draws them with (a blade as one of half its joint's radius), the root as a
/// ball: at most [`MAX_CASTERS`] of them, lowest first, into `casters`. Bones far above the floor
/// for their thickness are left out: they cast next to nothing. `candidates` is scratch.
pub fn nearest_casters(
    skeleton: &Skeleton,
    mesh: &BodyMesh,
    positions: &[Vec3],
    floor_y: f32,
    candidates: &mut Vec<(f32, Caster)>,
    casters: &mut Vec<Caster>,
) {
    casters.clear();
    candidates.clear();
    let root = skeleton.root();
    let r_root = mesh.joint_radii_m[root.index()];
    let p = positions[root.index()];
    candidates.push((
        p.y - r_root,
        Caster {
            a: p,
            r_a: r_root,
            b: p,
            r_b: r_root,
        },
    ));
    for id in skeleton.ids().skip(1) {
        let parent = skeleton.parent(id).expect("not the root");
        let [r0, r1] = match mesh::part_kind(skeleton, id) {
            PartKind::Capsule => mesh.bone_radii_m[id.index()],
            PartKind::Blade => {
                let r = 0.5 * skeleton.joint(id).radius_m;
                [r, r]
            }
        };
        let (a, b) = (positions[parent.index()], positions[id.index()]);
        let low = (a.y - r0).min(b.y - r1);
        if low - floor_y < 8.0 * r0.max(r1) + 0.05 {
            let caster = Caster {
                a,
                r_a: r0,
                b,
                r_b: r1,
            };
            candidates.push((low, caster));
        }
    }
    candidates.sort_by(|x, y| x.0.total_cmp(&y.0));
    casters.extend(candidates.iter().take(MAX_CASTERS).map(|&(_, c)| c));
}

#[cfg(test)]
mod tests;
