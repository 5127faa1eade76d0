use super::limits::LimitTest;
use super::*;
use crate::model::builtin;
use crate::model::file::{ModelFileError, parse_model};
use crate::pose::Pose;
use std::path::Path;

fn chain() -> Vec<Joint> {
    vec![
        Joint::new("root", None, Vec3::new(0.0, 1.0, 0.0)),
        Joint::new("a", Some("root"), Vec3::new(0.0, 0.5, 0.0)),
        Joint::new("b", Some("a"), Vec3::new(0.5, 0.0, 0.0)),
    ]
}

/// Joints listed children-first are reordered parents-first, subtrees contiguous.
#[test]
fn orders_parents_first() {
    let mut joints = chain();
    joints.reverse();
    joints.push(Joint::new("c", Some("root"), Vec3::X));
    let s = Skeleton::new("t", joints).unwrap();
    let names: Vec<&str> = s.joints().iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, ["root", "a", "b", "c"]);
    for id in s.ids().skip(1) {
        assert!(s.parent(id).unwrap() < id);
    }
    assert_eq!(
        s.hops_between(s.find("b").unwrap(), s.find("c").unwrap()),
        3
    );
}

/// FK composes rotations down the tree: turning `a` by 90° about Z swings `b` around it.
#[test]
fn forward_kinematics_composes_rotations() {
    let s = Skeleton::new("t", chain()).unwrap();
    let mut pose = Pose::rest(3);
    pose.rotations[1] = Vec3::new(0.0, 0.0, std::f32::consts::FRAC_PI_2);
    pose.root_translation = Vec3::new(1.0, 0.0, 0.0);
    let p = pose.positions(&s);
    assert!((p[1] - Vec3::new(1.0, 1.5, 0.0)).length() < 1e-6);
    assert!(
        (p[2] - Vec3::new(1.0, 2.0, 0.0)).length() < 1e-6,
        "{}",
        p[2]
    );
}

/// Each kind of broken skeleton is rejected with the right error.
#[test]
fn rejects_broken_skeletons() {
    let mut dup = chain();
    dup[2].name = "a".into();
    assert!(matches!(
        Skeleton::new("t", dup),
        Err(SkeletonError::DuplicateName { .. })
    ));
    let mut orphan = chain();
    orphan[2].parent = Some("nope".into());
    assert!(matches!(
        Skeleton::new("t", orphan),
        Err(SkeletonError::UnknownParent { .. })
    ));
    let mut cycle = chain();
    cycle[1].parent = Some("b".into());
    assert!(matches!(
        Skeleton::new("t", cycle),
        Err(SkeletonError::Cycle { .. })
    ));
    let mut nan = chain();
    nan[1].rest_offset.y = f32::NAN;
    assert!(matches!(
        Skeleton::new("t", nan),
        Err(SkeletonError::NonFinite { .. })
    ));
    let mut two_roots = chain();
    two_roots[2].parent = None;
    assert!(matches!(
        Skeleton::new("t", two_roots),
        Err(SkeletonError::SeveralRoots { .. })
    ));
    assert!(matches!(
        Skeleton::new("t", vec![]),
        Err(SkeletonError::Empty)
    ));
}

fn error_line(text: &str) -> (usize, String) {
    match parse_model(text, Path::new("bad.toml")) {
        Err(ModelFileError::Invalid { line, message, .. }) => (line, message),
        other => panic!("expected an error, got {other:?}"),
    }
}

const GOOD: &str = r#"name = "t"
[[joints]]
name = "root"
offset = [0.0, 0.0, 0.0]
[[joints]]
name = "tip"
parent = "root"
offset = [0.0, 1.0, 0.0]
"#;

/// Model file errors name the line of the offending entry: unknown parent, cycle, duplicate, NaN.
#[test]
fn model_file_errors_name_the_line() {
    assert!(parse_model(GOOD, Path::new("ok.toml")).is_ok());
    let (line, msg) = error_line(&GOOD.replace("parent = \"root\"", "parent = \"rot\""));
    assert_eq!(line, 7);
    assert!(
        msg.contains("unknown parent `rot`") && msg.contains("did you mean `root`"),
        "{msg}"
    );
    let (line, msg) = error_line(&GOOD.replace("name = \"tip\"", "name = \"root\""));
    assert_eq!(line, 5, "{msg}");
    assert!(msg.contains("duplicate joint name"));
    let (line, msg) =
        error_line(&GOOD.replace("offset = [0.0, 1.0, 0.0]", "offset = [0.0, nan, 0.0]"));
    assert_eq!(line, 8, "{msg}");
    assert!(msg.contains("non-finite offset"));
    let cyclic = format!(
        "{GOOD}[[joints]]\nname = \"x\"\nparent = \"y\"\noffset = [1.0, 0.0, 0.0]\n[[joints]]\nname = \"y\"\nparent = \"x\"\noffset = [1.0, 0.0, 0.0]\n"
    );
    let (line, msg) = error_line(&cyclic);
    assert!(msg.contains("cycle"), "{msg}");
    assert!(line == 9 || line == 13, "{line}");
    let (line, msg) = error_line(&GOOD.replace("offset = [0.0, 1.0, 0.0]", "offset = [0.0, 1.0]"));
    assert_eq!(line, 8, "{msg}");
    let (line, msg) = error_line(&GOOD.replace("name = \"tip\"", "name = \"tip\"\nlenght = 3"));
    assert_eq!(line, 7, "{msg}");
    assert!(msg.contains("lenght"), "{msg}");
}

