//! Tests of the spring model: drags that settle, follow, stop short or stay within limits, the
//! paper's solver comparisons, and the bit-for-bit guarantees (determinism, the round's schedule).

use super::*;
use crate::model::builtin;

fn human() -> Skeleton {
    builtin::load("human").unwrap().skeleton
}

fn id(s: &Skeleton, name: &str) -> JointId {
    s.find(name).unwrap()
}

/// Sum over every pair of arm joints of how far their distance moved from rest: the arm's change
/// of shape (a rigid arm scores 0).
fn arm_deformation(s: &Skeleton, positions: &[Vec3]) -> f32 {
    let arm: Vec<usize> = [
        "left_shoulder",
        "left_elbow",
        "left_wrist",
        "left_hand",
        "left_fingers",
    ]
    .iter()
    .map(|n| id(s, n).index())
    .collect();
    let rest = s.rest_positions();
    let mut total = 0.0;
    for (k, &a) in arm.iter().enumerate() {
        for &b in &arm[k + 1..] {
            total += (positions[a].distance(positions[b]) - rest[a].distance(rest[b])).abs();
        }
    }
    total
}

/// A 10 cm hand drag with the shoulder fixed keeps the shoulder bit-identical, puts the hand on
/// the target and leaves no spring more than 5 % off.
#[test]
fn hand_drag_with_fixed_shoulder() {
    let s = human();
    for limits in [true, false] {
        let settings = SpringSettings {
            limits,
            ..Default::default()
        };
        let mut m = SpringModel::new(&s, &Pose::rest(s.len()), settings);
        let (shoulder, hand) = (id(&s, "left_shoulder"), id(&s, "left_hand"));
        m.set_fixed(shoulder, true);
        let before = m.positions()[shoulder.index()];
        let target = s.rest_positions()[hand.index()] + Vec3::new(0.0, 0.0, 0.1);
        let (frames, report) = settle(&mut m, &s, &[(hand, target)], 500);
        assert!(frames < 500, "settled (limits {limits}): {report:?}");
        assert_eq!(
            m.positions()[shoulder.index()].to_array().map(f32::to_bits),
            before.to_array().map(f32::to_bits)
        );
        assert!(m.positions()[hand.index()].distance(target) < 1e-6);
        assert!(m.max_deviation() <= 0.05, "{}", m.max_deviation());
    }
}

/// With 1-hop springs the same drag bends the arm's shape more than with 3 (paper Figure 4).
#[test]
fn one_hop_is_floppier_than_three() {
    let s = human();
    let deform = |hops| {
        let settings = SpringSettings {
            hops,
            limits: false,
            ..Default::default()
        };
        let mut m = SpringModel::new(&s, &Pose::rest(s.len()), settings);
        let hand = id(&s, "left_hand");
        m.set_fixed(id(&s, "left_shoulder"), true);
        let target = s.rest_positions()[hand.index()] + Vec3::new(0.0, 0.05, 0.15);
        settle(&mut m, &s, &[(hand, target)], 500);
        arm_deformation(&s, m.positions())
    };
    let (one, three) = (deform(1), deform(3));
    assert!(one > 1.5 * three, "1 hop {one} vs 3 hops {three}");
}

