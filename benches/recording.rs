//! Recording analysis benchmark: a four-minute MP3 (the bundled `songs/groove_44.mid` rendered by
//! FluidSynth with FluidR3 GM, looped to 240 s and encoded by ffmpeg at 192 kbit/s) decoded and
//! analysed on one thread — decoding alone, decoding with the frame features, the analysis of
//! ready features, and the whole of `recording::analyze_file` — and the WAV of the same audio.
//! Run with `cargo bench --bench recording`; `benches/compare_recordings.py` sets the same files
//! beside madmom and librosa. The issue's bar: 100× real time, 2.4 s for the four minutes.
//!
//! The input is made on first use into `target/bench/` (`fluidsynth` and `ffmpeg` must be on the
//! path), so the bench needs no checked-in audio.

use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use criterion::{Criterion, criterion_group, criterion_main};
use pirouette::recording::{self, AudioReader};

/// Seconds of audio in the benchmark files.
const LENGTH_S: f64 = 240.0;

fn run(command: &mut Command) {
    let status = command
        .status()
        .unwrap_or_else(|e| panic!("cannot run {command:?}: {e} (install fluidsynth and ffmpeg)"));
    assert!(status.success(), "{command:?} failed");
}

/// The four-minute WAV and MP3, made when missing.
fn inputs() -> (PathBuf, PathBuf) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = root.join("target/bench");
    std::fs::create_dir_all(&dir).unwrap();
    let song = dir.join("groove_44_fluidsynth.wav");
    let wav = dir.join("recording_4min.wav");
    let mp3 = dir.join("recording_4min.mp3");
    if !song.exists() {
        run(Command::new("fluidsynth")
            .args(["-ni", "-q", "-r", "44100", "-F"])
            .arg(&song)
            .arg("/usr/share/sounds/sf2/FluidR3_GM.sf2")
            .arg(root.join("songs/groove_44.mid")));
    }
    for (out, codec) in [
        (&wav, &["-c:a", "pcm_s16le"][..]),
        (&mp3, &["-b:a", "192k"][..]),
    ] {
        if !out.exists() {
            run(Command::new("ffmpeg")
                .args(["-v", "error", "-y", "-stream_loop", "3", "-i"])
                .arg(&song)
                .args(["-t", &LENGTH_S.to_string()])
                .args(codec)
                .arg(out));
        }
    }
    (wav, mp3)
}

fn decode_only(path: &Path) -> u64 {
    let mut reader = AudioReader::open(path).unwrap();
    while reader.next_block().unwrap().is_some() {}
    reader.frames_read()
}

fn bench(c: &mut Criterion) {
    let (wav, mp3) = inputs();
    // One timed run of each, as a real-time factor, before criterion's statistics.
    for path in [&mp3, &wav] {
        let start = Instant::now();
        let analysis = recording::analyze_file(path).unwrap();
        let took_s = start.elapsed().as_secs_f64();
        eprintln!(
            "{}: {:.0} s analysed in {:.3} s, {:.0}× real time ({} beats)",
            path.file_name().unwrap().to_string_lossy(),
            analysis.duration_s,
            took_s,
            analysis.duration_s / took_s,
            analysis.beats_s.len()
        );
    }
    let (features, _, _) = recording::load_features(&mp3).unwrap();

    let mut group = c.benchmark_group("recording_4min");
    group.sample_size(10);
    group.bench_function("mp3_decode", |b| b.iter(|| black_box(decode_only(&mp3))));
    group.bench_function("mp3_decode_and_features", |b| {
        b.iter(|| black_box(recording::load_features(&mp3).unwrap().0.len()))
    });
    group.bench_function("analysis_of_features", |b| {
        b.iter(|| {
            black_box(
                recording::analyze_features(black_box(&features))
                    .beats_s
                    .len(),
            )
        })
    });
    group.bench_function("mp3_analyze_file", |b| {
        b.iter(|| black_box(recording::analyze_file(&mp3).unwrap().beats_s.len()))
    });
    group.bench_function("wav_analyze_file", |b| {
        b.iter(|| black_box(recording::analyze_file(&wav).unwrap().beats_s.len()))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
