//! Tests of the MIDI follower: which song messages go out for which clock readings (no port).

use super::*;
use crate::audio::sequence::TimedMessage;

fn song() -> Arc<Sequence> {
    let m = |time_s: f64, status: u8, data1: u8, data2: u8| TimedMessage {
        time_s,
        status,
        data1,
        data2,
    };
    Arc::new(Sequence::from_messages(
        vec![
            m(0.0, 0xC0, 5, 0),
            m(0.5, 0x90, 60, 100),
            m(1.0, 0x80, 60, 0),
            m(1.5, 0xB0, 7, 90),
            m(2.0, 0x90, 62, 100),
            m(2.5, 0x80, 62, 0),
        ],
        3.0,
    ))
}

fn at(epoch: u64, position_s: f64, playing: bool) -> ClockReading {
    ClockReading {
        epoch,
        position_s,
        playing,
    }
}

fn follow(f: &mut MidiFollower, reading: ClockReading) -> Vec<[u8; 3]> {
    let mut sent = Vec::new();
    f.follow(reading, &mut |b: &[u8]| sent.push([b[0], b[1], b[2]]));
    sent
}

/// Each message goes out once, in order, at the first reading past its time.
#[test]
fn messages_go_out_once_each_when_the_listener_reaches_them() {
    let mut f = MidiFollower::new(song());
    assert!(
        follow(&mut f, at(0, 0.0, false)).is_empty(),
        "nothing before play"
    );
    // Played in small steps: each message exactly once, in order, once its time is passed.
    let mut sent = Vec::new();
    let mut when = Vec::new();
    for k in 1..=300 {
        let t = f64::from(k) * 0.01;
        for m in follow(&mut f, at(0, t, true)) {
            sent.push(m);
            when.push(t);
        }
    }
    assert_eq!(
        sent,
        vec![
            [0xC0, 5, 0],
            [0x90, 60, 100],
            [0x80, 60, 0],
            [0xB0, 7, 90],
            [0x90, 62, 100],
            [0x80, 62, 0]
        ]
    );
    for (w, t) in when.iter().zip([0.0, 0.5, 1.0, 1.5, 2.0, 2.5]) {
        assert!(*w > t && *w <= t + 0.01 + 1e-9, "sent at {w} for {t}");
    }
}

/// A seek sends all notes off, then the channel state at the new place; a pause sends all notes
/// off.
#[test]
fn a_jump_silences_and_restores_the_channels_and_a_pause_silences() {
    let mut f = MidiFollower::new(song());
    follow(&mut f, at(0, 0.0, true));
    assert_eq!(
        follow(&mut f, at(0, 0.6, true)),
        vec![[0xC0, 5, 0], [0x90, 60, 100]]
    );
    // Seek to 1.7 s (epoch 1): notes off everywhere, then the program and the volume the song
    // set before 1.7 s; the note-off at 1.0 s is not sent late.
    let sent = follow(&mut f, at(1, 1.7, true));
    let offs: Vec<[u8; 3]> = (0..16u8).map(|c| [0xB0 | c, 123, 0]).collect();
    assert_eq!(sent[..16], offs[..]);
    assert_eq!(sent[16..], [[0xC0, 5, 0], [0xB0, 7, 90]]);
    assert_eq!(follow(&mut f, at(1, 2.1, true)), vec![[0x90, 62, 100]]);
    // Pause: notes off; resume: on from where it was.
    assert_eq!(follow(&mut f, at(1, 2.1, false)), offs);
    assert_eq!(follow(&mut f, at(1, 2.6, true)), vec![[0x80, 62, 0]]);
}

/// The follower says how long until its next message falls due while playing, and nothing while
/// paused, before a jump is followed, or once every message is sent.
#[test]
fn the_next_message_is_due_when_the_song_reaches_it() {
    let mut f = MidiFollower::new(song());
    assert_eq!(
        f.until_next_s(at(0, 0.2, true)),
        None,
        "nothing followed yet"
    );
    follow(&mut f, at(0, 0.2, true));
    let due = f.until_next_s(at(0, 0.2, true)).unwrap();
    assert!((due - 0.3).abs() < 1e-12, "the note at 0.5 s: {due}");
    assert_eq!(f.until_next_s(at(0, 0.2, false)), None, "paused");
    assert_eq!(
        f.until_next_s(at(1, 0.2, true)),
        None,
        "a jump not followed"
    );
    follow(&mut f, at(0, 3.0, true));
    assert_eq!(f.until_next_s(at(0, 3.0, true)), None, "all sent");
}
