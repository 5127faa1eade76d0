use glam::Vec2;

use super::*;
use crate::model::builtin;
use crate::model::builtin::footwork;
use crate::physics::footing::{Footing, FootingSettings};

struct Setup {
    footwork: Footwork,
    legs: Vec<Leg>,
    footing: Footing,
}

fn human() -> Setup {
    let model = builtin::load("human").unwrap();
    let footwork = footwork("human").unwrap();
    let legs = footwork.solver_legs(&model.skeleton);
    let footing = Footing::new(&model.skeleton, legs.clone(), FootingSettings::default());
    Setup {
        footwork,
        legs,
        footing,
    }
}

/// Beats every `beat_s` seconds from 0.
fn grid(count: usize, beat_s: f64) -> Vec<f64> {
    (0..count).map(|b| b as f64 * beat_s).collect()
}

/// `names` danced one after another from beat 1 (a move landing on beat 0 would have to lift
/// before the performance starts), alternate steps mirrored.
fn cues(footwork: &Footwork, names: &[&str], alternate: bool) -> Vec<StepCue> {
    let mut beat = 1;
    let mut out = Vec::new();
    for (k, name) in names.iter().enumerate() {
        let step = footwork.step_index(name).unwrap();
        out.push(StepCue {
            step,
            beat,
            mirror: alternate && k % 2 == 1,
        });
        beat += footwork.steps[step].beats as usize;
    }
    out
}

impl Setup {
    fn plan(&self, cues: &[StepCue], beats: &[f64], phrases: &[f64]) -> FloorPlan {
        FloorPlan::new(
            &self.footwork,
            &self.legs,
            cues,
            beats,
            phrases,
            &FloorSettings::default(),
        )
    }

    /// The stance every millisecond from 0 to `seconds`.
    fn sample(&self, plan: &FloorPlan, seconds: f64) -> Vec<Stance> {
        let mut cursor = plan.cursor();
        let mut stance = Stance::rest(&self.footing);
        (0..=(seconds * 1000.0) as usize)
            .map(|i| {
                plan.at(i as f64 * 1e-3, &mut cursor, &mut stance);
                stance.clone()
            })
            .collect()
    }
}

/// The height of foot `f`'s lowest point in a stance.
fn sole(setup: &Setup, stance: &Stance, f: usize) -> f32 {
    let t = &stance.feet[f].target;
    t.position.y - setup.legs[f].sole_height_at(t.rotation)
}

/// Every step, in an order where no step's first move waits on the one before (the jig's second
/// foot lands on the next step's first beat, so a bounce follows it).
const ALL: [&str; 16] = [
    "weight_shift",
    "step_touch",
    "side_step",
    "forward_step",
    "back_step",
    "walk",
    "pivot_quarter",
    "pivot_half",
    "box_step",
    "jig_hop",
    "bounce",
    "hop_step",
    "march",
    "kick",
    "heel_tap",
    "toe_tap",
];

/// Every landing of every step falls exactly on its beat, and no move is dropped at 120 BPM.
#[test]
fn landings_are_on_the_beats() {
    let setup = human();
    let beats = grid(200, 0.5);
    let plan = setup.plan(&cues(&setup.footwork, &ALL, true), &beats, &[0.0]);
    assert_eq!(plan.dropped(), 0);
    assert!(plan.landings().len() > 30);
    for l in plan.landings() {
        let nearest = (l.time_s / 0.5).round() * 0.5;
        assert!((l.time_s - nearest).abs() < 1e-9, "landing at {}", l.time_s);
    }
}

/// A foot moves over the floor only while its lowest point is at least 3 cm up, and a planted foot
/// does not move at all; no foot goes below the floor.
#[test]
fn feet_move_only_in_the_air() {
    let setup = human();
    let beats = grid(200, 0.5);
    let plan = setup.plan(&cues(&setup.footwork, &ALL, true), &beats, &[0.0]);
    let stances = setup.sample(&plan, 45.0);
    let mut swinging = 0;
    for pair in stances.windows(2) {
        for f in 0..2 {
            let (a, b) = (&pair[0].feet[f], &pair[1].feet[f]);
            let moved = Vec2::new(
                b.target.position.x - a.target.position.x,
                b.target.position.z - a.target.position.z,
            )
            .length();
            let low = sole(&setup, &pair[0], f).min(sole(&setup, &pair[1], f));
            assert!(low > -1e-5, "a foot below the floor: {low}");
            if low < 0.03 {
                assert!(moved < 1e-6, "foot {f} slid {moved} m at {low} m up");
            }
            if a.planted && b.planted {
                assert_eq!(a.target, b.target);
            } else {
                swinging += 1;
            }
        }
    }
    assert!(swinging > 5000);
}

/// Long runs of side steps, or of walking forward, would leave the stage: the plan mirrors the
/// side steps and turns the walk back towards the centre, and the body's centre stays on the
/// stage, inside the margin.
#[test]
fn the_dancer_stays_on_stage() {
    let setup = human();
    let stage = FloorSettings::default();
    for (name, must_turn) in [("side_step", false), ("walk", true)] {
        let names = vec![name; 100];
        let beats = grid(220, 0.5);
        let plan = setup.plan(&cues(&setup.footwork, &names, false), &beats, &[0.0]);
        let stances = setup.sample(&plan, 100.0);
        let mut turned = false;
        let mut far: f32 = 0.0;
        for s in &stances {
            assert!(
                stage.stage.contains(s.centre, stage.margin_m - 0.25),
                "{name}: centre {} off the stage",
                s.centre
            );
            turned |= wrap(s.yaw_rad).abs() > 0.5;
            far = far.max(s.centre.length());
        }
        assert_eq!(turned, must_turn, "{name}");
        assert!(far > 1.0, "{name} never went far: {far} m");
    }
}

