//! The analysis benchmark's input and our side of `benches/compare_midi.py`.
//!
//! `cargo run --release --example make_long_song [-- PATH]` writes a deterministic 30-minute,
//! 11-track (conductor + 10 parts), ~20,000-note Standard MIDI File to `PATH` (default
//! `target/bench/long.mid`): tempo changes every 16 bars, meter changes (4/4, 3/4, 6/8) every 32,
//! running status and note-on-velocity-0 note-offs as most sequencers write them, some controllers
//! and pitch bends for the parser to skip. `benches/analysis.rs` makes the same file.
//!
//! `make_long_song --time RUNS PATH` loads `PATH` with [`pirouette::midi::load_score`] `RUNS`
//! times (read, parse, tempo map, beats, downbeats, onsets: what `pirouette analyze` needs) and
//! prints one JSON line of timings, the median among them; `benches/compare_midi.py` runs this
//! next to symusic and pretty_midi.
//!
//! `make_long_song --minutes N PATH` writes the same kind of song, `N` minutes long (at least one
//! bar): `benches/export_memory.rs` makes songs of 1 to 120 minutes with it.
//!
//! Touch this when the benchmark should stress something else. Limits: the music is noise made
//! from chord tones by a fixed pseudo-random sequence; it is meant to be parsed, not heard.

use std::path::{Path, PathBuf};
use std::time::Instant;

use midly::num::{u4, u7, u14, u15, u24, u28};
use midly::{Format, Header, MetaMessage, MidiMessage, Smf, Timing, TrackEvent, TrackEventKind};

/// Ticks per quarter note of the long song.
const TPQ: u64 = 480;
/// The song runs until at least this long.
pub const LENGTH_S: f64 = 30.0 * 60.0;
/// Where the benchmark expects the song.
pub const DEFAULT_PATH: &str = "target/bench/long.mid";

/// Tempos of successive 16-bar sections, in quarters per minute.
const TEMPOS_BPM: [f64; 7] = [120.0, 132.0, 108.0, 96.0, 144.0, 126.0, 112.0];
/// Meters of successive 32-bar stretches.
const METERS: [(u8, u8); 3] = [(4, 4), (3, 4), (6, 8)];

/// A small deterministic pseudo-random sequence (xorshift64*), so the file never changes.
struct Sequence(u64);

impl Sequence {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    /// True with probability `p`.
    fn chance(&mut self, p: f64) -> bool {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64 <= p
    }

    /// A value in `0..n`.
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
}

/// How one part fills a bar: a note every `step` ticks with probability `chance`.
struct Voice {
    name: &'static str,
    channel: u8,
    program: u8,
    step: u64,
    chance: f64,
    /// Lowest key; notes are chord tones from here up `span` semitones.
    low: u8,
    span: u8,
    /// Notes struck together (chords).
    stack: usize,
}

const VOICES: [Voice; 10] = [
    Voice {
        name: "Drums",
        channel: 9,
        program: 0,
        step: TPQ / 2,
        chance: 0.55,
        low: 35,
        span: 12,
        stack: 1,
    },
    Voice {
        name: "Bass",
        channel: 0,
        program: 33,
        step: TPQ,
        chance: 0.8,
        low: 28,
        span: 12,
        stack: 1,
    },
    Voice {
        name: "Piano chords",
        channel: 1,
        program: 0,
        step: 2 * TPQ,
        chance: 0.6,
        low: 52,
        span: 12,
        stack: 3,
    },
    Voice {
        name: "Arpeggio",
        channel: 2,
        program: 46,
        step: TPQ / 2,
        chance: 0.35,
        low: 60,
        span: 24,
        stack: 1,
    },
    Voice {
        name: "Melody",
        channel: 3,
        program: 73,
        step: TPQ / 2,
        chance: 0.3,
        low: 67,
        span: 17,
        stack: 1,
    },
    Voice {
        name: "Counter melody",
        channel: 4,
        program: 71,
        step: TPQ,
        chance: 0.4,
        low: 55,
        span: 12,
        stack: 1,
    },
    Voice {
        name: "Pad",
        channel: 5,
        program: 89,
        step: 8 * TPQ,
        chance: 1.0,
        low: 48,
        span: 12,
        stack: 2,
    },
    Voice {
        name: "Strings",
        channel: 6,
        program: 48,
        step: 2 * TPQ,
        chance: 0.5,
        low: 55,
        span: 19,
        stack: 1,
    },
    Voice {
        name: "Brass",
        channel: 7,
        program: 61,
        step: TPQ,
        chance: 0.15,
        low: 55,
        span: 12,
        stack: 1,
    },
    Voice {
        name: "Shaker",
        channel: 9,
        program: 0,
        step: TPQ / 2,
        chance: 0.1,
        low: 69,
        span: 2,
        stack: 1,
    },
];

/// Chord roots (semitones above C) of the bar-by-bar progression I–vi–IV–V, and their qualities.
const PROGRESSION: [(u8, bool); 4] = [(0, true), (9, false), (5, true), (7, true)];

