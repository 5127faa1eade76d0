//! Tests of the song player: notes at their time, seeks, and the sample-exact loop, rendered
//! offline with the built-in synth.

use super::*;
use crate::audio::sequence::TimedMessage;

fn beep_sequence() -> Arc<Sequence> {
    // A4 from 0.5 s to 1.0 s.
    Arc::new(Sequence::from_messages(
        vec![
            TimedMessage {
                time_s: 0.5,
                status: 0x90,
                data1: 69,
                data2: 100,
            },
            TimedMessage {
                time_s: 1.0,
                status: 0x80,
                data1: 69,
                data2: 0,
            },
        ],
        1.0,
    ))
}

fn rms(x: &[f32]) -> f32 {
    (x.iter().map(|s| s * s).sum::<f32>() / x.len() as f32).sqrt()
}

/// A note sounds from its time, a seek back silences it, and a paused player does not advance.
#[test]
fn notes_sound_at_their_time_and_seek_restarts_there() {
    let mut p = Player::new(Synth::builtin(48_000), beep_sequence(), 48_000);
    p.set_playing(true);
    let mut out = vec![0.0; 2 * 24_000];
    p.render_interleaved(&mut out, 2); // 0 … 0.5 s: silence
    assert!(rms(&out) < 1e-6);
    p.render_interleaved(&mut out, 2); // 0.5 … 1.0 s: the note
    assert!(rms(&out) > 0.01);
    p.seek(0.25, 1);
    assert_eq!(p.position_frames(), 12_000);
    let mut short = vec![0.0; 2 * 4_800];
    p.render_interleaved(&mut short, 2); // 0.25 … 0.35 s: silence again
    assert!(rms(&short) < 1e-6, "a seek back stops the sounding note");
    p.set_playing(false);
    let before = p.position_frames();
    p.render_interleaved(&mut short, 2);
    assert_eq!(
        p.position_frames(),
        before,
        "paused: the song does not advance"
    );
}

/// First frame of `out` (stereo) louder than a whisper.
fn onset(out: &[f32]) -> Option<usize> {
    out.chunks(2).position(|f| f[0].abs() > 1e-4)
}

/// An armed loop wraps with no frame lost or doubled and the note in every pass; unarmed, it
/// holds at its end.
#[test]
fn a_loop_wraps_sample_exactly_when_armed_and_holds_at_its_end_when_not() {
    // Loop [0.4, 0.6) s around the note's start at 0.5 s; buffers of 1000 frames, which do
    // not divide the loop's 9600.
    let mut p = Player::new(Synth::builtin(48_000), beep_sequence(), 48_000);
    p.seek(0.4, 1);
    p.set_loop_end(Some(0.6));
    p.arm_wrap(Some((0.4, 2)));
    p.set_playing(true);
    let mut song = Vec::new();
    let mut buf = vec![0.0; 2 * 1000];
    let mut epoch = 2;
    for _ in 0..29 {
        p.render_interleaved(&mut buf, 2);
        song.extend_from_slice(&buf);
        if p.epoch() == epoch {
            // Wrapped: the engine arms the next pass.
            epoch += 1;
            p.arm_wrap(Some((0.4, epoch)));
        }
    }
    // 29 000 frames from 0.4 s: three whole passes of 9600 and 200 frames into the fourth,
    // with no frame lost or doubled at the wraps.
    assert_eq!(p.position_frames(), 19_200 + 29_000 - 3 * 9_600);
    assert_eq!(p.epoch(), 4, "three wraps, each with its armed epoch");
    // The note starts at 0.5 s, 4800 frames into the pass (to the 64-frame block)…
    let at = onset(&song[..2 * 9_600]).expect("the note");
    assert!((4_800 - 64..=4_800).contains(&at), "onset at {at}");
    let window = |from: usize, to: usize| rms(&song[2 * from..2 * to]);
    for pass in 1..3 {
        let start = pass * 9_600;
        // …and comes again in every pass.
        assert!(
            window(start + 4_800, start + 5_760) > 2.0 * window(start + 3_840, start + 4_736),
            "pass {pass}: no note at 0.5 s"
        );
        // Released at the wrap: the tail that rings into the pass decays (a held note would
        // sound on as it does within a pass).
        let (first, later) = (
            window(start, start + 960),
            window(start + 3_840, start + 4_736),
        );
        assert!(later < 0.7 * first, "pass {pass}: {first} then {later}");
    }

    // Not armed: the song reaches the end and holds there.
    p.arm_wrap(None);
    for _ in 0..12 {
        p.render_interleaved(&mut buf, 2);
    }
    assert_eq!(p.position_frames(), 28_800, "held at the loop end");
    assert_eq!(p.epoch(), 4);
    let clock = PlaybackClock::new(48_000);
    p.publish(&clock, 1_000_000_000);
    assert_eq!(
        clock.read_at(2_000_000_000).position_s,
        0.6,
        "the clock goes no further than the loop end"
    );
    // Armed late: it wraps at once.
    p.arm_wrap(Some((0.4, 9)));
    p.render_interleaved(&mut buf, 2);
    assert_eq!(p.position_frames(), 19_200 + 1_000);
    assert_eq!(p.epoch(), 9);
    // No loop: the song plays through.
    p.set_loop_end(None);
    for _ in 0..12 {
        p.render_interleaved(&mut buf, 2);
    }
    assert_eq!(p.position_frames(), 19_200 + 13_000);
}
