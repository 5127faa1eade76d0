//! Footwork's whole loop on a song (issue 21, phase 1): the model steps its vocabulary
//! (`postures/steps/MODEL.toml`) over the song's own choreography, and the dance is scored —
//! foot skate, PFC, foot travel, touchdowns on the beat, the lowest foot — with the worst moments
//! listed, optionally written as JSON positions or BVH, and footwork's cost per 1 kHz step timed.
//!
//! ```sh
//! cargo run --release --example footwork -- [--model human] [--song songs/groove_44.mid]
//!     [--seconds 40] [--steps step_touch,box_step] [--json OUT.json] [--bvh OUT.bvh] [--bench]
//! ```

use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

use glam::{Quat, Vec2, Vec3};

use pirouette::choreo::floor::{FloorPlan, FloorSettings};
use pirouette::choreo::grid::phrases;
use pirouette::choreo::metrics;
use pirouette::choreo::metrics::feet as footmetrics;
use pirouette::choreo::perform::{Performer, PerformerSettings};
use pirouette::choreo::plan::plan;
use pirouette::choreo::stepping::{Stepper, lay_steps};
use pirouette::export::{Recording, bvh, json};
use pirouette::midi;
use pirouette::model::builtin;
use pirouette::model::footwork::parse_footwork;
use pirouette::physics::footing::{Footing, FootingSettings, Stance};

const FPS: f64 = 30.0;

struct Args {
    model: String,
    song: PathBuf,
    seconds: f64,
    steps: Option<Vec<String>>,
    json: Option<PathBuf>,
    bvh: Option<PathBuf>,
    bench: bool,
}

fn args() -> Args {
    let mut a = Args {
        model: "human".into(),
        song: "songs/groove_44.mid".into(),
        seconds: 40.0,
        steps: None,
        json: None,
        bvh: None,
        bench: false,
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().unwrap_or_else(|| panic!("{flag} needs a value"));
        match flag.as_str() {
            "--model" => a.model = value(),
            "--song" => a.song = value().into(),
            "--seconds" => a.seconds = value().parse().expect("seconds"),
            "--steps" => a.steps = Some(value().split(',').map(str::to_owned).collect()),
            "--json" => a.json = Some(value().into()),
            "--bvh" => a.bvh = Some(value().into()),
            "--bench" => a.bench = true,
            other => panic!("unknown argument {other}"),
        }
    }
    a
}