/// The long song as Standard MIDI File bytes (format 1), [`LENGTH_S`] long. Deterministic.
pub fn long_song() -> Vec<u8> {
    long_song_of(LENGTH_S)
}

/// A song like [`long_song`] that runs until at least `length_s` (whole bars; at least one).
/// Deterministic, and each is the start of every longer one.
pub fn long_song_of(length_s: f64) -> Vec<u8> {
    let mut seq = Sequence(0x9E37_79B9_7F4A_7C15);
    // (tick, rank, event) per track; rank orders events at one tick (meta, program, off, on).
    let mut tracks: Vec<Vec<(u64, u8, TrackEventKind<'static>)>> = vec![vec![(
        0,
        0,
        TrackEventKind::Meta(MetaMessage::TrackName(b"Long benchmark song")),
    )]];
    for v in &VOICES {
        let channel = u4::new(v.channel);
        let mut events = vec![(
            0,
            0,
            TrackEventKind::Meta(MetaMessage::TrackName(v.name.as_bytes())),
        )];
        if v.channel != 9 {
            let message = MidiMessage::ProgramChange {
                program: u7::new(v.program),
            };
            events.push((0, 1, TrackEventKind::Midi { channel, message }));
            let message = MidiMessage::Controller {
                controller: u7::new(7),
                value: u7::new(100),
            };
            events.push((0, 1, TrackEventKind::Midi { channel, message }));
        }
        tracks.push(events);
    }

    let (mut tick, mut time_s, mut bar) = (0u64, 0.0f64, 0u64);
    while time_s < length_s || bar == 0 {
        let section = bar / 16;
        let bpm = TEMPOS_BPM[(section % TEMPOS_BPM.len() as u64) as usize];
        let (numerator, denominator) = METERS[((bar / 32) % METERS.len() as u64) as usize];
        let conductor = &mut tracks[0];
        if bar % 16 == 0 {
            let us = u24::new((60_000_000.0 / bpm).round() as u32);
            conductor.push((tick, 0, TrackEventKind::Meta(MetaMessage::Tempo(us))));
        }
        if bar % 32 == 0 {
            let exponent = denominator.trailing_zeros() as u8;
            let clocks = if numerator % 3 == 0 && numerator > 3 {
                36
            } else {
                24
            };
            let sig = MetaMessage::TimeSignature(numerator, exponent, clocks, 8);
            conductor.push((tick, 0, TrackEventKind::Meta(sig)));
        }
        let bar_ticks = u64::from(numerator) * 4 * TPQ / u64::from(denominator);
        let transpose = (section % 5) as u8;
        let (root, major) = PROGRESSION[(bar % 4) as usize];
        let third = if major { 4 } else { 3 };
        let pitch_classes = [
            (root + transpose) % 12,
            (root + transpose + third) % 12,
            (root + transpose + 7) % 12,
        ];

        for (t, v) in VOICES.iter().enumerate() {
            let channel = u4::new(v.channel);
            let events = &mut tracks[t + 1];
            // Chord tones of this voice's range, low to high.
            let tones: Vec<u8> = (v.low..v.low + v.span)
                .filter(|k| v.channel == 9 || pitch_classes.contains(&(k % 12)))
                .collect();
            let mut at = 0;
            while at < bar_ticks {
                if seq.chance(v.chance) {
                    let len = (v.step.min(bar_ticks - at) * (5 + seq.below(5)) / 10).max(1);
                    let first = seq.below(tones.len() as u64) as usize;
                    for s in 0..v.stack.min(tones.len()) {
                        let key = u7::new(tones[(first + s) % tones.len()]);
                        let vel = u7::new(40 + seq.below(80) as u8);
                        let on = MidiMessage::NoteOn { key, vel };
                        let off = MidiMessage::NoteOn {
                            key,
                            vel: u7::new(0),
                        };
                        events.push((
                            tick + at,
                            3,
                            TrackEventKind::Midi {
                                channel,
                                message: on,
                            },
                        ));
                        events.push((
                            tick + at + len,
                            2,
                            TrackEventKind::Midi {
                                channel,
                                message: off,
                            },
                        ));
                    }
                }
                at += v.step;
            }
            // Expression on the pad every bar; a pitch-bend scoop on the melody every 8 bars.
            if v.name == "Pad" {
                let value = u7::new(60 + (bar % 8) as u8 * 8);
                let message = MidiMessage::Controller {
                    controller: u7::new(11),
                    value,
                };
                events.push((tick, 1, TrackEventKind::Midi { channel, message }));
            }
            if v.name == "Melody" && bar % 8 == 0 {
                for (i, bend) in [6192u16, 7192, 8192].into_iter().enumerate() {
                    let message = MidiMessage::PitchBend {
                        bend: midly::PitchBend(u14::new(bend)),
                    };
                    events.push((
                        tick + i as u64 * TPQ / 8,
                        1,
                        TrackEventKind::Midi { channel, message },
                    ));
                }
            }
        }
        tick += bar_ticks;
        time_s += bar_ticks as f64 / TPQ as f64 * 60.0 / bpm;
        bar += 1;
    }

    let tracks: Vec<Vec<TrackEvent>> = tracks
        .into_iter()
        .map(|events| encode_track(events, tick))
        .collect();
    let mut smf = Smf::new(Header::new(
        Format::Parallel,
        Timing::Metrical(u15::new(TPQ as u16)),
    ));
    smf.tracks = tracks;
    let mut bytes = Vec::new();
    smf.write_std(&mut bytes)
        .expect("writing to a Vec cannot fail");
    bytes
}

