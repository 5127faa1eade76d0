//! Tests of the playback clock and the wall-clock transport. They run on manual clocks, moved by
//! exact amounts, so a reading off by a frame fails and a stalled machine changes nothing; one
//! test brackets a reading of the monotonic clock between two instants read around it.

use std::time::Duration;

use super::*;

/// 48 000 frames of a manual clock per second, milliseconds as nanoseconds.
const MS: u64 = 1_000_000;

/// A reading interpolates from the last publication at the sample rate, stops a buffer past it
/// (a late callback) and stands still while paused.
#[test]
fn reading_interpolates_between_publications_and_stops_when_paused() {
    let clock = PlaybackClock::new(48_000);
    clock.configure(48_000, 512);
    clock.publish(3, 48_000, 1_000_000_000, true);
    // 2 ms after frame 48000 is heard: 1.002 s.
    let r = clock.read_at(1_002_000_000);
    assert_eq!(r.epoch, 3);
    assert!((r.position_s - 1.002).abs() < 1e-9, "{r:?}");
    // A late callback: the reading stops one buffer (512 frames) ahead.
    let r = clock.read_at(2_000_000_000);
    assert!((r.position_s - (48_000.0 + 512.0) / 48_000.0).abs() < 1e-9);
    clock.publish(3, 48_000, 1_000_000_000, false);
    assert_eq!(clock.read_at(5_000_000_000).position_s, 1.0);
}

/// A manual clock's time moves only by what it is told, and its stamps follow.
#[test]
fn a_manual_clock_moves_only_when_told() {
    let clock = PlaybackClock::manual(48_000);
    assert_eq!((clock.now_ns(), clock.now_s()), (0, 0.0));
    clock.advance(25 * MS);
    clock.advance(5 * MS);
    assert_eq!(clock.now_ns(), 30 * MS);
    assert!((clock.now_s() - 0.030).abs() < 1e-12);
    clock.publish(0, 0, clock.now_ns(), true);
    clock.advance(MS);
    assert!((clock.read().position_s - 0.001).abs() < 1e-12);
}

/// The transport seeks, runs exactly as far as time goes while playing (20 ms: 2.52 s, where a
/// clock 25 ms off would read 2.545 s) and stands still while paused.
#[test]
fn wall_transport_seeks_and_pauses() {
    let clock = PlaybackClock::manual(48_000);
    let mut t = WallTransport::new(&clock);
    assert_eq!(clock.read().position_s, 0.0);
    clock.advance(300 * MS);
    t.seek(&clock, 2.5, 7);
    let r = clock.read();
    assert_eq!((r.epoch, r.position_s, r.playing), (7, 2.5, false));
    t.set_playing(&clock, true);
    clock.advance(20 * MS);
    let r = clock.read();
    assert!((r.position_s - 2.52).abs() < 1e-9, "{r:?}");
    assert!(r.playing);
    t.set_playing(&clock, false);
    let a = clock.read().position_s;
    assert!((a - 2.52).abs() < 1e-9, "paused where it was: {a}");
    clock.advance(5 * MS);
    assert_eq!(clock.read().position_s, a);
    // Playing again goes on from there.
    t.set_playing(&clock, true);
    clock.advance(10 * MS);
    assert!((clock.read().position_s - 2.53).abs() < 1e-9);
}

/// An armed loop wraps at its end, carrying the time run past the end into the start; unarmed it
/// holds at the end however long it is left; armed while holding, it wraps to the start exactly.
#[test]
fn wall_transport_wraps_a_loop_when_armed_and_holds_when_not() {
    let clock = PlaybackClock::manual(48_000);
    let mut t = WallTransport::new(&clock);
    t.seek(&clock, 1.0, 1);
    t.set_loop_end(&clock, Some(1.05));
    t.arm_wrap(Some((1.0, 2)));
    t.set_playing(&clock, true);
    clock.advance(70 * MS);
    // Before the poll the reading stops at the loop end.
    assert!((clock.read().position_s - 1.05).abs() < 1e-9);
    t.poll(&clock);
    let r = clock.read();
    assert_eq!(r.epoch, 2);
    // 70 ms from 1.0 s is 20 ms past the end: 1.02 s, carried into the start.
    assert!((r.position_s - 1.02).abs() < 1e-9, "{r:?}");
    // Not armed again: holds at the end, however long it is left.
    clock.advance(60 * MS);
    t.poll(&clock);
    clock.advance(20 * MS);
    t.poll(&clock);
    let r = clock.read();
    assert_eq!(r.epoch, 2);
    assert!((r.position_s - 1.05).abs() < 1e-9, "held: {r:?}");
    // Armed while holding: wraps to exactly the start, and runs on from it.
    t.arm_wrap(Some((1.0, 3)));
    t.poll(&clock);
    let r = clock.read();
    assert_eq!((r.epoch, r.position_s), (3, 1.0));
    clock.advance(4 * MS);
    assert!((clock.read().position_s - 1.004).abs() < 1e-9);
}

/// On the monotonic clock the transport runs with real time: a reading taken between two
/// instants lies between the positions those instants give (each bracket under 2 ms wide, so a
/// clock 25 ms off fails; a stall of the machine only widens a bracket, which is then taken
/// again).
#[test]
fn the_monotonic_transport_keeps_real_time() {
    let elapsed_s = |clock: &PlaybackClock| clock.origin().elapsed().as_secs_f64();
    for _ in 0..100 {
        let clock = PlaybackClock::new(48_000);
        let mut t = WallTransport::new(&clock);
        t.seek(&clock, 2.5, 7);
        let before_s = elapsed_s(&clock);
        t.set_playing(&clock, true);
        let after_s = elapsed_s(&clock);
        if after_s - before_s > 1e-3 {
            continue;
        }
        std::thread::sleep(Duration::from_millis(20));
        for _ in 0..100 {
            let t0_s = elapsed_s(&clock);
            let position_s = clock.read().position_s;
            let t1_s = elapsed_s(&clock);
            if t1_s - t0_s > 1e-3 {
                continue;
            }
            let (lo, hi) = (2.5 + (t0_s - after_s), 2.5 + (t1_s - before_s));
            let frame_s = 1.0 / 48_000.0;
            assert!(
                (lo - frame_s..=hi + frame_s).contains(&position_s),
                "read {position_s} s between {lo} s and {hi} s"
            );
            assert!(position_s >= 2.52 - 1e-9, "20 ms after play: {position_s}");
            return;
        }
    }
    panic!("no reading was bracketed within 2 ms in 100 tries");
}
