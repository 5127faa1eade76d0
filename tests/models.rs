//! The built-in model pool (`postures/*.toml`): every model loads, has the shape it promises
//! (joint counts, contacts, one-way knees and elbows), its posture pool is usable (within limits,
//! non-trivial, mirror-safe), its dynamics suit dancing, and the plants sway in wind as plants do.

use glam::Vec3;
use pirouette::model::builtin::{self, BUILTIN};
use pirouette::model::file::Model;
use pirouette::physics::Body;
use pirouette::physics::wind::Wind;
use pirouette::pose::Pose;
use pirouette::skeleton::{JointId, Skeleton};

const PLANTS: [&str; 3] = ["lily", "rose", "willow"];

fn model(name: &str) -> Model {
    builtin::load(name).unwrap_or_else(|| panic!("`{name}` is built in"))
}

fn all_models() -> Vec<Model> {
    builtin::names().map(model).collect()
}

fn joint(skeleton: &Skeleton, name: &str) -> JointId {
    skeleton
        .find(name)
        .unwrap_or_else(|| panic!("{}: no joint `{name}`", skeleton.name()))
}

/// Every built-in model loads, in the model pool's order, under its own name.
#[test]
fn every_builtin_model_loads() {
    let names: Vec<&str> = builtin::names().collect();
    assert_eq!(
        names,
        ["human", "lily", "rose", "quadruped", "myriapod", "willow"]
    );
    assert_eq!(BUILTIN.len(), names.len());
    for name in names {
        let m = model(name);
        assert_eq!(m.skeleton.name(), name);
        assert!(!m.description.is_empty(), "{name} has a description");
    }
}

/// The lily has exactly the paper's 29 joints and the human its 39.
#[test]
fn lily_has_29_joints_and_human_39() {
    assert_eq!(model("lily").skeleton.len(), 29);
    assert_eq!(model("human").skeleton.len(), 39);
}

/// The myriapod stands on at least eight leg tips, each marked as a floor contact.
#[test]
fn myriapod_stands_on_at_least_eight_contact_leg_tips() {
    let m = model("myriapod");
    let s = &m.skeleton;
    let tips = s
        .leaves()
        .filter(|&id| s.joint(id).contact && s.joint(id).name.contains("leg"))
        .count();
    assert!(tips >= 8, "{tips} contact leg tips");
    let rest = s.rest_positions();
    for id in s.contacts() {
        assert!(
            rest[id.index()].y.abs() < 0.01,
            "contact {} is on the floor",
            s.joint(id).name
        );
    }
}

/// The quadruped's paws are floor contacts.
#[test]
fn quadruped_paws_are_contacts() {
    let m = model("quadruped");
    let s = &m.skeleton;
    for side in ["left", "right"] {
        for end in ["front", "hind"] {
            let paw = joint(s, &format!("{side}_{end}_paw"));
            assert!(s.joint(paw).contact, "{} is a contact", s.joint(paw).name);
        }
    }
}

/// The quadruped's and the human's knees and elbows bend their own way and refuse the other.
#[test]
fn knee_and_elbow_limits_reject_the_wrong_bend() {
    for name in ["human", "quadruped"] {
        let m = model(name);
        let s = &m.skeleton;
        let mut hinges = 0;
        for id in s.ids() {
            let j = s.joint(id);
            if !(j.name.contains("knee") || j.name.contains("elbow")) {
                continue;
            }
            let limit = j
                .limit
                .unwrap_or_else(|| panic!("{name}: {} has a limit", j.name));
            let hinge = limit
                .hinge
                .unwrap_or_else(|| panic!("{name}: {} is a hinge", j.name));
            let axis = s.bone_axis(id);
            let right = hinge.axis * 0.8;
            let wrong = -hinge.axis * 0.8;
            assert!(
                (limit.project(axis, right) - right).length() < 1e-4,
                "{name}: {} bends its own way",
                j.name
            );
            assert!(
                (limit.project(axis, wrong) - wrong).length() > 0.3,
                "{name}: {} refuses to bend the wrong way",
                j.name
            );
            hinges += 1;
        }
        assert!(hinges >= 4, "{name}: {hinges} knees and elbows");
    }
}

