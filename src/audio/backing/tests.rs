//! Unit tests of the recording ring: what is pushed is what is mixed, at the song frame it
//! belongs to; a jump is asked where the ring is not; silence where the feeder is behind.

use super::*;

fn ramp(start: u64, n: usize) -> Vec<f32> {
    (0..n)
        .flat_map(|i| {
            let v = (start + i as u64) as f32;
            [v, -v]
        })
        .collect()
}

/// Frames pushed from a restart come out at their song frames, added to what was there.
#[test]
fn pushed_frames_mix_at_their_song_frames() {
    let ring = Backing::new(Path::new("x.wav"), 10.0);
    ring.ask_jump(1000, 48_000);
    assert_eq!(ring.request().start_frame, 1000);
    ring.restart_at(1000, 48_000);
    ring.push(&ramp(1000, 500));
    let (mut l, mut r) = (vec![1.0; 64], vec![0.0; 64]);
    ring.mix(1100, 48_000, &mut l, &mut r);
    for i in 0..64 {
        assert_eq!(l[i], 1.0 + (1100 + i) as f32);
        assert_eq!(r[i], -((1100 + i) as f32));
    }
    assert_eq!(ring.underruns(), 0);
}

/// Reading past what was fed is silence and one underrun; reading far elsewhere asks a jump.
#[test]
fn behind_is_silence_and_elsewhere_asks_a_jump() {
    let ring = Backing::new(Path::new("x.wav"), 100.0);
    ring.ask_jump(0, 48_000);
    ring.restart_at(0, 48_000);
    ring.push(&ramp(0, 100));
    let (mut l, mut r) = (vec![0.0; 64], vec![0.0; 64]);
    ring.mix(80, 48_000, &mut l, &mut r);
    assert_eq!(l[19], 99.0);
    assert_eq!(l[20], 0.0, "not fed yet");
    assert_eq!(ring.underruns(), 1);
    let asked = ring.request().jumps;
    ring.mix(1_000_000, 48_000, &mut l, &mut r);
    let request = ring.request();
    assert_eq!(request.jumps, asked + 1);
    assert_eq!(request.start_frame, 1_000_000);
}

/// The feeder never overwrites frames the player has not read: room shrinks as it fills.
#[test]
fn room_keeps_the_unread_frames() {
    let ring = Backing::new(Path::new("x.wav"), 100.0);
    ring.ask_jump(0, 44_100);
    ring.restart_at(0, 44_100);
    assert_eq!(ring.room(), RING_FRAMES - 1);
    ring.push(&ramp(0, RING_FRAMES));
    assert_eq!(ring.room(), 0);
    let (mut l, mut r) = (vec![0.0; 1000], vec![0.0; 1000]);
    ring.mix(0, 44_100, &mut l, &mut r);
    assert_eq!(ring.room(), 1000);
    assert_eq!(l[999], 999.0);
}

/// A player at another rate than the ring's hears nothing and asks for a refill at its rate.
#[test]
fn a_new_rate_asks_a_refill() {
    let ring = Backing::new(Path::new("x.wav"), 100.0);
    ring.ask_jump(0, 44_100);
    ring.restart_at(0, 44_100);
    ring.push(&ramp(0, 1000));
    let (mut l, mut r) = (vec![0.0; 64], vec![0.0; 64]);
    ring.mix(0, 48_000, &mut l, &mut r);
    assert!(l.iter().all(|&s| s == 0.0));
    assert_eq!(ring.request().rate_hz, 48_000);
}