/// A posture naming a joint the model lacks is an error with the line and a suggestion.
#[test]
fn posture_with_unknown_joint() {
    let text = format!("{GOOD}[[postures]]\nname = \"p\"\njoints = {{ tipp = [0.1, 0.0, 0.0] }}\n");
    let (line, msg) = error_line(&text);
    assert_eq!(line, 11);
    assert!(
        msg.contains("unknown joint `tipp`") && msg.contains("did you mean `tip`"),
        "{msg}"
    );
}

/// Limits: a hinge lets the knee bend back but not forward, a cone caps the swing, and twist is
/// clamped about the bone.
#[test]
fn limits_project_onto_their_range() {
    let knee = JointLimit {
        swing_max_rad: 0.0,
        twist_min_rad: -0.1,
        twist_max_rad: 0.1,
        hinge: Some(Hinge {
            axis: Vec3::X,
            bend_min_rad: 0.0,
            bend_max_rad: 2.5,
        }),
    };
    let axis = -Vec3::Y;
    assert_eq!(
        knee.project(axis, Vec3::new(1.0, 0.0, 0.0)),
        Vec3::new(1.0, 0.0, 0.0)
    );
    assert!(knee.project(axis, Vec3::new(-1.0, 0.0, 0.0)).length() < 1e-6);
    assert!((knee.project(axis, Vec3::new(3.0, 0.0, 0.0)).x - 2.5).abs() < 1e-5);
    assert!(knee.project(axis, Vec3::new(0.0, 0.0, 0.5)).length() < 1e-6);
    let twisted = knee.project(axis, Vec3::new(0.0, -1.0, 0.0));
    assert!(
        (twisted - Vec3::new(0.0, -0.1, 0.0)).length() < 1e-5,
        "{twisted}"
    );
    let cone = JointLimit {
        swing_max_rad: 0.5,
        twist_min_rad: -3.2,
        twist_max_rad: 3.2,
        hinge: None,
    };
    assert!((cone.project(Vec3::Y, Vec3::new(1.0, 0.0, 0.0)).length() - 0.5).abs() < 1e-5);
}

/// A widened limit allows what lies less than its margin outside the original (in swing, twist
/// and a hinge's bend) and no more.
#[test]
fn widened_limits_open_every_range_by_the_margin() {
    let knee = JointLimit {
        swing_max_rad: 0.1,
        twist_min_rad: -0.1,
        twist_max_rad: 0.2,
        hinge: Some(Hinge {
            axis: Vec3::X,
            bend_min_rad: 0.0,
            bend_max_rad: 2.5,
        }),
    };
    let cone = JointLimit {
        swing_max_rad: 0.5,
        twist_min_rad: -0.3,
        twist_max_rad: 0.3,
        hinge: None,
    };
    let axis = -Vec3::Y;
    let margin = 0.01;
    let cases = [
        (knee, Vec3::new(-0.5 * margin, 0.0, 0.0)),
        (knee, Vec3::new(2.5 + 0.5 * margin, 0.0, 0.0)),
        (knee, Vec3::new(0.0, -0.2 - 0.5 * margin, 0.0)),
        (knee, Vec3::new(0.0, 0.0, 0.1 + 0.5 * margin)),
        (cone, Vec3::new(0.5 + 0.5 * margin, 0.0, 0.0)),
        (cone, Vec3::new(0.0, 0.3 + 0.5 * margin, 0.0)),
    ];
    for (limit, inside_margin) in cases {
        let strict = LimitTest::new(limit, axis);
        let loose = LimitTest::new(limit.widened(margin), axis);
        assert!(!strict.contains(inside_margin), "{inside_margin}");
        assert!(loose.contains(inside_margin), "{inside_margin}");
        let beyond = inside_margin * (1.0 + 3.0 * margin / inside_margin.length());
        assert!(!loose.contains(beyond), "{beyond}");
    }
}

/// Forward kinematics (run level by level) gives exactly what walking the joints in index order,
/// each from its parent, gives: parents are always placed before their children.
#[test]
fn forward_kinematics_equals_a_walk_from_each_parent() {
    let model = builtin::load("human").unwrap();
    let s = &model.skeleton;
    let mut pose = model.pool.get("jump_ready").unwrap().to_pose(s, 1.2);
    pose.root_translation = Vec3::new(0.1, -0.2, 0.3);
    let got = pose.positions(s);
    let mut positions = vec![Vec3::ZERO; s.len()];
    let mut world = vec![Quat::IDENTITY; s.len()];
    for id in s.ids() {
        let i = id.index();
        let local = Quat::from_scaled_axis(pose.rotations[i]);
        match s.parent(id) {
            Some(p) => {
                let p = p.index();
                positions[i] = positions[p] + world[p] * s.joint(id).rest_offset;
                world[i] = world[p] * local;
            }
            None => {
                positions[i] = s.joint(id).rest_offset + pose.root_translation;
                world[i] = local;
            }
        }
    }
    assert_eq!(got, positions);
}

