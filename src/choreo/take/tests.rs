//! Tests of the take writer: placed at the song times the engine played it, holding what the
//! sustain pedal held, and layered over the song's dance.

use super::*;
use crate::model::builtin;
use crate::physics::elastic::Style;

/// A record the engine integrated at song time `song_s` (received a millisecond earlier on an
/// engine clock that started 0.3 s before the song).
fn record(song_s: f64, bytes: [u8; 3]) -> LogRecord {
    LogRecord {
        t_recv_s: song_s + 0.299,
        t_applied_s: song_s + 0.3,
        song_s,
        bytes,
        posture: None,
    }
}

fn setup() -> (Model, KeyMap, tempfile::TempDir) {
    let model = builtin::load("human").unwrap();
    let keymap = KeyMap::default_for(&model.pool);
    (model, keymap, tempfile::tempdir().unwrap())
}

/// The note-on times in a take's MIDI file, seconds (960 ticks a second).
fn note_on_times_s(path: &Path) -> Vec<f64> {
    let bytes = std::fs::read(path).unwrap();
    let smf = midly::Smf::parse(&bytes).unwrap();
    let mut tick = 0u64;
    let mut out = Vec::new();
    for e in &smf.tracks[0] {
        tick += u64::from(e.delta.as_int());
        if let midly::TrackEventKind::Midi {
            message: midly::MidiMessage::NoteOn { vel, .. },
            ..
        } = e.kind
            && vel > 0
        {
            out.push(tick as f64 / 960.0);
        }
    }
    out
}

/// A take played from 4.2 s into a song starts there, in the MIDI file and in the dance: not at
/// 0, timed from its first message.
#[test]
fn a_take_sits_at_the_song_times_it_was_played() {
    let (model, keymap, dir) = setup();
    let records = [
        record(4.2, [0x90, 60, 100]),
        record(4.5, [0x80, 60, 0]),
        record(4.7, [0x90, 62, 100]),
        record(5.0, [0x80, 62, 0]),
    ];
    let files = write_take(&dir.path().join("take"), &records, &model, &keymap).unwrap();
    let ons = note_on_times_s(&files.midi);
    assert_eq!(ons.len(), 2);
    assert!(
        (ons[0] - 4.2).abs() < 1.5e-3 && (ons[1] - 4.7).abs() < 1.5e-3,
        "{ons:?}"
    );
    let dance = Timeline::load(&files.dance).unwrap();
    let sends: Vec<f64> = dance.keyframes.iter().map(|k| k.send_s).collect();
    assert_eq!(sends, [4.2, 4.5, 4.7, 5.0]);
    let rise_s = model.dynamics.rise_time_s();
    assert!((dance.keyframes[0].time_s - (4.2 + rise_s)).abs() < 1e-9);
}

/// A note released while the sustain pedal is down stays in the take until the pedal comes up,
/// as the engine held it: no keyframe at its note-off, one releasing it at the pedal's release.
#[test]
fn the_take_holds_what_the_sustain_pedal_held() {
    let (model, keymap, dir) = setup();
    let records = [
        record(1.0, [0xB0, 64, 127]),
        record(1.2, [0x90, 60, 100]),
        record(1.4, [0x90, 64, 100]),
        record(1.6, [0x80, 60, 0]),
        record(1.8, [0x80, 64, 0]),
        record(2.5, [0xB0, 64, 0]),
    ];
    let files = write_take(&dir.path().join("take"), &records, &model, &keymap).unwrap();
    let dance = Timeline::load(&files.dance).unwrap();
    let shape: Vec<(f64, usize)> = dance
        .keyframes
        .iter()
        .map(|k| (k.send_s, k.layers.len()))
        .collect();
    assert_eq!(shape, [(1.2, 1), (1.4, 2), (2.5, 0)]);
}

/// Over a song's dance, every song keyframe stays, those sent while a key is held gain its
/// layer on top, and the live keyframes keep the song's layers and style under the key's.
#[test]
fn a_take_over_a_song_layers_on_the_songs_dance() {
    let (model, keymap, dir) = setup();
    let names: Vec<String> = model
        .pool
        .postures()
        .iter()
        .map(|p| p.name.clone())
        .collect();
    let song_key = |t: f64, posture: &str| Keyframe {
        time_s: t + 0.2,
        send_s: t,
        layers: vec![Layer {
            posture: posture.to_owned(),
            extent: 1.0,
        }],
        style: Some(Style::Brisk),
        source: "rule 1".into(),
    };
    let song = Timeline {
        model: "human".into(),
        song: Some("songs/groove_44.mid".into()),
        keyframes: vec![
            song_key(0.0, &names[3]),
            song_key(2.0, &names[4]),
            song_key(8.0, &names[3]),
        ],
        ..Default::default()
    };
    let records = [record(1.0, [0x90, 60, 100]), record(3.0, [0x80, 60, 0])];
    let files = write_take_over(
        &dir.path().join("take"),
        &records,
        &model,
        &keymap,
        Some(&song),
    )
    .unwrap();
    let dance = Timeline::load(&files.dance).unwrap();
    assert_eq!(dance.song, song.song);
    let key = &model.pool.postures()[keymap.binding(60).unwrap().posture].name;
    let shape: Vec<(f64, Vec<&str>, &str)> = dance
        .keyframes
        .iter()
        .map(|k| {
            assert_eq!(k.style, Some(Style::Brisk), "at {}", k.send_s);
            (
                k.send_s,
                k.layers.iter().map(|l| l.posture.as_str()).collect(),
                k.source.as_str(),
            )
        })
        .collect();
    assert_eq!(
        shape,
        [
            (0.0, vec![names[3].as_str()], "rule 1"),
            (1.0, vec![names[3].as_str(), key], "live"),
            (2.0, vec![names[4].as_str(), key], "rule 1"),
            (3.0, vec![names[4].as_str()], "live"),
            (8.0, vec![names[3].as_str()], "rule 1"),
        ]
    );
}
