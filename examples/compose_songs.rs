//! Composes the bundled songs in `songs/`: five short original pieces, written as format-1 Standard
//! MIDI Files with midly's writer. Run `cargo run --example compose_songs -- songs/` to regenerate
//! them; `tests/songs.rs` checks that the committed files equal a fresh composition.
//!
//! Touch this to add a song (write a `fn name() -> Song`, list it in [`compose_all`], describe it
//! in `songs/README.md`) or to change one. Everything is deterministic: no randomness, no clock, so
//! the same source always gives the same bytes. The music is written out by hand (melodies as
//! note-name strings, chords as voicings); the helpers only lay out bars, phrase velocities (an
//! arch over each phrase plus metric accents) and encode the events.
//!
//! Limits: one tempo map and meter per song on the conductor track; drums use General MIDI keys
//! on channel 10; no controllers or pitch bend.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use midly::num::{u4, u7, u15, u24, u28};
use midly::{Format, Header, MetaMessage, MidiMessage, Smf, Timing, TrackEvent, TrackEventKind};

/// Ticks per quarter note of every song.
pub const TPQ: u64 = 480;
/// A quarter note, in ticks.
const Q: u64 = TPQ;
/// An eighth note, in ticks.
const E: u64 = TPQ / 2;
/// A sixteenth note, in ticks.
const S: u64 = TPQ / 4;

// General MIDI percussion keys (channel 10).
const KICK: u8 = 36;
const SIDE_STICK: u8 = 37;
const SNARE: u8 = 38;
const CLOSED_HAT: u8 = 42;
const PEDAL_HAT: u8 = 44;
const OPEN_HAT: u8 = 46;
const CRASH: u8 = 49;
const RIDE: u8 = 51;
const HIGH_TOM: u8 = 50;
const HIGH_MID_TOM: u8 = 48;
const LOW_MID_TOM: u8 = 47;
const LOW_TOM: u8 = 45;
const FLOOR_TOM: u8 = 43;

/// The MIDI channel index of General MIDI drums (channel 10).
const DRUM_CHANNEL: u8 = 9;

/// One note of a part, in absolute ticks.
#[derive(Clone, Copy, Debug)]
struct NoteEvent {
    start: u64,
    len: u64,
    key: u8,
    velocity: u8,
}

/// One instrument: a track with a name, a channel, a General MIDI program and its notes.
#[derive(Debug)]
struct Part {
    name: &'static str,
    channel: u8,
    program: Option<u8>,
    notes: Vec<NoteEvent>,
}

impl Part {
    /// A melodic part playing General MIDI `program` (0-based) on channel index `channel`.
    fn new(name: &'static str, channel: u8, program: u8) -> Part {
        Part {
            name,
            channel,
            program: Some(program),
            notes: Vec::new(),
        }
    }

    /// The drum part, on channel 10 with the default kit.
    fn drums() -> Part {
        Part {
            name: "Drums",
            channel: DRUM_CHANNEL,
            program: None,
            notes: Vec::new(),
        }
    }

    /// Adds a note; velocities are clamped to 1–127.
    fn note(&mut self, start: u64, len: u64, key: u8, velocity: f64) {
        self.notes.push(NoteEvent {
            start,
            len: len.max(1),
            key,
            velocity: velocity.round().clamp(1.0, 127.0) as u8,
        });
    }

    /// Plays the melody `text` from `start` (see [`parse_line`]; durations count `unit` ticks),
    /// holding each note for `gate` of its length; `velocity` gets each note's tick offset from
    /// `start`. Returns the tick where the line ends.
    fn line(
        &mut self,
        start: u64,
        unit: u64,
        text: &str,
        gate: f64,
        velocity: impl Fn(u64) -> f64,
    ) -> u64 {
        let mut at = start;
        for (key, units) in parse_line(text) {
            let len = units * unit;
            if let Some(key) = key {
                self.note(at, (len as f64 * gate) as u64, key, velocity(at - start));
            }
            at += len;
        }
        at
    }
}

/// A conductor-track event.
#[derive(Clone, Copy, Debug)]
enum Conductor {
    Tempo { bpm: f64 },
    TimeSignature { numerator: u8, denominator: u8 },
    Marker(&'static str),
}

/// A song being composed: conductor events and parts.
#[derive(Debug)]
struct Song {
    title: &'static str,
    conductor: Vec<(u64, Conductor)>,
    parts: Vec<Part>,
}

impl Song {
    fn new(title: &'static str) -> Song {
        Song {
            title,
            conductor: Vec::new(),
            parts: Vec::new(),
        }
    }

    fn tempo(&mut self, tick: u64, bpm: f64) {
        self.conductor.push((tick, Conductor::Tempo { bpm }));
    }

    fn meter(&mut self, tick: u64, numerator: u8, denominator: u8) {
        self.conductor.push((
            tick,
            Conductor::TimeSignature {
                numerator,
                denominator,
            },
        ));
    }

    fn marker(&mut self, tick: u64, text: &'static str) {
        self.conductor.push((tick, Conductor::Marker(text)));
    }

