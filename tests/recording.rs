//! Recordings end to end: every format Pirouette reads decodes to what ffmpeg decodes from the
//! same file; bad audio ends in one line naming the file (a cut-short file in a warning and an
//! analysis of what is there); silence warns; and on madmom's own annotated recordings (by path
//! from the shared folder beside the repository, never copied: they are CC BY-NC-SA) the beats
//! and onsets are where people marked them.
//!
//! Touch this when a format or a message changes. The fixtures are made here: a signal written
//! with hound, encoded by ffmpeg (which the README's apt line installs) in a temporary folder.
//! The beat accuracy on rendered MIDI, scored with mir_eval, is `tests/recordings/accuracy.py`.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

use pirouette::recording::{self, LoadRecordingError, decode};
use tempfile::TempDir;

const RATE_HZ: u32 = 44_100;

/// `shared/` beside the repository (or beside a folder above it, for a git worktree).
fn shared_dir() -> PathBuf {
    if let Some(dir) = std::env::var_os("PIROUETTE_SHARED") {
        return PathBuf::from(dir);
    }
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .skip(1)
        .map(|a| a.join("shared"))
        .find(|s| s.join("audio/peer-madmom").is_dir())
        .expect("the shared folder (shared/audio/peer-madmom) beside the repository")
}

/// Three seconds of stereo music-like signal: a chord a second, a click every half second, and a
/// different tone on each channel.
fn test_signal() -> Vec<f32> {
    let n = 3 * RATE_HZ as usize;
    let mut out = Vec::with_capacity(2 * n);
    for i in 0..n {
        let t = i as f64 / f64::from(RATE_HZ);
        let since_beat = t % 0.5;
        let click = (-(since_beat / 0.01)).exp() * (2.0 * std::f64::consts::PI * 3000.0 * t).sin();
        let root = [220.0, 261.63, 196.0][(t as usize).min(2)];
        let chord: f64 = [1.0, 1.25, 1.5]
            .iter()
            .map(|r| (2.0 * std::f64::consts::PI * root * r * t).sin())
            .sum::<f64>()
            * (-(t % 1.0) / 0.6).exp();
        let left =
            0.2 * chord + 0.3 * click + 0.05 * (2.0 * std::f64::consts::PI * 440.0 * t).sin();
        let right =
            0.2 * chord + 0.2 * click + 0.05 * (2.0 * std::f64::consts::PI * 660.0 * t).sin();
        out.push(left as f32);
        out.push(right as f32);
    }
    out
}

fn write_wav(path: &Path, samples: &[f32], channels: u16, rate_hz: u32) {
    let spec = hound::WavSpec {
        channels,
        sample_rate: rate_hz,
        bits_per_sample: 16,
        sample_format: hound::SampleFormat::Int,
    };
    let mut writer = hound::WavWriter::create(path, spec).unwrap();
    for &s in samples {
        writer
            .write_sample((s * 32767.0).round().clamp(-32768.0, 32767.0) as i16)
            .unwrap();
    }
    writer.finalize().unwrap();
}