/// Paper §4.1: with the Jacobi sum and 1-hop springs, h = 1 vibrates while h = 0.5 settles.
#[test]
fn h_one_vibrates_h_half_settles() {
    let s = human();
    // A 2 cm tug on the hand, then rounds with the hand held: count how often the forearm spring's
    // stretch changes sign (vibration) and whether the stretch dies out.
    let run = |h: f32| {
        let settings = SpringSettings {
            hops: 1,
            step: h,
            solver: SpringSolver::Jacobi,
            limits: false,
            elongation_rounds: 0,
            reach_limit: false,
            ..Default::default()
        };
        let mut m = SpringModel::new(&s, &Pose::rest(s.len()), settings);
        let hand = id(&s, "left_hand");
        m.set_fixed(id(&s, "left_shoulder"), true);
        let target = s.rest_positions()[hand.index()] + Vec3::new(0.0, 0.0, 0.02);
        let (w, e) = (id(&s, "left_wrist").index(), id(&s, "left_elbow").index());
        let rest = s.rest_positions()[w].distance(s.rest_positions()[e]);
        let mut sign_changes = 0;
        let mut last = 0.0f32;
        for _ in 0..200 {
            m.drag(&s, hand, target);
            let ext = m.positions()[w].distance(m.positions()[e]) - rest;
            if ext * last < 0.0 && ext.abs() > 1e-5 || (ext.is_nan() && !last.is_nan()) {
                sign_changes += 1;
            }
            last = ext;
        }
        (sign_changes, m.max_elongation())
    };
    let (flips_1, stretch_1) = run(1.0);
    let (flips_half, stretch_half) = run(0.5);
    println!(
        "h = 1: {flips_1} sign changes, stretch {stretch_1}; h = 0.5: {flips_half}, {stretch_half}"
    );
    assert!(flips_1 >= 5, "h = 1 should vibrate: {flips_1} sign changes");
    assert!(
        stretch_1.is_nan() || stretch_1 >= 0.01,
        "h = 1 does not settle: {stretch_1}"
    );
    assert!(
        flips_half < 5,
        "h = 0.5 should not vibrate: {flips_half} sign changes"
    );
    assert!(stretch_half < 0.01, "h = 0.5 settles: {stretch_half}");
}

/// Why the default is Gauss–Seidel: the plain Jacobi sum with 3-hop springs does not settle a drag
/// that the default settles.
#[test]
fn jacobi_sum_fails_with_three_hops_where_gauss_seidel_settles() {
    let s = human();
    let run = |solver| {
        let settings = SpringSettings {
            solver,
            limits: false,
            reach_limit: false,
            ..Default::default()
        };
        let mut m = SpringModel::new(&s, &Pose::rest(s.len()), settings);
        let hand = id(&s, "left_hand");
        m.set_fixed(id(&s, "hips"), true);
        let target = s.rest_positions()[hand.index()] + Vec3::new(0.0, 0.0, 0.05);
        for _ in 0..100 {
            m.drag(&s, hand, target);
        }
        m.max_elongation()
    };
    let gs = run(SpringSolver::GaussSeidel);
    let jacobi = run(SpringSolver::Jacobi);
    assert!(gs <= 0.05, "Gauss–Seidel settles: {gs}");
    assert!(
        jacobi.is_nan() || jacobi > 1.0,
        "the plain Jacobi sum diverges with 3-hop springs: {jacobi}"
    );
}

/// A 20 cm hand drag on the free human settles within a few frames of N = 10 rounds.
#[test]
fn twenty_centimetre_drag_settles_quickly() {
    let s = human();
    let mut m = SpringModel::new(
        &s,
        &Pose::rest(s.len()),
        SpringSettings {
            limits: false,
            ..Default::default()
        },
    );
    let hand = id(&s, "left_hand");
    let target = s.rest_positions()[hand.index()] + Vec3::new(0.0, 0.1, 0.173);
    let mut rounds = 0;
    let mut frames = 0;
    while frames < 50 {
        let r = m.drag(&s, hand, target);
        rounds += r.rounds;
        frames += 1;
        if m.positions()[hand.index()].distance(target) < 1e-6 && r.max_elongation <= 0.05 {
            break;
        }
    }
    assert!(m.positions()[hand.index()].distance(target) < 1e-6);
    assert!(rounds <= 40, "took {rounds} rounds in {frames} frames");
}

/// Moving every pinned joint by the same vector translates the whole body rigidly.
#[test]
fn translating_all_pins_translates_rigidly() {
    let s = human();
    let mut m = SpringModel::new(&s, &Pose::rest(s.len()), SpringSettings::default());
    let shift = Vec3::new(0.04, 0.02, -0.03);
    let pins: Vec<(JointId, Vec3)> = ["hips", "left_hand", "right_toe_end", "head_top"]
        .iter()
        .map(|n| {
            let j = id(&s, n);
            (j, s.rest_positions()[j.index()] + shift)
        })
        .collect();
    settle(&mut m, &s, &pins, 500);
    for (p, rest) in m.positions().iter().zip(s.rest_positions()) {
        assert!(
            (*p - (*rest + shift)).length() < 1e-3,
            "{p} vs {}",
            *rest + shift
        );
    }
}