fn default_steps(model: &str, song: &str) -> Vec<&'static str> {
    match (model, song) {
        ("quadruped", _) => vec![
            "trot",
            "trot_forward",
            "prance",
            "prance_forward",
            "play_bow",
        ],
        ("myriapod", _) => vec!["wave_forward", "wave"],
        (_, s) if s.contains("waltz") => {
            vec![
                "box_step",
                "box_step",
                "pivot_quarter",
                "side_step",
                "step_touch",
            ]
        }
        (_, s) if s.contains("jig") => {
            vec![
                "jig_hop",
                "jig_hop",
                "bounce",
                "hop_step",
                "hop_step",
                "step_touch",
            ]
        }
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

fn main() {
    let a = args();
    let model = builtin::load(&a.model).expect("a built-in model");
    let skeleton = &model.skeleton;
    let score = midi::load_score(&a.song).expect("a readable song");
    let timeline = plan(&score, &model, Some(&a.song), None)
        .expect("a dance")
        .timeline;
    let steps_path = PathBuf::from(format!("postures/steps/{}.toml", a.model));
    let text = std::fs::read_to_string(&steps_path).expect("the model's steps");
    let footwork = parse_footwork(&text, &steps_path, skeleton).unwrap_or_else(|e| panic!("{e}"));
    let names: Vec<String> = a.steps.clone().unwrap_or_else(|| {
        default_steps(&a.model, &a.song.to_string_lossy())
            .into_iter()
            .map(str::to_owned)
            .collect()
    });
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    let beats = score.beats_s().to_vec();
    let end = a.seconds.min(score.end_time_s());
    let cues = lay_steps(&footwork, &names, 1, beats.partition_point(|&b| b < end));
    let bars = score.bars();
    let phrase_starts: Vec<f64> = phrases(&score)
        .iter()
        .map(|p| bars[p.first_bar].start_s)
        .collect();
    let legs = footwork.solver_legs(skeleton);
    let floor = FloorPlan::new(
        &footwork,
        &legs,
        &cues,
        &beats,
        &phrase_starts,
        &FloorSettings::default(),
    );
    println!(
        "{} on {}: {} steps, {} landings, {} moves dropped, {:.1} s",
        a.model,
        a.song.display(),
        cues.len(),
        floor.landings().len(),
        floor.dropped(),
        end
    );
    let mut stepper = Stepper::new(
        &model,
        &timeline,
        PerformerSettings::default(),
        &footwork,
        floor.clone(),
    )
    .expect("a performer");

    // Record, keeping the worst IK misses of planted feet.
    let frames = (end * FPS).floor() as usize + 1;
    let n = skeleton.len();
    let mut positions = Vec::with_capacity(frames * n);
    let mut rotations = Vec::with_capacity(frames * n);
    let mut roots = Vec::with_capacity(frames);
    let mut pose = pirouette::pose::Pose::rest(n);
    let mut worst_miss = (0.0f32, 0.0f64, 0usize);
    let mut limited = 0usize;
    for f in 0..frames {
        let t = f as f64 / FPS;
        stepper.step_to(t);
        positions.extend_from_slice(stepper.positions());
        stepper.write_pose(&mut pose);
        rotations.extend_from_slice(&pose.rotations);
        roots.push(pose.root_translation);
        for (i, r) in stepper.placement().reports.iter().enumerate() {
            if stepper.stance().feet[i].planted {
                if r.error_m > worst_miss.0 {
                    worst_miss = (r.error_m, t, i);
                }
                limited += usize::from(r.limited);
            }
        }
    }
    println!(
        "planted feet: worst IK miss {:.2} mm (leg {} at {:.2} s), {} planted frames limited",
        worst_miss.0 * 1e3,
        legs[worst_miss.2].name(),
        worst_miss.1,
        limited
    );

    // Scores.
    let feet: Vec<usize> = {
        let mut v: Vec<usize> = legs
            .iter()
            .flat_map(|l| std::iter::once(l.foot()).chain(l.contacts().iter().copied()))
            .map(|j| j.index())
            .collect();
        v.sort();
        v.dedup();
        v
    };
    let skate = footmetrics::skate_ratio(&positions, n, FPS, &feet).unwrap_or(0.0);
    let lowest = footmetrics::lowest_m(&positions, n, &feet);
    let travel_joints: Vec<usize> = legs.iter().map(|l| l.foot().index()).collect();
    let travel = footmetrics::foot_travel_m_per_min(&positions, n, FPS, &travel_joints);
    let mut downs: Vec<(f64, usize)> = Vec::new();
    for (i, l) in legs.iter().enumerate() {
        let joints: Vec<usize> = std::iter::once(l.foot())
            .chain(l.contacts().iter().copied())
            .map(|j| j.index())
            .collect();
        for t in footmetrics::touchdowns_s(&positions, n, FPS, &joints, 0.0) {
            downs.push((t, i));
        }
    }
    downs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let times: Vec<f64> = downs.iter().map(|d| d.0).collect();
    let on_beat = footmetrics::share_near_beats(&times, &beats, 0.05).unwrap_or(0.0);
    let at60 = footmetrics::resample(&positions, n, FPS, 60.0);
    let bas = metrics::beat_alignment_score(&at60, n, 60.0, &beats).unwrap_or(0.0);
    let hips = (0..frames)
        .map(|f| {
            let p = positions[f * n];
            Vec2::new(p.x, p.z).abs().max_element()
        })
        .fold(0.0f32, f32::max);
    print!(
        "skate {skate:.4}, travel {travel:.1} m/min, touchdowns on the beat {on_beat:.2} \
         ({} of them), lowest foot {lowest:.4} m, hips within {hips:.2} m of the centre, \
         BAS {bas:.2}",
        times.len()
    );
    if let (Some(la), Some(lt), Some(ra), Some(rt)) = (
        skeleton.find("left_ankle"),
        skeleton.find("left_toe"),
        skeleton.find("right_ankle"),
        skeleton.find("right_toe"),
    ) {
        let ends = |j: pirouette::skeleton::JointId| j.index();
        let left = [ends(la), ends(lt)];
        let right = [ends(ra), ends(rt)];
        let joints = footmetrics::PfcJoints {
            root: 0,
            left,
            right,
        };
        let pfc = footmetrics::pfc(&positions, n, joints);
        print!(", PFC {pfc:.4}");
    }
    println!();

    // The worst moments.
    let name = |j: usize| skeleton.joints()[j].name.as_str();
    let mut skates = Vec::new();
    for f in 0..frames - 1 {
        for &j in &feet {
            let p = positions[f * n + j];
            let q = positions[(f + 1) * n + j];
            let speed = Vec2::new(q.x - p.x, q.z - p.z).length() as f64 * FPS;
            if f64::from(p.y) <= footmetrics::NEAR_FLOOR_M && speed > footmetrics::SKATE_SPEED_M_S {
                skates.push((speed, f as f64 / FPS, j, p.y));
            }
        }
    }
    skates.sort_by(|a, b| b.0.total_cmp(&a.0));
    for (speed, t, j, y) in skates.iter().take(6) {
        println!(
            "  skate {:.2} m/s at {t:.3} s: {} {:.1} cm up",
            speed,
            name(*j),
            y * 100.0
        );
    }
    for f in 0..frames {
        for &j in &feet {
            let y = positions[f * n + j].y;
            if y < -0.005 {
                println!(
                    "  low {:.1} cm at {:.3} s: {}",
                    y * 100.0,
                    f as f64 / FPS,
                    name(j)
                );
            }
        }
    }
    let off: Vec<String> = downs
        .iter()
        .filter(|(t, _)| footmetrics::share_near_beats(&[*t], &beats, 0.05) == Some(0.0))
        .map(|(t, i)| format!("{} {t:.3}", legs[*i].name()))
        .collect();
    if !off.is_empty() {
        println!("  off-beat touchdowns: {}", off.join(", "));
    }

    if a.json.is_some() || a.bvh.is_some() {
        let recording = Recording {
            fps: FPS,
            skeleton: skeleton.clone(),
            root_translations: roots,
            rotations,
            positions: positions.clone(),
        };
        if let Some(path) = &a.json {
            json::save_json(path, &recording).expect("JSON written");
            println!("wrote {}", path.display());
        }
        if let Some(path) = &a.bvh {
            bvh::save_bvh(path, &recording).expect("BVH written");
            println!("wrote {}", path.display());
        }
    }

    if a.bench {
        bench(&model, &timeline, &footwork, &floor, end);
    }
}

/// Times footwork at 1 kHz: the performer alone (grounded, as today, and ungrounded), the
/// performer with footwork at every step, and footwork's lookup and placement alone.
fn bench(
    model: &pirouette::model::file::Model,
    timeline: &pirouette::choreo::timeline::Timeline,
    footwork: &pirouette::model::footwork::Footwork,
    floor: &FloorPlan,
    end: f64,
) {
    let steps = (end * 1000.0) as usize;
    let time = |label: &str, mut f: Box<dyn FnMut()>| {
        let start = Instant::now();
        f();
        let ns = start.elapsed().as_nanos() as f64 / steps as f64;
        println!("  {label}: {ns:.0} ns a step");
        ns
    };
    println!("1 kHz steps over {end:.0} s of {}:", model.skeleton.name());
    let grounded = PerformerSettings::default();
    let mut p = Performer::new(model, timeline, grounded).unwrap();
    time(
        "performer, grounded (today)",
        Box::new(move || {
            for _ in 0..steps {
                p.step();
            }
            black_box(p.positions());
        }),
    );
    let ungrounded = PerformerSettings {
        ground: None,
        ..grounded
    };
    let mut p = Performer::new(model, timeline, ungrounded).unwrap();
    let base = time(
        "performer, ungrounded",
        Box::new(move || {
            for _ in 0..steps {
                p.step();
            }
            black_box(p.positions());
        }),
    );
    let skeleton = &model.skeleton;
    let footing = Footing::new(
        skeleton,
        footwork.solver_legs(skeleton),
        FootingSettings::default(),
    );
    let mut p = Performer::new(model, timeline, ungrounded).unwrap();
    let mut stance = Stance::rest(&footing);
    let mut placement = footing.placement(skeleton.len());
    let mut cursor = floor.cursor();
    let (floor2, footing2) = (floor.clone(), footing.clone());
    let with = time(
        "performer + footwork",
        Box::new(move || {
            for _ in 0..steps {
                p.step();
                let body = p.body();
                floor2.at(p.time_s(), &mut cursor, &mut stance);
                footing2.place(
                    body.positions(),
                    body.world_rotations(),
                    &stance,
                    &mut placement,
                );
            }
            black_box(&placement);
        }),
    );
    println!("  footwork's share: {:.0} ns a step", with - base);
    // The lookup and the placement alone, on a fixed pose.
    let body = pirouette::physics::Body::new(skeleton.clone(), model.joint_dynamics());
    let mut stance = Stance::rest(&footing);
    let mut placement = footing.placement(skeleton.len());
    let mut cursor = floor.cursor();
    let (positions, world): (Vec<Vec3>, Vec<Quat>) =
        (body.positions().to_vec(), body.world_rotations().to_vec());
    let floor3 = floor.clone();
    time(
        "floor plan lookup",
        Box::new({
            let mut stance = stance.clone();
            let floor3 = floor3.clone();
            let mut cursor = cursor.clone();
            move || {
                for i in 0..steps {
                    floor3.at(i as f64 * 1e-3, &mut cursor, &mut stance);
                }
                black_box(&stance);
            }
        }),
    );
    time(
        "lookup + footing (IK)",
        Box::new(move || {
            for i in 0..steps {
                floor3.at(i as f64 * 1e-3, &mut cursor, &mut stance);
                footing.place(&positions, &world, &stance, &mut placement);
            }
            black_box(&placement);
        }),
    );
}