/// A quarter turn mid-phrase is turned back by the steps before the next phrase starts: the dancer
/// faces the front on each phrase start.
#[test]
fn phrases_start_facing_front() {
    let setup = human();
    let names = [
        "pivot_quarter",
        "step_touch",
        "step_touch",
        "step_touch",
        "pivot_quarter",
        "pivot_quarter",
        "side_step",
        "side_step",
        "forward_step",
    ];
    let beats = grid(40, 0.5);
    let phrases = [0.0, 4.5, 8.5];
    let plan = setup.plan(&cues(&setup.footwork, &names, false), &beats, &phrases);
    let mut cursor = plan.cursor();
    let mut stance = Stance::rest(&setup.footing);
    let mut turned = false;
    for t in [2.5, 6.5] {
        plan.at(t - 0.6, &mut cursor, &mut stance);
        turned |= stance.yaw_rad.abs() > 0.5;
    }
    assert!(turned, "the pivots did turn the dancer");
    // Facing the front as the phrase's first step lifts its first foot.
    for &p in &phrases[1..] {
        plan.at(p - 0.31, &mut cursor, &mut stance);
        assert!(
            wrap(stance.yaw_rad).abs() < 0.02,
            "yaw {} at {p} s",
            stance.yaw_rad
        );
    }
}

/// A weight shift moves the body's centre over the foot taking the weight, and back.
#[test]
fn weight_shifts_move_the_hips() {
    let setup = human();
    let beats = grid(10, 0.5);
    let plan = setup.plan(
        &cues(&setup.footwork, &["weight_shift"], false),
        &beats,
        &[0.0],
    );
    let mut cursor = plan.cursor();
    let mut stance = Stance::rest(&setup.footing);
    plan.at(0.55, &mut cursor, &mut stance);
    let left = stance.centre.x;
    plan.at(1.05, &mut cursor, &mut stance);
    let right = stance.centre.x;
    // The feet are 18 cm apart; 0.6 of the way over one is 5.4 cm from the centre.
    assert!((left - 0.054).abs() < 0.005, "{left}");
    assert!((right + 0.054).abs() < 0.005, "{right}");
}

/// The bounce dips the body by its depth on the beats (or between them, off-beat) and not at all
/// halfway; a hop lifts the body while both feet are up.
#[test]
fn bounce_and_hops_move_the_body_up_and_down() {
    let setup = human();
    let beats = grid(20, 0.5);
    let on = setup.plan(
        &cues(&setup.footwork, &["bounce", "bounce"], false),
        &beats,
        &[0.0],
    );
    let off = setup.plan(
        &cues(
            &setup.footwork,
            &["bounce_offbeat", "bounce_offbeat"],
            false,
        ),
        &beats,
        &[0.0],
    );
    let lift = |plan: &FloorPlan, t: f64| {
        let mut stance = Stance::rest(&setup.footing);
        plan.at(t, &mut plan.cursor(), &mut stance);
        stance.lift_m
    };
    assert!((lift(&on, 1.0) + 0.03).abs() < 1e-6);
    assert!(lift(&on, 1.25).abs() < 1e-6);
    assert!((lift(&off, 1.25) + 0.03).abs() < 1e-6);
    assert!(lift(&off, 1.0).abs() < 1e-6);

    let jig = setup.plan(
        &cues(&setup.footwork, &["jig_hop", "jig_hop"], true),
        &beats,
        &[0.0],
    );
    let stances = setup.sample(&jig, 2.5);
    let airborne = stances
        .iter()
        .filter(|s| s.feet.iter().all(|f| !f.planted))
        .map(|s| s.lift_m)
        .fold(0.0f32, f32::max);
    assert!(airborne > 0.04, "the hop rose {airborne} m");
}

/// Lookups in any order give what a fresh cursor gives.
#[test]
fn lookups_do_not_depend_on_the_cursor() {
    let setup = human();
    let beats = grid(100, 0.45);
    let plan = setup.plan(&cues(&setup.footwork, &ALL, true), &beats, &[0.0, 10.0]);
    let mut cursor = plan.cursor();
    let mut walked = Stance::rest(&setup.footing);
    let mut fresh = Stance::rest(&setup.footing);
    for t in [3.0, 17.2, 0.4, 25.0, 24.9, 5.5, 40.0, 0.0] {
        plan.at(t, &mut cursor, &mut walked);
        plan.at(t, &mut plan.cursor(), &mut fresh);
        assert_eq!(walked, fresh, "at {t}");
    }
}

/// A step crowded onto the one before (no time for its foot to swing) is dropped and counted.
#[test]
fn impossible_moves_are_dropped() {
    let setup = human();
    let beats = grid(20, 0.5);
    let touch = setup.footwork.step_index("step_touch").unwrap();
    let cues = [
        StepCue {
            step: touch,
            beat: 2,
            mirror: false,
        },
        StepCue {
            step: touch,
            beat: 3,
            mirror: true,
        },
    ];
    let plan = setup.plan(&cues, &beats, &[0.0]);
    assert_eq!(plan.dropped(), 1);
}
