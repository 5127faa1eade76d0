//! Export's peak memory against song length: songs of 1, 10, 30 and 120 minutes (made by
//! `examples/make_long_song.rs`, included here; 11 tracks, about 700 notes a minute) danced by
//! the human, planned by the auto-choreographer and exported at 60 fps as BVH, JSON and `.glb`
//! — what `pirouette export LONG.mid -o OUT.bvh` does. Each export runs in a child process
//! (this bench run again), which reports its peak resident memory (`VmHWM` in
//! `/proc/self/status`) after planning and after exporting, its time and the file's size.
//!
//! The `engine` rows are what the studio's engine holds open on the song: the performer and
//! every seek checkpoint the service thread builds (run to the end in a [`ManualEngine`]).
//!
//! Run with `cargo bench --bench export_memory` (Linux: it reads `/proc`).
//! `PIROUETTE_EXPORT_MINUTES=1,10` picks the lengths; the songs are kept in `target/bench/`.
//! The goals: export's peak under ~300 MB at any length; the studio under ~500 MB on a 2-hour
//! song.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Arc;
use std::time::Instant;

use pirouette::audio::clock::PlaybackClock;
use pirouette::audio::sequence::Sequence;
use pirouette::choreo::perform::{Performer, PerformerSettings};
use pirouette::choreo::plan::plan;
use pirouette::engine::{EngineCore, EngineSetup, ManualEngine};
use pirouette::export::{Frames, bvh, gltf, json};
use pirouette::model::builtin;

#[allow(dead_code)] // the example's `main` and timing mode are not used here
#[path = "../examples/make_long_song.rs"]
mod make_long_song;

/// The environment variable that makes this process a child: `FORMAT SONG OUT`.
const CHILD: &str = "PIROUETTE_EXPORT_MEMORY_CHILD";

/// Peak resident memory of this process so far, bytes (`VmHWM`).
fn peak_rss_bytes() -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").expect("Linux's /proc");
    let line = status
        .lines()
        .find(|l| l.starts_with("VmHWM:"))
        .expect("VmHWM in /proc/self/status");
    let kib: u64 = line
        .split_whitespace()
        .nth(1)
        .and_then(|n| n.parse().ok())
        .expect("a number of kB");
    kib * 1024
}

/// One export, as `pirouette export` does it; prints
/// `notes frames planned_peak_bytes peak_bytes export_s file_bytes`.
fn child(job: &str) {
    let mut words = job.split(' ');
    let (Some(format), Some(song), Some(out)) = (words.next(), words.next(), words.next()) else {
        panic!("{CHILD}: expected `FORMAT SONG OUT`, got {job:?}");
    };
    let (song, out) = (Path::new(song), Path::new(out));
    let score = pirouette::midi::load_score(song).unwrap();
    let model = builtin::load("human").unwrap();
    let timeline = plan(&score, &model, Some(song), None).unwrap().timeline;
    let mut performer = Performer::new(&model, &timeline, PerformerSettings::default()).unwrap();
    drop(timeline);
    let planned = peak_rss_bytes();
    let frames = Frames::whole(60.0, score.end_time_s());
    let start = Instant::now();
    match format {
        "bvh" => bvh::export(out, &mut performer, frames).unwrap(),
        "json" => json::export(out, &mut performer, frames).unwrap(),
        "glb" => {
            let mesh = pirouette::render::mesh::BodyMesh::new(&model.skeleton).to_skinned();
            gltf::export(out, &mut performer, frames, &mesh).unwrap()
        }
        "engine" => {
            let model = Arc::new(model);
            let keymap = pirouette::midi::keymap::KeyMap::default_for(&model.pool);
            let core = EngineCore::new(Arc::clone(&model), Box::new(performer), keymap);
            let setup = EngineSetup {
                core,
                sequence: Arc::new(Sequence::from_notes(&score)),
                rate_hz: 1000.0,
            };
            let mut engine = ManualEngine::new(setup, Arc::new(PlaybackClock::new(48_000)));
            while engine.serve() {}
            std::fs::write(out, b"").unwrap();
        }
        other => panic!("unknown format {other}"),
    }
    let export_s = start.elapsed().as_secs_f64();
    let bytes = std::fs::metadata(out).unwrap().len();
    println!(
        "{} {} {planned} {} {export_s:.3} {bytes}",
        score.notes().len(),
        frames.count,
        peak_rss_bytes()
    );
}

fn mib(bytes: u64) -> f64 {
    bytes as f64 / f64::from(1 << 20)
}

fn main() {
    if let Ok(job) = std::env::var(CHILD) {
        child(&job);
        return;
    }
    let minutes: Vec<f64> = std::env::var("PIROUETTE_EXPORT_MINUTES")
        .unwrap_or_else(|_| "1,10,30,120".to_owned())
        .split(',')
        .map(|m| m.trim().parse().expect("minutes, comma-separated"))
        .collect();
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/bench");
    let me = std::env::current_exe().expect("this bench's path");
    println!("export of the human at 60 fps, auto-choreographed; peak resident memory (VmHWM)");
    println!(
        "{:>7} {:>7} {:>8} {:>6} {:>12} {:>11} {:>9} {:>10}",
        "minutes", "notes", "frames", "format", "after plan", "peak", "export", "file"
    );
    for m in minutes {
        let song = dir.join(format!("long_{m}min.mid"));
        make_long_song::ensure_song(&song, &make_long_song::long_song_of(m * 60.0))
            .expect("write the long song");
        for format in ["bvh", "json", "glb", "engine"] {
            let out: PathBuf = dir.join(format!("long_{m}min.{format}"));
            let run = Command::new(&me)
                .env(
                    CHILD,
                    format!("{format} {} {}", song.display(), out.display()),
                )
                .output()
                .expect("the child runs");
            assert!(
                run.status.success(),
                "{m} min {format}: {}",
                String::from_utf8_lossy(&run.stderr)
            );
            let line = String::from_utf8_lossy(&run.stdout);
            let v: Vec<f64> = line
                .split_whitespace()
                .map(|w| w.parse().expect("the child's figures"))
                .collect();
            let [notes, frames, planned, peak, export_s, bytes] = v[..] else {
                panic!("the child said {line:?}");
            };
            println!(
                "{m:>7} {notes:>7} {frames:>8} {format:>6} {:>8.1} MiB {:>7.1} MiB {export_s:>7.2} s {:>6.1} MiB",
                mib(planned as u64),
                mib(peak as u64),
                mib(bytes as u64)
            );
            let _ = std::fs::remove_file(&out);
        }
    }
}
