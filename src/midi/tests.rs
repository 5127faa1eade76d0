//! Unit tests of the MIDI reader and analysis on synthetic files written with midly: tempo map,
//! meter grid, note pairing, bars, energy, repeated bars, drums, lenient reading, hostile input.

use std::path::Path;

use midly::num::{u4, u7, u15, u24, u28};
use midly::{
    Format as MidlyFormat, Header, MetaMessage, MidiMessage, Smf, Timing, TrackEvent,
    TrackEventKind,
};

use super::tempo::{self, Division, TempoEvent, TempoMap, TimeSignature};
use super::*;

/// Tempo events from `(tick, µs per quarter)` pairs.
fn tempos(events: &[(u64, u32)]) -> Vec<TempoEvent> {
    events
        .iter()
        .map(|&(tick, us_per_quarter)| TempoEvent {
            tick,
            us_per_quarter,
        })
        .collect()
}

/// One event at an absolute tick.
type At = (u64, TrackEventKind<'static>);

fn on(tick: u64, channel: u8, key: u8, vel: u8) -> At {
    (
        tick,
        TrackEventKind::Midi {
            channel: u4::new(channel),
            message: MidiMessage::NoteOn {
                key: u7::new(key),
                vel: u7::new(vel),
            },
        },
    )
}

fn off(tick: u64, channel: u8, key: u8) -> At {
    (
        tick,
        TrackEventKind::Midi {
            channel: u4::new(channel),
            message: MidiMessage::NoteOff {
                key: u7::new(key),
                vel: u7::new(64),
            },
        },
    )
}

/// A note-on and its note-off.
fn note(tick: u64, length: u64, channel: u8, key: u8, vel: u8) -> [At; 2] {
    [
        on(tick, channel, key, vel),
        off(tick + length, channel, key),
    ]
}

fn tempo_event(tick: u64, us_per_quarter: u32) -> At {
    (
        tick,
        TrackEventKind::Meta(MetaMessage::Tempo(u24::new(us_per_quarter))),
    )
}

fn meter(tick: u64, numerator: u8, exponent: u8) -> At {
    (
        tick,
        TrackEventKind::Meta(MetaMessage::TimeSignature(numerator, exponent, 24, 8)),
    )
}

/// A Standard MIDI File with `timing` and one track per list (events in any order, ties kept).
fn smf_with(timing: Timing, tracks: Vec<Vec<At>>) -> Vec<u8> {
    let mut smf = Smf::new(Header::new(MidlyFormat::Parallel, timing));
    for mut events in tracks {
        events.sort_by_key(|e| e.0);
        let mut last = 0;
        let mut track: Vec<TrackEvent<'static>> = events
            .into_iter()
            .map(|(tick, kind)| {
                let delta = u28::new((tick - last) as u32);
                last = tick;
                TrackEvent { delta, kind }
            })
            .collect();
        track.push(TrackEvent {
            delta: u28::new(0),
            kind: TrackEventKind::Meta(MetaMessage::EndOfTrack),
        });
        smf.tracks.push(track);
    }
    let mut bytes = Vec::new();
    smf.write_std(&mut bytes).unwrap();
    bytes
}

fn smf(ticks_per_beat: u16, tracks: Vec<Vec<At>>) -> Vec<u8> {
    smf_with(Timing::Metrical(u15::new(ticks_per_beat)), tracks)
}

fn parse(bytes: &[u8]) -> Score {
    parse_score(bytes, Path::new("test.mid")).unwrap()
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9
}

fn all_close(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| close(*x, *y))
}

/// Ticks convert to seconds through every tempo change, and back.
#[test]
fn tempo_map_converts_both_ways() {
    let map = TempoMap::new(Division::TicksPerBeat(480), &tempos(&[(960, 1_000_000)]));
    assert!(close(map.seconds_at(480.0), 0.5));
    assert!(close(map.seconds_at(960.0), 1.0));
    assert!(close(map.seconds_at(1440.0), 2.0));
    for ticks in [0.0, 100.0, 960.0, 1234.5, 5000.0] {
        assert!(close(map.ticks_at(map.seconds_at(ticks)), ticks));
    }
    assert!(close(map.tempo_at_s(1.5).bpm(), 60.0));
}

