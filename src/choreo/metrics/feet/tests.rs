//! Unit tests of the foot measures on synthetic motions with known answers, and of finding the
//! feet by joint name.

use super::*;

const FPS: f64 = 30.0;

/// `frames × joints` positions over `seconds` at `fps`, one closure per joint of the time (s).
fn motion(seconds: f64, fps: f64, joints: &[&dyn Fn(f64) -> Vec3]) -> Vec<Vec3> {
    let frames = (seconds * fps).round() as usize + 1;
    let mut out = Vec::with_capacity(frames * joints.len());
    for f in 0..frames {
        let t = f as f64 / fps;
        out.extend(joints.iter().map(|j| j(t)));
    }
    out
}

/// A foot planted on the floor never skates.
#[test]
fn a_planted_foot_does_not_skate() {
    let planted = |_: f64| Vec3::new(0.1, 0.0, 0.3);
    let m = motion(5.0, 60.0, &[&planted]);
    assert_eq!(skate_ratio(&m, 1, 60.0, &[0]), Some(0.0));
}

/// A foot sliding along the floor at 10 cm/s skates in every frame.
#[test]
fn a_sliding_foot_skates_always() {
    let slide = |t: f64| Vec3::new((0.1 * t) as f32, 0.01, (0.02 * t) as f32);
    let m = motion(5.0, 60.0, &[&slide]);
    assert_eq!(skate_ratio(&m, 1, 60.0, &[0]), Some(1.0));
}

/// Half the time gliding at 10 cm/s and half standing skates in half the frames; lifted 5 cm it
/// is never near the floor, and crawling at 4 cm/s it does not skate.
#[test]
fn skate_ratio_counts_only_fast_feet_near_the_floor() {
    let glide = |t: f64| Vec3::new(if t < 5.0 { 0.1 * t } else { 0.5 } as f32, 0.01, 0.0);
    let r = skate_ratio(&motion(10.0, FPS, &[&glide]), 1, FPS, &[0]).unwrap();
    assert!((r - 0.5).abs() < 0.01, "{r}");
    let lifted = |t: f64| Vec3::new((0.1 * t) as f32, 0.05, 0.0);
    assert_eq!(
        skate_ratio(&motion(10.0, FPS, &[&lifted]), 1, FPS, &[0]),
        None
    );
    let crawl = |t: f64| Vec3::new((0.04 * t) as f32, 0.0, 0.0);
    assert_eq!(
        skate_ratio(&motion(10.0, FPS, &[&crawl]), 1, FPS, &[0]),
        Some(0.0)
    );
}

const PFC_JOINTS: PfcJoints = PfcJoints {
    root: 0,
    left: [1, 2],
    right: [3, 4],
};

/// A root at rest scores PFC 0 however the feet slide (EDGE would divide 0 by 0).
#[test]
fn a_root_at_rest_scores_pfc_zero() {
    let rest = |_: f64| Vec3::new(0.0, 0.9, 0.0);
    let slide = |t: f64| Vec3::new((0.3 * t) as f32, 0.0, 0.0);
    let m = motion(4.0, FPS, &[&rest, &slide, &slide, &slide, &slide]);
    assert_eq!(pfc(&m, 5, PFC_JOINTS), 0.0);
}

/// PFC's root acceleration is normalised by its own maximum, so only its shape over time counts:
/// a root that jolts a thousand times less scores the same.
#[test]
fn pfc_ignores_the_scale_of_the_roots_acceleration() {
    let root = |scale: f64| move |t: f64| Vec3::new((scale * (3.0 * t).sin()) as f32, 0.9, 0.0);
    let slide = |t: f64| Vec3::new((0.3 * t) as f32, 0.0, (0.1 * t.sin()) as f32);
    let (big, small) = (root(0.5), root(0.0005));
    let a = pfc(
        &motion(4.0, FPS, &[&big, &slide, &slide, &slide, &slide]),
        5,
        PFC_JOINTS,
    );
    let b = pfc(
        &motion(4.0, FPS, &[&small, &slide, &slide, &slide, &slide]),
        5,
        PFC_JOINTS,
    );
    assert!(a > 0.0 && (a - b).abs() < 0.05 * a, "{a} vs {b}");
}