/// A target far out of reach stops the hand on the line towards it, without tearing the body:
/// every frame stays near `d_max` and the body settles within it.
#[test]
fn out_of_reach_target_does_not_tear() {
    let s = human();
    let mut m = SpringModel::new(&s, &Pose::rest(s.len()), SpringSettings::default());
    let (hand, hips) = (id(&s, "left_hand"), id(&s, "hips"));
    m.set_fixed(hips, true);
    m.set_fixed(id(&s, "spine2"), true);
    let start = s.rest_positions()[hand.index()];
    let target = start + Vec3::new(2.0, 0.0, 0.0);
    let mut worst = 0.0f32;
    let mut settled = f32::INFINITY;
    for frame in 0..300 {
        let r = m.drag(&s, hand, target);
        worst = worst.max(r.max_elongation);
        if frame >= 280 {
            settled = settled.min(r.max_elongation);
            assert!(r.reached_fraction < 1.0, "the target was reachable: {r:?}");
        }
    }
    assert!(worst < 0.075, "a frame tore the body: {worst}");
    assert!(settled <= 0.05, "the body settles within d_max: {settled}");
    let at = m.positions()[hand.index()];
    let along = (at - start).dot(Vec3::X);
    let off_line = (at - start - along * Vec3::X).length();
    // With 3-hop springs the shoulder resists opening (the paper's stiff "stick" limbs), so the
    // hand follows about 11 cm before the springs across the shoulder reach d_max.
    assert!(
        along > 0.05,
        "the hand followed the mouse as far as the body allows: {along}"
    );
    assert!(
        along < 0.8,
        "the hand did not follow the mouse 2 m away: {along}"
    );
    assert!(
        off_line < 1e-4,
        "the hand stays on the line towards the mouse: {off_line}"
    );
}

/// With limits on, dragging the ankle forward and up (which would bend the knee the wrong way)
/// leaves the knee and hip within their ranges; with limits off the pose leaves some range.
#[test]
fn limits_keep_the_knee_bending_one_way() {
    let s = human();
    let (hip, knee) = (id(&s, "left_hip"), id(&s, "left_knee"));
    let within = |pose: &Pose, j: JointId| {
        s.joint(j)
            .limit
            .unwrap()
            .allows(s.bone_axis(j), pose.rotations[j.index()], 0.02)
    };
    let drag = |limits: bool| {
        let mut m = SpringModel::new(
            &s,
            &Pose::rest(s.len()),
            SpringSettings {
                limits,
                ..Default::default()
            },
        );
        m.set_fixed(id(&s, "hips"), true);
        let ankle = id(&s, "left_ankle");
        let target = s.rest_positions()[ankle.index()] + Vec3::new(0.0, 0.15, 0.3);
        settle(&mut m, &s, &[(ankle, target)], 300);
        m.to_pose(&s)
    };
    let free = drag(false);
    assert!(
        !(within(&free, hip) && within(&free, knee)),
        "without limits the leg leaves its range"
    );
    let limited = drag(true);
    assert!(
        within(&limited, knee),
        "knee {} outside its range",
        limited.rotations[knee.index()]
    );
    assert!(
        within(&limited, hip),
        "hip {} outside its range",
        limited.rotations[hip.index()]
    );
}

