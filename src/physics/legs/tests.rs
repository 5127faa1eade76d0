use glam::{Quat, Vec3};

use super::*;
use crate::model::builtin;

fn skeleton(name: &str) -> Skeleton {
    builtin::load(name).unwrap().skeleton
}

fn names(s: &Skeleton, legs: &[LegSpec]) -> Vec<(String, String)> {
    legs.iter()
        .map(|l| (s.joint(l.hip).name.clone(), s.joint(l.foot).name.clone()))
        .collect()
}

/// World positions of every joint with `locals` as local rotations and the root at rest.
fn positions(s: &Skeleton, locals: &[Quat]) -> Vec<Vec3> {
    let mut p = vec![Vec3::ZERO; s.len()];
    let mut w = vec![Quat::IDENTITY; s.len()];
    s.forward_kinematics_with(|i| locals[i], Vec3::ZERO, &mut p, &mut w);
    p
}

/// World rotation of `joint`'s parent with `locals`.
fn parent_world(s: &Skeleton, locals: &[Quat], joint: JointId) -> Quat {
    let mut chain = Vec::new();
    let mut at = s.parent(joint);
    while let Some(j) = at {
        chain.push(j);
        at = s.parent(j);
    }
    chain
        .iter()
        .rev()
        .fold(Quat::IDENTITY, |w, j| w * locals[j.index()])
}

fn yaw(deg: f32) -> Quat {
    Quat::from_rotation_y(deg.to_radians())
}

/// A tiny deterministic generator (xorshift), so the random cases are the same every run.
struct Rng(u64);

impl Rng {
    fn unit(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }

    fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.unit()
    }
}

/// The human's legs run from each hip to its ankle; the dog's from each hip or shoulder to its
/// paw (three bones); the centipede has eighteen two-bone legs; plants have none.
#[test]
fn legs_are_found_from_the_contacts() {
    let human = skeleton("human");
    assert_eq!(
        names(&human, &detect(&human)),
        vec![
            ("left_hip".into(), "left_ankle".into()),
            ("right_hip".into(), "right_ankle".into())
        ]
    );
    let dog = skeleton("quadruped");
    let legs = detect(&dog);
    assert_eq!(
        names(&dog, &legs),
        vec![
            ("left_front_shoulder".into(), "left_front_paw".into()),
            ("right_front_shoulder".into(), "right_front_paw".into()),
            ("left_hind_hip".into(), "left_hind_paw".into()),
            ("right_hind_hip".into(), "right_hind_paw".into()),
        ]
    );
    for l in &legs {
        assert_eq!(Leg::new(&dog, l).unwrap().chain().len(), 4);
    }
    let centipede = skeleton("myriapod");
    let legs = detect(&centipede);
    assert_eq!(legs.len(), 18);
    assert!(
        names(&centipede, &legs)
            .iter()
            .all(|(h, f)| f == &format!("{h}_foot"))
    );
    for plant in ["lily", "rose", "willow"] {
        assert!(detect(&skeleton(plant)).is_empty(), "{plant}");
    }
}

/// A foot's contacts, rest height and sole: the human's heel, toe and toe tip lie 8 cm below its
/// ankle; the dog's toes 3 cm below its paw; a centipede's foot is its own contact.
#[test]
fn foot_geometry() {
    let human = skeleton("human");
    let leg = &Leg::detect_all(&human)[0];
    let contacts: Vec<&str> = leg
        .contacts()
        .iter()
        .map(|c| human.joint(*c).name.as_str())
        .collect();
    assert_eq!(contacts, ["left_heel", "left_toe", "left_toe_end"]);
    assert!((leg.sole_height_m() - 0.08).abs() < 1e-6);
    // Pointing the foot 30° lifts the ankle onto the toe tip: 8 cm·cos + 18 cm·sin.
    let pointed = leg.sole_height_at(Quat::from_rotation_x(30f32.to_radians()));
    let expected = 0.08 * 30f32.to_radians().cos() + 0.18 * 30f32.to_radians().sin();
    assert!((pointed - expected).abs() < 1e-5, "{pointed} vs {expected}");
    let dog = skeleton("quadruped");
    let paw = &Leg::detect_all(&dog)[0];
    assert!((paw.sole_height_m() - 0.03).abs() < 1e-6);
    let centipede = skeleton("myriapod");
    let foot = &Leg::detect_all(&centipede)[0];
    assert_eq!(foot.contacts(), &[foot.foot()]);
    assert_eq!(foot.sole_height_m(), 0.0);
}

