//! Unit tests of the export helpers: the integer number formatter against the standard one.

use super::{fixed, fixed_std};

/// The integer formatter prints exactly what the standard one prints.
#[test]
fn fixed_matches_the_standard_formatter() {
    let mut seed = 0x9e3779b97f4a7c15u64;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed
    };
    let mut values = vec![
        0.0,
        -0.0,
        0.5,
        1.5,
        2.5,
        -2.5,
        0.125,
        0.375,
        -0.00005,
        0.00005,
        0.00015,
        1e-300,
        -1e-310,
        9_007_199_254_740_991.0,
        123.456_75,
        -359.999_95,
        1e20,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        5e-324,
    ];
    for _ in 0..20_000 {
        let r = next();
        values.push(f64::from_bits(r));
        // Values of the size BVH and JSON files hold, and exact ties at 4 decimals.
        values.push((r >> 11) as f64 / (1u64 << 53) as f64 * 720.0 - 360.0);
        values.push(((r >> 40) as i64 - (1 << 23)) as f64 / 32768.0);
    }
    for x in values {
        for decimals in [0, 1, 2, 4, 8, 9, 12] {
            let (mut a, mut b) = (String::new(), String::new());
            fixed(x, decimals, &mut a);
            fixed_std(x, decimals, &mut b);
            assert_eq!(a, b, "{x:e} with {decimals} decimals");
        }
    }
}