/// The human has 39 joints with a rigger's names, and its knees and elbows are hinges.
#[test]
fn human_is_rigged_as_promised() {
    let model = builtin::load("human").unwrap();
    let s = &model.skeleton;
    assert_eq!(s.len(), 39);
    for name in [
        "hips",
        "spine",
        "neck",
        "head",
        "left_shoulder",
        "right_elbow",
        "left_wrist",
        "right_hand",
        "left_fingers",
        "right_hip",
        "left_knee",
        "right_ankle",
        "left_toe",
    ] {
        assert!(s.find(name).is_some(), "{name}");
    }
    for name in ["left_knee", "right_knee", "left_elbow", "right_elbow"] {
        assert!(
            s.joint(s.find(name).unwrap())
                .limit
                .unwrap()
                .hinge
                .is_some(),
            "{name}"
        );
    }
    let lowest = s
        .rest_positions()
        .iter()
        .map(|p| p.y)
        .fold(f32::INFINITY, f32::min);
    assert!(lowest.abs() < 1e-6);
    assert!(model.pool.len() >= 12);
}

/// Numbers spread evenly over `[-1, 1)`, the same from the same `seed` (a 64-bit LCG's top bits).
fn uniform_symmetric(mut seed: u64) -> impl FnMut() -> f32 {
    move || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 33) as f32 / (1u64 << 31) as f32) * 2.0 - 1.0
    }
}

/// The fast limit test agrees with projection on random rotations for every limited joint of the
/// human and the quadruped.
#[test]
fn fast_limit_test_agrees_with_projection() {
    use super::limits::LimitTest;
    let mut rand = uniform_symmetric(12345);
    for name in ["human", "quadruped"] {
        let model = builtin::load(name).unwrap();
        let s = &model.skeleton;
        for id in s.ids() {
            let Some(limit) = s.joint(id).limit else {
                continue;
            };
            let test = LimitTest::new(limit, s.bone_axis(id));
            let mut disagreements = 0;
            for _ in 0..2000 {
                let r = Vec3::new(rand(), rand(), rand()) * 2.5;
                let projected = limit.project(s.bone_axis(id), r);
                let exact = crate::pose::angle_between(projected, r) < 1e-4;
                if test.contains(r) != exact {
                    disagreements += 1;
                }
            }
            assert!(
                disagreements <= 2,
                "{name} {}: {disagreements} disagreements",
                s.joint(id).name
            );
        }
    }
}

/// The quaternion projection the spring model uses gives the rotation [`JointLimit::project`]
/// gives (to 1e-5 rad), and leaves alone what it leaves alone, for every limit of every built-in
/// model (and the same limits opened by the spring model's slack), over random rotations most of
/// which lie outside.
#[test]
fn quaternion_projection_is_the_rotation_vector_projection() {
    use super::limits::{LimitTest, rotation_vector};
    let mut rand = uniform_symmetric(0x2545_f491_4f6c_dd1d);
    let (mut limits, mut projected, mut left) = (0, 0, 0);
    for name in builtin::names() {
        let s = builtin::load(name).unwrap().skeleton;
        for id in s.ids() {
            let Some(limit) = s.joint(id).limit else {
                continue;
            };
            let axis = s.bone_axis(id);
            for limit in [limit, limit.widened(1e-3)] {
                limits += 1;
                let test = LimitTest::new(limit, axis);
                let mut disagreements = 0;
                for k in 0..2000 {
                    // Half the draws within 0.3 rad of rest, where most joints move.
                    let scale = if k % 2 == 0 { 0.3 } else { 3.0 };
                    let r = Vec3::new(rand(), rand(), rand()) * scale;
                    let exact = limit.project(axis, r);
                    match test.project_quat(Quat::from_scaled_axis(r)) {
                        None if exact == r => left += 1,
                        Some(q) if exact != r => {
                            projected += 1;
                            let off = rotation_vector(q.inverse() * Quat::from_scaled_axis(exact))
                                .length();
                            assert!(
                                off < 1e-5,
                                "{name} {} {r}: {off} rad from the projection",
                                s.joint(id).name
                            );
                        }
                        _ => disagreements += 1,
                    }
                }
                assert!(
                    disagreements <= 2,
                    "{name} {}: {disagreements} disagreements on what is allowed",
                    s.joint(id).name
                );
            }
        }
    }
    assert!(
        limits >= 40 && projected > 10_000 && left > 10_000,
        "{limits} {projected} {left}"
    );
}
