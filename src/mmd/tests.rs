use std::path::Path;

use glam::{Quat, Vec3};

use super::bezier::Bezier;
use super::bones::{self, STANDARD};
use super::frame;
use super::names;
use super::reduce::{Tolerance, Track, reduce};
use super::replay::{Replay, sample};
use super::rig::{Rig, RigPose, stance};
use super::vmd::{BoneKey, Curves, IkSwitch, Vmd, VmdError};
use crate::model::builtin;
use crate::pose::Pose;

fn human() -> crate::model::Model {
    builtin::load("human").expect("built in")
}

/// Every standard bone name is Shift-JIS of at most 15 bytes and decodes back to itself.
#[test]
fn standard_names_fit_shift_jis() {
    for b in STANDARD {
        let bytes = names::encode(b.name, names::BONE_NAME_BYTES).unwrap();
        assert_eq!(bytes.len(), 15);
        assert_eq!(names::decode(&bytes), b.name);
        assert!(names::encoded_len(b.name).unwrap() <= 15, "{}", b.name);
    }
    assert!(matches!(
        names::encode("左つま先ＩＫ延長ボーン", 15),
        Err(names::NameError::TooLong { .. })
    ));
    assert!(matches!(
        names::encode("bone😀", 15),
        Err(names::NameError::Unencodable { .. })
    ));
}

/// Spellings models use (ASCII IK, kanji for kana, ASCII digits) find the standard bone.
#[test]
fn spellings_find_standard_bones() {
    assert_eq!(bones::find("左足IK").unwrap().name, "左足ＩＫ");
    assert_eq!(bones::find("右肘").unwrap().name, "右ひじ");
    assert_eq!(bones::find("左人差指1").unwrap().name, "左人指１");
    assert_eq!(bones::find("上半身2").unwrap().name, "上半身2");
    assert!(bones::find("髪1").is_none());
}

/// Turning a point and then mirroring it into MMD's frame is mirroring it and then turning it by
/// the mirrored rotation, and both maps undo themselves.
#[test]
fn frame_conversion_commutes_with_rotation() {
    let q = Quat::from_scaled_axis(Vec3::new(0.3, -1.1, 0.7));
    let p = Vec3::new(0.2, 1.3, -0.4);
    let a = frame::position_to_mmd(q * p);
    let b = frame::rotation_to_mmd(q) * frame::position_to_mmd(p);
    assert!(a.abs_diff_eq(b, 1e-5), "{a} {b}");
    assert!(frame::rotation_from_mmd(frame::rotation_to_mmd(q)).abs_diff_eq(q, 1e-7));
    assert!(frame::position_from_mmd(frame::position_to_mmd(p)).abs_diff_eq(p, 1e-6));
}

fn sample_vmd() -> Vmd {
    let curve = Bezier {
        x1: 64,
        y1: 0,
        x2: 64,
        y2: 127,
    };
    Vmd {
        model_name: "human".into(),
        bones: vec![
            BoneKey {
                bone: "センター".into(),
                frame: 0,
                translation: Vec3::new(0.0, -1.0, 0.5),
                rotation: Quat::IDENTITY,
                curves: Curves::LINEAR,
            },
            BoneKey {
                bone: "左腕".into(),
                frame: 30,
                translation: Vec3::ZERO,
                rotation: Quat::from_rotation_z(0.5),
                curves: Curves {
                    rotation: curve,
                    ..Curves::LINEAR
                },
            },
        ],
        ik: vec![IkSwitch {
            frame: 0,
            visible: true,
            bones: vec![("左足ＩＫ".into(), false), ("右足ＩＫ".into(), true)],
        }],
    }
}

/// A VMD written and read back is the same motion, and its size is what the format says.
#[test]
fn vmd_round_trip() {
    let vmd = sample_vmd();
    let bytes = vmd.to_bytes().unwrap();
    assert_eq!(
        bytes.len(),
        30 + 20 + 4 + 2 * 111 + 4 * 4 + 4 + (4 + 1 + 4 + 2 * 21)
    );
    let back = Vmd::parse(&bytes, Path::new("m.vmd")).unwrap();
    assert_eq!(back, vmd);
    assert!(!back.ik_on("左足ＩＫ", 10) && back.ik_on("右足ＩＫ", 10) && back.ik_on("頭", 0));
}

/// The interpolation bytes hold the curves in MMD's interleaved order, the first row repeated
/// shifted by one byte in each later row.
#[test]
fn interpolation_layout() {
    let c = Curves {
        x: Bezier {
            x1: 1,
            y1: 2,
            x2: 3,
            y2: 4,
        },
        y: Bezier {
            x1: 5,
            y1: 6,
            x2: 7,
            y2: 8,
        },
        z: Bezier {
            x1: 9,
            y1: 10,
            x2: 11,
            y2: 12,
        },
        rotation: Bezier {
            x1: 13,
            y1: 14,
            x2: 15,
            y2: 16,
        },
    };
    let b = c.to_bytes();
    assert_eq!(
        &b[..16],
        &[1, 5, 9, 13, 2, 6, 10, 14, 3, 7, 11, 15, 4, 8, 12, 16]
    );
    assert_eq!(
        &b[16..32],
        &[5, 9, 13, 2, 6, 10, 14, 3, 7, 11, 15, 4, 8, 12, 16, 1]
    );
    assert_eq!(b[17], b[2]);
    assert_eq!(Curves::from_bytes(&b), c);
}

