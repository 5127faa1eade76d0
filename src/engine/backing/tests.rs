//! Tests of the recording feeder: a player mixing the ring hears the file, at the output rate,
//! from wherever it jumps.

use std::path::Path;
use std::time::{Duration, Instant};

use super::*;

/// A 2 s stereo WAV at 44.1 kHz whose left channel is a 441 Hz sine, its right silence.
fn write_tone(path: &Path) {
    let spec = hound::WavSpec {
        channels: 2,
        sample_rate: 44_100,
        bits_per_sample: 16,
        sample_format: hound::SampleFormat::Int,
    };
    let mut w = hound::WavWriter::create(path, spec).unwrap();
    for i in 0..2 * 44_100 {
        let t = f64::from(i) / 44_100.0;
        w.write_sample((0.5 * (2.0 * std::f64::consts::PI * 441.0 * t).sin() * 32767.0) as i16)
            .unwrap();
        w.write_sample(0i16).unwrap();
    }
    w.finalize().unwrap();
}

/// Mixes `frames` from `frame` at `rate_hz`, waiting (generously) for the feeder to get there.
fn hear(ring: &Backing, frame: u64, rate_hz: u32, frames: usize) -> (Vec<f32>, Vec<f32>) {
    ring.ask_jump(frame, rate_hz);
    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        let before = ring.underruns();
        let (mut l, mut r) = (vec![0.0; frames], vec![0.0; frames]);
        ring.mix(frame, rate_hz, &mut l, &mut r);
        if ring.underruns() == before {
            return (l, r);
        }
        assert!(
            Instant::now() < deadline,
            "the feeder never filled the ring"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Resampled to 48 kHz and heard from 1 s on: the left channel is the 441 Hz tone (its zero
/// crossings), the right silent; the feeder ends once the ring is let go.
#[test]
fn the_feeder_plays_the_file_resampled_from_a_jump() {
    let dir = tempfile::tempdir().unwrap();
    let wav = dir.path().join("tone.wav");
    write_tone(&wav);
    let ring = spawn(&wav, 2.0).unwrap();
    let (l, r) = hear(&ring, 48_000, 48_000, 9_600);
    let crossings = l
        .windows(2)
        .filter(|w| (w[0] < 0.0) != (w[1] < 0.0))
        .count();
    let frequency_hz = crossings as f64 / 2.0 / 0.2;
    assert!((frequency_hz - 441.0).abs() < 10.0, "{frequency_hz} Hz");
    let peak = l.iter().fold(0.0f32, |m, s| m.max(s.abs()));
    assert!((peak - 0.5).abs() < 0.05, "peak {peak}");
    assert!(r.iter().all(|s| s.abs() < 1e-3));
    // At the file's own rate, no resampler: the samples themselves.
    let (l, _) = hear(&ring, 44_100, 44_100, 441);
    let expected = (0.5 * 32767.0f64 * (2.0 * std::f64::consts::PI * 441.0).sin()) as i16;
    assert!(
        (l[0] - f32::from(expected) / 32768.0).abs() < 1e-3,
        "{}",
        l[0]
    );
    let weak = Arc::downgrade(&ring);
    drop(ring);
    let deadline = Instant::now() + Duration::from_secs(10);
    while weak.strong_count() > 0 {
        assert!(Instant::now() < deadline, "the feeder outlived its song");
        std::thread::sleep(Duration::from_millis(5));
    }
}