/// Solving for the rest foot gives back the rest pose of every leg of every model.
#[test]
fn rest_target_gives_the_rest_pose() {
    for model in ["human", "quadruped", "myriapod"] {
        let s = skeleton(model);
        let rest = s.rest_positions();
        for leg in Leg::detect_all(&s) {
            let mut locals = vec![Quat::IDENTITY; s.len()];
            let target = FootTarget {
                position: rest[leg.foot().index()],
                rotation: Quat::IDENTITY,
            };
            let report = leg.solve(
                Quat::IDENTITY,
                rest[leg.hip().index()],
                &target,
                &mut locals,
            );
            assert!(report.error_m < 1e-5, "{model} {}: {report:?}", leg.name());
            for j in leg.chain() {
                let angle = locals[j.index()].angle_between(Quat::IDENTITY);
                assert!(angle < 2e-3, "{model} {}: {angle}", s.joint(*j).name);
            }
        }
    }
}

/// Feet placed anywhere a step can put them (up to 35 % of the leg's length forward or back, 30 %
/// up and to the side (8 % for the dog, whose paws stay under it), turned ±35°) are reached
/// within 0.1 mm, with every leg joint inside its limit and the human's sole flat: heel, toe and toe
/// tip at one height.
#[test]
fn reachable_targets_are_reached_within_limits() {
    let mut rng = Rng(0x2545_f491_4f6c_dd1d);
    for model in ["human", "quadruped", "myriapod"] {
        let s = skeleton(model);
        let rest = s.rest_positions().to_vec();
        for leg in Leg::detect_all(&s) {
            let size = (rest[leg.hip().index()] - rest[leg.foot().index()]).length();
            let (mut solved, mut limited) = (0, 0);
            for _ in 0..300 {
                // A dog's paws stay under it: its wrists and hocks allow 10° off their hinges.
                let side = if model == "quadruped" { 0.08 } else { 0.3 };
                let offset = Vec3::new(
                    rng.range(-side, side),
                    rng.range(0.0, 0.3),
                    rng.range(-0.35, 0.35),
                ) * size;
                let rotation = yaw(rng.range(-35.0, 35.0));
                let mut locals = vec![Quat::IDENTITY; s.len()];
                let target = FootTarget {
                    position: rest[leg.foot().index()] + offset,
                    rotation,
                };
                // Lower the hip so the target is always within the soft-knee reach.
                let end = leg.end_target(&target);
                let mut hip = rest[leg.hip().index()];
                let reach = leg.reach_m(0.15);
                let d = end - hip;
                let horizontal = Vec3::new(d.x, 0.0, d.z).length();
                if horizontal >= reach * 0.98 {
                    continue;
                }
                hip.y = hip
                    .y
                    .min(end.y + (reach * reach - horizontal * horizontal).sqrt());
                let report = leg.solve(Quat::IDENTITY, hip, &target, &mut locals);
                if report.limited {
                    limited += 1;
                    continue;
                }
                solved += 1;
                assert!(report.error_m < 1e-4, "{model} {}: {report:?}", leg.name());
                // Limits hold (the projection found nothing to change).
                for j in leg.chain() {
                    if let Some(l) = s.joint(*j).limit {
                        let r = crate::skeleton::limits::rotation_vector(locals[j.index()]);
                        assert!(l.allows(s.bone_axis(*j), r, 1e-3), "{}", s.joint(*j).name);
                    }
                }
                let mut full = locals.clone();
                full[0] = Quat::IDENTITY;
                let lift = hip - rest[leg.hip().index()];
                let p: Vec<Vec3> = positions(&s, &full).iter().map(|p| *p + lift).collect();
                assert!((p[leg.foot().index()] - target.position).length() < 1e-4);
                if model == "human" {
                    let heights: Vec<f32> = leg.contacts().iter().map(|c| p[c.index()].y).collect();
                    let spread = heights
                        .iter()
                        .fold(0.0f32, |m, h| m.max((h - heights[0]).abs()));
                    assert!(spread < 1e-4, "{heights:?}");
                }
            }
            assert!(
                solved >= 150,
                "{model} {}: {solved} solved, {limited} limited",
                leg.name()
            );
        }
    }
}