/// Reading rotations back off the positions reproduces a posture's positions (FK round trip).
#[test]
fn positions_to_rotations_round_trip() {
    let model = builtin::load("human").unwrap();
    let s = &model.skeleton;
    for name in ["jump_ready", "bow", "twist_torso", "star"] {
        let posture = model.pool.get(name).unwrap().to_pose(s, 1.0);
        let mut m = SpringModel::new(s, &posture, SpringSettings::default());
        let back = m.to_pose(s).positions(s);
        for (a, b) in back.iter().zip(posture.positions(s).iter()) {
            assert!(a.distance(*b) < 1e-5, "{name}: {a} vs {b}");
        }
    }
}

/// The human with its hips fixed and its left hand settled on the start (angle 0) of a circle of
/// `radius_m` around the hand's rest position plus `offset`, in the XY plane; returns the spring
/// model and the circle's centre. The drags below (and the benchmark's) go round such circles.
fn hand_on_circle(s: &Skeleton, offset: Vec3, radius_m: f32) -> (SpringModel, Vec3) {
    let hand = id(s, "left_hand");
    let centre = s.rest_positions()[hand.index()] + offset;
    let mut springs = SpringModel::new(s, &Pose::rest(s.len()), SpringSettings::default());
    springs.set_fixed(id(s, "hips"), true);
    settle(
        &mut springs,
        s,
        &[(hand, centre + Vec3::new(radius_m, 0.0, 0.0))],
        500,
    );
    (springs, centre)
}

/// A long drag around a circle partly out of reach (the hand at the arm's full stretch, hips
/// fixed), limits on, for 9000 frames: every frame ends within `d_max`, the hand trails its target
/// by less than 2 cm on average (the README's figure) and never by more than 11 cm.
#[test]
fn a_long_circular_drag_never_tears() {
    let s = human();
    let hand = id(&s, "left_hand");
    let (mut springs, centre) = hand_on_circle(&s, Vec3::new(0.0, 0.05, 0.15), 0.05);
    let d_max = springs.settings().max_elongation;
    let mut angle = 0.0f32;
    let (mut worst_off, mut total_off) = (0.0f32, 0.0f32);
    let frames = 9000;
    for frame in 0..frames {
        angle += 0.06;
        let target = centre + 0.05 * Vec3::new(angle.cos(), angle.sin(), 0.0);
        let report = springs.drag(&s, hand, target);
        assert!(
            report.max_elongation <= d_max + 1e-5,
            "frame {frame}: stretched {:.4}",
            report.max_elongation
        );
        let off = springs.positions()[hand.index()].distance(target);
        worst_off = worst_off.max(off);
        total_off += off;
    }
    let mean_off = total_off / frames as f32;
    assert!(
        mean_off < 0.02 && worst_off < 0.11,
        "the hand trailed its target by {mean_off:.4} m on average, {worst_off:.3} m at most"
    );
}

/// A drag the body can follow (a 2 cm circle just in front of the hand, 1 mm a frame): the hand
/// stays on its target frame after frame.
#[test]
fn a_reachable_circle_is_followed() {
    let s = human();
    let hand = id(&s, "left_hand");
    let (mut springs, centre) = hand_on_circle(&s, Vec3::new(-0.05, 0.0, 0.05), 0.02);
    let mut angle = 0.0f32;
    let mut total_off = 0.0f32;
    let frames = 3000;
    for _ in 0..frames {
        angle += 0.05;
        let target = centre + 0.02 * Vec3::new(angle.cos(), angle.sin(), 0.0);
        springs.drag(&s, hand, target);
        total_off += springs.positions()[hand.index()].distance(target);
    }
    let mean_off = total_off / frames as f32;
    assert!(
        mean_off < 0.002,
        "the hand trailed its target by {mean_off:.4} m on average"
    );
}