    /// Encodes the song as a format-1 Standard MIDI File: the conductor track (title, meter,
    /// tempo, section markers), then one track per part.
    fn to_bytes(&self) -> Vec<u8> {
        let end = self
            .parts
            .iter()
            .flat_map(|p| p.notes.iter().map(|n| n.start + n.len))
            .max()
            .unwrap_or(0);
        let mut tracks = Vec::with_capacity(self.parts.len() + 1);

        // Events carry a rank so that at one tick metadata comes first, then program changes,
        // then note-offs before note-ons (a repeated key is released before it is struck again).
        let mut conductor: Vec<(u64, u8, TrackEventKind)> =
            vec![(0, 0, meta(MetaMessage::TrackName(self.title.as_bytes())))];
        for &(tick, event) in &self.conductor {
            let kind = match event {
                Conductor::Tempo { bpm } => {
                    let us_per_quarter = (60_000_000.0 / bpm).round() as u32;
                    meta(MetaMessage::Tempo(u24::new(us_per_quarter)))
                }
                Conductor::TimeSignature {
                    numerator,
                    denominator,
                } => {
                    let compound = numerator > 3 && numerator % 3 == 0;
                    // MIDI clocks (24 per quarter) per metronome click: the beat.
                    let clocks = 24 * 4 / u32::from(denominator) * if compound { 3 } else { 1 };
                    meta(MetaMessage::TimeSignature(
                        numerator,
                        denominator.trailing_zeros() as u8,
                        clocks as u8,
                        8,
                    ))
                }
                Conductor::Marker(text) => meta(MetaMessage::Marker(text.as_bytes())),
            };
            conductor.push((tick, 0, kind));
        }
        tracks.push(encode_track(conductor, end));

        for part in &self.parts {
            let channel = u4::new(part.channel);
            let mut events: Vec<(u64, u8, TrackEventKind)> =
                vec![(0, 0, meta(MetaMessage::TrackName(part.name.as_bytes())))];
            if let Some(program) = part.program {
                let message = MidiMessage::ProgramChange {
                    program: u7::new(program),
                };
                events.push((0, 1, TrackEventKind::Midi { channel, message }));
            }
            for n in &part.notes {
                let key = u7::new(n.key);
                let on = MidiMessage::NoteOn {
                    key,
                    vel: u7::new(n.velocity),
                };
                let off = MidiMessage::NoteOff {
                    key,
                    vel: u7::new(64),
                };
                events.push((
                    n.start,
                    3,
                    TrackEventKind::Midi {
                        channel,
                        message: on,
                    },
                ));
                let message = off;
                events.push((
                    n.start + n.len,
                    2,
                    TrackEventKind::Midi { channel, message },
                ));
            }
            tracks.push(encode_track(events, end));
        }

        let header = Header::new(Format::Parallel, Timing::Metrical(u15::new(TPQ as u16)));
        let mut smf = Smf::new(header);
        smf.tracks = tracks;
        let mut bytes = Vec::new();
        smf.write_std(&mut bytes)
            .expect("writing to a Vec cannot fail");
        bytes
    }
}

fn meta(message: MetaMessage<'_>) -> TrackEventKind<'_> {
    TrackEventKind::Meta(message)
}

/// Sorts `events` by (tick, rank) — stably, so equal events keep the order they were written in —
/// turns them into delta times and closes the track at `end` (or its last event, if later).
fn encode_track(mut events: Vec<(u64, u8, TrackEventKind)>, end: u64) -> Vec<TrackEvent> {
    events.sort_by_key(|&(tick, rank, _)| (tick, rank));
    let mut track = Vec::with_capacity(events.len() + 1);
    let mut last = 0;
    for (tick, _, kind) in events {
        track.push(TrackEvent {
            delta: u28::new((tick - last) as u32),
            kind,
        });
        last = tick;
    }
    track.push(TrackEvent {
        delta: u28::new((end.max(last) - last) as u32),
        kind: meta(MetaMessage::EndOfTrack),
    });
    track
}

/// The MIDI key of a scientific pitch name: `C4` = 60, `F#5`, `Bb3`.
fn key(name: &str) -> u8 {
    let bytes = name.as_bytes();
    let class: i32 = match bytes[0] {
        b'C' => 0,
        b'D' => 2,
        b'E' => 4,
        b'F' => 5,
        b'G' => 7,
        b'A' => 9,
        b'B' => 11,
        _ => panic!("not a pitch name: {name}"),
    };
    let (accidental, rest) = match bytes.get(1) {
        Some(b'#') => (1, &name[2..]),
        Some(b'b') => (-1, &name[2..]),
        _ => (0, &name[1..]),
    };
    let octave: i32 = rest
        .parse()
        .unwrap_or_else(|_| panic!("not a pitch name: {name}"));
    u8::try_from(12 * (octave + 1) + class + accidental).expect("pitch in MIDI range")
}

/// Parses a melody: space-separated `PITCH:UNITS` tokens (`E5:2`), `r:UNITS` for a rest, and `|`
/// bar lines, which are ignored (they only make the text readable).
fn parse_line(text: &str) -> Vec<(Option<u8>, u64)> {
    text.split_whitespace()
        .filter(|t| *t != "|")
        .map(|token| {
            let (pitch, units) = token
                .split_once(':')
                .unwrap_or_else(|| panic!("token without duration: {token}"));
            let units: u64 = units
                .parse()
                .unwrap_or_else(|_| panic!("bad duration in {token}"));
            let key = (pitch != "r").then(|| key(pitch));
            (key, units)
        })
        .collect()
}

/// A chord: a bass note and an upper voicing, written `"F2 F3 A3 C4"` (bass first).
#[derive(Clone, Debug)]
struct Chord {
    bass: u8,
    voicing: Vec<u8>,
}

impl Chord {
    /// The interval in semitones from the bass up to the chord tone a bass line leans on: the
    /// fifth when the chord has one over its bass, otherwise the third (an inverted chord).
    fn tone_above_bass(&self) -> u8 {
        let in_chord = |interval: u8| {
            self.voicing
                .iter()
                .any(|&k| (k + 12 - self.bass % 12) % 12 == interval)
        };
        [7, 3, 4].into_iter().find(|&i| in_chord(i)).unwrap_or(7)
    }
}

fn chord(text: &str) -> Chord {
    let mut keys = text.split_whitespace().map(key);
    let bass = keys.next().expect("a chord needs a bass note");
    Chord {
        bass,
        voicing: keys.collect(),
    }
}

fn chords(texts: &[&str]) -> Vec<Chord> {
    texts.iter().map(|t| chord(t)).collect()
}

/// The phrasing arch: `base` rising by up to `swell` toward the middle of a phrase of `len` ticks
/// and falling back at its end, for a note `at` ticks into it.
fn arch(base: f64, swell: f64, at: u64, len: u64) -> f64 {
    let x = (at % len) as f64 / len as f64;
    base + swell * (PI * x).sin()
}

/// Metric accent of a note `at` ticks into a bar of `bar` ticks with beats of `beat` ticks:
/// `strong` on the downbeat, half of it on other beats, nothing off the beat.
fn accent(at: u64, bar: u64, beat: u64, strong: f64) -> f64 {
    if at.is_multiple_of(bar) {
        strong
    } else if at.is_multiple_of(beat) {
        strong / 2.0
    } else {
        0.0
    }
}

// ---------------------------------------------------------------------------------------------
// groove_44: F major pop groove, 4/4 at 110 BPM, drums, bass, electric piano, lead.
// ---------------------------------------------------------------------------------------------

/// How a groove bar is played.
#[derive(Clone, Copy)]
struct Feel {
    /// A crash cymbal on the downbeat (section starts).
    crash: bool,
    /// A tom fill over beats 3–4 (section ends).
    fill: bool,
    /// Ride cymbal in quarters and held chords instead of hi-hat eighths and stabs (the bridge).
    smooth: bool,
    /// Velocity offset of the whole bar (section dynamics).
    level: f64,
}

/// One bar of the groove's rhythm section (drums, bass, electric piano) from `at`.
fn groove_bar(parts: &mut [Part], at: u64, c: &Chord, feel: Feel) {
    let [drums, bass, keys, ..] = parts else {
        unreachable!("the groove has four parts")
    };
    let lv = feel.level;
    // Drums, on a sixteenth grid.
    if feel.crash {
        drums.note(at, Q, CRASH, 110.0 + lv);
    }
    for &(step, vel) in &[(0, 112.0), (6, 84.0), (8, 104.0), (10, 92.0)] {
        if !(feel.fill && step > 8) {
            drums.note(at + step * S, S, KICK, vel + lv);
        }
    }
    drums.note(at + 4 * S, S, SNARE, 104.0 + lv);
    if !feel.fill {
        drums.note(at + 12 * S, S, SNARE, 108.0 + lv);
    }
    let cymbal_end = if feel.fill { 8 } else { 16 };
    for step in (0..cymbal_end).step_by(2) {
        if feel.crash && step == 0 {
            continue;
        }
        if feel.smooth {
            if step % 4 == 0 {
                drums.note(at + step * S, E, RIDE, 80.0 + lv + accent(step, 16, 4, 8.0));
            }
        } else if step == 14 {
            drums.note(at + step * S, E, OPEN_HAT, 74.0 + lv);
        } else {
            let vel = if step % 4 == 0 { 78.0 } else { 58.0 };
            drums.note(at + step * S, S, CLOSED_HAT, vel + lv);
        }
    }
    if feel.fill {
        let toms = [
            HIGH_TOM,
            HIGH_TOM,
            HIGH_MID_TOM,
            HIGH_MID_TOM,
            LOW_MID_TOM,
            LOW_TOM,
            FLOOR_TOM,
            FLOOR_TOM,
        ];
        for (i, &tom) in toms.iter().enumerate() {
            let vel = 84.0 + 4.0 * i as f64 + lv;
            drums.note(at + (8 + i as u64) * S, S, tom, vel);
        }
    }

    // Bass: root, root, fifth, root, octave on a 3-3-2 eighth-note figure (over an inverted
    // chord such as C/E the "fifth" is the chord tone a third above the bass).
    let r = c.bass;
    let figure = [
        (0, 3, r),
        (3, 1, r),
        (4, 2, r + c.tone_above_bass()),
        (6, 1, r),
        (7, 1, r + 12),
    ];
    for &(pos, len, key) in &figure {
        let vel = 92.0 + lv + accent(pos * E, 4 * Q, Q, 10.0);
        bass.note(at + pos * E, len * E * 9 / 10, key, vel);
    }

    // Electric piano: 3-3-2 stabs, or two held halves in the bridge.
    let hits: &[(u64, u64)] = if feel.smooth {
        &[(0, 4), (4, 4)]
    } else {
        &[(0, 3), (3, 3), (6, 2)]
    };
    for &(pos, len) in hits {
        for (i, &key) in c.voicing.iter().enumerate() {
            let vel = 70.0 + lv + accent(pos * E, 4 * Q, Q, 8.0) - 3.0 * i as f64;
            let gate = if feel.smooth { 0.95 } else { 0.6 };
            keys.note(
                at + pos * E,
                (len as f64 * E as f64 * gate) as u64,
                key,
                vel,
            );
        }
    }
}

fn groove_44() -> Song {
    const BAR: u64 = 4 * Q;
    let mut song = Song::new("Groove in F");
    song.meter(0, 4, 4);
    song.tempo(0, 110.0);
    let mut parts = vec![
        Part::drums(),
        Part::new("Bass", 1, 33),          // Electric Bass (finger)
        Part::new("Electric piano", 2, 4), // Electric Piano 1
        Part::new("Lead", 3, 80),          // Lead 1 (square)
    ];

    let intro = chords(&["F2 F3 A3 C4", "E2 E3 G3 C4"]);
    let verse = chords(&[
        "F2 F3 A3 C4",   // F
        "E2 E3 G3 C4",   // C/E
        "D2 D3 F3 A3",   // Dm
        "Bb1 D3 F3 Bb3", // Bb
        "F2 F3 A3 C4",   // F
        "E2 E3 G3 C4",   // C/E
        "Bb1 D3 F3 Bb3", // Bb
        "C2 E3 G3 C4",   // C
    ]);
    let bridge = chords(&[
        "D2 D3 F3 A3",   // Dm
        "Bb1 D3 F3 Bb3", // Bb
        "F2 F3 A3 C4",   // F
        "C2 E3 G3 C4",   // C
        "D2 D3 F3 A3",   // Dm
        "Bb1 D3 F3 Bb3", // Bb
        "G2 D3 G3 Bb3",  // Gm
        "C2 E3 G3 Bb3",  // C7
    ]);
    let verse_tune = "r:1 C5:1 F5:2 A5:2 G5:1 F5:1 | E5:3 D5:1 C5:2 r:2 | \
                      r:1 D5:1 F5:2 A5:2 C6:1 A5:1 | Bb5:3 A5:1 G5:2 F5:2 | \
                      r:1 C5:1 F5:2 A5:2 G5:1 F5:1 | E5:2 G5:2 C6:3 Bb5:1 | \
                      A5:2 G5:2 F5:2 D5:2 | E5:3 F5:1 G5:4";
    let bridge_tune = "A5:4 F5:2 A5:2 | Bb5:4 D6:2 Bb5:2 | C6:3 A5:1 F5:4 | G5:4 E5:2 G5:2 | \
                       A5:4 F5:2 A5:2 | Bb5:4 D6:2 C6:2 | Bb5:2 A5:2 G5:2 D5:2 | E5:4 G5:2 Bb5:2";

    let mut at = 0;
    song.marker(at, "Intro");
    for (i, c) in intro.iter().enumerate() {
        let feel = Feel {
            crash: i == 0,
            fill: i == 1,
            smooth: false,
            level: -12.0,
        };
        groove_bar(&mut parts, at + i as u64 * BAR, c, feel);
    }
    at += 2 * BAR;

    // A A B A: the verse returns unchanged but for its dynamics.
    let sections: [(&str, &[Chord], &str, f64, bool); 4] = [
        ("A", &verse, verse_tune, -4.0, false),
        ("A", &verse, verse_tune, 2.0, false),
        ("B", &bridge, bridge_tune, -8.0, true),
        ("A", &verse, verse_tune, 6.0, false),
    ];
    for (name, progression, tune, level, smooth) in sections {
        song.marker(at, name);
        for (i, c) in progression.iter().enumerate() {
            let feel = Feel {
                crash: i == 0,
                fill: i + 1 == progression.len(),
                smooth,
                level,
            };
            groove_bar(&mut parts, at + i as u64 * BAR, c, feel);
        }
        parts[3].line(at, E, tune, 0.9, |t| {
            arch(84.0 + level, 14.0, t, 4 * BAR) + accent(t, BAR, Q, 6.0)
        });
        at += 8 * BAR;
    }

    song.marker(at, "Outro");
    let tonic = chord("F2 F3 A3 C4");
    let feel = Feel {
        crash: true,
        fill: false,
        smooth: false,
        level: 0.0,
    };
    groove_bar(&mut parts, at, &tonic, feel);
    parts[3].line(at, E, "A5:2 G5:2 F5:4", 0.9, |t| {
        90.0 - 6.0 * (t / Q) as f64
    });
    at += BAR;
    // Final hit: crash, kick, held tonic.
    let [drums, bass, keys, lead] = &mut parts[..] else {
        unreachable!()
    };
    drums.note(at, 2 * Q, CRASH, 112.0);
    drums.note(at, S, KICK, 112.0);
    bass.note(at, 2 * Q, tonic.bass, 96.0);
    for &k in &tonic.voicing {
        keys.note(at, 2 * Q, k, 80.0);
    }
    lead.note(at, 2 * Q, key("F5"), 88.0);

    song.parts = parts;
    song
}

// ---------------------------------------------------------------------------------------------
// waltz_34: G major waltz, 3/4 at 96 BPM, violin, piano, cello.
// ---------------------------------------------------------------------------------------------

fn waltz_34() -> Song {
    const BAR: u64 = 3 * Q;
    let mut song = Song::new("Little Waltz in G");
    song.meter(0, 3, 4);
    song.tempo(0, 96.0);
    let mut violin = Part::new("Violin", 0, 40); // Violin
    let mut piano = Part::new("Piano", 1, 0); // Acoustic Grand Piano
    let mut cello = Part::new("Cello", 2, 42); // Cello

    let a = chords(&[
        "G2 B3 D4 G4",  // G
        "E2 B3 E4 G4",  // Em
        "C3 C4 E4 G4",  // C
        "D3 A3 C4 F#4", // D7
        "G2 B3 D4 G4",  // G
        "E2 B3 E4 G4",  // Em
        "A2 A3 C4 E4",  // Am
        "D3 A3 C4 F#4", // D7
    ]);
    let b = chords(&[
        "C3 C4 E4 G4",  // C
        "D3 A3 C4 F#4", // D7
        "G2 B3 D4 G4",  // G
        "E2 B3 E4 G4",  // Em
        "C3 C4 E4 G4",  // C
        "D3 A3 C4 F#4", // D7
        "A2 A3 C4 E4",  // Am
        "D3 A3 C4 F#4", // D7
    ]);
    let a_tune = "B4:2 D5:1 | G5:2 F#5:1 | E5:2 C5:1 | D5:3 | \
                  B4:2 D5:1 | G5:2 B5:1 | A5:1 G5:1 E5:1 | F#5:2 D5:1";
    let b_tune = "E5:1 G5:1 C6:1 | C6:2 A5:1 | B5:2 G5:1 | E5:3 | \
                  E5:1 G5:1 C6:1 | C6:2 A5:1 | C6:1 B5:1 A5:1 | A5:2 F#5:1";

    // Oom-pah-pah: the bass note on one, the chord on two and three.
    let accompany = |piano: &mut Part, cello: &mut Part, at: u64, c: &Chord, level: f64| {
        piano.note(at, Q * 9 / 10, c.bass + 12, 68.0 + level);
        for beat in 1..3 {
            for (i, &k) in c.voicing.iter().enumerate() {
                let vel = 50.0 + level - 2.0 * i as f64 - 3.0 * (beat - 1) as f64;
                piano.note(at + beat * Q, Q * 6 / 10, k, vel);
            }
        }
        cello.note(at, 3 * Q * 95 / 100, c.bass, 62.0 + level);
    };

    let mut at = 0;
    let sections: [(&str, &[Chord], &str, f64); 4] = [
        ("A", &a, a_tune, -6.0),
        ("A", &a, a_tune, 0.0),
        ("B", &b, b_tune, 6.0),
        ("A", &a, a_tune, -2.0),
    ];
    for (name, progression, tune, level) in sections {
        song.marker(at, name);
        for (i, c) in progression.iter().enumerate() {
            accompany(&mut piano, &mut cello, at + i as u64 * BAR, c, level);
        }
        violin.line(at, Q, tune, 0.95, |t| {
            arch(72.0 + level, 16.0, t, 4 * BAR) + accent(t, BAR, BAR, 6.0)
        });
        at += 8 * BAR;
    }

    song.marker(at, "Coda");
    let tonic = chord("G2 B3 D4 G4");
    accompany(&mut piano, &mut cello, at, &tonic, -4.0);
    violin.line(at, Q, "D5:1 B4:1 G4:1", 0.95, |t| {
        70.0 - 5.0 * (t / Q) as f64
    });
    at += BAR;
    violin.note(at, 3 * Q, key("G4"), 58.0);
    piano.note(at, 3 * Q, tonic.bass + 12, 56.0);
    for &k in &tonic.voicing {
        piano.note(at, 3 * Q, k, 48.0);
    }
    cello.note(at, 3 * Q, tonic.bass, 54.0);

    song.parts = vec![violin, piano, cello];
    song
}

// ---------------------------------------------------------------------------------------------
// jig_68: D major jig, 6/8 at dotted quarter = 112, fiddle, guitar, bass, bodhrán-like drum.
// ---------------------------------------------------------------------------------------------

fn jig_68() -> Song {
    const BAR: u64 = 6 * E;
    const BEAT: u64 = 3 * E; // a dotted quarter
    let mut song = Song::new("The Tinker's Jig");
    song.meter(0, 6, 8);
    song.tempo(0, 112.0 * 1.5); // MIDI tempo counts quarters: dotted quarter = 112
    let mut fiddle = Part::new("Fiddle", 0, 110); // Fiddle
    let mut guitar = Part::new("Guitar", 1, 25); // Acoustic Guitar (steel)
    let mut bass = Part::new("Bass", 2, 32); // Acoustic Bass
    let mut drum = Part::drums();

    let a = chords(&[
        "D2 D3 F#3 A3", // D
        "G2 D3 G3 B3",  // G
        "D2 D3 F#3 A3", // D
        "A2 C#3 E3 A3", // A
        "D2 D3 F#3 A3", // D
        "G2 D3 G3 B3",  // G
        "A2 C#3 E3 A3", // A
        "D2 D3 F#3 A3", // D
    ]);
    let b = chords(&[
        "B2 D3 F#3 B3", // Bm
        "G2 D3 G3 B3",  // G
        "D2 D3 F#3 A3", // D
        "A2 C#3 E3 A3", // A
        "B2 D3 F#3 B3", // Bm
        "G2 D3 G3 B3",  // G
        "A2 C#3 E3 A3", // A
        "D2 D3 F#3 A3", // D
    ]);
    let a_tune = "F#5:1 E5:1 D5:1 A4:2 D5:1 | B4:1 A4:1 G4:1 B4:2 D5:1 | \
                  F#5:1 E5:1 D5:1 A4:1 B4:1 A4:1 | E5:1 F#5:1 G5:1 E5:2 C#5:1 | \
                  F#5:1 E5:1 D5:1 A4:2 D5:1 | G5:1 F#5:1 E5:1 D5:2 B4:1 | \
                  A4:1 B4:1 C#5:1 E5:2 C#5:1 | D5:2 A4:1 D5:3";
    let b_tune = "B5:1 A5:1 F#5:1 D5:2 F#5:1 | G5:1 F#5:1 E5:1 D5:2 B4:1 | \
                  A5:1 F#5:1 D5:1 A4:2 D5:1 | E5:1 F#5:1 G5:1 A5:2 G5:1 | \
                  B5:1 A5:1 F#5:1 D5:2 F#5:1 | G5:1 F#5:1 E5:1 D5:2 B4:1 | \
                  C#5:1 D5:1 E5:1 A4:2 C#5:1 | D5:2 A4:1 D5:3";

    let accompany = |parts: [&mut Part; 3], at: u64, c: &Chord, level: f64| {
        let [guitar, bass, drum] = parts;
        // Guitar: strums on each dotted-quarter beat and a lighter one on its last eighth.
        for &(pos, len, vel) in &[(0, 2, 72.0), (2, 1, 52.0), (3, 2, 64.0), (5, 1, 50.0)] {
            for (i, &k) in c.voicing.iter().enumerate() {
                let v = vel + level - 2.0 * i as f64;
                guitar.note(at + pos * E, len * E * 8 / 10, k, v);
            }
        }
        // Bass: root on the first beat, fifth on the second.
        bass.note(at, BEAT * 9 / 10, c.bass, 84.0 + level);
        bass.note(at + BEAT, BEAT * 9 / 10, c.bass + 7, 74.0 + level);
        // Hand drum: low on the beats, rim taps between.
        for step in 0..6 {
            let (k, v) = match step {
                0 => (LOW_TOM, 76.0),
                3 => (LOW_TOM, 66.0),
                _ => (SIDE_STICK, 38.0 + 4.0 * (step % 3) as f64),
            };
            drum.note(at + step * E, E / 2, k, v + level);
        }
    };

    let mut at = 0;
    let sections: [(&str, &[Chord], &str, f64); 5] = [
        ("A", &a, a_tune, -6.0),
        ("A", &a, a_tune, 0.0),
        ("B", &b, b_tune, 4.0),
        ("B", &b, b_tune, 8.0),
        ("A", &a, a_tune, 2.0),
    ];
    for (name, progression, tune, level) in sections {
        song.marker(at, name);
        for (i, c) in progression.iter().enumerate() {
            accompany(
                [&mut guitar, &mut bass, &mut drum],
                at + i as u64 * BAR,
                c,
                level,
            );
        }
        fiddle.line(at, E, tune, 0.85, |t| {
            arch(78.0 + level, 12.0, t, 4 * BAR) + accent(t, BAR, BEAT, 10.0)
        });
        at += 8 * BAR;
    }
    // Final chord.
    let tonic = chord("D2 D3 F#3 A3");
    fiddle.note(at, BAR, key("D5"), 84.0);
    for &k in &tonic.voicing {
        guitar.note(at, BAR, k, 70.0);
    }
    bass.note(at, BAR, tonic.bass, 86.0);
    drum.note(at, E / 2, LOW_TOM, 84.0);

    song.parts = vec![fiddle, guitar, bass, drum];
    song
}

// ---------------------------------------------------------------------------------------------
// tempo_ramp: A minor, 4/4, 84 BPM, accelerando to 132, ritardando to 66 at the end.
// ---------------------------------------------------------------------------------------------

/// Plays the tempo-ramp rhythm section for bar chord `c` from `at`: piano eighth-note
/// arpeggio, held strings, bass in quarters, and drums when `drums` is above 0 (1: kick and hat,
/// 2: with snare).
fn ramp_bar(parts: &mut [Part], at: u64, c: &Chord, drums: u8, level: f64) {
    let [_, piano, strings, bass, kit] = parts else {
        unreachable!("the ramp has five parts")
    };
    // Arpeggio over the chord's root, fifth, octave and tenth (the third an octave up).
    let root = c.voicing[0];
    let third = c.voicing[1] - root;
    let tones = [root, root + 7, root + 12, root + 12 + third];
    for (i, &t) in [0, 1, 2, 3, 2, 1, 2, 1].iter().enumerate() {
        let pos = i as u64 * E;
        let vel = 56.0 + level + accent(pos, 4 * Q, Q, 8.0);
        piano.note(at + pos, E * 9 / 10, tones[t], vel);
    }
    for &k in &c.voicing {
        strings.note(at, 4 * Q - S, k + 12, 52.0 + level);
    }
    for beat in 0..4 {
        let k = if beat == 2 { c.bass + 7 } else { c.bass };
        bass.note(
            at + beat * Q,
            Q * 8 / 10,
            k,
            80.0 + level + accent(beat * Q, 4 * Q, Q, 8.0),
        );
    }
    if drums > 0 {
        kit.note(at, S, KICK, 96.0 + level);
        kit.note(at + 2 * Q, S, KICK, 90.0 + level);
        for step in 0..8 {
            let vel = if step % 2 == 0 { 70.0 } else { 52.0 };
            kit.note(at + step * E, S, CLOSED_HAT, vel + level);
        }
        if drums > 1 {
            kit.note(at + Q, S, SNARE, 98.0 + level);
            kit.note(at + 3 * Q, S, SNARE, 102.0 + level);
        }
    }
}

fn tempo_ramp() -> Song {
    const BAR: u64 = 4 * Q;
    let mut song = Song::new("Gathering Pace");
    song.meter(0, 4, 4);
    let mut parts = vec![
        Part::new("Flute", 0, 73),   // Flute
        Part::new("Piano", 1, 0),    // Acoustic Grand Piano
        Part::new("Strings", 2, 48), // String Ensemble 1
        Part::new("Bass", 3, 43),    // Contrabass
        Part::drums(),
    ];
    let a = chords(&[
        "A2 A3 C4 E4",  // Am
        "F2 F3 A3 C4",  // F
        "C3 C4 E4 G4",  // C
        "G2 G3 B3 D4",  // G
        "A2 A3 C4 E4",  // Am
        "F2 F3 A3 C4",  // F
        "G2 G3 B3 D4",  // G
        "E2 E3 G#3 B3", // E
    ]);
    let climb = chords(&[
        "D2 D3 F3 A3",  // Dm
        "A2 A3 C4 E4",  // Am
        "F2 F3 A3 C4",  // F
        "E2 E3 G#3 B3", // E
    ]);
    let ending = chords(&[
        "A2 A3 C4 E4",  // Am
        "F2 F3 A3 C4",  // F
        "E2 E3 G#3 B3", // E
        "A2 A3 C4 E4",  // Am
    ]);
    let a_tune = "E5:4 C5:2 A4:2 | F5:4 C5:2 A4:2 | G5:4 E5:2 C5:2 | D5:6 B4:2 | \
                  E5:4 C5:2 A4:2 | A5:4 F5:2 C5:2 | B4:2 D5:2 G5:2 F5:2 | E5:4 D5:2 B4:2";
    let climb_tune = "D5:2 F5:2 A5:4 | C6:2 A5:2 E5:4 | F5:2 A5:2 C6:4 | B5:4 G#5:4";
    let ending_tune = "E5:4 C5:2 A4:2 | A4:4 C5:4 | B4:4 G#4:4 | A4:8";

    let mut at = 0;
    // Bars 1–8 steady at 84 BPM, without flute or drums.
    song.marker(at, "A (84 BPM)");
    song.tempo(at, 84.0);
    for (i, c) in a.iter().enumerate() {
        ramp_bar(&mut parts, at + i as u64 * BAR, c, 0, -8.0);
    }
    at += 8 * BAR;

    // Bars 9–20: accelerando, a tempo change on every beat from 84 to 132 BPM.
    song.marker(at, "A and climb (accelerando)");
    let ramp_beats: u32 = 12 * 4;
    for beat in 0..ramp_beats {
        let bpm = 84.0 + (132.0 - 84.0) * f64::from(beat + 1) / f64::from(ramp_beats);
        song.tempo(at + u64::from(beat) * Q, bpm);
    }
    for (i, c) in a.iter().chain(&climb).enumerate() {
        ramp_bar(&mut parts, at + i as u64 * BAR, c, 1, -4.0 + i as f64);
    }
    let flute = |t: u64, base: f64| arch(base, 12.0, t, 4 * BAR) + accent(t, BAR, Q, 6.0);
    let end = parts[0].line(at, E, a_tune, 0.92, |t| flute(t, 74.0));
    parts[0].line(end, E, climb_tune, 0.92, |t| flute(t, 84.0));
    at += 12 * BAR;

    // Bars 21–28: a tempo at 132 BPM, full drums.
    song.marker(at, "A (132 BPM)");
    song.tempo(at, 132.0);
    parts[4].note(at, Q, CRASH, 108.0);
    for (i, c) in a.iter().enumerate() {
        ramp_bar(&mut parts, at + i as u64 * BAR, c, 2, 8.0);
    }
    parts[0].line(at, E, a_tune, 0.92, |t| flute(t, 90.0));
    at += 8 * BAR;

    // Bars 29–32: ritardando from 132 to 66 BPM over the cadence, a change on every beat.
    song.marker(at, "Ending (ritardando)");
    let rit_beats: u32 = 4 * 4;
    for beat in 0..rit_beats {
        let bpm = 132.0 - (132.0 - 66.0) * f64::from(beat + 1) / f64::from(rit_beats);
        song.tempo(at + u64::from(beat) * Q, bpm);
    }
    parts[4].note(at, Q, CRASH, 100.0);
    for (i, c) in ending.iter().take(3).enumerate() {
        ramp_bar(&mut parts, at + i as u64 * BAR, c, 1, 4.0 - 6.0 * i as f64);
    }
    parts[0].line(at, E, ending_tune, 0.95, |t| 88.0 - 2.0 * (t / Q) as f64);
    // The last bar: one held chord.
    let last = at + 3 * BAR;
    let tonic = &ending[3];
    let [_, piano, strings, bass, kit] = &mut parts[..] else {
        unreachable!()
    };
    for &k in &tonic.voicing {
        piano.note(last, BAR, k, 60.0);
        strings.note(last, BAR, k + 12, 56.0);
    }
    bass.note(last, BAR, tonic.bass, 70.0);
    kit.note(last, S, KICK, 80.0);

    song.parts = parts;
    song
}

// ---------------------------------------------------------------------------------------------
// calm_and_loud: E minor, 4/4 at 100 BPM; a quiet piano-and-pad half, then a loud band half.
// ---------------------------------------------------------------------------------------------

fn calm_and_loud() -> Song {
    const BAR: u64 = 4 * Q;
    let mut song = Song::new("Still Water, Open Sea");
    song.meter(0, 4, 4);
    song.tempo(0, 100.0);
    let mut melody = Part::new("Melody", 0, 73); // Flute (quiet half)
    let mut piano = Part::new("Piano", 1, 0); // Acoustic Grand Piano
    let mut pad = Part::new("Pad", 2, 89); // Pad 2 (warm)
    let mut guitar = Part::new("Guitar", 3, 29); // Overdriven Guitar
    let mut bass = Part::new("Bass", 4, 34); // Electric Bass (pick)
    let mut lead = Part::new("Lead", 5, 30); // Distortion Guitar
    let mut drums = Part::drums();

    let progression = chords(&[
        "E2 E3 G3 B3",  // Em
        "C2 C3 E3 G3",  // C
        "G2 G3 B3 D4",  // G
        "D2 D3 F#3 A3", // D
    ]);
    let tune = "B4:2 E5:2 G5:2 F#5:2 | E5:4 G5:2 E5:2 | D5:2 G5:2 B5:2 A5:2 | F#5:6 r:2 | \
                B4:2 E5:2 G5:2 F#5:2 | G5:2 E5:2 C5:2 E5:2 | D5:4 B4:2 D5:2 | A4:6 r:2";
    let climax = "B5:8 | C6:4 B5:4 | G5:4 B5:4 | A5:8";

    // Quiet: piano arpeggio in eighths, a soft pad; 4 bars alone, then the tune on flute.
    let mut at = 0;
    song.marker(at, "Calm");
    for bar in 0..12u64 {
        let c = &progression[(bar % 4) as usize];
        let start = at + bar * BAR;
        let tones = [c.bass + 12, c.voicing[1], c.voicing[2], c.voicing[1] + 12];
        for (i, &t) in [0, 1, 2, 3, 2, 1, 2, 1].iter().enumerate() {
            let pos = i as u64 * E;
            let vel = arch(34.0, 8.0, bar * BAR + pos, 4 * BAR) + accent(pos, BAR, Q, 6.0);
            piano.note(start + pos, E * 2, tones[t], vel);
        }
        for &k in &c.voicing {
            pad.note(start, BAR - S, k + 12, 30.0);
        }
    }
    melody.line(at + 4 * BAR, E, tune, 0.95, |t| {
        arch(44.0, 10.0, t, 4 * BAR) + accent(t, BAR, Q, 4.0)
    });
    at += 12 * BAR;

    // Loud: the same tune on distortion guitar over drums, power chords and picked bass.
    song.marker(at, "Loud");
    let loud_bars = 12u64;
    for bar in 0..loud_bars {
        let c = &progression[(bar % 4) as usize];
        let start = at + bar * BAR;
        let section_start = bar % 8 == 0 && bar < 9;
        if section_start {
            drums.note(start, Q, CRASH, 124.0);
        }
        for &(step, vel) in &[(0, 124.0), (3, 104.0), (8, 118.0), (10, 108.0)] {
            drums.note(start + step * S, S, KICK, vel);
        }
        drums.note(start + 4 * S, S, SNARE, 120.0);
        drums.note(start + 12 * S, S, SNARE, 124.0);
        for step in (0..16).step_by(2) {
            if section_start && step == 0 {
                continue;
            }
            let (k, v) = if step % 4 == 0 {
                (OPEN_HAT, 104.0)
            } else {
                (PEDAL_HAT, 92.0)
            };
            drums.note(start + step * S, S, k, v);
        }
        let root = c.bass + 12;
        for i in 0..8u64 {
            let vel = 106.0 + accent(i * E, BAR, Q, 10.0);
            for k in [root, root + 7, root + 12] {
                guitar.note(start + i * E, E * 8 / 10, k, vel);
            }
            bass.note(start + i * E, E * 8 / 10, c.bass, vel + 4.0);
        }
    }
    let end = lead.line(at, E, tune, 0.95, |t| {
        arch(106.0, 12.0, t, 4 * BAR) + accent(t, BAR, Q, 6.0)
    });
    lead.line(end, E, climax, 0.95, |t| 116.0 + accent(t, BAR, Q, 6.0));
    at += loud_bars * BAR;

    // Final hit.
    drums.note(at, 2 * Q, CRASH, 127.0);
    drums.note(at, S, KICK, 127.0);
    let tonic = &progression[0];
    for k in [tonic.bass + 12, tonic.bass + 19, tonic.bass + 24] {
        guitar.note(at, 2 * Q, k, 118.0);
    }
    bass.note(at, 2 * Q, tonic.bass, 120.0);
    lead.note(at, 2 * Q, key("E5"), 118.0);

    song.parts = vec![melody, piano, pad, guitar, bass, lead, drums];
    song
}

/// Every bundled song, composed: `(file name, Standard MIDI File bytes)`, in a fixed order.
pub fn compose_all() -> Vec<(&'static str, Vec<u8>)> {
    vec![
        ("groove_44.mid", groove_44().to_bytes()),
        ("waltz_34.mid", waltz_34().to_bytes()),
        ("jig_68.mid", jig_68().to_bytes()),
        ("tempo_ramp.mid", tempo_ramp().to_bytes()),
        ("calm_and_loud.mid", calm_and_loud().to_bytes()),
    ]
}

/// Writes every song of [`compose_all`] into `dir` (created if missing); returns the paths.
pub fn write_all(dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir)?;
    compose_all()
        .into_iter()
        .map(|(name, bytes)| {
            let path = dir.join(name);
            std::fs::write(&path, bytes)?;
            Ok(path)
        })
        .collect()
}

fn main() -> std::io::Result<()> {
    let dir = std::env::args_os()
        .nth(1)
        .map_or_else(|| PathBuf::from("songs"), PathBuf::from);
    for path in write_all(&dir)? {
        println!("wrote {}", path.display());
    }
    Ok(())
}
