//! Export benchmark: a 10-minute dance performed at 1 kHz (elastic model, easing, tempo fit,
//! grounding), sampled at 60 fps and written as BVH as it is performed — what `pirouette export
//! SONG -o OUT.bvh` does after planning, less the disk. Run with `cargo bench --bench export`;
//! the goal is ≤ 1 s. Its memory against song length is `benches/export_memory.rs`.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

use pirouette::choreo::perform::{Performer, PerformerSettings};
use pirouette::choreo::timeline::{Keyframe, Timeline};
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

fn export_ten_minutes(c: &mut Criterion) {
    let model = builtin::load("human").unwrap();
    let timeline = ten_minutes(&model);
    let mut group = c.benchmark_group("export");
    group.sample_size(10);
    group.bench_function("human_10_min_bvh_60fps", |b| {
        b.iter(|| {
            let mut performer =
                Performer::new(&model, &timeline, PerformerSettings::default()).unwrap();
            let frames = Frames::whole(60.0, 600.0);
            let skeleton = performer.body().skeleton().clone();
            let mut writer = BvhWriter::new(std::io::sink(), &skeleton, frames).unwrap();
            export::perform(&mut performer, frames, &mut writer).unwrap();
            black_box(writer.finish().unwrap())
        })
    });
    group.finish();
}

criterion_group!(benches, export_ten_minutes);
criterion_main!(benches);
