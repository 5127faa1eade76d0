//! Tests of the contact-shadow map: the culled blob sums against the definition, the fast
//! exponential against the library's.

use super::*;

/// The map by the definition: every caster's blob at every texel, nothing culled.
fn brute_force(
    casters: &[Caster],
    centre: Vec2,
    floor_y: f32,
    inner_m: f32,
    side: usize,
) -> Vec<u8> {
    let texel_m = 2.0 * inner_m / side as f32;
    (0..side * side)
        .map(|k| {
            let (i, j) = (k % side, k / side);
            let p = Vec3::new(
                centre.x - inner_m + (i as f32 + 0.5) * texel_m,
                floor_y,
                centre.y - inner_m + (j as f32 + 0.5) * texel_m,
            );
            let o: f32 = casters
                .iter()
                .map(|c| c.shadow_at(p, c.inverse_length_sq()))
                .sum();
            light_byte(o)
        })
        .collect()
}

/// The map computed with each blob cut off at its reach is within one level of every blob summed
/// at every texel, dark under a foot and lit far from every bone.
#[test]
fn culled_blobs_match_every_blob_everywhere() {
    let casters = [
        // A foot on the floor, a shin above it, a hand out near the map's edge, a ball
        // lying off the map whose blob reaches in.
        Caster {
            a: Vec3::new(0.1, 0.05, 0.0),
            r_a: 0.04,
            b: Vec3::new(0.1, 0.04, 0.2),
            r_b: 0.03,
        },
        Caster {
            a: Vec3::new(0.1, 0.5, 0.0),
            r_a: 0.05,
            b: Vec3::new(0.1, 0.06, 0.0),
            r_b: 0.045,
        },
        Caster {
            a: Vec3::new(1.9, 0.3, -1.8),
            r_a: 0.03,
            b: Vec3::new(2.1, 0.25, -1.9),
            r_b: 0.03,
        },
        Caster {
            a: Vec3::new(-2.5, 0.1, 0.5),
            r_a: 0.1,
            b: Vec3::new(-2.5, 0.1, 0.5),
            r_b: 0.1,
        },
    ];
    let (centre, floor_y, inner_m, side) = (Vec2::new(0.2, -0.1), 0.0, 2.2, 64);
    let mut occlusion = vec![0.0; side * side];
    let mut texels = vec![0; side * side];
    shade_map(
        &casters,
        centre,
        floor_y,
        inner_m,
        side,
        &mut occlusion,
        &mut texels,
    );
    let expected = brute_force(&casters, centre, floor_y, inner_m, side);
    let worst = texels
        .iter()
        .zip(&expected)
        .map(|(&a, &b)| (i32::from(a) - i32::from(b)).abs())
        .max()
        .unwrap();
    assert!(worst <= 1, "{worst} levels apart");
    // The foot darkens the floor under it; the floor far from every bone stays lit.
    let at = |x: f32, z: f32| {
        let i = ((x - centre.x + inner_m) / (2.0 * inner_m) * side as f32) as usize;
        let j = ((z - centre.y + inner_m) / (2.0 * inner_m) * side as f32) as usize;
        texels[j * side + i]
    };
    assert!(at(0.1, 0.1) < 200, "{}", at(0.1, 0.1));
    assert_eq!(at(-1.0, -1.8), 255);
}

/// `exp_neg` is within a relative 4·10⁻⁶ of `f32::exp` over `−20 ≤ x ≤ 0`, exact at 0, and
/// vanishes far below.
#[test]
fn the_fast_exponential_matches_the_library_one() {
    for i in 0..=20_000 {
        let x = -(i as f32) * 0.001;
        let (fast, exact) = (exp_neg(x), x.exp());
        assert!(
            (fast - exact).abs() <= 4e-6 * exact + 1e-30,
            "{x}: {fast} vs {exact}"
        );
    }
    assert_eq!(exp_neg(0.0), 1.0);
    assert!(exp_neg(-200.0) < 1e-37);
}

/// A bone whose blob cannot reach the map leaves every texel lit (and the scratch reset).
#[test]
fn a_bone_off_the_map_leaves_it_lit() {
    let casters = [Caster {
        a: Vec3::new(9.0, 0.0, 9.0),
        r_a: 0.05,
        b: Vec3::new(9.5, 0.0, 9.0),
        r_b: 0.05,
    }];
    let side = 32;
    let mut occlusion = vec![1.0; side * side];
    let mut texels = vec![0; side * side];
    shade_map(
        &casters,
        Vec2::ZERO,
        0.0,
        1.0,
        side,
        &mut occlusion,
        &mut texels,
    );
    assert!(texels.iter().all(|&t| t == 255));
}
