//! Dancing to recordings: a song's audio render, analysed, is choreographed into a dance that
//! lands on the MIDI's own beats as well as the MIDI's dance does (Beat Alignment Score ≥ 0.30,
//! elastic jerk at most half the linear baseline's, as `tests/export.rs` asks of MIDI dances);
//! silence still gets a gentle dance and a warning; `render` puts the recording's own sound in
//! the video, the stretch filmed.
//!
//! Touch this when the way a recording reaches the choreographer changes. The renders are made
//! here, with `pirouette export SONG.mid -o SONG.wav` (the playback synth); FluidSynth renders,
//! a synthesizer not ours, are scored in `tests/recordings/accuracy.py`.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use pirouette::choreo::metrics;
use pirouette::choreo::perform::{Interp, Performer, PerformerSettings};
use pirouette::choreo::plan;
use pirouette::export;
use pirouette::midi;
use pirouette::model::builtin;
use pirouette::recording;
use tempfile::TempDir;

const FPS: f64 = 60.0;

fn pirouette(args: &[&str]) -> Output {
    let output = Command::new(env!("CARGO_BIN_EXE_pirouette"))
        .args(args)
        .env(
            "PIROUETTE_USER_DIR",
            std::env::temp_dir().join("pirouette-recording-dance"),
        )
        .output()
        .expect("the binary runs");
    assert!(
        output.status.success(),
        "pirouette {args:?}: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    output
}

fn song(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("songs")
        .join(name)
}

/// The song's audio, rendered by the playback synth into `dir`.
fn render_wav(dir: &Path, name: &str) -> PathBuf {
    let wav = dir.join(name).with_extension("wav");
    pirouette(&[
        "export",
        song(name).to_str().unwrap(),
        "-o",
        wav.to_str().unwrap(),
    ]);
    wav
}

/// A recording's dance, planned: the model, the recording's score and the timeline.
type Planned = (
    pirouette::model::file::Model,
    midi::Score,
    pirouette::choreo::timeline::Timeline,
);

/// The recording's dance (the auto-choreographer, as `export` plans it), analysed and planned
/// once.
fn plan_recording(recording: &Path) -> Planned {
    let model = builtin::load("human").unwrap();
    let song = recording::load_song(recording).unwrap();
    assert!(song.is_recording());
    let timeline = plan::plan(&song.score, &model, Some(recording), None)
        .unwrap()
        .timeline;
    (model, song.score, timeline)
}

/// That dance performed with `interp`: (Beat Alignment Score against `beats_s`, RMS jerk).
fn dance_of(planned: &Planned, interp: Interp, beats_s: &[f64]) -> (f64, f64) {
    let (model, score, timeline) = planned;
    let settings = PerformerSettings {
        interp,
        ..PerformerSettings::default()
    };
    let mut performer = Performer::new(model, timeline, settings).unwrap();
    let r = export::record(&mut performer, FPS, score.end_time_s());
    let n = r.joint_count();
    let bas = metrics::beat_alignment_score(&r.positions, n, FPS, beats_s).unwrap_or(0.0);
    (bas, metrics::rms_jerk(&r.positions, n, FPS))
}

/// A 4/4 groove with drums, a 3/4 waltz and a 6/8 jig, each rendered to audio: the dance of the
/// recording scores BAS ≥ 0.30 against the MIDI's beats, and, its steps taken out (they move the
/// feet alike under both), moves at most half as jerkily as the linear baseline.
#[test]
fn recordings_dance_on_the_midi_beats() {
    let dir = TempDir::new().unwrap();
    let mut failures = Vec::new();
    for name in ["groove_44.mid", "waltz_34.mid", "jig_68.mid"] {
        let wav = render_wav(dir.path(), name);
        let score = midi::load_score(&song(name)).unwrap();
        let planned = plan_recording(&wav);
        let (bas, _) = dance_of(&planned, Interp::Elastic, score.beats_s());
        let mut on_the_spot = planned;
        on_the_spot.2.steps.clear();
        let (_, jerk) = dance_of(&on_the_spot, Interp::Elastic, score.beats_s());
        let (_, linear_jerk) = dance_of(&on_the_spot, Interp::Linear, score.beats_s());
        let ratio = jerk / linear_jerk;
        eprintln!("{name}: BAS {bas:.3}, jerk {jerk:.1} m/s³ = {ratio:.2}× linear");
        if bas < 0.30 || ratio > 0.5 {
            failures.push(format!("{name}: BAS {bas:.3}, jerk {ratio:.2}× linear"));
        }
    }
    assert!(failures.is_empty(), "{failures:?}");
}

/// Eight seconds of near silence: `export` warns, naming the file, and the dancer still moves
/// (a steady grid at the fallback tempo), gently.
#[test]
fn silence_dances_gently_with_a_warning() {
    let dir = TempDir::new().unwrap();
    let wav = dir.path().join("hush.wav");
    let spec = hound::WavSpec {
        channels: 1,
        sample_rate: 44_100,
        bits_per_sample: 16,
        sample_format: hound::SampleFormat::Int,
    };
    let mut writer = hound::WavWriter::create(&wav, spec).unwrap();
    for i in 0..8 * 44_100u32 {
        writer.write_sample(((i % 7) as i16) - 3).unwrap(); // −80 dBFS of hiss
    }
    writer.finalize().unwrap();
    let json = dir.path().join("hush.json");
    let out = pirouette(&[
        "export",
        wav.to_str().unwrap(),
        "-o",
        json.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr
            .lines()
            .any(|l| l.starts_with("warning:") && l.contains("hush.wav")),
        "{stderr}"
    );
    let doc: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let frames = doc["frames"].as_array().expect("frames");
    let hand = |f: &serde_json::Value| {
        let joints = f.as_array().unwrap();
        let p = joints[joints.len() / 2].as_array().unwrap();
        [
            p[0].as_f64().unwrap(),
            p[1].as_f64().unwrap(),
            p[2].as_f64().unwrap(),
        ]
    };
    let first = hand(&frames[0]);
    let furthest = frames
        .iter()
        .map(|f| {
            let p = hand(f);
            ((p[0] - first[0]).powi(2) + (p[1] - first[1]).powi(2) + (p[2] - first[2]).powi(2))
                .sqrt()
        })
        .fold(0.0, f64::max);
    assert!(furthest > 0.02, "the dancer stood still: {furthest} m");
}

/// `render` of a recording: the video's sound is the recording's, from `--start` on. The
/// recording is a 440 Hz tone for 3 s, then 880 Hz; a second filmed from 4 s holds 880 Hz.
#[test]
fn render_muxes_the_recordings_own_sound() {
    if Command::new("ffmpeg").arg("-version").output().is_err() {
        panic!("ffmpeg is on the README's apt line");
    }
    let dir = TempDir::new().unwrap();
    let wav = dir.path().join("tones.wav");
    let spec = hound::WavSpec {
        channels: 2,
        sample_rate: 48_000,
        bits_per_sample: 16,
        sample_format: hound::SampleFormat::Int,
    };
    let mut writer = hound::WavWriter::create(&wav, spec).unwrap();
    for i in 0..6 * 48_000u32 {
        let t = f64::from(i) / 48_000.0;
        let f = if t < 3.0 { 440.0 } else { 880.0 };
        let s = (0.3 * (2.0 * std::f64::consts::PI * f * t).sin() * 32767.0) as i16;
        writer.write_sample(s).unwrap();
        writer.write_sample(s).unwrap();
    }
    writer.finalize().unwrap();
    let mp4 = dir.path().join("tones.mp4");
    pirouette(&[
        "render",
        wav.to_str().unwrap(),
        "--start",
        "4",
        "--duration",
        "1",
        "--size",
        "160x96",
        "--fps",
        "10",
        "--msaa",
        "1",
        "-o",
        mp4.to_str().unwrap(),
    ]);
    let decoded = Command::new("ffmpeg")
        .args([
            "-v",
            "error",
            "-i",
            mp4.to_str().unwrap(),
            "-map",
            "0:a",
            "-ac",
            "1",
        ])
        .args(["-ar", "48000", "-f", "f32le", "-"])
        .output()
        .unwrap();
    assert!(decoded.status.success(), "the video has a sound track");
    let samples: Vec<f32> = decoded
        .stdout
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect();
    assert!(samples.len() > 40_000, "{} samples", samples.len());
    // Zero crossings a second, away from the ends the encoder pads.
    let middle = &samples[4_800..samples.len() - 4_800];
    let crossings = middle
        .windows(2)
        .filter(|w| (w[0] < 0.0) != (w[1] < 0.0))
        .count() as f64;
    let frequency_hz = crossings / 2.0 / (middle.len() as f64 / 48_000.0);
    assert!(
        (frequency_hz - 880.0).abs() < 30.0,
        "the sound at 4 s is {frequency_hz:.0} Hz, not the recording's 880 Hz"
    );
}

/// A recording as the engine's song, on the paced virtual device (48 kHz, as the file; the
/// resampling feeder has its own test in `engine/backing`): silent for its first second, then a
/// tone. What the device plays is silence before
/// 1 s and the tone after it; a seek back into the silence is silent again, and one forward into
/// the tone plays it within 300 ms: the sound follows the song position the engine dances to.
#[test]
fn the_engine_plays_a_recording_where_it_dances() {
    use std::sync::Arc;
    use std::time::{Duration, Instant};

    use pirouette::audio::sequence::Sequence;
    use pirouette::audio::synth::Synth;
    use pirouette::engine::{Engine, EngineCore, EngineSetup, engine_audio};
    use pirouette::midi::keymap::KeyMap;

    let dir = TempDir::new().unwrap();
    let wav = dir.path().join("late_tone.wav");
    let spec = hound::WavSpec {
        channels: 1,
        sample_rate: 48_000,
        bits_per_sample: 16,
        sample_format: hound::SampleFormat::Int,
    };
    let mut writer = hound::WavWriter::create(&wav, spec).unwrap();
    for i in 0..4 * 48_000u32 {
        let t = f64::from(i) / 48_000.0;
        let s = if t < 1.0 {
            0.0
        } else {
            0.5 * (2.0 * std::f64::consts::PI * 330.0 * t).sin()
        };
        writer.write_sample((s * 32767.0) as i16).unwrap();
    }
    writer.finalize().unwrap();

    let sequence = Arc::new(Sequence::recording(
        pirouette::engine::backing::spawn(&wav, 4.0).unwrap(),
    ));
    let (tx_capture, capture) = crossbeam_channel::unbounded();
    let (clock, device, tx) = engine_audio(
        Arc::clone(&sequence),
        Synth::builtin(48_000),
        48_000,
        256,
        3_000_000,
        Some(tx_capture),
    )
    .unwrap();
    let model = Arc::new(builtin::load("human").unwrap());
    let song = recording::load_song(&wav).unwrap();
    let timeline = plan::plan(&song.score, &model, Some(&wav), None)
        .unwrap()
        .timeline;
    let performer =
        Box::new(Performer::new(&model, &timeline, PerformerSettings::default()).unwrap());
    let core = EngineCore::new(
        Arc::clone(&model),
        performer,
        KeyMap::default_for(&model.pool),
    );
    let engine = Engine::start(
        EngineSetup {
            core,
            sequence,
            rate_hz: 1000.0,
        },
        Arc::clone(&clock),
        Some((device, tx)),
    )
    .unwrap();
    engine.play();
    // (epoch, song second, RMS) of every buffer played in an epoch after `after_epoch` (a seek
    // starts a new one), until the song has passed `until_s` in it.
    let listen = |after_epoch: Option<u64>, until_s: f64| {
        let deadline = Instant::now() + Duration::from_secs(30);
        let mut heard = Vec::new();
        loop {
            let buffer = capture
                .recv_timeout(Duration::from_secs(5))
                .expect("the virtual device keeps playing");
            if buffer.playing && after_epoch.is_none_or(|e| buffer.epoch > e) {
                let at_s = buffer.first_frame as f64 / 48_000.0;
                heard.push((buffer.epoch, at_s, buffer.rms));
                if at_s > until_s {
                    return heard;
                }
            }
            assert!(
                Instant::now() < deadline,
                "the song never reached {until_s} s"
            );
        }
    };
    let heard = listen(None, 2.5);
    let silent: Vec<f32> = heard.iter().filter(|h| h.1 < 0.9).map(|h| h.2).collect();
    let tone: Vec<f32> = heard.iter().filter(|h| h.1 > 1.3).map(|h| h.2).collect();
    assert!(
        !silent.is_empty() && silent.iter().all(|&r| r < 0.01),
        "{silent:?}"
    );
    // A 0.5 sine has an RMS of 0.354 over both (equal) channels.
    assert!(
        tone.len() > 10 && tone.iter().all(|&r| (r - 0.354).abs() < 0.05),
        "{tone:?}"
    );
    engine.seek(0.2);
    let epoch = heard.last().unwrap().0;
    let after: Vec<(u64, f64, f32)> = listen(Some(epoch), 0.8)
        .into_iter()
        .filter(|h| h.1 > 0.3)
        .collect();
    assert!(!after.is_empty(), "no buffer after the seek");
    assert!(
        after.iter().all(|h| h.2 < 0.01),
        "the seek back did not silence it: {after:?}"
    );
    // And forward into the tone again: heard within 300 ms of the seek (the feeder refilling).
    let epoch = after.last().unwrap().0;
    engine.seek(2.0);
    let again: Vec<f32> = listen(Some(epoch), 2.7)
        .into_iter()
        .filter(|h| h.1 > 2.3)
        .map(|h| h.2)
        .collect();
    assert!(
        again.len() > 5 && again.iter().all(|&r| (r - 0.354).abs() < 0.05),
        "{again:?}"
    );
    engine.stop();
}
