//! Writes short pieces in the meters the shared MIDI files and the bundled songs lack — 2/4, 6/8
//! without drums, 9/8 and 2/2 — as Standard MIDI Files, for the recording accuracy test
//! (`tests/recordings/accuracy.py` renders them with FluidSynth and tracks their beats).
//!
//! Run `cargo run --example meter_songs -- DIR`. Touch this to add a meter or a texture. Every
//! piece is deterministic (no clock, no randomness beyond a fixed-seed generator): a chord per
//! bar, a bass, an accompaniment figure, a melody walking over chord and scale tones, and drums
//! where the style has them. The notated beat is a quarter in 2/4, a dotted quarter in 6/8 and
//! 9/8, a half in 2/2.

use std::path::{Path, PathBuf};

use midly::num::{u4, u7, u15, u24, u28};
use midly::{Format, Header, MetaMessage, MidiMessage, Smf, Timing, TrackEvent, TrackEventKind};

/// Ticks per quarter note.
const TPQ: u64 = 480;

/// One piece: its meter, tempo and texture.
#[derive(Clone, Copy, Debug)]
struct Piece {
    file: &'static str,
    numerator: u8,
    denominator: u8,
    /// Notated beats a minute.
    beat_bpm: f64,
    /// Ticks in a notated beat.
    beat_ticks: u64,
    beats_per_bar: u64,
    /// Subdivisions of a beat in the accompaniment (2 or 3).
    subdivision: u64,
    bars: usize,
    /// Tonic as a MIDI key, and whether the key is minor.
    tonic: u8,
    minor: bool,
    /// General MIDI programs: melody, accompaniment, bass.
    programs: [u8; 3],
    drums: bool,
    seed: u64,
}

const PIECES: [Piece; 4] = [
    Piece {
        file: "march_24.mid",
        numerator: 2,
        denominator: 4,
        beat_bpm: 108.0,
        beat_ticks: TPQ,
        beats_per_bar: 2,
        subdivision: 2,
        bars: 32,
        tonic: 58,
        minor: false,
        programs: [56, 61, 58],
        drums: true,
        seed: 24,
    },
    Piece {
        file: "barcarolle_68.mid",
        numerator: 6,
        denominator: 8,
        beat_bpm: 58.0,
        beat_ticks: 3 * TPQ / 2,
        beats_per_bar: 2,
        subdivision: 3,
        bars: 26,
        tonic: 57,
        minor: true,
        programs: [71, 0, 32],
        drums: false,
        seed: 68,
    },
    Piece {
        file: "slip_jig_98.mid",
        numerator: 9,
        denominator: 8,
        beat_bpm: 96.0,
        beat_ticks: 3 * TPQ / 2,
        beats_per_bar: 3,
        subdivision: 3,
        bars: 28,
        tonic: 62,
        minor: false,
        programs: [110, 25, 32],
        drums: true,
        seed: 98,
    },
    Piece {
        file: "cut_time_22.mid",
        numerator: 2,
        denominator: 2,
        beat_bpm: 76.0,
        beat_ticks: 2 * TPQ,
        beats_per_bar: 2,
        subdivision: 2,
        bars: 30,
        tonic: 60,
        minor: false,
        programs: [73, 0, 43],
        drums: false,
        seed: 22,
    },
];

/// Scale degrees (0-based) of the chord roots, a bar each, repeated as needed.
const PROGRESSION: [usize; 8] = [0, 3, 4, 0, 5, 1, 4, 0];

/// A small deterministic generator (64-bit linear congruential, high bits).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self, n: u64) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 33) % n
    }
}

/// The key of scale degree `degree` (any integer) above `tonic`.
fn degree_key(tonic: u8, minor: bool, degree: i64) -> u8 {
    let steps: [i64; 7] = if minor {
        [0, 2, 3, 5, 7, 8, 10]
    } else {
        [0, 2, 4, 5, 7, 9, 11]
    };
    let octave = degree.div_euclid(7);
    let step = steps[degree.rem_euclid(7) as usize];
    (i64::from(tonic) + 12 * octave + step).clamp(0, 127) as u8
}

/// A note: start and length in ticks, channel, key, velocity.
type Note = (u64, u64, u8, u8, u8);