fn ffmpeg(args: &[&str]) -> Output {
    let output = Command::new("ffmpeg")
        .args(["-v", "error", "-nostdin", "-y"])
        .args(args)
        .output()
        .expect("ffmpeg runs (it is on the README's apt line)");
    assert!(
        output.status.success(),
        "ffmpeg {args:?}: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    output
}

/// ffmpeg's decode of `path`: interleaved f32 at the file's own rate and channel count.
fn ffmpeg_decode(path: &Path) -> Vec<f32> {
    let output = ffmpeg(&["-i", path.to_str().unwrap(), "-f", "f32le", "-"]);
    output
        .stdout
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect()
}

/// Signal-to-difference ratio in dB of `ours` against `theirs`, over the frames both hold.
fn agreement_db(ours: &[f32], theirs: &[f32]) -> f64 {
    let n = ours.len().min(theirs.len());
    let signal: f64 = theirs[..n].iter().map(|&x| f64::from(x).powi(2)).sum();
    let error: f64 = ours[..n]
        .iter()
        .zip(&theirs[..n])
        .map(|(&a, &b)| f64::from(a - b).powi(2))
        .sum();
    10.0 * (signal / error.max(1e-30)).log10()
}

/// Every format decodes to ffmpeg's samples: lossless ones exactly (to f32 rounding), lossy ones
/// within 60 dB, with the same rate, channels and length (to a codec frame).
#[test]
fn every_format_decodes_like_ffmpeg() {
    let dir = TempDir::new().unwrap();
    let source = dir.path().join("source.wav");
    write_wav(&source, &test_signal(), 2, RATE_HZ);
    let src = source.to_str().unwrap();
    let cases: [(&str, &[&str], bool); 7] = [
        ("pcm16.wav", &[], true),
        ("float48k.wav", &["-c:a", "pcm_f32le", "-ar", "48000"], true),
        (
            "mono24bit.wav",
            &["-c:a", "pcm_s24le", "-ac", "1", "-ar", "22050"],
            true,
        ),
        ("lossless.flac", &["-c:a", "flac"], true),
        ("vorbis.ogg", &["-c:a", "libvorbis", "-q:a", "5"], false),
        ("lame.mp3", &["-c:a", "libmp3lame", "-b:a", "192k"], false),
        (
            "mono.mp3",
            &["-c:a", "libmp3lame", "-ac", "1", "-ar", "32000"],
            false,
        ),
    ];
    for (name, codec, lossless) in cases {
        let path = dir.path().join(name);
        let mut args = vec!["-i", src];
        args.extend_from_slice(codec);
        args.push(path.to_str().unwrap());
        ffmpeg(&args);
        let (info, ours, warnings) = decode::decode_all(&path).unwrap();
        assert!(warnings.is_empty(), "{name}: {warnings:?}");
        let theirs = ffmpeg_decode(&path);
        let frames = |samples: &[f32]| samples.len() / info.channels;
        let expected_channels = if name.starts_with("mono") { 1 } else { 2 };
        assert_eq!(info.channels, expected_channels, "{name}");
        let slack = if lossless { 0 } else { 1152 };
        assert!(
            frames(&ours).abs_diff(frames(&theirs)) <= slack,
            "{name}: {} frames, ffmpeg {}",
            frames(&ours),
            frames(&theirs)
        );
        let db = agreement_db(&ours, &theirs);
        let needed = if lossless { 120.0 } else { 60.0 };
        assert!(db >= needed, "{name}: agrees with ffmpeg to {db:.1} dB");
        let seconds = frames(&ours) as f64 / f64::from(info.sample_rate_hz);
        assert!((seconds - 3.0).abs() < 0.05, "{name}: {seconds} s");
    }
}

/// Runs `pirouette analyze --json` on `path`.
fn analyze(path: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pirouette"))
        .args(["analyze", "--json"])
        .arg(path)
        .stdin(Stdio::null())
        .output()
        .expect("the binary starts")
}

fn stderr_lines(output: &Output) -> Vec<String> {
    String::from_utf8_lossy(&output.stderr)
        .lines()
        .map(str::to_owned)
        .collect()
}

/// Missing, empty, foreign, cut-in-the-header and unsupported audio each end in one `error:`
/// line that names the file, with exit status 1 — never a panic.
#[test]
fn bad_audio_is_one_line_naming_the_file() {
    let dir = TempDir::new().unwrap();
    let d = dir.path();
    let good = d.join("good.wav");
    write_wav(&good, &test_signal(), 2, RATE_HZ);
    let good_bytes = std::fs::read(&good).unwrap();
    let mut cases: Vec<(PathBuf, &str)> = Vec::new();
    let mut add = |name: &str, bytes: &[u8], expect: &'static str| {
        let path = d.join(name);
        std::fs::write(&path, bytes).unwrap();
        cases.push((path, expect));
    };
    add("empty.wav", b"", "");
    add("text.mp3", b"this is not audio, just some text\n", "");
    add("header_cut.wav", &good_bytes[..20], "");
    add("no_samples.wav", &good_bytes[..44], "");
    add(
        "midi_renamed.flac",
        &std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join("songs/waltz_34.mid")).unwrap(),
        "unsupported",
    );
    let mut noise = 0x1234_5678u32;
    let random: Vec<u8> = (0..50_000)
        .map(|_| {
            noise ^= noise << 13;
            noise ^= noise >> 17;
            noise ^= noise << 5;
            (noise >> 24) as u8
        })
        .collect();
    add("random.ogg", &random, "");
    add("random.flac", &random, "");
    cases.push((d.join("missing.wav"), "cannot read"));
    let opus = d.join("opus.ogg");
    ffmpeg(&[
        "-i",
        good.to_str().unwrap(),
        "-c:a",
        "libopus",
        opus.to_str().unwrap(),
    ]);
    cases.push((opus, "opus"));
    for (path, expect) in cases {
        let output = analyze(&path);
        let lines = stderr_lines(&output);
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        assert_eq!(output.status.code(), Some(1), "{name}: {lines:?}");
        assert_eq!(lines.len(), 1, "{name}: {lines:?}");
        assert!(lines[0].starts_with("error: "), "{name}: {lines:?}");
        assert!(
            lines[0].contains(path.to_str().unwrap()),
            "{name}: {lines:?}"
        );
        assert!(
            lines[0].contains(expect),
            "{name}: {lines:?} should say {expect:?}"
        );
    }
    // The same through the library: the error names the file too.
    let err = recording::analyze_file(&d.join("empty.wav")).unwrap_err();
    assert!(err.to_string().contains("empty.wav"), "{err}");
    assert!(matches!(
        recording::analyze_file(&d.join("missing.wav")),
        Err(LoadRecordingError::Read { .. })
    ));
}

