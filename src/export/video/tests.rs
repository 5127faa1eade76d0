//! Unit tests of video export: the YUV 4:2:0 frames the MP4 encoder gets against the BT.601
//! formula.

use super::*;

/// BT.601 limited range as the standard writes it (E'y = 0.299 E'r + 0.587 E'g + 0.114 E'b;
/// Cb from (E'b − E'y) / 1.772, Cr from (E'r − E'y) / 1.402; 219 and 224 levels of range).
fn bt601(rgb: [f64; 3]) -> [f64; 3] {
    let [r, g, b] = rgb;
    let e_y = 0.299 * r + 0.587 * g + 0.114 * b;
    [
        16.0 + 219.0 * e_y,
        128.0 + 224.0 * (b - e_y) / 1.772,
        128.0 + 224.0 * (r - e_y) / 1.402,
    ]
}

/// The frames the MP4 encoder gets are the standard's Y, Cb and Cr of the picture, to
/// within rounding: every luma byte within 1 level of the formula, every chroma byte within
/// 1.5 of the formula on its 2×2 pixels' mean, over a picture of gradients, noise and pure
/// primaries (the extremes of the chroma range).
#[test]
fn yuv420_frames_are_bt601_of_the_picture() {
    let size = UVec2::new(66, 38);
    let (w, h) = (size.x as usize, size.y as usize);
    let mut seed = 12345u32;
    let mut noise = move || {
        seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        (seed >> 24) as u8
    };
    let mut rgba = vec![0u8; w * h * 4];
    for y in 0..h {
        for x in 0..w {
            let i = 4 * (y * w + x);
            let px: [u8; 3] = match x / 22 {
                0 => [(x * 11) as u8, (y * 6) as u8, 200],
                1 => [noise(), noise(), noise()],
                _ => [[255, 0, 0], [0, 255, 0], [0, 0, 255], [255, 255, 255]][y % 4],
            };
            rgba[i..i + 3].copy_from_slice(&px);
            rgba[i + 3] = 255;
        }
    }
    let mut yuv = vec![0u8; w * h * 3 / 2];
    yuv420(&rgba, size, &mut yuv);
    let rgb = |x: usize, y: usize| {
        let i = 4 * (y * w + x);
        [0, 1, 2].map(|c| f64::from(rgba[i + c]) / 255.0)
    };
    let mut worst = [0.0f64; 3];
    for y in 0..h {
        for x in 0..w {
            let want = bt601(rgb(x, y))[0];
            worst[0] = worst[0].max((f64::from(yuv[y * w + x]) - want).abs());
        }
    }
    let (cw, ch) = (w / 2, h / 2);
    for cy in 0..ch {
        for cx in 0..cw {
            let mut mean = [0.0; 3];
            for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                let p = rgb(2 * cx + dx, 2 * cy + dy);
                (0..3).for_each(|c| mean[c] += p[c] / 4.0);
            }
            let want = bt601(mean);
            for plane in [1, 2] {
                let got = yuv[w * h + (plane - 1) * cw * ch + cy * cw + cx];
                worst[plane] = worst[plane].max((f64::from(got) - want[plane]).abs());
            }
        }
    }
    assert!(worst[0] <= 1.0, "luma off by {:.2} levels", worst[0]);
    assert!(
        worst[1] <= 1.5 && worst[2] <= 1.5,
        "chroma off by {worst:?}"
    );
}
