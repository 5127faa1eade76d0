//! Footwork end to end, before it is wired into the performer (issue 21, phase 1): each bundled
//! song danced with the elastic model's upper body from the song's own choreography and the legs
//! from leg IK over a floor plan of the model's steps, sampled at 30 fps and scored as the issue
//! asks — foot skate, PFC, foot travel, touchdowns on the beats, no foot below the floor, the hips
//! on the stage. The dog and the centipede step too, and their feet do not skate.
//!
//! Touch this when a footwork promise changes. The step files are `postures/steps/*.toml` until
//! they join the model files.

use std::path::{Path, PathBuf};

use glam::{Vec2, Vec3};

use pirouette::choreo::floor::{FloorPlan, FloorSettings};
use pirouette::choreo::grid::phrases;
use pirouette::choreo::metrics;
use pirouette::choreo::metrics::feet as footmetrics;
use pirouette::choreo::perform::PerformerSettings;
use pirouette::choreo::plan::plan;
use pirouette::choreo::stepping::{Stepper, lay_steps};
use pirouette::midi::{self, Score};
use pirouette::model::builtin;
use pirouette::model::footwork::{Footwork, parse_footwork};
use pirouette::skeleton::Skeleton;

const FPS: f64 = 30.0;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn footwork(model: &str, skeleton: &Skeleton) -> Footwork {
    let path = root().join(format!("postures/steps/{model}.toml"));
    let text = std::fs::read_to_string(&path).unwrap();
    parse_footwork(&text, &path, skeleton).unwrap()
}

/// A danced song: positions at 30 fps and what scoring them needs.
struct Danced {
    positions: Vec<Vec3>,
    joints: usize,
    skeleton: Skeleton,
    footwork: Footwork,
    beats_s: Vec<f64>,
    plan: FloorPlan,
}

impl Danced {
    fn index(&self, name: &str) -> usize {
        self.skeleton.find(name).unwrap().index()
    }

    /// Every foot joint: each leg's foot joint and its contacts.
    fn foot_joints(&self) -> Vec<usize> {
        let legs = self.footwork.solver_legs(&self.skeleton);
        let mut out: Vec<usize> = legs
            .iter()
            .flat_map(|l| std::iter::once(l.foot()).chain(l.contacts().iter().copied()))
            .map(|j| j.index())
            .collect();
        out.sort();
        out.dedup();
        out
    }

    /// Each foot's joints, for its touchdowns.
    fn feet(&self) -> Vec<Vec<usize>> {
        self.footwork
            .solver_legs(&self.skeleton)
            .iter()
            .map(|l| {
                std::iter::once(l.foot())
                    .chain(l.contacts().iter().copied())
                    .map(|j| j.index())
                    .collect()
            })
            .collect()
    }
}

/// `song` danced by `model` stepping `steps` in turn (each repeat mirrored), to `seconds`.
fn dance(model: &str, song: &Path, steps: &[&str], seconds: f64) -> Danced {
    let m = builtin::load(model).unwrap();
    let score: Score = midi::load_score(song).unwrap();
    let timeline = plan(&score, &m, Some(song), None).unwrap().timeline;
    let footwork = footwork(model, &m.skeleton);
    let beats = score.beats_s().to_vec();
    let end = seconds.min(score.end_time_s());
    let last_beat = beats.partition_point(|&b| b < end);
    let cues = lay_steps(&footwork, steps, 1, last_beat);
    let bars = score.bars();
    let phrase_starts: Vec<f64> = phrases(&score)
        .iter()
        .map(|p| bars[p.first_bar].start_s)
        .collect();
    let legs = footwork.solver_legs(&m.skeleton);
    let plan = FloorPlan::new(
        &footwork,
        &legs,
        &cues,
        &beats,
        &phrase_starts,
        &FloorSettings::default(),
    );
    let mut stepper = Stepper::new(
        &m,
        &timeline,
        PerformerSettings::default(),
        &footwork,
        plan.clone(),
    )
    .unwrap();
    let (positions, _) = stepper.record(FPS, end);
    Danced {
        positions,
        joints: m.skeleton.len(),
        skeleton: m.skeleton.clone(),
        footwork,
        beats_s: beats,
        plan,
    }
}

fn song(name: &str) -> PathBuf {
    root().join("songs").join(name)
}

/// The human's steps for a song's meter: box steps in 3/4, jigs in 6/8, the rest in 4/4.
fn human_steps(song: &str) -> Vec<&'static str> {
    match song {
        "waltz_34.mid" => vec![
            "box_step",
            "box_step",
            "pivot_quarter",
            "side_step",
            "step_touch",
        ],
        "jig_68.mid" => vec![
            "jig_hop",
            "jig_hop",
            "bounce",
            "hop_step",
            "hop_step",
            "step_touch",
        ],
        _ => vec![
            "step_touch",
            "step_touch",
            "side_step",
            "forward_step",
            "back_step",
            "pivot_quarter",
            "walk",
            "heel_tap",
            "toe_tap",
            "kick",
            "march",
            "pivot_half",
            "weight_shift",
            "box_step",
        ],
    }
}