/// Random bytes in an MP3 (which a decoder may take for frames) never panic or hang: one line,
/// an error or a warning-free analysis.
#[test]
fn random_bytes_as_mp3_do_not_panic() {
    let dir = TempDir::new().unwrap();
    let path = dir.path().join("random.mp3");
    let bytes: Vec<u8> = (0..200_000u32)
        .map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8)
        .collect();
    std::fs::write(&path, bytes).unwrap();
    let output = analyze(&path);
    let code = output.status.code();
    assert!(code == Some(0) || code == Some(1), "{:?}", output.status);
    if code == Some(1) {
        let lines = stderr_lines(&output);
        assert_eq!(lines.len(), 1, "{lines:?}");
        assert!(lines[0].contains("random.mp3"), "{lines:?}");
    }
}

/// A WAV cut short inside its samples is analysed up to the cut, with one warning naming the file.
#[test]
fn cut_short_audio_is_read_with_a_warning() {
    let dir = TempDir::new().unwrap();
    let good = dir.path().join("good.wav");
    write_wav(&good, &test_signal(), 2, RATE_HZ);
    let bytes = std::fs::read(&good).unwrap();
    let cut = dir.path().join("cut.wav");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let output = analyze(&cut);
    assert_eq!(output.status.code(), Some(0), "{:?}", stderr_lines(&output));
    let lines = stderr_lines(&output);
    assert_eq!(lines.len(), 1, "{lines:?}");
    assert!(lines[0].starts_with("warning: "), "{lines:?}");
    assert!(
        lines[0].contains("cut.wav") && lines[0].contains("truncated"),
        "{lines:?}"
    );
    let json: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    let duration = json["duration_s"].as_f64().unwrap();
    assert!((duration - 1.5).abs() < 0.05, "{duration}");
}