/// Bad VMD bytes are one-line errors naming the file: wrong magic, truncation anywhere, NaN, a
/// count larger than the file.
#[test]
fn bad_vmd_is_reported() {
    let path = Path::new("bad.vmd");
    let bytes = sample_vmd().to_bytes().unwrap();
    let e = Vmd::parse(b"Vocaloid Motion Data 0001 hello", path).unwrap_err();
    assert!(matches!(e, VmdError::Magic { .. }), "{e}");
    for cut in [10, 40, 54, 60, 54 + 111 + 50, bytes.len() - 3] {
        let e = Vmd::parse(&bytes[..cut], path).unwrap_err();
        let text = e.to_string();
        assert!(
            text.starts_with("bad.vmd: ") && !text.contains('\n'),
            "{text}"
        );
        assert!(matches!(e, VmdError::Truncated { .. }), "{cut}: {text}");
    }
    let mut nan = bytes.clone();
    nan[54 + 15 + 4..54 + 15 + 8].copy_from_slice(&f32::NAN.to_le_bytes());
    let e = Vmd::parse(&nan, path).unwrap_err().to_string();
    assert!(
        e.contains("non-finite translation") && e.contains("センター"),
        "{e}"
    );
    let mut huge = bytes;
    huge[50..54].copy_from_slice(&u32::MAX.to_le_bytes());
    assert!(matches!(
        Vmd::parse(&huge, path),
        Err(VmdError::Truncated { .. })
    ));
}

/// Keys interpolate with their curves: linear halfway, eased with the curve, held outside.
#[test]
fn sampling_follows_curves() {
    let vmd = sample_vmd();
    let mut with_start = vmd.bones.clone();
    with_start.insert(
        0,
        BoneKey {
            bone: "左腕".into(),
            frame: 0,
            translation: Vec3::ZERO,
            rotation: Quat::IDENTITY,
            curves: Curves::LINEAR,
        },
    );
    let track: Vec<&BoneKey> = with_start.iter().filter(|k| k.bone == "左腕").collect();
    let (q, _) = sample(&track, 15.0);
    let eased = with_start[2].curves.rotation.progress(0.5) as f32;
    assert!(q.abs_diff_eq(Quat::from_rotation_z(0.5 * eased), 1e-5));
    let (q, _) = sample(&track, 99.0);
    assert!(q.abs_diff_eq(Quat::from_rotation_z(0.5), 1e-6));
    let (q, _) = sample(&track, -5.0);
    assert!(q.abs_diff_eq(Quat::IDENTITY, 1e-6));
}

/// The standard rig on the human puts every bone at rest where the joint it stands for is in
/// MMD's stance, and in any posture its bones land exactly on our joints.
#[test]
fn standard_rig_follows_the_human() {
    let model = human();
    let s = &model.skeleton;
    let rig = Rig::standard(s).unwrap();
    assert!(rig.find("上半身3").is_some() && rig.find("左人指１").is_some());
    let (_, stance_positions, _) = stance(s);
    let arm = rig.find("左ひじ").unwrap();
    let elbow = s.find("left_elbow").unwrap();
    assert!(
        rig.bones[arm]
            .rest_m
            .abs_diff_eq(stance_positions[elbow.index()], 1e-6)
    );
    let drop = (rig.bones[arm].rest_m - rig.bones[rig.find("左腕").unwrap()].rest_m).normalize();
    assert!(
        (drop.y + super::rig::ARM_DROP_DEG.to_radians().sin()).abs() < 1e-4,
        "{drop}"
    );
    for posture in model.pool.postures() {
        let mut pose = posture.to_pose(s, 1.0);
        pose.root_translation = Vec3::new(0.1, -0.2, 0.3);
        let mut positions = vec![Vec3::ZERO; s.len()];
        let mut world = vec![Quat::IDENTITY; s.len()];
        pose.forward_kinematics(s, &mut positions, &mut world);
        let mut rig_pose = RigPose::rest(&rig);
        rig.retarget(&world, &positions, &mut rig_pose);
        // The rig's own forward kinematics from its local rotations and translations agrees.
        let mut again = RigPose {
            world: vec![Quat::IDENTITY; rig.bones.len()],
            positions: vec![Vec3::ZERO; rig.bones.len()],
            ..rig_pose.clone()
        };
        rig.forward_kinematics(&mut again);
        for b in 0..rig.bones.len() {
            assert!(
                again.positions[b].abs_diff_eq(rig_pose.positions[b], 1e-5),
                "{} {}",
                posture.name,
                rig.bones[b].name
            );
        }
        for (name, joint) in [
            ("左手首", "left_wrist"),
            ("右足首", "right_ankle"),
            ("頭先", "head_top"),
            ("左人指先", "left_index"),
            ("左足ＩＫ", "left_ankle"),
        ] {
            let b = rig.find(name).unwrap();
            let j = s.find(joint).unwrap();
            assert!(
                rig_pose.positions[b].abs_diff_eq(positions[j.index()], 1e-5),
                "{}: {name} at {} not {}",
                posture.name,
                rig_pose.positions[b],
                positions[j.index()]
            );
        }
        // Back from the rig: the same rotations on every joint that has children.
        let back = rig.to_pose(&rig_pose, s);
        for id in s.ids().filter(|&id| !s.children(id).is_empty()) {
            let a =
                crate::pose::angle_between(back.rotations[id.index()], pose.rotations[id.index()]);
            assert!(
                a < 1e-3,
                "{}: {} off by {a}",
                posture.name,
                s.joint(id).name
            );
        }
        assert!(
            back.root_translation
                .abs_diff_eq(pose.root_translation, 1e-5)
        );
    }
}