/// Of several tempi at one tick the last wins, a repeated tempo is no change, 120 BPM comes first.
#[test]
fn tempo_changes_collapse() {
    let map = TempoMap::new(
        Division::TicksPerBeat(480),
        &tempos(&[
            (0, 400_000),
            (0, 600_000),
            (480, 600_000),
            (960, 500_000),
            (960, 600_000),
        ]),
    );
    let changes = map.changes();
    assert_eq!(changes.len(), 1, "{changes:?}");
    assert!(close(changes[0].bpm(), 100.0));
    let later = TempoMap::new(
        Division::TicksPerBeat(480),
        &tempos(&[(960, 500_000), (1920, 250_000)]),
    );
    assert_eq!(later.changes().len(), 2);
    assert_eq!(later.changes()[1].tick, 1920);
    assert!(close(later.changes()[1].time_s, 2.0));
}

/// Time signatures merge by tick, 4/4 fills tick 0, repeats of the meter in force are dropped.
#[test]
fn time_signatures_merge() {
    let sig = |tick, numerator, denominator| TimeSignature {
        tick,
        numerator,
        denominator,
    };
    let merged = tempo::merge_time_signatures(&[sig(1920, 3, 4), sig(3360, 3, 4), sig(0, 4, 4)]);
    assert_eq!(merged, vec![sig(0, 4, 4), sig(1920, 3, 4)]);
    assert_eq!(
        tempo::merge_time_signatures(&[]),
        vec![TimeSignature::DEFAULT]
    );
    assert_eq!(
        tempo::merge_time_signatures(&[sig(0, 6, 8)]),
        vec![sig(0, 6, 8)]
    );
}

/// 6/8 beats dotted quarters, two to the bar; 3/8 beats eighths, three to the bar.
#[test]
fn compound_meters_beat_in_threes() {
    let score = parse(&smf(
        480,
        vec![vec![meter(0, 6, 3), on(0, 0, 60, 100), off(2880, 0, 60)]],
    ));
    assert!(all_close(score.beats_s(), &[0.0, 0.75, 1.5, 2.25]));
    assert!(all_close(score.downbeats_s(), &[0.0, 1.5]));
    let score = parse(&smf(
        480,
        vec![vec![meter(0, 3, 3), on(0, 0, 60, 100), off(1440, 0, 60)]],
    ));
    assert!(all_close(
        score.beats_s(),
        &[0.0, 0.25, 0.5, 0.75, 1.0, 1.25]
    ));
    assert!(all_close(score.downbeats_s(), &[0.0, 0.75]));
}

/// A time signature change restarts the grid, even mid-bar; beats stop strictly before the end.
#[test]
fn grid_restarts_at_each_signature() {
    let mut events = vec![meter(0, 4, 2), meter(1200, 3, 2)];
    events.extend(note(0, 2640, 0, 60, 100));
    let score = parse(&smf(480, vec![events]));
    // 4/4 beats at 0, 480, 960; 3/4 from 1200: 1200, 1680, 2160 (2640 is the end: excluded).
    let ticks: Vec<f64> = score.beats().iter().map(|b| b.ticks).collect();
    assert_eq!(ticks, vec![0.0, 480.0, 960.0, 1200.0, 1680.0, 2160.0]);
    assert!(all_close(score.downbeats_s(), &[0.0, 1.25]));
    assert!(close(score.end_time_s(), 2.75));
}

/// Bars number from 1, end at the next downbeat, the last lasts a full bar.
#[test]
fn bars_follow_downbeats() {
    let mut events = vec![meter(0, 4, 2), meter(1200, 3, 2)];
    events.extend(note(0, 2600, 0, 60, 100));
    let bars = parse(&smf(480, vec![events])).bars();
    assert_eq!(bars.len(), 2);
    assert_eq!(
        (bars[0].number, bars[0].start_ticks, bars[0].end_ticks),
        (1, 0.0, 1200.0)
    );
    assert_eq!(bars[0].beat_count, 3);
    assert_eq!(
        (bars[1].number, bars[1].start_ticks, bars[1].end_ticks),
        (2, 1200.0, 2640.0)
    );
    assert_eq!(bars[1].first_beat, 3);
    assert_eq!(bars[1].signature.numerator, 3);
    assert!(close(bars[1].end_s, 2.75));
}