/// The followable circle with limits on (the default), for 20 000 frames: the body drifts
/// through the springs' null space (the chest turning about the spine, the arm about the
/// shoulder–hand line), which the projection must hold: every joint, pinned chain included, reads
/// within its range throughout, and the hand stays on its target. The one exception is the
/// dragged arm's elbow, held straight on its hinge's boundary by the drag: turning about the
/// shoulder–hand line cannot bend it, and it reads up to about 0.05 rad (3°) overstraightened, so
/// it gets 0.06 rad.
#[test]
fn a_long_followed_circle_stays_within_limits() {
    let s = human();
    let (hand, elbow) = (id(&s, "left_hand"), id(&s, "left_elbow"));
    let (mut springs, centre) = hand_on_circle(&s, Vec3::new(-0.05, 0.0, 0.05), 0.02);
    let mut angle = 0.0f32;
    let mut worst_off = 0.0f32;
    let mut rounds = 0u32;
    let frames = 20_000;
    for frame in 0..frames {
        angle += 0.05;
        let target = centre + 0.02 * Vec3::new(angle.cos(), angle.sin(), 0.0);
        rounds += springs.drag(&s, hand, target).rounds;
        worst_off = worst_off.max(springs.positions()[hand.index()].distance(target));
        if frame % 500 == 499 {
            for (joint, off) in springs.limit_violations(&s) {
                let tolerance = if joint == elbow {
                    0.06
                } else {
                    LIMIT_TOLERANCE_RAD
                };
                assert!(
                    off <= tolerance,
                    "frame {frame}: {} reads {off:.3} rad outside its range",
                    s.joint(joint).name
                );
            }
        }
    }
    assert!(worst_off < 1e-3, "the hand strayed {worst_off:.4} m");
    let per_frame = rounds as f32 / frames as f32;
    assert!(per_frame < 4.0, "{per_frame} rounds a frame");
}

/// With limits on, rounds between a frame's first and last skip the projection while the last one
/// turned no joint past the tolerance: on the followed circle (about 3 rounds a frame, a quarter
/// of the frames at the `N + 1` cap) fewer projections run than rounds, yet every frame projects
/// at least once, and a_long_followed_circle_stays_within_limits holds the joints in range.
#[test]
fn rounds_within_tolerance_skip_the_projection() {
    let s = human();
    let hand = id(&s, "left_hand");
    let (mut springs, centre) = hand_on_circle(&s, Vec3::new(-0.05, 0.0, 0.05), 0.02);
    let before = springs.projection.projections;
    let mut angle = 0.0f32;
    let mut rounds = 0u64;
    let frames = 4000u64;
    for _ in 0..frames {
        angle += 0.05;
        let target = centre + 0.02 * Vec3::new(angle.cos(), angle.sin(), 0.0);
        rounds += u64::from(springs.drag(&s, hand, target).rounds);
    }
    let projections = springs.projection.projections - before;
    assert!(
        projections >= frames,
        "{projections} projections in {frames} frames"
    );
    assert!(
        (projections as f64) < 0.8 * rounds as f64,
        "{projections} projections in {rounds} rounds"
    );
}

/// A joint a hair outside its range (a knee bent backwards by less than the projection's slack)
/// is left exactly where it is, while one farther out is turned back: the slack spares the
/// straight knees and elbows that read 1e-8 rad outside after every round.
#[test]
fn the_projection_leaves_a_joint_within_its_slack_alone() {
    let s = human();
    let knee = id(&s, "left_knee");
    let settings = SpringSettings {
        limits: true,
        ..SpringSettings::default()
    };
    let hinge = s.joint(knee).limit.unwrap().hinge.unwrap();
    for (outside_rad, turned) in [(5e-4, false), (0.02, true)] {
        let mut pose = Pose::rest(s.len());
        // A negative bend about the hinge axis: the knee bent the way it cannot go.
        pose.rotations[knee.index()] = -outside_rad * hinge.axis;
        let mut springs = SpringModel::new(&s, &pose, settings);
        let before = springs.positions().to_vec();
        let largest = springs.project_limits(&s);
        assert_eq!(
            largest > 0.0,
            turned,
            "{outside_rad} rad outside: turned {largest}"
        );
        assert_eq!(
            springs.positions() == &before[..],
            !turned,
            "{outside_rad} rad outside"
        );
    }
}