/// A lily has no humanoid joints: no standard rig, with a message that says why.
#[test]
fn plants_have_no_standard_rig() {
    let lily = builtin::load("lily").unwrap();
    let e = Rig::standard(&lily.skeleton).unwrap_err().to_string();
    assert!(e.contains("lily") && e.contains("hips"), "{e}");
}

/// A smooth turn reduces to a few keys that replay within the tolerance; a still bone gets one
/// key, a bone at rest none.
#[test]
fn reduction_keeps_within_tolerance() {
    let frames = 90;
    let rotations: Vec<Quat> = (0..frames)
        .map(|f| {
            let t = f as f32 / 30.0;
            Quat::from_rotation_x(0.8 * (t * 2.0).sin()) * Quat::from_rotation_z(0.3 * t)
        })
        .collect();
    let track = Track {
        rotations: rotations.clone(),
        translations: Some(
            (0..frames)
                .map(|f| Vec3::new(0.0, (f as f32 / 10.0).sin(), 0.0))
                .collect(),
        ),
        reach: 5.0,
    };
    let tolerance = Tolerance {
        distance: 0.05,
        angle_rad: 0.01,
    };
    let keys = reduce(&track, tolerance);
    assert!(keys.len() < frames / 3, "{} keys", keys.len());
    let vmd_keys: Vec<BoneKey> = keys
        .iter()
        .map(|k| BoneKey {
            bone: "b".into(),
            frame: k.frame,
            translation: k.translation,
            rotation: k.rotation,
            curves: k.curves,
        })
        .collect();
    let refs: Vec<&BoneKey> = vmd_keys.iter().collect();
    for (f, q) in rotations.iter().enumerate() {
        let (r, t) = sample(&refs, f as f64);
        let angle = crate::skeleton::limits::rotation_vector(r.inverse() * *q).length();
        assert!(
            angle <= 0.0101 && angle * 5.0 <= 0.0501,
            "frame {f}: {angle}"
        );
        let want = track.translations.as_ref().unwrap()[f];
        assert!((t - want).length() <= 0.0501, "frame {f}: {t} vs {want}");
    }
    let still = Track {
        rotations: vec![Quat::from_rotation_y(0.2); 40],
        translations: None,
        reach: 1.0,
    };
    assert_eq!(reduce(&still, tolerance).len(), 1);
    let rest = Track {
        rotations: vec![Quat::IDENTITY; 40],
        translations: None,
        reach: 1.0,
    };
    assert!(reduce(&rest, tolerance).is_empty());
}

/// With IK on, the leg IK brings the ankle to its IK bone: the rig's knee bends so that a raised
/// IK goal is reached.
#[test]
fn leg_ik_reaches_its_goal() {
    let model = human();
    let rig = Rig::standard(&model.skeleton).unwrap();
    let ik = rig.find("左足ＩＫ").unwrap();
    let ankle = rig.find("左足首").unwrap();
    let vmd = Vmd {
        model_name: "human".into(),
        bones: vec![BoneKey {
            bone: "左足ＩＫ".into(),
            frame: 0,
            translation: Vec3::new(0.0, 2.0, -1.0),
            rotation: Quat::IDENTITY,
            curves: Curves::LINEAR,
        }],
        ik: Vec::new(),
    };
    let replay = Replay::new(&vmd, &rig);
    let mut pose = RigPose::rest(&rig);
    replay.pose_at(0.0, &mut pose);
    let d = pose.positions[ankle].distance(pose.positions[ik]);
    assert!(d < 0.01, "ankle {} from its goal", d);
    let knee = rig.find("左ひざ").unwrap();
    let bend = crate::skeleton::limits::rotation_vector(pose.rotations[knee]);
    assert!(
        bend.x > 0.1 && bend.y.abs() < 1e-4 && bend.z.abs() < 1e-4,
        "{bend}"
    );
    let _ = Pose::rest(1);
}
