use glam::Vec3;

use super::*;

const FPS: f64 = 30.0;

/// `frames × joints` positions from one closure per joint of the time in seconds.
fn motion(seconds: f64, fps: f64, joints: &[&dyn Fn(f64) -> Vec3]) -> Vec<Vec3> {
    let frames = (seconds * fps).round() as usize + 1;
    let mut out = Vec::with_capacity(frames * joints.len());
    for f in 0..frames {
        let t = f as f64 / fps;
        for j in joints {
            out.push(j(t));
        }
    }
    out
}

/// A foot joint gliding over the floor at 10 cm/s for half the time and standing the other half
/// skates in half its frames; lifted 5 cm, or crawling at 4 cm/s, it does not skate at all.
#[test]
fn skate_ratio_of_known_motions() {
    let glide = |t: f64| {
        let x = if t < 5.0 { 0.1 * t } else { 0.5 };
        Vec3::new(x as f32, 0.01, 0.0)
    };
    let m = motion(10.0, FPS, &[&glide]);
    let r = skate_ratio(&m, 1, FPS, &[0], 0.0).unwrap();
    assert!((r - 0.5).abs() < 0.01, "{r}");
    let lifted = |t: f64| Vec3::new((0.1 * t) as f32, 0.05, 0.0);
    let m = motion(10.0, FPS, &[&lifted]);
    assert_eq!(skate_ratio(&m, 1, FPS, &[0], 0.0), None);
    let crawl = |t: f64| Vec3::new((0.04 * t) as f32, 0.0, (0.0 * t) as f32);
    let m = motion(10.0, FPS, &[&crawl]);
    assert_eq!(skate_ratio(&m, 1, FPS, &[0], 0.0), Some(0.0));
}

/// Both feet sliding at `v` while the root accelerates steadily: PFC is `(v / 30)² · 10⁴`. With one
/// foot planted it is 0, and a root that only falls (its downward acceleration clamped) scores 0.
#[test]
fn pfc_of_known_motions() {
    let v = 0.3;
    let root = |t: f64| Vec3::new((0.5 * 0.8 * t * t) as f32, 0.9, 0.0);
    let slide = |dz: f32| move |t: f64| Vec3::new((v * t) as f32, 0.0, dz);
    let (a, b, c, d) = (slide(0.0), slide(0.1), slide(-0.2), slide(-0.1));
    let m = motion(4.0, FPS, &[&root, &a, &b, &c, &d]);
    let got = pfc(&m, 5, 0, [1, 2], [3, 4]);
    let expected = (v / FPS).powi(2) * 1e4;
    assert!(
        (got - expected).abs() < 1e-3 * expected,
        "{got} vs {expected}"
    );
    let planted = |_: f64| Vec3::new(0.0, 0.0, 0.1);
    let m = motion(4.0, FPS, &[&root, &planted, &b, &c, &d]);
    assert!(pfc(&m, 5, 0, [1, 2], [3, 4]) < 1e-9);
    let falling = |t: f64| Vec3::new(0.0, (0.9 - 4.9 * t * t) as f32, 0.0);
    let m = motion(1.0, FPS, &[&falling, &a, &b, &c, &d]);
    assert_eq!(pfc(&m, 5, 0, [1, 2], [3, 4]), 0.0);
}

/// Windows of a steady motion (the root going round a circle at a steady speed, the feet sliding
/// steadily) score what the whole does.
#[test]
fn windowed_pfc_of_a_steady_motion() {
    let root = |t: f64| Vec3::new(t.cos() as f32, 0.9, t.sin() as f32);
    let slide = |t: f64| Vec3::new((0.3 * t) as f32, 0.0, 0.0);
    let m = motion(20.0, FPS, &[&root, &slide, &slide, &slide, &slide]);
    let whole = pfc(&m, 5, 0, [1, 2], [3, 4]);
    let windowed = pfc_windowed(&m, 5, 150, 0, [1, 2], [3, 4]);
    assert!((whole - windowed).abs() < 1e-2 * whole, "{whole} vs {windowed}");
}