/// Sorts by (tick, rank), stably, into delta times, and ends the track at `end`.
fn encode_track(
    mut events: Vec<(u64, u8, TrackEventKind<'static>)>,
    end: u64,
) -> Vec<TrackEvent<'static>> {
    events.sort_by_key(|&(tick, rank, _)| (tick, rank));
    let mut last = 0;
    let mut track: Vec<TrackEvent> = events
        .into_iter()
        .map(|(tick, _, kind)| {
            let delta = u28::new((tick - last) as u32);
            last = tick;
            TrackEvent { delta, kind }
        })
        .collect();
    track.push(TrackEvent {
        delta: u28::new((end.max(last) - last) as u32),
        kind: TrackEventKind::Meta(MetaMessage::EndOfTrack),
    });
    track
}

/// Writes [`long_song`] to `path` unless a file with the same bytes is there already.
pub fn ensure_long_song(path: &Path) -> std::io::Result<()> {
    ensure_song(path, &long_song())
}

/// Writes `bytes` to `path` unless a file with the same bytes is there already.
pub fn ensure_song(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    if std::fs::read(path).is_ok_and(|old| old == bytes) {
        return Ok(());
    }
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    std::fs::write(path, bytes)
}

/// Median of `samples` (sorted in place).
fn median(samples: &mut [f64]) -> f64 {
    samples.sort_by(f64::total_cmp);
    let n = samples.len();
    if n % 2 == 1 {
        samples[n / 2]
    } else {
        (samples[n / 2 - 1] + samples[n / 2]) / 2.0
    }
}

/// Times `runs` loads of `path` and prints the JSON line `benches/compare_midi.py` reads.
fn time_loads(path: &Path, runs: usize) -> Result<(), String> {
    let load = |path: &Path| pirouette::midi::load_score(path).map_err(|e| e.to_string());
    let score = load(path)?; // warm the page cache and check the file
    let mut analyse_ms = Vec::with_capacity(runs);
    let mut json_ms = Vec::with_capacity(runs);
    let mut checksum = 0.0;
    for _ in 0..runs {
        let start = Instant::now();
        let s = load(path)?;
        // Beats and onsets are computed by the load; read them as a caller would.
        checksum += s.beats_s().iter().sum::<f64>() + s.onsets_s().iter().sum::<f64>();
        analyse_ms.push(start.elapsed().as_secs_f64() * 1e3);

        let start = Instant::now();
        let s = load(path)?;
        let json = s.analysis_json();
        checksum += json["end_time_s"].as_f64().unwrap_or(0.0);
        json_ms.push(start.elapsed().as_secs_f64() * 1e3);
    }
    println!(
        "{{\"runs\": {runs}, \"median_ms\": {:.4}, \"min_ms\": {:.4}, \"json_median_ms\": {:.4}, \
         \"notes\": {}, \"beats\": {}, \"onsets\": {}, \"end_time_s\": {:.3}, \"checksum\": {checksum:.3}}}",
        median(&mut analyse_ms),
        analyse_ms[0],
        median(&mut json_ms),
        score.notes().len(),
        score.beats_s().len(),
        score.onsets_s().len(),
        score.end_time_s(),
    );
    Ok(())
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.as_slice() {
        [flag, runs, path] if flag == "--time" => {
            let runs: usize = runs
                .parse()
                .map_err(|_| format!("--time RUNS: not a count: {runs}"))?;
            time_loads(Path::new(path), runs.max(1))
        }
        [flag, minutes, path] if flag == "--minutes" => {
            let minutes: f64 = minutes
                .parse()
                .ok()
                .filter(|m: &f64| m.is_finite() && *m > 0.0)
                .ok_or_else(|| format!("--minutes N: not a positive number: {minutes}"))?;
            let path = Path::new(path);
            ensure_song(path, &long_song_of(minutes * 60.0))
                .map_err(|e| format!("{}: {e}", path.display()))?;
            println!("{}", path.display());
            Ok(())
        }
        [] | [_] => {
            let path = args
                .first()
                .map_or_else(|| PathBuf::from(DEFAULT_PATH), PathBuf::from);
            ensure_long_song(&path).map_err(|e| format!("{}: {e}", path.display()))?;
            println!("{}", path.display());
            Ok(())
        }
        _ => Err(
            "usage: make_long_song [PATH] | make_long_song --minutes N PATH | \
             make_long_song --time RUNS PATH"
                .to_owned(),
        ),
    }
}