/// Both feet sliding at `v` while the root accelerates steadily: PFC is `(v / 30)² · 10⁴`. With
/// one foot's toe planted it is 0, and a root that only falls (its downward part clamped) scores 0.
#[test]
fn pfc_of_known_motions() {
    let v = 0.3;
    let root = |t: f64| Vec3::new((0.5 * 0.8 * t * t) as f32, 0.9, 0.0);
    let slide = |dz: f32| move |t: f64| Vec3::new((v * t) as f32, 0.0, dz);
    let (a, b, c, d) = (slide(0.0), slide(0.1), slide(-0.2), slide(-0.1));
    let got = pfc(&motion(4.0, FPS, &[&root, &a, &b, &c, &d]), 5, PFC_JOINTS);
    let expected = (v / FPS).powi(2) * 1e4;
    assert!(
        (got - expected).abs() < 1e-3 * expected,
        "{got} vs {expected}"
    );
    let planted = |_: f64| Vec3::new(0.0, 0.0, 0.1);
    let m = motion(4.0, FPS, &[&root, &a, &planted, &c, &d]);
    assert!(pfc(&m, 5, PFC_JOINTS) < 1e-9);
    let falling = |t: f64| Vec3::new(0.0, (0.9 - 4.9 * t * t) as f32, 0.0);
    let m = motion(1.0, FPS, &[&falling, &a, &b, &c, &d]);
    assert_eq!(pfc(&m, 5, PFC_JOINTS), 0.0);
}

/// A walk of 12 m in a straight line over a minute, each ankle going the whole way, travels
/// 24 m a minute for both ankles; an ankle going round a 0.5 m circle every 10 s travels 6π m.
#[test]
fn foot_travel_of_a_walk_and_a_circle() {
    let left = |t: f64| Vec3::new(0.1, 0.08, (0.2 * t) as f32);
    let right = |t: f64| Vec3::new(-0.1, 0.08, (0.2 * t) as f32);
    let m = motion(60.0, FPS, &[&left, &right]);
    let both = foot_travel_m_per_min(&m, 2, FPS, &[0, 1]);
    assert!((both - 24.0).abs() < 1e-3, "{both}");
    let round = |t: f64| {
        let a = std::f64::consts::TAU * t / 10.0;
        Vec3::new((0.5 * a.cos()) as f32, 0.1, (0.5 * a.sin()) as f32)
    };
    let one = foot_travel_m_per_min(&motion(60.0, FPS, &[&round]), 1, FPS, &[0]);
    let expected = 6.0 * std::f64::consts::PI;
    assert!((one - expected).abs() < 1e-3 * expected, "{one}");
}

/// Resampling 60 fps to 30 keeps every other frame; 30 to 60 interpolates between them.
#[test]
fn resampling() {
    let line = |t: f64| Vec3::new(t as f32, 0.0, 0.0);
    let m = motion(1.0, 60.0, &[&line]);
    let half = resample(&m, 1, 60.0, 30.0);
    assert_eq!(half.len(), 31);
    assert!(
        half.iter()
            .zip(m.iter().step_by(2))
            .all(|(a, b)| (a.x - b.x).abs() < 1e-6)
    );
    let double = resample(&half, 1, 30.0, 60.0);
    assert_eq!(double.len(), 61);
    assert!((double[5].x - 5.0 / 60.0).abs() < 1e-6);
}

/// Pirouette's human: every heel, toe and ankle is a foot joint, the ankles travel, and PFC takes
/// the ankles and the toes (not the toes' ends), as EDGE's SMPL joints 7, 10, 8, 11.
#[test]
fn the_humans_feet() {
    let names = [
        "hips",
        "spine",
        "left_hip",
        "left_knee",
        "left_ankle",
        "left_heel",
        "left_toe",
        "left_toe_end",
        "right_hip",
        "right_knee",
        "right_ankle",
        "right_heel",
        "right_toe",
        "right_toe_end",
    ];
    let feet = Feet::find(&names).unwrap();
    assert_eq!(feet.contacts, [4, 5, 6, 7, 10, 11, 12, 13]);
    assert_eq!(feet.ankles, [4, 10]);
    assert_eq!(
        feet.pfc,
        Some(PfcJoints {
            root: 0,
            left: [4, 6],
            right: [10, 12],
        })
    );
}

/// A Mixamo rig's feet are its `Foot` and `ToeBase` joints; a dog's paws travel and it has no PFC
/// (no ankle and toe pair per side); a plant has no feet.
#[test]
fn other_rigs_feet() {
    let mixamo = [
        "mixamorig:Hips",
        "mixamorig:LeftUpLeg",
        "mixamorig:LeftFoot",
        "mixamorig:LeftToeBase",
        "mixamorig:RightUpLeg",
        "mixamorig:RightFoot",
        "mixamorig:RightToeBase",
    ];
    let feet = Feet::find(&mixamo).unwrap();
    assert_eq!(feet.ankles, [2, 5]);
    assert_eq!(feet.pfc.map(|p| (p.left, p.right)), Some(([2, 3], [5, 6])));
    let dog = [
        "root",
        "left_front_paw",
        "left_front_toes",
        "right_front_paw",
        "right_front_toes",
        "left_hind_paw",
        "left_hind_toes",
        "right_hind_paw",
        "right_hind_toes",
    ];
    let feet = Feet::find(&dog).unwrap();
    assert_eq!(feet.contacts.len(), 8);
    assert_eq!(feet.ankles, [1, 3, 5, 7]);
    assert_eq!(feet.pfc, None);
    assert_eq!(Feet::find(&["stem_base", "stem1", "bloom"]), None);
}