fn compose(p: &Piece) -> Vec<Note> {
    let mut rng = Lcg(p.seed);
    let mut notes = Vec::new();
    let bar_ticks = p.beat_ticks * p.beats_per_bar;
    let sub = p.beat_ticks / p.subdivision;
    let mut melody_degree: i64 = 7;
    for bar in 0..p.bars {
        let start = bar as u64 * bar_ticks;
        let root = PROGRESSION[bar % PROGRESSION.len()] as i64;
        let chord = [root, root + 2, root + 4];
        let last = bar + 1 == p.bars;
        // Bass: the root on the downbeat, the fifth on the bar's middle (or last) beat.
        let bass = |d: i64| degree_key(p.tonic - 24, p.minor, d);
        notes.push((start, p.beat_ticks - 20, 2, bass(root), 96));
        if !last {
            for beat in 1..p.beats_per_bar {
                let d = if beat == p.beats_per_bar - 1 {
                    root + 4
                } else {
                    root
                };
                notes.push((
                    start + beat * p.beat_ticks,
                    p.beat_ticks - 20,
                    2,
                    bass(d),
                    80,
                ));
            }
        }
        // Accompaniment: chord tones on every subdivision but the beat's first (arpeggios
        // in compound meters, off-beat chords in simple ones).
        for beat in 0..p.beats_per_bar {
            for s in 0..p.subdivision {
                let at = start + beat * p.beat_ticks + s * sub;
                if last && beat > 0 {
                    break;
                }
                if p.subdivision == 3 {
                    let d = chord[s as usize];
                    let v = if s == 0 { 78 } else { 58 };
                    notes.push((at, sub - 10, 1, degree_key(p.tonic - 12, p.minor, d), v));
                } else if s == 1 {
                    for &d in &chord {
                        notes.push((at, sub - 10, 1, degree_key(p.tonic - 12, p.minor, d), 62));
                    }
                }
            }
        }
        // Melody: a long note on the downbeat, then a walk over the bar's subdivisions.
        let target = chord[rng.next(3) as usize] + 7;
        melody_degree = if (melody_degree - target).abs() > 4 {
            target
        } else {
            melody_degree
        };
        let mut at = start;
        let end = if last {
            start + p.beat_ticks
        } else {
            start + bar_ticks
        };
        while at < end {
            let on_beat = (at - start).is_multiple_of(p.beat_ticks);
            let len = if on_beat && rng.next(3) == 0 {
                p.beat_ticks
            } else if rng.next(4) == 0 {
                2 * sub
            } else {
                sub
            };
            let len = len.min(end - at);
            let velocity = if at == start {
                100
            } else if on_beat {
                88
            } else {
                72
            };
            let key = degree_key(p.tonic, p.minor, melody_degree);
            notes.push((at, len - 15, 0, key, velocity));
            melody_degree += [-1, 1, -2, 2, 1, -1][rng.next(6) as usize];
            melody_degree = melody_degree.clamp(4, 13);
            at += len;
        }
        if p.drums {
            for beat in 0..p.beats_per_bar {
                let at = start + beat * p.beat_ticks;
                if last && beat > 0 {
                    break;
                }
                let (key, v) = if beat == 0 {
                    (36, 110)
                } else if p.subdivision == 3 {
                    (45, 84)
                } else {
                    (38, 96)
                };
                notes.push((at, 60, 9, key, v));
                for s in 1..p.subdivision {
                    notes.push((at + s * sub, 40, 9, 42, 54));
                }
            }
        }
    }
    notes
}

fn meta(message: MetaMessage<'_>) -> TrackEventKind<'_> {
    TrackEventKind::Meta(message)
}

fn encode(mut events: Vec<(u64, u8, TrackEventKind<'_>)>, end: u64) -> Vec<TrackEvent<'_>> {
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

fn to_bytes(p: &Piece) -> Vec<u8> {
    let notes = compose(p);
    let end = notes.iter().map(|n| n.0 + n.1).max().unwrap_or(0);
    let quarter_bpm = p.beat_bpm * p.beat_ticks as f64 / TPQ as f64;
    let us_per_quarter = (60_000_000.0 / quarter_bpm).round() as u32;
    let clocks = (24 * p.beat_ticks / TPQ) as u8;
    let conductor = vec![
        (0, 0, meta(MetaMessage::TrackName(p.file.as_bytes()))),
        (
            0,
            0,
            meta(MetaMessage::TimeSignature(
                p.numerator,
                p.denominator.trailing_zeros() as u8,
                clocks,
                8,
            )),
        ),
        (0, 0, meta(MetaMessage::Tempo(u24::new(us_per_quarter)))),
    ];
    let mut tracks = vec![encode(conductor, end)];
    for channel in [0u8, 1, 2, 9] {
        let mut events: Vec<(u64, u8, TrackEventKind)> = Vec::new();
        if channel != 9 {
            events.push((
                0,
                1,
                TrackEventKind::Midi {
                    channel: u4::new(channel),
                    message: MidiMessage::ProgramChange {
                        program: u7::new(p.programs[usize::from(channel)]),
                    },
                },
            ));
        }
        for &(start, len, ch, key, velocity) in notes.iter().filter(|n| n.2 == channel) {
            let midi = |message| TrackEventKind::Midi {
                channel: u4::new(ch),
                message,
            };
            events.push((
                start,
                3,
                midi(MidiMessage::NoteOn {
                    key: u7::new(key),
                    vel: u7::new(velocity),
                }),
            ));
            events.push((
                start + len,
                2,
                midi(MidiMessage::NoteOff {
                    key: u7::new(key),
                    vel: u7::new(0),
                }),
            ));
        }
        if events.len() > 1 || channel != 9 {
            tracks.push(encode(events, end));
        }
    }
    let smf = Smf {
        header: Header::new(Format::Parallel, Timing::Metrical(u15::new(TPQ as u16))),
        tracks,
    };
    let mut bytes = Vec::new();
    smf.write_std(&mut bytes).expect("writing to memory");
    bytes
}

fn write_all(dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir)?;
    PIECES
        .iter()
        .map(|p| {
            let path = dir.join(p.file);
            std::fs::write(&path, to_bytes(p))?;
            Ok(path)
        })
        .collect()
}

fn main() -> std::io::Result<()> {
    let dir = std::env::args_os()
        .nth(1)
        .map_or_else(|| PathBuf::from("target/meter-songs"), PathBuf::from);
    for path in write_all(&dir)? {
        println!("wrote {}", path.display());
    }
    Ok(())
}