/// Silence: exit status 0, no beats, and one warning line that names the file.
#[test]
fn silence_warns() {
    let dir = TempDir::new().unwrap();
    let path = dir.path().join("silence.wav");
    write_wav(&path, &vec![0.0; 2 * 5 * RATE_HZ as usize], 2, RATE_HZ);
    let output = analyze(&path);
    assert_eq!(output.status.code(), Some(0));
    let lines = stderr_lines(&output);
    assert_eq!(lines.len(), 1, "{lines:?}");
    assert!(
        lines[0].contains("silence.wav") && lines[0].contains("silent"),
        "{lines:?}"
    );
    let json: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(json["beats_s"].as_array().unwrap().len(), 0);
    assert!((json["duration_s"].as_f64().unwrap() - 5.0).abs() < 0.01);
}

/// mir_eval's F-measure: estimates matched one to one to references within `window_s` (greedily,
/// nearest first, which equals mir_eval's maximum matching when the events are further apart than
/// twice the window, as annotated beats and onsets here are).
fn f_measure(reference: &[f64], estimate: &[f64], window_s: f64) -> f64 {
    if reference.is_empty() || estimate.is_empty() {
        return 0.0;
    }
    let mut used = vec![false; estimate.len()];
    let mut hits = 0;
    for &r in reference {
        let best = estimate
            .iter()
            .enumerate()
            .filter(|&(i, &e)| !used[i] && (e - r).abs() <= window_s)
            .min_by(|a, b| (a.1 - r).abs().total_cmp(&(b.1 - r).abs()));
        if let Some((i, _)) = best {
            used[i] = true;
            hits += 1;
        }
    }
    let precision = hits as f64 / estimate.len() as f64;
    let recall = hits as f64 / reference.len() as f64;
    if hits == 0 {
        0.0
    } else {
        2.0 * precision * recall / (precision + recall)
    }
}

/// The first column of a whitespace-separated annotation file.
fn first_column(path: &Path) -> Vec<f64> {
    std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .lines()
        .filter_map(|l| l.split_whitespace().next()?.parse().ok())
        .collect()
}

/// madmom's `sample.wav`: every annotated beat found (F = 1 at 70 ms) and onsets F ≥ 0.9 (50 ms).
#[test]
fn madmom_sample_beats_and_onsets() {
    let dir = shared_dir().join("audio/peer-madmom");
    let analysis = recording::analyze_file(&dir.join("sample.wav")).unwrap();
    let beats = first_column(&dir.join("sample.beats"));
    let onsets = first_column(&dir.join("sample.onsets"));
    let beat_f = f_measure(&beats, &analysis.beats_s, 0.07);
    assert_eq!(
        beat_f, 1.0,
        "beats {:?} against {beats:?}",
        analysis.beats_s
    );
    let onset_f = f_measure(&onsets, &analysis.onsets_s(), 0.05);
    assert!(onset_f >= 0.9, "onset F {onset_f:.3}");
}

/// Onsets within `delta_s` of the previous (running mean) merged, as madmom's onset evaluation
/// combines annotations (30 ms).
fn combine_events(times: &[f64], delta_s: f64) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::new();
    for &t in times {
        match out.last_mut() {
            Some(last) if t - *last <= delta_s => *last = 0.5 * (*last + t),
            _ => out.push(t),
        }
    }
    out
}

/// madmom's `stereo_sample.flac`: onsets F ≥ 0.9 against the notes it was played from (notes
/// within 30 ms combined, as madmom's evaluation does: a rolled chord spreads four over 51 ms).
#[test]
fn madmom_stereo_sample_onsets() {
    let dir = shared_dir().join("audio/peer-madmom");
    let analysis = recording::analyze_file(&dir.join("stereo_sample.flac")).unwrap();
    assert_eq!(analysis.channels, 2);
    let mut times = first_column(&dir.join("stereo_sample.notes"));
    times.sort_by(f64::total_cmp);
    let notes = combine_events(&times, 0.03);
    let onset_f = f_measure(&notes, &analysis.onsets_s(), 0.05);
    assert!(
        onset_f >= 0.9,
        "onset F {onset_f:.3}: {:?} against {notes:?}",
        analysis.onsets_s()
    );
}