/// Circling a hand for 3000 frames (50 s at 60 fps; hips fixed, limits on) leaves every joint
/// within 6.5 cm of where it started (the README's figure): the springs only hold distances, and
/// the pull towards the start ([`ANCHOR_PULL`]) keeps the body from drifting in the motions they
/// do not resist.
#[test]
fn a_long_drag_does_not_let_the_body_wander() {
    let s = human();
    let hand = id(&s, "left_hand");
    let (mut springs, centre) = hand_on_circle(&s, Vec3::new(-0.05, 0.0, 0.05), 0.02);
    let start = springs.positions().to_vec();
    let mut angle = 0.0f32;
    for _ in 0..3000 {
        angle += 0.05;
        let target = centre + 0.02 * Vec3::new(angle.cos(), angle.sin(), 0.0);
        springs.drag(&s, hand, target);
    }
    for (j, (now, then)) in springs.positions().iter().zip(&start).enumerate() {
        let off = now.distance(*then);
        assert!(
            off < 0.065,
            "{} wandered {off:.4} m from where it started",
            s.joint(JointId(j as u16)).name
        );
    }
}

/// The springs are scheduled for the CPU, not for the arithmetic: every two springs that share a
/// joint act in the order they were built in (joint by joint), so a round gives bit for bit what a
/// plain sweep in that order gives, on every model, mid-drag, with a fixed and a dragged joint.
#[test]
fn scheduled_rounds_match_the_joint_by_joint_sweep_bit_for_bit() {
    for name in builtin::names() {
        let s = builtin::load(name).unwrap().skeleton;
        let mut m = SpringModel::new(&s, &Pose::rest(s.len()), SpringSettings::default());
        let leaf = JointId((s.len() - 1) as u16);
        m.set_fixed(s.root(), true);
        let target = s.rest_positions()[leaf.index()] + Vec3::new(0.02, 0.03, -0.01);
        for _ in 0..5 {
            m.drag(&s, leaf, target);
        }
        // The order the springs were built in: by first joint, then second.
        let mut built = m.springs.clone();
        built.sort_by_key(|sp| (sp.a, sp.b));
        assert_ne!(built, m.springs, "{name}: the schedule reorders something");
        // Springs sharing a joint keep their order.
        for j in s.ids() {
            let touching = |list: &[Spring]| -> Vec<Spring> {
                list.iter()
                    .filter(|sp| sp.a == j || sp.b == j)
                    .copied()
                    .collect()
            };
            assert_eq!(
                touching(&built),
                touching(&m.springs),
                "{name}, joint {j:?}"
            );
        }
        // And one round matches a plain sweep in the built order, bit for bit.
        let h = m.settings.step;
        let mut expected = m.positions.clone();
        for sp in &built {
            let (a, b) = (sp.a.index(), sp.b.index());
            let (free_a, free_b) = (!m.pinned[a], !m.pinned[b]);
            let d = expected[b] - expected[a];
            let len = d.length();
            if !(free_a || free_b) || len < 1e-9 {
                continue;
            }
            let dx = d * ((len - sp.rest_m) / len);
            if free_a && free_b {
                expected[a] += h * dx;
                expected[b] -= h * dx;
            } else if free_a {
                expected[a] += 2.0 * h * dx;
            } else {
                expected[b] -= 2.0 * h * dx;
            }
        }
        m.round();
        let bits = |p: &[Vec3]| -> Vec<[u32; 3]> {
            p.iter().map(|v| v.to_array().map(f32::to_bits)).collect()
        };
        assert_eq!(bits(&m.positions), bits(&expected), "{name}");
    }
}

