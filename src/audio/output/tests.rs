//! Unit tests of the output's fallback logic: what a stream error does to the playback clock.

use super::*;

/// A clock as a device's callback leaves it: 50 ms of run-ahead, second 1 of the song heard at
/// monotonic second 1, playing.
fn clock_after_last_buffer() -> PlaybackClock {
    let clock = PlaybackClock::new(48_000);
    clock.configure(48_000, 48_000 / 20);
    clock.publish(0, 48_000, 1_000_000_000, true);
    clock
}

/// A vanished device sets the clock free: two seconds after the last buffer the song is two
/// seconds further on, where without the fallback it would have stalled 50 ms past that buffer.
#[test]
fn a_lost_device_lets_the_dance_run_on_the_monotonic_clock() {
    for kind in [
        cpal::ErrorKind::DeviceNotAvailable,
        cpal::ErrorKind::HostUnavailable,
        cpal::ErrorKind::StreamInvalidated,
    ] {
        let clock = clock_after_last_buffer();
        assert!((clock.read_at(3_000_000_000).position_s - 1.05).abs() < 1e-9);
        assert!(on_stream_error(&clock, 48_000, kind).is_some(), "{kind:?}");
        let reading = clock.read_at(3_000_000_000);
        assert!(
            (reading.position_s - 3.0).abs() < 1e-9,
            "{kind:?}: {reading:?}"
        );
        assert!(reading.playing);
    }
}

/// An xrun (the device still calls back) is reported but keeps the stall guard, so the dance
/// never runs ahead of the sound; a reroute the stream followed is not even reported.
#[test]
fn hiccups_keep_the_stall_guard() {
    let clock = clock_after_last_buffer();
    assert_eq!(
        on_stream_error(&clock, 48_000, cpal::ErrorKind::Xrun),
        Some("playing on")
    );
    assert!((clock.read_at(3_000_000_000).position_s - 1.05).abs() < 1e-9);
    assert_eq!(
        on_stream_error(&clock, 48_000, cpal::ErrorKind::DeviceChanged),
        None
    );
    assert!((clock.read_at(3_000_000_000).position_s - 1.05).abs() < 1e-9);
}

/// The stream errors that mean the device is gone are told from those a device recovers from.
#[test]
fn a_gone_device_is_told_from_a_hiccup() {
    use cpal::ErrorKind as K;
    assert!(device_gone(K::DeviceNotAvailable));
    assert!(device_gone(K::HostUnavailable));
    assert!(device_gone(K::StreamInvalidated));
    assert!(!device_gone(K::DeviceChanged));
    assert!(!device_gone(K::Xrun));
    assert!(!device_gone(K::BackendError));
}
