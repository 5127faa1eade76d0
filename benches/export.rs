//! Export benchmark: a 10-minute dance performed at 1 kHz (elastic model, easing, tempo fit,
//! grounding), sampled at 60 fps and written as BVH as it is performed — what `pirouette export
//! SONG -o OUT.bvh` does after planning, less the disk. Run with `cargo bench --bench export`;
//! the goal is ≤ 1 s. The same dance stepping (footwork on a 120-BPM grid) runs beside it, for
//! the ratio footwork costs (goal ≤ 1.5×), and the engine's 1 kHz step with and without footwork
//! (goal ≤ 20 µs). Its memory against song length is `benches/export_memory.rs`.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

use pirouette::choreo::perform::{Performer, PerformerSettings};
use pirouette::choreo::timeline::{Keyframe, StepKey, Timeline};
use pirouette::export::bvh::BvhWriter;
use pirouette::export::{self, Frames};
use pirouette::model::builtin;
use pirouette::pose::Layer;

/// One keyframe per beat at 120 BPM for ten minutes, cycling through the human's pool, each sent
/// when the one before lands (as the scheduler sends them).
fn ten_minutes(model: &pirouette::model::file::Model) -> Timeline {
    let names: Vec<String> = model
        .pool
        .postures()
        .iter()
        .map(|p| p.name.clone())
        .collect();
    let keyframes = (1..=1200)
        .map(|beat| {
            let time_s = beat as f64 * 0.5;
            Keyframe {
                time_s,
                send_s: time_s - 0.5,
                layers: vec![Layer {
                    posture: names[(beat * 7) % names.len()].clone(),
                    extent: 0.6 + 0.1 * (beat % 7) as f32,
                }],
                style: None,
                source: "bench".into(),
            }
        })
        .collect();
    Timeline {
        model: "human".into(),
        song: None,
        keyframes,
        ..Default::default()
    }
}

/// The same dance stepping: the human's travelling steps in turn, back to back on the 120-BPM
/// beats, every other time a step comes mirrored.
fn ten_minutes_stepping(model: &pirouette::model::file::Model) -> Timeline {
    let footwork = model.footwork.as_ref().expect("the human steps");
    let names = [
        "step_touch",
        "side_step",
        "forward_step",
        "back_step",
        "pivot_quarter",
        "walk",
        "march",
        "box_step",
    ];
    let beats_s: Vec<f64> = (0..=1200).map(|b| b as f64 * 0.5).collect();
    let mut steps = Vec::new();
    let mut beat = 1;
    for k in 0.. {
        let name = names[k % names.len()];
        let beats = footwork.step(name).expect("a built-in step").beats as usize;
        if beat + beats >= beats_s.len() {
            break;
        }
        steps.push(StepKey {
            time_s: beats_s[beat],
            step: name.into(),
            mirror: (k / names.len()) % 2 == 1,
            source: "bench".into(),
        });
        beat += beats;
    }
    Timeline {
        steps,
        beats_s,
        phrases_s: vec![0.5],
        ..ten_minutes(model)
    }
}

fn export_ten_minutes(c: &mut Criterion) {
    let model = builtin::load("human").unwrap();
    let on_the_spot = ten_minutes(&model);
    let stepping = ten_minutes_stepping(&model);
    let mut group = c.benchmark_group("export");
    group.sample_size(10);
    for (name, timeline) in [
        ("human_10_min_bvh_60fps", &on_the_spot),
        ("human_10_min_bvh_60fps_stepping", &stepping),
    ] {
        group.bench_function(name, |b| {
            b.iter(|| {
                let mut performer =
                    Performer::new(&model, timeline, PerformerSettings::default()).unwrap();
                let frames = Frames::whole(60.0, 600.0);
                let skeleton = performer.body().skeleton().clone();
                let mut writer = BvhWriter::new(std::io::sink(), &skeleton, frames).unwrap();
                export::perform(&mut performer, frames, &mut writer).unwrap();
                black_box(writer.finish().unwrap())
            })
        });
    }
    group.finish();
}

/// The engine's step as the real-time thread takes it: one performer step with the whole body's
/// kinematics (and, stepping, the footing), 1 000 steps an iteration, back to the start before
/// the dance ends.
fn engine_step(c: &mut Criterion) {
    let model = builtin::load("human").unwrap();
    let mut group = c.benchmark_group("engine_step");
    for (name, timeline) in [
        ("on_the_spot", ten_minutes(&model)),
        ("stepping", ten_minutes_stepping(&model)),
    ] {
        let mut performer =
            Performer::new(&model, &timeline, PerformerSettings::default()).unwrap();
        group.bench_function(name, |b| {
            b.iter(|| {
                if performer.time_s() > 590.0 {
                    performer.rewind();
                }
                for _ in 0..1_000 {
                    performer.step();
                }
                black_box(performer.positions()[0])
            })
        });
    }
    group.finish();
}

criterion_group!(benches, export_ten_minutes, engine_step);
criterion_main!(benches);