/// The Rust PFC matches EDGE's own code (adapted to Y up) on the motions in `tests/data/footwork`,
/// scored by `tests/footwork/eval_pfc.py`.
#[test]
fn pfc_matches_edges_code() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/footwork");
    let reference: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("reference.json")).unwrap())
            .unwrap();
    let files = reference["files"].as_object().unwrap();
    assert_eq!(files.len(), 3);
    for (name, expected) in files {
        let text = std::fs::read_to_string(dir.join(name)).unwrap();
        let motion: serde_json::Value = serde_json::from_str(&text).unwrap();
        let joints: Vec<&str> = motion["joints"]
            .as_array()
            .unwrap()
            .iter()
            .map(|j| j.as_str().unwrap())
            .collect();
        let index = |n: &str| joints.iter().position(|j| *j == n).unwrap();
        let positions: Vec<Vec3> = motion["frames"]
            .as_array()
            .unwrap()
            .iter()
            .flat_map(|f| f.as_array().unwrap().iter())
            .map(|p| {
                let c = p.as_array().unwrap();
                Vec3::new(
                    c[0].as_f64().unwrap() as f32,
                    c[1].as_f64().unwrap() as f32,
                    c[2].as_f64().unwrap() as f32,
                )
            })
            .collect();
        let got = pfc(
            &positions,
            joints.len(),
            0,
            [index("left_ankle"), index("left_toe")],
            [index("right_ankle"), index("right_toe")],
        );
        let expected = expected.as_f64().unwrap();
        assert!(
            (got - expected).abs() < 1e-4 * expected.abs().max(1e-3),
            "{name}: {got} vs EDGE's {expected}"
        );
    }
}

/// An ankle going round a 0.5 m circle every 10 s travels `π` m a turn: 6π m/min, twice that for
/// two ankles.
#[test]
fn foot_travel_of_a_circle() {
    let round = |t: f64| {
        let a = std::f64::consts::TAU * t / 10.0;
        Vec3::new((0.5 * a.cos()) as f32, 0.1, (0.5 * a.sin()) as f32)
    };
    let m = motion(60.0, FPS, &[&round, &round]);
    let one = foot_travel_m_per_min(&m, 2, FPS, &[0]);
    let expected = 6.0 * std::f64::consts::PI;
    assert!((one - expected).abs() < 1e-3 * expected, "{one}");
    let both = foot_travel_m_per_min(&m, 2, FPS, &[0, 1]);
    assert!((both - 2.0 * one).abs() < 1e-9);
}

/// A foot that swings and lands on every beat (0.5 s) touches down within a frame after each,
/// and the lowest point it reaches is the floor.
#[test]
fn touchdowns_fall_on_the_beats() {
    let foot = |t: f64| {
        let phase = t.rem_euclid(0.5);
        let s = (phase - 0.2) / 0.3;
        let h = if (0.0..1.0).contains(&s) {
            0.08 * (std::f64::consts::PI * s).sin().powi(2)
        } else {
            0.0
        };
        let x = 0.4 * (t / 0.5).floor()
            + if (0.0..1.0).contains(&s) {
                0.4 * s
            } else {
                0.0
            };
        Vec3::new(x as f32, h as f32, 0.0)
    };
    let m = motion(10.0, FPS, &[&foot]);
    let downs = touchdowns_s(&m, 1, FPS, &[0], 0.0);
    let beats: Vec<f64> = (0..=20).map(|b| b as f64 * 0.5).collect();
    assert!(downs.len() >= 18, "{downs:?}");
    for d in &downs {
        let late = d - (d / 0.5).floor() * 0.5;
        assert!(late <= 1.0 / FPS + 1e-9, "{d}");
    }
    assert_eq!(share_near_beats(&downs, &beats, 0.05), Some(1.0));
    assert!(lowest_m(&m, 1, &[0]).abs() < 1e-6);
}

/// Resampling 60 fps to 30 keeps every other frame; 30 to 60 interpolates between them.
#[test]
fn resampling() {
    let line = |t: f64| Vec3::new(t as f32, 0.0, 0.0);
    let m = motion(1.0, 60.0, &[&line]);
    let half = resample(&m, 1, 60.0, 30.0);
    assert_eq!(half.len(), 31);
    assert!((half[3].x - 0.1).abs() < 1e-6);
    let double = resample(&half, 1, 30.0, 60.0);
    assert_eq!(double.len(), 61);
    assert!((double[5].x - 5.0 / 60.0).abs() < 1e-6);
}