/// Beat energy sums velocity / 127 of the notes starting within each beat.
#[test]
fn beat_energy_sums_velocities() {
    let mut events = Vec::new();
    events.extend(note(0, 100, 0, 60, 127));
    events.extend(note(0, 100, 0, 64, 127));
    events.extend(note(479, 100, 0, 67, 127)); // still beat 0
    events.extend(note(960, 100, 0, 60, 127)); // beat 2
    events.extend(note(1500, 380, 0, 60, 127)); // beat 3 (the last one spans a full beat)
    let energy = parse(&smf(480, vec![events])).beat_energy();
    assert_eq!(energy.len(), 4);
    assert_eq!(energy, vec![3.0, 0.0, 1.0, 1.0]);
}

/// A bar whose keys, channels and quantized onsets match an earlier bar's points at the first
/// such bar; velocity and a shift under 1/96 bar do not matter, another key or channel does.
#[test]
fn repeated_bars_are_found() {
    let bar = 1920; // 4/4 at 480 ticks per beat
    let mut events = Vec::new();
    let motif = |start: u64, shift: u64, key: u8, channel: u8, vel: u8| {
        let mut v = Vec::new();
        v.extend(note(start + shift, 200, channel, key, vel));
        v.extend(note(start + 480 + shift, 200, channel, key + 4, vel));
        v
    };
    events.extend(motif(0, 0, 60, 0, 100)); // bar 0
    events.extend(motif(bar, 0, 62, 0, 100)); // bar 1: other keys
    events.extend(motif(2 * bar, 15, 60, 0, 30)); // bar 2: = bar 0 (shift 15 ticks < 20, softer)
    events.extend(motif(4 * bar, 0, 60, 1, 100)); // bar 4: other channel; bar 3 is empty
    events.extend(motif(5 * bar, 0, 62, 0, 90)); // bar 5: = bar 1
    events.extend(motif(6 * bar, 40, 60, 0, 100)); // bar 6: shifted a full 1/48: new
    events.extend(motif(7 * bar, 0, 60, 0, 100)); // bar 7: = bar 0
    let score = parse(&smf(480, vec![events]));
    assert_eq!(score.bars().len(), 8);
    assert_eq!(
        score.repeated_bars(),
        vec![None, None, Some(0), None, None, Some(1), None, Some(0)]
    );
}

/// Overlapping notes of one key end oldest first, note-on with velocity 0 ends a note, a note never
/// ended ends with its track (and says so), and end_time is the last note end.
#[test]
fn notes_pair_on_and_off() {
    let events = vec![
        on(0, 0, 60, 90),
        on(100, 0, 60, 80),
        off(200, 0, 60),
        on(300, 0, 60, 0),
        on(400, 2, 70, 50),
        (1000, TrackEventKind::Meta(MetaMessage::Text(b"late"))),
    ];
    let score = parse(&smf(480, vec![events]));
    let notes = score.notes();
    assert_eq!(notes.len(), 3);
    assert_eq!((notes[0].start_ticks, notes[0].end_ticks), (0, 200));
    assert_eq!((notes[1].start_ticks, notes[1].end_ticks), (100, 300));
    assert_eq!((notes[2].start_ticks, notes[2].end_ticks), (400, 1000));
    assert_eq!(notes[2].channel.number(), 3);
    assert_eq!(notes[2].velocity.value(), 50);
    assert_eq!(score.end_ticks(), 1000);
    assert!(score.warnings().iter().any(|w| w.contains("never ended")));
    assert!(all_close(
        score.onsets_s(),
        &[0.0, 100.0 / 960.0, 400.0 / 960.0]
    ));
}

/// Tempo and meter events of every track merge; notes from several tracks sort by start.
#[test]
fn tracks_merge() {
    let conductor = vec![tempo_event(0, 1_000_000), meter(0, 3, 2)];
    let mut a = note(960, 10, 0, 60, 100).to_vec();
    a.extend(note(0, 10, 0, 62, 100));
    let b = vec![
        tempo_event(480, 500_000),
        on(480, 1, 64, 100),
        off(1440, 1, 64),
    ];
    let score = parse(&smf(480, vec![conductor, a, b]));
    assert_eq!(score.tracks().len(), 3);
    let starts: Vec<(u64, usize)> = score
        .notes()
        .iter()
        .map(|n| (n.start_ticks, n.track))
        .collect();
    assert_eq!(starts, vec![(0, 1), (480, 2), (960, 1)]);
    assert!(close(score.notes()[2].start_s, 1.5));
    assert!(all_close(score.downbeats_s(), &[0.0]));
    assert_eq!(score.time_signatures()[0].numerator, 3);
    assert_eq!(
        score.analysis_json()["tempo_changes"]
            .as_array()
            .unwrap()
            .len(),
        2
    );
}