/// Knees bend the way the model's hinges allow: the human's knee and the dog's stifle forward of
/// the hip–ankle line, the dog's elbow backward.
#[test]
fn knees_bend_their_own_way() {
    let cases = [
        ("human", "left_ankle", 1.0),
        ("quadruped", "left_hind_paw", 1.0),
        ("quadruped", "left_front_paw", -1.0),
    ];
    for (model, foot, forward) in cases {
        let s = skeleton(model);
        let leg = Leg::detect_all(&s)
            .into_iter()
            .find(|l| s.joint(l.foot()).name == foot)
            .unwrap();
        let rest = s.rest_positions();
        let hip = rest[leg.hip().index()] - Vec3::Y * 0.12 * leg.reach_m(0.0);
        let mut locals = vec![Quat::IDENTITY; s.len()];
        let target = FootTarget {
            position: rest[leg.foot().index()],
            rotation: Quat::IDENTITY,
        };
        let report = leg.solve(Quat::IDENTITY, hip, &target, &mut locals);
        assert!(report.error_m < 1e-4, "{model}: {report:?}");
        let lift = hip - rest[leg.hip().index()];
        let p: Vec<Vec3> = positions(&s, &locals).iter().map(|p| *p + lift).collect();
        let knee = p[leg.chain()[1].index()];
        let end = p[leg.chain()[2].index()];
        let along = (end - hip).normalize();
        let off = (knee - hip) - along * (knee - hip).dot(along);
        assert!(
            off.z * forward > 0.02,
            "{model}: knee off the line by {off}"
        );
    }
}

/// A target beyond reach leaves the leg straight towards it and reports the shortfall.
#[test]
fn out_of_reach_is_reported() {
    let s = skeleton("human");
    let leg = &Leg::detect_all(&s)[0];
    let rest = s.rest_positions();
    let hip = rest[leg.hip().index()];
    let target = FootTarget {
        position: rest[leg.foot().index()] - Vec3::Y * 0.2,
        rotation: Quat::IDENTITY,
    };
    let mut locals = vec![Quat::IDENTITY; s.len()];
    let report = leg.solve(Quat::IDENTITY, hip, &target, &mut locals);
    let short = (leg.end_target(&target) - hip).length() - leg.reach_m(0.0);
    assert!(report.limited);
    assert!(
        (report.error_m - short).abs() < 2e-3,
        "{report:?} vs {short}"
    );
}

/// The hip's parent may be turned (a yawed, tilted pelvis, a dog's bowed chest): the foot still
/// lands on target, and turning everything by a yaw turns the solution with it.
#[test]
fn solutions_turn_with_the_body() {
    let s = skeleton("quadruped");
    let leg = Leg::detect_all(&s)
        .into_iter()
        .find(|l| s.joint(l.foot()).name == "left_front_paw")
        .unwrap();
    let rest = s.rest_positions();
    let mut locals = vec![Quat::IDENTITY; s.len()];
    let chest = s.find("chest").unwrap();
    locals[chest.index()] = Quat::from_rotation_x(0.25);
    let pw = parent_world(&s, &locals, leg.hip());
    let p = positions(&s, &locals);
    let target = FootTarget {
        position: rest[leg.foot().index()] + Vec3::new(0.02, 0.0, 0.05),
        rotation: yaw(10.0),
    };
    let report = leg.solve(pw, p[leg.hip().index()], &target, &mut locals);
    assert!(report.error_m < 1e-4, "{report:?}");
    let solved = positions(&s, &locals)[leg.foot().index()];
    assert!((solved - target.position).length() < 1e-4);

    let turn = yaw(70.0);
    let mut turned = vec![Quat::IDENTITY; s.len()];
    let turned_target = FootTarget {
        position: turn * target.position,
        rotation: turn * target.rotation,
    };
    turned[chest.index()] = locals[chest.index()];
    leg.solve(
        turn * pw,
        turn * p[leg.hip().index()],
        &turned_target,
        &mut turned,
    );
    for j in leg.chain() {
        let angle = turned[j.index()].angle_between(locals[j.index()]);
        assert!(angle < 1e-3, "{}: {angle}", s.joint(*j).name);
    }
}

/// Specs that name no leg are errors saying why.
#[test]
fn bad_specs_are_errors() {
    let s = skeleton("human");
    let find = |n: &str| s.find(n).unwrap();
    let spec = |hip: &str, foot: &str| LegSpec {
        name: "x".into(),
        hip: find(hip),
        foot: find(foot),
    };
    let e = Leg::new(&s, &spec("right_hip", "left_ankle")).unwrap_err();
    assert!(e.to_string().contains("not above"), "{e}");
    let e = Leg::new(&s, &spec("left_knee", "left_ankle")).unwrap_err();
    assert!(e.to_string().contains("1 bones"), "{e}");
    assert!(Leg::new(&s, &spec("hips", "left_ankle")).is_ok());
}