/// Dragging the deepest leaf of every model by 5 % of the model's size, with the root fixed, in
/// each of the six axis directions, with limits on and off: no spring ends stretched more than
/// `d_max` = 5 % (compression is not bounded: it is how joints bend; up to 7.3 % is seen), and
/// the leaf reaches its target (to 0.1 mm) in at least four of the six directions. Seen: five or
/// six; the rest pull a straight chain along itself, out of reach, and the leaf stops short.
#[test]
fn dragging_the_deepest_leaf_of_every_model_keeps_every_spring_within_d_max() {
    for name in builtin::names() {
        let s = builtin::load(name).unwrap().skeleton;
        let rest = s.rest_positions();
        let (lo, hi) = rest.iter().fold(
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(lo, hi), p| (lo.min(*p), hi.max(*p)),
        );
        let size_m = (hi - lo).max_element();
        let leaf = s
            .ids()
            .filter(|&j| s.children(j).is_empty())
            .max_by_key(|&j| (s.depth(j), j.index()))
            .unwrap();
        for limits in [true, false] {
            let mut reached = 0;
            for dir in [Vec3::X, Vec3::Y, Vec3::Z, -Vec3::X, -Vec3::Y, -Vec3::Z] {
                let settings = SpringSettings {
                    limits,
                    ..Default::default()
                };
                let mut m = SpringModel::new(&s, &Pose::rest(s.len()), settings);
                m.set_fixed(s.root(), true);
                let target = rest[leaf.index()] + dir * 0.05 * size_m;
                let (_, report) = settle(&mut m, &s, &[(leaf, target)], 600);
                let stretch = m.max_elongation();
                assert!(
                    stretch <= settings.max_elongation && report.max_elongation == stretch,
                    "{name} {} {dir} (limits {limits}): stretched {stretch}",
                    s.joint(leaf).name
                );
                if m.positions()[leaf.index()].distance(target) < 1e-4 {
                    reached += 1;
                }
            }
            assert!(
                reached >= 4,
                "{name} {} (limits {limits}): reached {reached} of 6",
                s.joint(leaf).name
            );
        }
    }
}

/// The same drags give the same frames bit for bit: two models started alike, and a clone taken
/// mid-drag, step through every solver, limits on and off, to identical positions and reports.
#[test]
fn drags_are_deterministic_bit_for_bit() {
    let s = human();
    let hand = id(&s, "left_hand");
    let bits = |m: &SpringModel| -> Vec<[u32; 3]> {
        m.positions()
            .iter()
            .map(|v| v.to_array().map(f32::to_bits))
            .collect()
    };
    for (solver, limits) in [
        (SpringSolver::GaussSeidel, true),
        (SpringSolver::GaussSeidel, false),
        (SpringSolver::JacobiAveraged, true),
    ] {
        let settings = SpringSettings {
            solver,
            limits,
            ..Default::default()
        };
        let pose = Pose::rest(s.len());
        let (mut a, mut b) = (
            SpringModel::new(&s, &pose, settings),
            SpringModel::new(&s, &pose, settings),
        );
        for m in [&mut a, &mut b] {
            m.set_fixed(id(&s, "hips"), true);
        }
        let start = s.rest_positions()[hand.index()];
        let mut clone = None;
        for frame in 0..300 {
            let t = frame as f32 * 0.04;
            let target = start + Vec3::new(0.3 * t.sin(), 0.2 * (1.0 - t.cos()), 0.25 * t.sin());
            let (ra, rb) = (a.drag(&s, hand, target), b.drag(&s, hand, target));
            let report_bits = |r: DragReport| {
                let f = [r.reached_fraction, r.max_elongation, r.max_move_m];
                (r.rounds, f.map(f32::to_bits))
            };
            assert_eq!(report_bits(ra), report_bits(rb), "{solver:?} frame {frame}");
            assert_eq!(bits(&a), bits(&b), "{solver:?} frame {frame}");
            if frame == 150 {
                clone = Some(a.clone());
            }
            if let Some(c) = clone.as_mut().filter(|_| frame > 150) {
                c.drag(&s, hand, target);
                assert_eq!(bits(c), bits(&a), "{solver:?} clone, frame {frame}");
            }
        }
        let (pa, pb) = (a.to_pose(&s), b.to_pose(&s));
        let pose_bits = |p: &Pose| -> Vec<[u32; 3]> {
            p.rotations
                .iter()
                .map(|r| r.to_array().map(f32::to_bits))
                .collect()
        };
        assert_eq!(pose_bits(&pa), pose_bits(&pb), "{solver:?}");
    }
}