/// Drum notes are the channel-10 note-ons; each GM key maps to its kind.
#[test]
fn drums_are_channel_ten() {
    let mut events = Vec::new();
    for (i, key) in [36u8, 38, 42, 49, 45, 56].into_iter().enumerate() {
        events.extend(note(i as u64 * 120, 60, 9, key, 100));
    }
    events.extend(note(0, 60, 0, 36, 100)); // key 36 on a melodic channel: not a drum
    let score = parse(&smf(480, vec![events]));
    assert_eq!(score.drum_notes().count(), 6);
    assert_eq!(score.analysis_json()["drum_notes"], 6);
    let kinds: Vec<DrumKind> = score.drum_notes().filter_map(Note::drum_kind).collect();
    assert_eq!(
        kinds,
        vec![
            DrumKind::Kick,
            DrumKind::Snare,
            DrumKind::HiHat,
            DrumKind::Cymbal,
            DrumKind::Tom,
            DrumKind::OtherPercussion
        ]
    );
    assert!(score.drum_kind_counts().iter().all(|c| c.notes == 1));
    for (key, kind) in [
        (35, DrumKind::Kick),
        (37, DrumKind::Snare),
        (39, DrumKind::Snare),
        (40, DrumKind::Snare),
        (44, DrumKind::HiHat),
        (46, DrumKind::HiHat),
        (51, DrumKind::Cymbal),
        (52, DrumKind::Cymbal),
        (55, DrumKind::Cymbal),
        (57, DrumKind::Cymbal),
        (59, DrumKind::Cymbal),
        (41, DrumKind::Tom),
        (43, DrumKind::Tom),
        (47, DrumKind::Tom),
        (48, DrumKind::Tom),
        (50, DrumKind::Tom),
        (34, DrumKind::OtherPercussion),
        (60, DrumKind::OtherPercussion),
    ] {
        assert_eq!(
            DrumKind::from_key(Key::new(key).unwrap()),
            kind,
            "key {key}"
        );
    }
}

/// The newtypes hold only what MIDI allows.
#[test]
fn newtypes_check_their_range() {
    assert!(Channel::new(15).is_some() && Channel::new(16).is_none());
    assert!(Key::new(127).is_some() && Key::new(128).is_none());
    assert!(Velocity::new(128).is_none());
    assert_eq!(Key::new(60).unwrap().name(), "C4");
    assert_eq!(Key::new(0).unwrap().name(), "C-1");
    assert_eq!(Channel::DRUMS.number(), 10);
    assert_eq!(Velocity::new(127).unwrap().unit(), 1.0);
    assert!(serde_json::from_str::<Key>("200").is_err());
    assert_eq!(serde_json::from_str::<Key>("64").unwrap().number(), 64);
}

/// A time signature with only numerator and denominator (2 data bytes) is read from them.
#[test]
fn short_time_signature_is_read_leniently() {
    let mut events = vec![(0, TrackEventKind::Meta(MetaMessage::Unknown(0x58, &[3, 2])))];
    events.extend(note(0, 1440, 0, 60, 100));
    let score = parse(&smf(480, vec![events]));
    assert_eq!(score.time_signatures()[0].numerator, 3);
    assert_eq!(score.time_signatures()[0].denominator, 4);
    assert_eq!(score.downbeats_s().len(), 1);
    assert!(
        score.warnings()[0].contains("2 data bytes"),
        "{:?}",
        score.warnings()
    );
}

/// SMPTE timecode runs at ticks / (fps × ticks per frame) and ignores tempo events.
#[test]
fn smpte_runs_at_a_fixed_rate() {
    let timing = Timing::Timecode(midly::Fps::Fps25, 40); // 1000 ticks per second
    let mut events = vec![tempo_event(0, 1_000_000)];
    events.extend(note(1000, 1500, 0, 60, 100));
    let score = parse(&smf_with(timing, vec![events]));
    assert!(close(score.notes()[0].start_s, 1.0));
    assert!(close(score.end_time_s(), 2.5));
    let json = score.analysis_json();
    assert_eq!(json["ticks_per_beat"], 500);
    assert_eq!(json["tempo_changes"].as_array().unwrap().len(), 1);
    assert_eq!(score.beats_s().len(), 5);
    assert!(score.warnings().iter().any(|w| w.contains("SMPTE")));
}

