//! MIDI analysis benchmark: `pirouette::midi::parse_score` (chunks, events, notes, tempo map,
//! beats, downbeats, onsets — what `pirouette analyze` computes) on a 30-minute, 11-track,
//! ~21,000-note file, and the same followed by the `--json` document. Run with
//! `cargo bench --bench analysis`; `benches/compare_midi.py` sets the same work beside symusic and
//! pretty_midi.
//!
//! The input is made by `examples/make_long_song.rs` (included here) into
//! `target/bench/long.mid`, so the bench needs no checked-in data.

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use pirouette::midi;

#[allow(dead_code)] // the example's `main` and timing mode are not used here
#[path = "../examples/make_long_song.rs"]
mod make_long_song;

/// Parsing and analysing the long song, from bytes in memory and from the file.
fn analysis(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(make_long_song::DEFAULT_PATH);
    make_long_song::ensure_long_song(&path).expect("write the long benchmark song");
    let bytes = std::fs::read(&path).unwrap();
    let notes = midi::parse_score(&bytes, &path).unwrap().notes().len();

    let mut group = c.benchmark_group("analysis_30min");
    group.throughput(Throughput::Elements(notes as u64));
    group.bench_function("parse_score", |b| {
        b.iter(|| {
            let score = midi::parse_score(black_box(&bytes), &path).unwrap();
            black_box((score.beats_s().len(), score.onsets_s().len()))
        })
    });
    group.bench_function("load_score", |b| {
        b.iter(|| {
            let score = midi::load_score(black_box(&path)).unwrap();
            black_box((score.beats_s().len(), score.onsets_s().len()))
        })
    });
    group.bench_function("parse_score_and_json", |b| {
        b.iter(|| {
            let score = midi::parse_score(black_box(&bytes), &path).unwrap();
            black_box(score.analysis_json())
        })
    });
    group.finish();
}

criterion_group!(benches, analysis);
criterion_main!(benches);
