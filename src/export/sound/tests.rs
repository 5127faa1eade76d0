//! Unit tests of the song's WAV: the normalising gain's rules, and the two ways of writing a
//! long song (samples held, or rendered again) giving the same file.

use super::*;
use crate::audio::sequence::TimedMessage;

/// A few notes on the built-in synth, `length_s` long.
fn tune(length_s: f64) -> Arc<Sequence> {
    let mut messages = Vec::new();
    for (i, key) in [60u8, 64, 67, 72].into_iter().enumerate() {
        let on_s = 0.1 + 0.4 * i as f64;
        messages.push(TimedMessage {
            time_s: on_s,
            status: 0x90,
            data1: key,
            data2: 40 + 20 * i as u8,
        });
        messages.push(TimedMessage {
            time_s: on_s + 0.3,
            status: 0x80,
            data1: key,
            data2: 0,
        });
    }
    Arc::new(Sequence::from_messages(messages, length_s))
}

/// The gain reaches the loudness target unless the peak ceiling comes first, and leaves
/// silence alone.
#[test]
fn gain_meets_the_target_or_the_ceiling() {
    let quiet = Loudness {
        integrated_lufs: -30.0,
        true_peak_dbtp: -20.0,
    };
    assert_eq!(normalising_gain_db(quiet), 14.0);
    let peaky = Loudness {
        integrated_lufs: -30.0,
        true_peak_dbtp: -6.0,
    };
    assert_eq!(normalising_gain_db(peaky), 5.0, "held at the ceiling");
    let loud = Loudness {
        integrated_lufs: -10.0,
        true_peak_dbtp: -0.5,
    };
    assert_eq!(normalising_gain_db(loud), -6.0);
    let silent = Loudness {
        integrated_lufs: f64::NEG_INFINITY,
        true_peak_dbtp: f64::NEG_INFINITY,
    };
    assert_eq!(normalising_gain_db(silent), 0.0);
}

/// A song too long to hold between the passes is rendered again, and the file is the same as
/// when the samples are held; the report's written loudness is the target.
#[test]
fn rendering_twice_writes_what_holding_writes() {
    let dir = std::env::temp_dir().join(format!("pirouette-sound-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let synths = SynthSource::builtin(22_050);
    let song = tune(2.5);
    let (held, again) = (dir.join("held.wav"), dir.join("again.wav"));
    let a = write_wav_holding(&held, &synths, &song, 0.2, 2.4, usize::MAX).unwrap();
    let b = write_wav_holding(&again, &synths, &song, 0.2, 2.4, 0).unwrap();
    assert_eq!(a, b);
    assert_eq!(a.frames, 48_510);
    assert_eq!(
        std::fs::read(&held).unwrap(),
        std::fs::read(&again).unwrap()
    );
    let written = a.written();
    assert!(
        (written.integrated_lufs - TARGET_LUFS).abs() < 1e-9
            || (written.true_peak_dbtp - CEILING_DBTP).abs() < 1e-9,
        "{a:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