/// Every bundled song danced by the stepping human meets issue 21's targets: foot-skate ratio
/// ≤ 0.02, PFC ≤ 1.0, ≥ 10 m of foot travel a minute, ≥ 80 % of touchdowns within 50 ms of a beat,
/// no foot joint below −1 cm, the hips on the 4 m stage, and a Beat Alignment Score ≥ 0.3.
#[test]
fn the_human_steps_every_song() {
    let mut report = Vec::new();
    for name in [
        "groove_44.mid",
        "waltz_34.mid",
        "jig_68.mid",
        "tempo_ramp.mid",
        "calm_and_loud.mid",
    ] {
        let d = dance("human", &song(name), &human_steps(name), 40.0);
        let feet = d.foot_joints();
        let n = d.joints;
        let skate = footmetrics::skate_ratio(&d.positions, n, FPS, &feet).unwrap();
        let joints = footmetrics::PfcJoints {
            root: 0,
            left: [d.index("left_ankle"), d.index("left_toe")],
            right: [d.index("right_ankle"), d.index("right_toe")],
        };
        let pfc = footmetrics::pfc(&d.positions, n, joints);
        let ankles = [d.index("left_ankle"), d.index("right_ankle")];
        let travel = footmetrics::foot_travel_m_per_min(&d.positions, n, FPS, &ankles);
        let downs: Vec<f64> = d
            .feet()
            .iter()
            .flat_map(|f| footmetrics::touchdowns_s(&d.positions, n, FPS, f, 0.0))
            .collect();
        let on_beat = footmetrics::share_near_beats(&downs, &d.beats_s, 0.05).unwrap();
        let lowest = footmetrics::lowest_m(&d.positions, n, &feet);
        let frames = d.positions.len() / n;
        let hips_off = (0..frames)
            .map(|f| {
                let p = d.positions[f * n];
                Vec2::new(p.x, p.z).abs().max_element()
            })
            .fold(0.0f32, f32::max);
        let at60 = footmetrics::resample(&d.positions, n, FPS, 60.0);
        let bas = metrics::beat_alignment_score(&at60, n, 60.0, &d.beats_s).unwrap();
        report.push(format!(
            "{name}: skate {skate:.4}, PFC {pfc:.3}, travel {travel:.1} m/min, \
             touchdowns on the beat {on_beat:.2} ({} of them), lowest {lowest:.4} m, \
             hips within {hips_off:.2} m, BAS {bas:.2}, {} moves dropped",
            downs.len(),
            d.plan.dropped()
        ));
        let ok = skate <= 0.02
            && pfc <= 1.0
            && travel >= 10.0
            && on_beat >= 0.8
            && lowest >= -0.01
            && hips_off <= 2.0
            && bas >= 0.3;
        assert!(ok, "{}", report.join("\n"));
    }
    eprintln!("{}", report.join("\n"));
}

/// The dog trots, prances and bows, and the centipede walks its wave gait, on every bundled song
/// without their paws or feet skating (ratio ≤ 0.02) or going through the floor (none below
/// −1 cm).
#[test]
fn the_dog_and_the_centipede_step_without_skating() {
    let cases = [
        (
            "quadruped",
            vec![
                "trot",
                "trot_forward",
                "prance",
                "prance_forward",
                "play_bow",
            ],
        ),
        ("myriapod", vec!["wave_forward", "wave"]),
    ];
    let songs = [
        "groove_44.mid",
        "waltz_34.mid",
        "jig_68.mid",
        "tempo_ramp.mid",
        "calm_and_loud.mid",
    ];
    let mut report = Vec::new();
    for (model, steps) in &cases {
        for name in songs {
            let d = dance(model, &song(name), steps, 30.0);
            let feet = d.foot_joints();
            let n = d.joints;
            let skate = footmetrics::skate_ratio(&d.positions, n, FPS, &feet).unwrap();
            let lowest = footmetrics::lowest_m(&d.positions, n, &feet);
            let travel = footmetrics::foot_travel_m_per_min(&d.positions, n, FPS, &feet);
            report.push(format!(
                "{model} on {name}: skate {skate:.4}, lowest {lowest:.4} m, travel {travel:.1} m/min"
            ));
            let ok = skate <= 0.02 && lowest >= -0.01 && travel > 1.0;
            assert!(ok, "{}", report.join("\n"));
        }
    }
    eprintln!("{}", report.join("\n"));
}