/// Every posture of every model lies within the joint limits (projecting leaves it unchanged).
#[test]
fn every_posture_is_within_the_limits() {
    for m in all_models() {
        let s = &m.skeleton;
        for p in m.pool.postures() {
            for &(id, r) in &p.rotations {
                let Some(limit) = s.joint(id).limit else {
                    continue;
                };
                let projected = limit.project(s.bone_axis(id), r);
                assert!(
                    (projected - r).length() < 1e-4,
                    "{}: posture `{}` moves `{}` to {r} outside its limit (nearest allowed {projected})",
                    s.name(),
                    p.name,
                    s.joint(id).name
                );
            }
        }
    }
}

/// The quadruped's limits are on, and its neck and head together cannot turn the head round.
#[test]
fn quadruped_has_limits() {
    let m = model("quadruped");
    let s = &m.skeleton;
    for name in [
        "neck",
        "head",
        "tail1",
        "left_hind_hock",
        "right_front_wrist",
    ] {
        assert!(s.joint(joint(s, name)).limit.is_some(), "{name} is limited");
    }
    // Their twist ranges together stay under 180°.
    let turn: f32 = ["neck", "head"]
        .iter()
        .map(|n| s.joint(joint(s, n)).limit.unwrap().twist_max_rad)
        .sum();
    assert!(turn < std::f32::consts::PI, "neck + head twist {turn} rad");
}

/// Every model's pool has at least six postures, and each one visibly moves the body.
#[test]
fn every_pool_has_six_postures_that_move_something() {
    for m in all_models() {
        let s = &m.skeleton;
        assert!(m.pool.len() >= 6, "{}: {} postures", s.name(), m.pool.len());
        let rest = s.rest_positions().to_vec();
        for p in m.pool.postures() {
            assert!(
                !p.rotations.is_empty(),
                "{}: `{}` is empty",
                s.name(),
                p.name
            );
            let moved = p
                .to_pose(s, 1.0)
                .positions(s)
                .iter()
                .zip(&rest)
                .map(|(a, b)| a.distance(*b))
                .fold(0.0, f32::max);
            assert!(
                moved > 0.005,
                "{}: `{}` moves at most {moved} m",
                s.name(),
                p.name
            );
        }
    }
}

/// Postures of every model but the human turn no joint past 1.5 rad, so extent 2 stays sane.
#[test]
fn postures_are_moderate() {
    for m in all_models()
        .into_iter()
        .filter(|m| m.skeleton.name() != "human")
    {
        let s = &m.skeleton;
        for p in m.pool.postures() {
            for &(id, r) in &p.rotations {
                let name = &s.joint(id).name;
                assert!(
                    r.length() <= 1.5,
                    "{}: `{}` turns {name} by {r}",
                    s.name(),
                    p.name
                );
            }
        }
    }
}

/// Every model stands on the floor: its lowest joint at rest is at y ≈ 0 (within 3 cm).
#[test]
fn every_model_stands_on_the_floor() {
    for m in all_models() {
        let lowest = m
            .skeleton
            .rest_positions()
            .iter()
            .map(|p| p.y)
            .fold(f32::INFINITY, f32::min);
        assert!(
            lowest.abs() <= 0.03,
            "{}: lowest joint at y = {lowest}",
            m.skeleton.name()
        );
    }
}

/// Mirroring any posture twice gives it back, as a posture and as a pose.
#[test]
fn mirroring_twice_gives_the_posture_back() {
    for m in all_models() {
        let s = &m.skeleton;
        for p in m.pool.postures() {
            let twice = p.mirrored(s, "once").mirrored(s, "twice");
            assert_eq!(twice.rotations.len(), p.rotations.len());
            for ((a, ra), (b, rb)) in p.rotations.iter().zip(&twice.rotations) {
                assert_eq!(a, b, "{}: `{}`", s.name(), p.name);
                assert!((*ra - *rb).length() < 1e-6, "{}: `{}`", s.name(), p.name);
            }
            let pose = p.to_pose(s, 1.0);
            assert!(pose.mirrored(s).mirrored(s).max_angle_to(&pose) < 1e-5);
        }
    }
}

/// Every `left…` joint has a `right…` twin, so mirroring swaps sides rather than sticking.
#[test]
fn every_left_joint_has_a_right_twin() {
    for m in all_models() {
        let s = &m.skeleton;
        for j in s.joints() {
            if j.name.contains("left") {
                let twin = j.name.replace("left", "right");
                assert!(
                    s.find(&twin).is_some(),
                    "{}: {} has no {twin}",
                    s.name(),
                    j.name
                );
            }
        }
    }
}