/// A RIFF RMID container reads like the file inside it.
#[test]
fn riff_container_is_unwrapped() {
    let inner = smf(480, vec![note(0, 960, 0, 60, 100).to_vec()]);
    let mut riff = b"RIFF".to_vec();
    riff.extend(((4 + 12 + 8 + inner.len()) as u32).to_le_bytes());
    riff.extend(b"RMIDLIST");
    riff.extend(3u32.to_le_bytes());
    riff.extend(b"abc\0"); // odd chunk, padded
    riff.extend(b"data");
    riff.extend((inner.len() as u32).to_le_bytes());
    riff.extend(&inner);
    let a = parse(&inner).analysis_json();
    let b = parse(&riff).analysis_json();
    assert_eq!(a, b);
}

/// Hostile numbers give a clear error or a lenient read, never a panic: zero division, zero
/// tempo, absurd meter, data with no running status, a grid too large for memory.
#[test]
fn hostile_timing_is_handled() {
    let mut zero_division = smf(480, vec![note(0, 10, 0, 60, 100).to_vec()]);
    zero_division[12] = 0;
    zero_division[13] = 0;
    let err = parse_score(&zero_division, Path::new("z.mid")).unwrap_err();
    assert!(
        err.to_string()
            .starts_with("z.mid: bad MIDI header: 0 ticks per beat"),
        "{err}"
    );

    let mut events = vec![tempo_event(0, 0), meter(0, 0, 2), meter(0, 4, 200)];
    events.extend(note(0, 960, 0, 60, 100));
    let score = parse(&smf(480, vec![events]));
    assert!(close(score.end_time_s(), 1.0));
    assert_eq!(score.warnings().len(), 3, "{:?}", score.warnings());

    // Running status with nothing to run: the track stops there, the notes before it remain.
    let mut bytes = smf(480, vec![note(0, 10, 0, 60, 100).to_vec()]);
    let eot = bytes.len() - 4; // 00 FF 2F 00
    bytes.splice(eot..eot, [0x00, 0xF0, 0x00, 0x00, 0x40, 0x40]); // empty sysex, then bare data
    let track_len = (bytes.len() - 22) as u32;
    bytes[18..22].copy_from_slice(&track_len.to_be_bytes());
    let score = parse(&bytes);
    assert_eq!(score.notes().len(), 1);
    assert!(
        score.warnings().iter().any(|w| w.contains("unreadable")),
        "{:?}",
        score.warnings()
    );

    // Maximal deltas at 1 tick per beat in 4/128: billions of beats.
    let far = (1u64 << 28) - 1;
    let events: Vec<At> = (0..64)
        .flat_map(|i| note(i * far, far, 0, 60, 100))
        .chain([meter(0, 4, 7)])
        .collect();
    let err = parse_score(&smf(1, vec![events]), Path::new("far.mid")).unwrap_err();
    assert!(
        matches!(err, LoadScoreError::ImplausibleTiming { .. }),
        "{err}"
    );
    assert!(err.to_string().starts_with("far.mid: "));
}

/// A file holding no notes has an empty grid and ends at 0.
#[test]
fn no_notes_no_beats() {
    let score = parse(&smf(96, vec![vec![tempo_event(0, 400_000)], vec![]]));
    assert_eq!(score.end_time_s(), 0.0);
    assert!(score.beats_s().is_empty() && score.downbeats_s().is_empty());
    assert!(score.bars().is_empty() && score.beat_energy().is_empty());
    assert!(score.repeated_bars().is_empty());
}

/// The beat grid's tempo cursor gives `seconds_at`'s answer bit for bit, for ticks in any order.
#[test]
fn tempo_cursor_matches_search() {
    let map = TempoMap::new(
        Division::TicksPerBeat(96),
        &tempos(&[
            (100, 400_000),
            (250, 700_000),
            (251, 300_000),
            (4000, 900_000),
        ]),
    );
    let mut ticks: Vec<f64> = (-20..5000).map(|t| f64::from(t) * 0.75).collect();
    ticks.extend([1e18, f64::NAN, 250.0, 0.0, 4000.0, 3999.5, -1.0]);
    let mut cursor = 0;
    for &t in &ticks {
        let walked = map.seconds_at_from(&mut cursor, t);
        assert_eq!(walked.to_bits(), map.seconds_at(t).to_bits(), "at {t}");
    }
}

