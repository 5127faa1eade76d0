//! Video benchmark: `songs/calm_and_loud.mid` (59 s) danced by the human and filmed at 640×360,
//! 30 fps, orbit camera — planning, the song synthesized to WAV (beside the first frames), the
//! dance performed at 1 kHz, every frame rendered offscreen (MSAA) and read back, and H.264 + AAC
//! encoding by ffmpeg, to a finished MP4. What
//! `pirouette render songs/calm_and_loud.mid --size 640x360 -o OUT.mp4` does.
//!
//! Run with `cargo bench --bench render` (needs a GPU adapter — lavapipe will do — and ffmpeg).
//! Prints the time of each stage and the speed as a multiple of real time; the goal is ≥ 4× on
//! a 2-core CPU with lavapipe. A plain timing harness: one run is 10–30 s, too long to repeat for
//! criterion's statistics.

use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use glam::UVec2;
use pirouette::audio::player::render_wav;
use pirouette::audio::sequence::Sequence;
use pirouette::audio::synth::Synth;
use pirouette::choreo::perform::{Performer, PerformerSettings};
use pirouette::choreo::plan::plan;
use pirouette::export::video::{self, FilmSettings, VideoWriter};
use pirouette::midi;
use pirouette::model::builtin;
use pirouette::render::{CameraPreset, Offscreen};

fn main() {
    // `cargo bench` passes `--bench`; a filter that does not name this bench skips it.
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    if !args.is_empty()
        && !args
            .iter()
            .any(|a| "render_60s_640x360".contains(a.as_str()))
    {
        return;
    }
    if !video::ffmpeg_available() {
        eprintln!("render bench: ffmpeg not found (apt-get install ffmpeg)");
        std::process::exit(1);
    }
    let song = Path::new(env!("CARGO_MANIFEST_DIR")).join("songs/calm_and_loud.mid");
    let size = UVec2::new(640, 360);
    let fps = 30.0;
    let dir = tempfile::tempdir().unwrap();
    let output = dir.path().join("bench.mp4");

    for samples in [4, 1] {
        film(&song, &output, size, fps, samples);
    }
}

/// CPU seconds so far: this process's (its rendering threads included) and its waited-for
/// children's (ffmpeg), from `/proc/self/stat` (Linux; zeros elsewhere).
fn cpu_s() -> (f64, f64) {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return (0.0, 0.0);
    };
    // Fields after the command name, which is in parentheses and may hold spaces.
    let rest = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<f64> = rest
        .split_whitespace()
        .map(|v| v.parse().unwrap_or(0.0))
        .collect();
    // utime, stime, cutime, cstime are fields 14–17, in clock ticks (100 a second on Linux).
    let tick = |i: usize| f.get(i).copied().unwrap_or(0.0) / 100.0;
    (tick(11) + tick(12), tick(13) + tick(14))
}

/// One complete run with `samples` per pixel; prints its figures.
fn film(song: &Path, output: &Path, size: UVec2, fps: f64, samples: u32) {
    let start = Instant::now();
    let cpu_start = cpu_s();
    let score = midi::load_score(song).unwrap();
    let model = builtin::load("human").unwrap();
    let timeline = plan(&score, &model, Some(song), None).unwrap().timeline;
    let mut performer = Performer::new(&model, &timeline, PerformerSettings::default()).unwrap();
    let planned = start.elapsed().as_secs_f64();

    let t = Instant::now();
    let mut target = Offscreen::new(&model.skeleton, size, samples, false)
        .unwrap_or_else(|e| panic!("render bench: {e}"));
    let gpu_init = t.elapsed().as_secs_f64();

    let t = Instant::now();
    // The song is synthesized on the writer's thread while the first frames are drawn.
    let sequence = Arc::new(Sequence::from_midi(&std::fs::read(song).unwrap(), &score));
    let (synth, _) = Synth::best(None, 44_100);
    let mut writer = VideoWriter::create(output, size, fps, move |wav| {
        render_wav(sequence, synth, 44_100, 2.0, wav).map(|_| ())
    })
    .unwrap();
    let audio = t.elapsed().as_secs_f64();

    let t = Instant::now();
    // `PIROUETTE_BENCH_SECONDS` films only the start, for quick comparisons.
    let duration_s = std::env::var("PIROUETTE_BENCH_SECONDS")
        .ok()
        .and_then(|s| s.parse::<f64>().ok())
        .map_or(score.end_time_s(), |s| s.min(score.end_time_s()));
    let times = video::render_dance(
        &mut performer,
        duration_s,
        FilmSettings {
            fps,
            camera: CameraPreset::Orbit,
            footprints: false,
        },
        &mut target,
        &mut writer,
        |_, _| {},
    )
    .unwrap();
    let frames_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let path = writer.finish().unwrap();
    let tail = t.elapsed().as_secs_f64();
    let total = start.elapsed().as_secs_f64();
    let cpu_end = cpu_s();
    let ours_s = cpu_end.0 - cpu_start.0;
    let ffmpeg_s = cpu_end.1 - cpu_start.1;
    let bytes = std::fs::metadata(&path).unwrap().len();
    let per_frame = |s: f64| 1e3 * s / times.frames as f64;
    println!(
        "render_60s_640x360 (MSAA {samples}): {duration_s:.1} s of song, {} frames at {fps} fps on {}",
        times.frames,
        target.adapter()
    );
    println!(
        "  plan {planned:.2} s, GPU start {gpu_init:.2} s, song prepared {audio:.2} s \
         (synthesized beside the frames), frames {frames_s:.2} s (perform {:.2} ms, render+read \
         {:.2} ms, to ffmpeg {:.2} ms a frame), encoder tail {tail:.2} s",
        per_frame(times.perform_s),
        per_frame(times.render_s),
        per_frame(times.write_s)
    );
    println!(
        "  total {total:.2} s = {:.2}x real time (goal 4x); MP4 {:.1} MB",
        duration_s / total,
        bytes as f64 / 1e6
    );
    println!(
        "  CPU {:.2} s ours (rendering threads included) + {ffmpeg_s:.2} s ffmpeg = {:.2} cores \
         busy on average of {}",
        ours_s,
        (ours_s + ffmpeg_s) / total,
        std::thread::available_parallelism().map_or(1, |n| n.get())
    );
}