/// Every joint dances: 0.9–2.1 Hz, damping ratio 0.2–1 (animals ≥ 0.45), within the UI's ranges.
#[test]
fn every_joint_has_dancing_dynamics() {
    use pirouette::physics::elastic::{DAMPING_RANGE, INERTIA_RANGE, STIFFNESS_RANGE};
    for m in all_models() {
        let s = &m.skeleton;
        let plant = PLANTS.contains(&s.name());
        for (id, d) in s.ids().zip(m.joint_dynamics()) {
            let name = &s.joint(id).name;
            assert!(
                (INERTIA_RANGE.0..=INERTIA_RANGE.1).contains(&d.inertia),
                "{name}: {d:?}"
            );
            assert!(
                (DAMPING_RANGE.0..=DAMPING_RANGE.1).contains(&d.damping),
                "{name}: {d:?}"
            );
            assert!(
                (STIFFNESS_RANGE.0..=STIFFNESS_RANGE.1).contains(&d.stiffness),
                "{name}: {d:?}"
            );
            if s.children(id).is_empty() {
                continue; // a tip's rotation moves nothing
            }
            let f = d.natural_frequency_hz();
            let zeta = d.damping_ratio();
            assert!((0.9..=2.1).contains(&f), "{}: {name} at {f} Hz", s.name());
            let min_zeta = if plant { 0.2 } else { 0.45 };
            assert!(
                (min_zeta..=1.01).contains(&zeta),
                "{}: {name} damping ratio {zeta}",
                s.name()
            );
        }
    }
}

/// What a plant does in a 10 m/s wind over 6 s of 1 ms steps, targets at rest.
struct WindRun {
    /// Mean over time and over the tips (joints with no children) of their distance from rest, m.
    tip_mean_m: f32,
    /// The same over the joints at depth 1–2.
    low_mean_m: f32,
    /// Largest angle any joint reached, rad.
    max_angle_rad: f32,
    /// Largest angle the root reached, rad.
    root_max_rad: f32,
    /// Largest angle a joint next to a tip (a tip's parent) reached, rad.
    upper_max_rad: f32,
    /// The root's angle at the end, rad.
    root_final_rad: f32,
    /// Mean angle of the tips' parents at the end, rad.
    upper_final_rad: f32,
}

fn blow(m: &Model, direction: Vec3, gustiness: f32) -> WindRun {
    let s = m.skeleton.clone();
    let n = s.len();
    let rest = s.rest_positions().to_vec();
    let tips: Vec<usize> = s.leaves().map(JointId::index).collect();
    let low: Vec<usize> = s
        .ids()
        .filter(|&id| (1..=2).contains(&s.depth(id)))
        .map(JointId::index)
        .collect();
    let upper: Vec<usize> = s
        .leaves()
        .filter_map(|id| s.parent(id))
        .map(JointId::index)
        .collect();
    let mut body = Body::new(s, m.joint_dynamics());
    body.wind = Wind::new(direction, 10.0, gustiness);
    let targets = Pose::rest(n).rotations;
    let (mut tip_sum, mut low_sum) = (0.0f64, 0.0f64);
    let (mut max_angle, mut root_max, mut upper_max) = (0.0f32, 0.0f32, 0.0f32);
    let steps = 6000;
    for _ in 0..steps {
        body.step(1e-3, &targets);
        let p = body.positions();
        let mean = |set: &[usize]| {
            set.iter().map(|&i| p[i].distance(rest[i])).sum::<f32>() / set.len() as f32
        };
        tip_sum += f64::from(mean(&tips));
        low_sum += f64::from(mean(&low));
        let angle = |i: usize| body.elastic.angle(i).length() as f32;
        max_angle = (0..n).map(angle).fold(max_angle, f32::max);
        root_max = root_max.max(angle(0));
        upper_max = upper.iter().map(|&i| angle(i)).fold(upper_max, f32::max);
    }
    let angle = |i: usize| body.elastic.angle(i).length() as f32;
    let upper_final = upper.iter().map(|&i| angle(i)).sum::<f32>() / upper.len() as f32;
    WindRun {
        root_final_rad: angle(0),
        upper_final_rad: upper_final,
        tip_mean_m: (tip_sum / steps as f64) as f32,
        low_mean_m: (low_sum / steps as f64) as f32,
        max_angle_rad: max_angle,
        root_max_rad: root_max,
        upper_max_rad: upper_max,
    }
}