/// Notes of several tracks struck at the same ticks come in (start, track, channel, key, end)
/// order, whether the radix sort of starts takes one pass or three (past 2³² ticks too).
#[test]
fn chords_of_many_tracks_merge_in_order() {
    let far = (1u64 << 28) - 1;
    for base in [0, 5_000_000, 17 * far] {
        // Deltas hold 28 bits: ignored note-offs every `far` ticks carry the time past `base`.
        let filler: Vec<At> = (1..=base / far).map(|i| on(i * far, 15, 0, 0)).collect();
        let chord = |ch: u8, keys: &[u8], length: u64| -> Vec<At> {
            keys.iter()
                .flat_map(|&k| note(base + 8, length + u64::from(k % 3), ch, k, 90))
                .chain(note(base + 2, 4, ch, 70, 80))
                .chain(note(base + 20, 4, ch, 71, 80))
                .collect()
        };
        let tracks = vec![
            [filler.clone(), chord(3, &[64, 60, 67], 10)].concat(),
            [filler.clone(), chord(1, &[62, 60], 5), chord(0, &[61], 3)].concat(),
            [filler, chord(2, &[60, 72, 48], 7)].concat(),
        ];
        let score = parse(&smf(32767, tracks));
        let got: Vec<(u64, usize, u8, u8, u64)> = score
            .notes()
            .iter()
            .map(|n| {
                let (ch, key) = (n.channel.index(), n.key.number());
                (n.start_ticks, n.track, ch, key, n.end_ticks)
            })
            .collect();
        let mut want = got.clone();
        want.sort();
        assert_eq!(got, want, "base {base}");
        assert_eq!(got.len(), 17, "base {base}");
        assert_eq!(score.onsets_s().len(), 3, "base {base}");
    }
}

/// A file of format 0 with one track holding `events` (raw bytes, no End of Track), 480 ticks per
/// quarter.
fn raw_track(events: &[u8]) -> Vec<u8> {
    let mut bytes = b"MThd\0\0\0\x06\0\0\0\x01\x01\xE0MTrk".to_vec();
    bytes.extend((events.len() as u32).to_be_bytes());
    bytes.extend(events);
    bytes
}

/// Channel messages read as midly reads them: a 4-byte delta with every top bit set is used as it
/// is, running status carries over notes and stops at a meta event, and a bad data byte or a
/// message cut short ends the track there, with a warning that says where.
#[test]
fn channel_messages_read_like_midly() {
    let far = (1u64 << 28) - 1;
    let score = parse(&raw_track(&[
        0x00, 0x90, 60, 100, 0x60, 60, 0, 0xFF, 0xFF, 0xFF, 0xFF, 62, 90, 0x10, 0x80, 62, 0,
    ]));
    let notes: Vec<(u8, u64, u64)> = score
        .notes()
        .iter()
        .map(|n| (n.key.number(), n.start_ticks, n.end_ticks))
        .collect();
    assert_eq!(notes, [(60, 0, 0x60), (62, 0x60 + far, 0x70 + far)]);
    assert!(score.warnings().is_empty(), "{:?}", score.warnings());
    assert_eq!(score.tracks()[0].events, 4);

    let cases: [(&[u8], &str); 4] = [
        (
            &[0x00, 0x90, 60, 100, 0x10, 0x80, 60, 0xC0],
            "track 0: unreadable data after event 1 (tick 0, 4 bytes left)",
        ),
        (
            &[0x00, 0x90, 60, 100, 0x10, 0x90, 0xBC, 0x40],
            "track 0: unreadable data after event 1 (tick 0, 4 bytes left)",
        ),
        (
            &[0x00, 0x90, 60],
            "track 0: unreadable data after event 0 (tick 0, 3 bytes left)",
        ),
        (
            &[0x00, 0x90, 60, 100, 0x00, 0xFF, 0x01, 0x00, 0x10, 60, 0],
            "track 0: unreadable data after event 2 (tick 0, 3 bytes left)",
        ),
    ];
    for (events, warning) in cases {
        let score = parse(&raw_track(events));
        let first = score.warnings().first().map_or("", String::as_str);
        assert!(first.starts_with(warning), "{first}");
    }
}