/// In a steady 10 m/s wind plant tips sway far more than the base, and no joint passes 1.5 rad.
#[test]
fn plants_sway_in_a_steady_wind() {
    for name in PLANTS {
        let m = model(name);
        for direction in [Vec3::X, Vec3::Z] {
            let r = blow(&m, direction, 0.0);
            eprintln!(
                "{name} wind {direction}: tips {:.3} m, depth 1-2 {:.4} m, root {:.3} rad \
                 (max {:.3}), tips' parents {:.3} rad (max {:.3}), max {:.3} rad",
                r.tip_mean_m,
                r.low_mean_m,
                r.root_final_rad,
                r.root_max_rad,
                r.upper_final_rad,
                r.upper_max_rad,
                r.max_angle_rad
            );
            assert!(
                r.tip_mean_m > r.low_mean_m,
                "{name}: tips sway more than the base"
            );
            assert!(
                r.max_angle_rad < 1.5,
                "{name}: max angle {}",
                r.max_angle_rad
            );
            assert!(r.upper_max_rad > 0.1, "{name}: upper joints bend visibly");
            assert!(
                r.root_max_rad < 0.1,
                "{name}: root bends {}",
                r.root_max_rad
            );
            assert!(
                r.tip_mean_m > 5.0 * r.low_mean_m,
                "{name}: tips far more than the base"
            );
        }
    }
}

/// In a gusty 10 m/s wind (speed swinging ±50 %) no plant joint bends past 1.5 rad.
#[test]
fn plants_stay_sane_in_gusts() {
    for name in PLANTS {
        let m = model(name);
        let r = blow(&m, Vec3::new(1.0, 0.0, 0.6), 0.5);
        eprintln!("{name} gusty: max {:.3} rad", r.max_angle_rad);
        assert!(
            r.max_angle_rad < 1.5,
            "{name}: max angle {}",
            r.max_angle_rad
        );
        assert!(r.tip_mean_m > r.low_mean_m);
    }
}

/// The willow's strands, each a chain `NAME_1` (at its bough) … `NAME_5` (its tip).
fn willow_strands(s: &Skeleton) -> Vec<[usize; 5]> {
    s.joints()
        .iter()
        .filter_map(|j| {
            j.name
                .strip_suffix("_strand_inner_1")
                .map(|b| (b, "inner"))
                .or_else(|| j.name.strip_suffix("_strand_outer_1").map(|b| (b, "outer")))
        })
        .map(|(bough, which)| {
            std::array::from_fn(|k| joint(s, &format!("{bough}_strand_{which}_{}", k + 1)).index())
        })
        .collect()
}

/// The willow's eight strands hang at rest as gravity hangs a strand, not as spokes: each leaves
/// its bough at least 40° from plumb, outwards, turns towards plumb at every joint down, hangs its
/// last segment within 5° of straight down, and ends at least 0.65 m below where it starts.
#[test]
fn willow_strands_hang_in_a_curve() {
    let m = model("willow");
    let s = &m.skeleton;
    let rest = s.rest_positions();
    let strands = willow_strands(s);
    assert_eq!(strands.len(), 8);
    for strand in strands {
        let name = &s.joint(JointId(strand[0] as u16)).name;
        let from_plumb: Vec<f32> = strand
            .windows(2)
            .map(|w| {
                (rest[w[1]] - rest[w[0]])
                    .angle_between(Vec3::NEG_Y)
                    .to_degrees()
            })
            .collect();
        assert!(
            from_plumb[0] >= 40.0,
            "{name}: leaves its bough {from_plumb:.0?}° from plumb"
        );
        assert!(
            from_plumb.windows(2).all(|w| w[1] < w[0]),
            "{name}: turns towards plumb all the way down: {from_plumb:.0?}°"
        );
        assert!(
            from_plumb[3] <= 5.0,
            "{name}: its last segment {from_plumb:.0?}° from plumb"
        );
        let out = |p: Vec3| Vec3::new(p.x, 0.0, p.z).length();
        assert!(
            out(rest[strand[4]]) > out(rest[strand[0]]),
            "{name}: hangs outwards"
        );
        let drop_m = rest[strand[0]].y - rest[strand[4]].y;
        assert!(
            drop_m >= 0.65,
            "{name}: its tip hangs {drop_m:.2} m below its start"
        );
    }
}
