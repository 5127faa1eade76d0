//! Standard MIDI files → an owned, tempo-resolved [`Score`], and the features the choreographer
//! reads from it (beats, bars, onsets, drums, per-beat energy, repeated bars, the analysis JSON).
//!
//! Touch this when a real-world file reads wrongly or the analysis needs a new feature. The reading
//! is lenient the way midly's default (non-`strict`) mode is, and exact about what it did: this file
//! walks the chunks itself (so that a RIFF `.rmi` container, a chunk whose length lies or a missing
//! track can be reported), midly decodes the events of each track, and everything that was read
//! leniently is listed in [`Score::warnings`]. Malformed data ends its track where midly stops;
//! a time signature with only 2 data bytes (as some sequencers write) is read from those 2 bytes.
//! Track indices are 0-based everywhere (notes, warnings, errors).

use std::collections::HashMap;
use std::io;
use std::path::{Path, PathBuf};

use midly::{MetaMessage, MidiMessage, TrackEventKind};
use serde_json::{Value, json};

use super::tempo::{self, Division, GridBeat, MAX_GRID_BEATS, TempoMap, TimeSignature};
use super::{Channel, DrumKind, Key, Velocity};

/// Why a MIDI file could not be read. Every message is one line that starts with the file's path.
#[derive(Debug, thiserror::Error)]
pub enum LoadScoreError {
    /// The file could not be read from disk.
    #[error("{}: cannot read: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        #[source]
        source: io::Error,
    },
    /// The bytes are not a Standard MIDI File (nor a RIFF `.rmi` holding one).
    #[error("{}: not a MIDI file ({reason})", path.display())]
    NotMidi {
        /// The file.
        path: PathBuf,
        /// What was found instead, e.g. `no MThd header`.
        reason: String,
    },
    /// The header chunk is there but cannot be used.
    #[error("{}: bad MIDI header: {reason}", path.display())]
    BadHeader {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// The file stops before any track could be read.
    #[error("{}: truncated: {reason}", path.display())]
    Truncated {
        /// The file.
        path: PathBuf,
        /// Where it stops.
        reason: String,
    },
    /// The timing is so large that the beat grid would not fit in memory: corrupt deltas or meter.
    #[error(
        "{}: implausible timing: the beat grid would hold {beats} beats (at most {} are allowed); the file's deltas or time signatures look corrupt",
        path.display(),
        MAX_GRID_BEATS
    )]
    ImplausibleTiming {
        /// The file.
        path: PathBuf,
        /// How many beats the grid would hold.
        beats: u64,
    },
}

/// The layout of a Standard MIDI File (the header's format field).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Format {
    /// Format 0: one track holding every channel.
    SingleTrack,
    /// Format 1: several tracks played together (usually the first holds tempo and meter).
    Parallel,
    /// Format 2: several independent sequences. Pirouette reads them like format 1 (one shared
    /// tempo map and timeline), which is what nearly every player does.
    Sequential,
}

impl Format {
    /// The header's number: 0, 1 or 2.
    pub fn number(self) -> u8 {
        match self {
            Format::SingleTrack => 0,
            Format::Parallel => 1,
            Format::Sequential => 2,
        }
    }
}

/// One note: a note-on (velocity > 0) and the note-off (or note-on with velocity 0) of the same key
/// on the same channel in the same track that ends it. Of several sounding notes of one key the
/// earliest is ended first; a note never ended ends with its track.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Note {
    /// Index of the track (chunk) it is in, 0-based.
    pub track: usize,
    /// Its channel.
    pub channel: Channel,
    /// Its key.
    pub key: Key,
    /// Its note-on velocity, 1–127.
    pub velocity: Velocity,
    /// Absolute tick of the note-on.
    pub start_ticks: u64,
    /// Absolute tick of the note-off.
    pub end_ticks: u64,
    /// Note-on time, seconds.
    pub start_s: f64,
    /// Note-off time, seconds.
    pub end_s: f64,
}

impl Note {
    /// Whether it is on the General MIDI drum channel (channel 10).
    pub fn is_drum(&self) -> bool {
        self.channel.is_drums()
    }

    /// What it plays, where it is a drum note.
    pub fn drum_kind(&self) -> Option<DrumKind> {
        self.is_drum().then(|| DrumKind::from_key(self.key))
    }

    /// How long it sounds, seconds.
    pub fn duration_s(&self) -> f64 {
        self.end_s - self.start_s
    }
}

/// What a track (MTrk chunk) holds, for summaries.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackInfo {
    /// Its first track-name meta event, if any (lossy UTF-8).
    pub name: Option<String>,
    /// Number of events read.
    pub events: usize,
    /// Number of notes in it.
    pub notes: usize,
    /// Tick of its End of Track event (or of its last event read).
    pub end_ticks: u64,
}

/// One bar of the beat grid: from a downbeat to the next (a bar cut short by a time signature
/// change ends at the change; the last bar lasts its full length).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bar {
    /// Bar number, counting from 1.
    pub number: usize,
    /// Index of its downbeat in [`Score::beats`].
    pub first_beat: usize,
    /// Number of grid beats in it.
    pub beat_count: usize,
    /// Its time signature.
    pub signature: TimeSignature,
    /// Start, ticks.
    pub start_ticks: f64,
    /// End, ticks.
    pub end_ticks: f64,
    /// Start (the downbeat), seconds.
    pub start_s: f64,
    /// End, seconds.
    pub end_s: f64,
}

/// A MIDI file read into owned, tempo-resolved data, with the analysis of DESIGN §4.
///
/// Times are seconds from the start of the file, ticks are absolute. See the definitions on each
/// accessor; [`Score::analysis_json`] gives them in the reference format.
#[derive(Clone, Debug)]
pub struct Score {
    format: Format,
    division: Division,
    tracks: Vec<TrackInfo>,
    tempo_map: TempoMap,
    time_signatures: Vec<TimeSignature>,
    grid: Vec<GridBeat>,
    beats_s: Vec<f64>,
    downbeats_s: Vec<f64>,
    end_ticks: u64,
    end_time_s: f64,
    notes: Vec<Note>,
    onsets_s: Vec<f64>,
    warnings: Vec<String>,
}

/// Reads and analyses the MIDI file at `path` (a `.mid`, or a RIFF `.rmi` holding one).
pub fn load_score(path: &Path) -> Result<Score, LoadScoreError> {
    let bytes = std::fs::read(path).map_err(|source| LoadScoreError::Read {
        path: path.to_owned(),
        source,
    })?;
    parse_score(&bytes, path)
}

/// Reads and analyses a MIDI file from its bytes; `path` only names it in errors. Never panics, and
/// takes time proportional to the input (the beat grid is capped at [`MAX_GRID_BEATS`]).
pub fn parse_score(bytes: &[u8], path: &Path) -> Result<Score, LoadScoreError> {
    let mut warnings = Vec::new();
    let smf = unwrap_riff(bytes, path, &mut warnings)?;
    let (format, division, declared_tracks, header_len) = read_header(smf, path)?;

    let chunks = track_chunks(smf, header_len.saturating_add(8), &mut warnings);
    if chunks.is_empty() && declared_tracks > 0 {
        return Err(LoadScoreError::Truncated {
            path: path.to_owned(),
            reason: format!(
                "the header declares {declared_tracks} track(s) but the file ends before the first"
            ),
        });
    }
    if chunks.len() != usize::from(declared_tracks) {
        warnings.push(format!(
            "the header declares {declared_tracks} track(s), the file holds {}",
            chunks.len()
        ));
    }

    for (index, chunk) in chunks.iter().enumerate() {
        if let Some(declared) = chunk.declared_len {
            warnings.push(format!(
                "track {index} is cut short: it declares {declared} bytes, the file holds {}; read what is there",
                chunk.data.len()
            ));
        }
    }
    // Tracks are independent until their notes are merged: a big multi-track file reads them in
    // parallel (rayon), each into its own part, joined in track order, so the result is the
    // same as reading them one after another.
    let read_one = |(index, chunk): (usize, &TrackChunk<'_>)| {
        let mut part = RawScore::default();
        let mut part_warnings = Vec::new();
        read_track(index, chunk.data, &mut part, &mut part_warnings);
        (part, part_warnings)
    };
    let total_bytes: usize = chunks.iter().map(|c| c.data.len()).sum();
    let parts: Vec<(RawScore, Vec<String>)> =
        if chunks.len() > 1 && total_bytes >= PARALLEL_TRACKS_MIN_BYTES {
            use rayon::prelude::*;
            chunks.par_iter().enumerate().map(read_one).collect()
        } else {
            chunks.iter().enumerate().map(read_one).collect()
        };
    let mut raw = RawScore::default();
    raw.notes
        .reserve(parts.iter().map(|(p, _)| p.notes.len()).sum());
    for (part, part_warnings) in parts {
        raw.tracks.extend(part.tracks);
        raw.notes.extend(part.notes);
        raw.tempos.extend(part.tempos);
        raw.signatures.extend(part.signatures);
        warnings.extend(part_warnings);
    }
    if division.is_timecode() && !raw.tempos.is_empty() {
        warnings.push(format!(
            "SMPTE timing: {} tempo event(s) ignored (timecode runs at a fixed rate)",
            raw.tempos.len()
        ));
    }

    let tempo_map = TempoMap::new(division, &raw.tempos);
    let time_signatures = tempo::merge_time_signatures(&raw.signatures);
    let mut raw_notes = raw.notes;
    // Each track's notes are in start order already: order only the notes struck together
    // (chords) by channel, key and end; then a stable sort on the start merges the tracks, whose
    // runs are in track order, into (start, track, channel, key, end) order.
    let mut group = 0;
    while group < raw_notes.len() {
        let (track, start) = (raw_notes[group].track, raw_notes[group].start_ticks);
        let mut stop = group + 1;
        while stop < raw_notes.len()
            && raw_notes[stop].track == track
            && raw_notes[stop].start_ticks == start
        {
            stop += 1;
        }
        if stop - group > 1 {
            raw_notes[group..stop].sort_by_key(|n| (n.channel, n.key, n.end_ticks));
        }
        group = stop;
    }
    raw_notes.sort_by_key(|n| n.start_ticks);
    let changes = tempo_map.changes();
    let tpq = tempo_map.ticks_per_quarter();
    let at = |c: &tempo::TempoChange, ticks: u64| {
        c.time_s + (ticks as f64 - c.tick as f64) * f64::from(c.us_per_quarter) / (1e6 * tpq)
    };
    let mut cursor = 0;
    let notes: Vec<Note> = raw_notes
        .iter()
        .map(|n| {
            while cursor + 1 < changes.len() && changes[cursor + 1].tick <= n.start_ticks {
                cursor += 1;
            }
            let mut end = cursor;
            while end + 1 < changes.len() && changes[end + 1].tick <= n.end_ticks {
                end += 1;
            }
            Note {
                track: n.track,
                channel: n.channel,
                key: n.key,
                velocity: n.velocity,
                start_ticks: n.start_ticks,
                end_ticks: n.end_ticks,
                start_s: at(&changes[cursor], n.start_ticks),
                end_s: at(&changes[end], n.end_ticks),
            }
        })
        .collect();

    let end_ticks = notes.iter().map(|n| n.end_ticks).max().unwrap_or(0);
    let end_time_s = tempo_map.seconds_at(end_ticks as f64);
    let grid = tempo::beat_grid(&time_signatures, &tempo_map, end_ticks).map_err(|beats| {
        LoadScoreError::ImplausibleTiming {
            path: path.to_owned(),
            beats,
        }
    })?;
    let beats_s = grid.iter().map(|b| b.time_s).collect();
    let downbeats_s = grid
        .iter()
        .filter(|b| b.is_downbeat())
        .map(|b| b.time_s)
        .collect();
    let mut onsets_s: Vec<f64> = Vec::with_capacity(notes.len());
    let mut last = None;
    for n in &notes {
        if last != Some(n.start_ticks) {
            onsets_s.push(n.start_s);
            last = Some(n.start_ticks);
        }
    }

    Ok(Score {
        format,
        division,
        tracks: raw.tracks,
        tempo_map,
        time_signatures,
        grid,
        beats_s,
        downbeats_s,
        end_ticks,
        end_time_s,
        notes,
        onsets_s,
        warnings,
    })
}

/// The Standard MIDI File inside `bytes`: the bytes themselves, or the `data` chunk of a RIFF RMID.
fn unwrap_riff<'a>(
    bytes: &'a [u8],
    path: &Path,
    warnings: &mut Vec<String>,
) -> Result<&'a [u8], LoadScoreError> {
    let not_midi = |reason: &str| LoadScoreError::NotMidi {
        path: path.to_owned(),
        reason: reason.to_owned(),
    };
    if bytes.is_empty() {
        return Err(not_midi("the file is empty"));
    }
    if bytes.starts_with(b"MThd") {
        return Ok(bytes);
    }
    if !bytes.starts_with(b"RIFF") {
        return Err(not_midi("no MThd header"));
    }
    // RIFF: "RIFF", length (little-endian), form type "RMID", then chunks, each padded to even size.
    if bytes.get(8..12) != Some(b"RMID".as_slice()) {
        return Err(not_midi("a RIFF file, but not RMID (MIDI)"));
    }
    let riff_len = le_u32(&bytes[4..8]) as usize;
    let body_end = 8usize.saturating_add(riff_len).min(bytes.len());
    let mut at = 12;
    while body_end.saturating_sub(at) >= 8 {
        let id = &bytes[at..at + 4];
        let len = le_u32(&bytes[at + 4..at + 8]) as usize;
        let start = at + 8;
        let end = start.saturating_add(len);
        if id == b"data" {
            if end > bytes.len() {
                warnings.push(format!(
                    "the RIFF data chunk declares {len} bytes, the file holds {}",
                    bytes.len() - start
                ));
            }
            let data = &bytes[start..end.min(bytes.len())];
            return if data.starts_with(b"MThd") {
                Ok(data)
            } else {
                Err(not_midi(
                    "a RIFF RMID file whose data chunk has no MThd header",
                ))
            };
        }
        at = end.saturating_add(len & 1);
    }
    Err(not_midi("a RIFF RMID file without a data chunk"))
}

/// Format, division, declared track count and header chunk length, from the `MThd` chunk.
fn read_header(smf: &[u8], path: &Path) -> Result<(Format, Division, u16, usize), LoadScoreError> {
    let bad = |reason: String| LoadScoreError::BadHeader {
        path: path.to_owned(),
        reason,
    };
    if smf.len() < 14 {
        return Err(LoadScoreError::Truncated {
            path: path.to_owned(),
            reason: format!(
                "the header needs 14 bytes, the file holds {} after its start",
                smf.len()
            ),
        });
    }
    let header_len = be_u32(&smf[4..8]) as usize;
    if header_len < 6 {
        return Err(bad(format!(
            "the header chunk is {header_len} bytes long, at least 6 are needed"
        )));
    }
    let format_number = u16::from_be_bytes([smf[8], smf[9]]);
    if format_number > 2 {
        return Err(bad(format!(
            "unknown format {format_number} (0, 1 or 2 expected)"
        )));
    }
    let [hi, lo] = [smf[12], smf[13]];
    if hi & 0x80 != 0 {
        let fps = (hi as i8).unsigned_abs();
        if ![24, 25, 29, 30].contains(&fps) {
            return Err(bad(format!(
                "unknown SMPTE frame rate {fps} (24, 25, 29 or 30 expected)"
            )));
        }
        if lo == 0 {
            return Err(bad("SMPTE timing with 0 ticks per frame".to_owned()));
        }
    } else if hi == 0 && lo == 0 {
        return Err(bad(
            "0 ticks per beat: the file's timing is undefined".to_owned()
        ));
    }
    // midly decodes the header; the checks above make sure it accepts it.
    let (header, _) =
        midly::parse(&smf[..8 + header_len.min(smf.len() - 8)]).map_err(|e| bad(e.to_string()))?;
    let format = match header.format {
        midly::Format::SingleTrack => Format::SingleTrack,
        midly::Format::Parallel => Format::Parallel,
        midly::Format::Sequential => Format::Sequential,
    };
    let division = match header.timing {
        midly::Timing::Metrical(ticks) => Division::TicksPerBeat(ticks.as_int()),
        midly::Timing::Timecode(fps, ticks_per_frame) => Division::Timecode {
            frames_per_second: match fps {
                midly::Fps::Fps24 => 24.0,
                midly::Fps::Fps25 => 25.0,
                midly::Fps::Fps29 => 30_000.0 / 1001.0,
                midly::Fps::Fps30 => 30.0,
            },
            ticks_per_frame,
        },
    };
    let declared_tracks = u16::from_be_bytes([smf[10], smf[11]]);
    Ok((format, division, declared_tracks, header_len))
}

/// One `MTrk` chunk's bytes; `declared_len` is set where the chunk claims more than the file holds.
struct TrackChunk<'a> {
    data: &'a [u8],
    declared_len: Option<usize>,
}

/// The track chunks after the header, in file order; unknown chunks are skipped.
fn track_chunks<'a>(
    smf: &'a [u8],
    start: usize,
    warnings: &mut Vec<String>,
) -> Vec<TrackChunk<'a>> {
    let mut chunks = Vec::new();
    let mut at = start.min(smf.len());
    while at < smf.len() {
        if smf.len() - at < 8 {
            warnings.push(format!(
                "{} byte(s) after the last chunk ignored",
                smf.len() - at
            ));
            break;
        }
        let id = &smf[at..at + 4];
        let len = be_u32(&smf[at + 4..at + 8]) as usize;
        let data_start = at + 8;
        let data_end = data_start.saturating_add(len).min(smf.len());
        let data = &smf[data_start..data_end];
        if id == b"MTrk" {
            chunks.push(TrackChunk {
                data,
                declared_len: (data.len() < len).then_some(len),
            });
        } else {
            warnings.push(format!(
                "skipped a chunk of unknown type {:?} ({len} bytes)",
                String::from_utf8_lossy(id)
            ));
        }
        at = data_end;
    }
    chunks
}

/// A note with ticks only, before the tempo map exists.
struct RawNote {
    track: usize,
    channel: Channel,
    key: Key,
    velocity: Velocity,
    start_ticks: u64,
    end_ticks: u64,
}

/// What the tracks hold, collected before times can be resolved.
#[derive(Default)]
struct RawScore {
    tracks: Vec<TrackInfo>,
    notes: Vec<RawNote>,
    /// `(tick, µs per quarter)`, track by track.
    tempos: Vec<(u64, u32)>,
    signatures: Vec<TimeSignature>,
}

/// Track bytes above which the tracks of a file are read in parallel (below it, threads cost more
/// than they save).
const PARALLEL_TRACKS_MIN_BYTES: usize = 64 * 1024;

/// Reads one track's events with midly into `raw`.
fn read_track(index: usize, data: &[u8], raw: &mut RawScore, warnings: &mut Vec<String>) {
    let mut events = midly::EventIter::new(data);
    let mut tick: u64 = 0;
    let mut count = 0usize;
    let mut name = None;
    let first_note = raw.notes.len();
    // Sounding notes per (channel, key), oldest first: indices into `raw.notes`.
    // Sounding notes per channel*128+key, oldest first: a FIFO linked through `next`.
    const NONE: u32 = u32::MAX;
    let mut head = [NONE; 16 * 128];
    let mut tail = [NONE; 16 * 128];
    let mut next: Vec<u32> = Vec::with_capacity(data.len() / 6);
    raw.notes.reserve(data.len() / 6);
    loop {
        let before = events.unread().len();
        let Some(event) = events.next() else {
            if before > 0 {
                // midly (not in strict mode) ends a track silently at malformed data.
                warnings.push(format!(
                    "track {index}: unreadable data after event {count} (tick {tick}, {before} bytes left); the rest of the track is skipped"
                ));
            }
            break;
        };
        let Ok(event) = event else {
            // Only midly's `strict` feature reports errors here; treat one like the silent stop.
            warnings.push(format!(
                "track {index}: unreadable data after event {count} (tick {tick}); the rest of the track is skipped"
            ));
            break;
        };
        count += 1;
        tick = tick.saturating_add(u64::from(event.delta.as_int()));
        match event.kind {
            TrackEventKind::Midi { channel, message } => {
                let channel = Channel(channel.as_int());
                let (key, on_velocity) = match message {
                    MidiMessage::NoteOn { key, vel } => (key.as_int(), vel.as_int()),
                    MidiMessage::NoteOff { key, .. } => (key.as_int(), 0),
                    _ => continue,
                };
                let slot = usize::from(channel.0) * 128 + usize::from(key);
                if on_velocity > 0 {
                    let i = (raw.notes.len() - first_note) as u32;
                    next.push(NONE);
                    if tail[slot] == NONE {
                        head[slot] = i;
                    } else {
                        next[tail[slot] as usize] = i;
                    }
                    tail[slot] = i;
                    raw.notes.push(RawNote {
                        track: index,
                        channel,
                        key: Key(key),
                        velocity: Velocity(on_velocity),
                        start_ticks: tick,
                        end_ticks: tick,
                    });
                } else if head[slot] != NONE {
                    let i = head[slot];
                    head[slot] = next[i as usize];
                    if head[slot] == NONE {
                        tail[slot] = NONE;
                    }
                    raw.notes[first_note + i as usize].end_ticks = tick;
                }
            }
            TrackEventKind::Meta(meta) => match meta {
                MetaMessage::EndOfTrack => break,
                MetaMessage::TrackName(bytes) if name.is_none() => {
                    name = Some(String::from_utf8_lossy(bytes).into_owned());
                }
                MetaMessage::Tempo(us) => {
                    let us = us.as_int();
                    if us == 0 {
                        warnings.push(format!(
                            "track {index}: a tempo of 0 µs per quarter at tick {tick} ignored"
                        ));
                    } else {
                        raw.tempos.push((tick, us));
                    }
                }
                MetaMessage::Unknown(0x51, bytes) => warnings.push(format!(
                    "track {index}: a tempo event with {} data bytes (3 expected) at tick {tick} ignored",
                    bytes.len()
                )),
                MetaMessage::TimeSignature(numerator, exponent, _, _) => {
                    push_signature(index, tick, numerator, exponent, raw, warnings);
                }
                // Some sequencers write only numerator and denominator: midly leaves those as
                // unknown meta events; the 2 bytes say all the analysis needs.
                MetaMessage::Unknown(0x58, bytes) if bytes.len() >= 2 => {
                    let before = raw.signatures.len();
                    push_signature(index, tick, bytes[0], bytes[1], raw, warnings);
                    if let Some(sig) = raw.signatures.get(before) {
                        warnings.push(format!(
                            "track {index}: a time signature with {} data bytes (4 expected) at tick {tick}, read as {}/{}",
                            bytes.len(),
                            sig.numerator,
                            sig.denominator
                        ));
                    }
                }
                MetaMessage::Unknown(0x58, bytes) => warnings.push(format!(
                    "track {index}: a time signature with {} data bytes (4 expected) at tick {tick} ignored",
                    bytes.len()
                )),
                _ => {}
            },
            TrackEventKind::SysEx(_) | TrackEventKind::Escape(_) => {}
        }
    }
    let mut unended = 0;
    for &first in &head {
        let mut i = first;
        while i != NONE {
            raw.notes[first_note + i as usize].end_ticks = tick;
            unended += 1;
            i = next[i as usize];
        }
    }
    if unended > 0 {
        warnings.push(format!(
            "track {index}: {unended} note(s) never ended; they end with the track at tick {tick}"
        ));
    }
    raw.tracks.push(TrackInfo {
        name,
        events: count,
        notes: raw.notes.len() - first_note,
        end_ticks: tick,
    });
}

/// Adds a time signature event (denominator as a power of two), skipping impossible ones.
fn push_signature(
    index: usize,
    tick: u64,
    numerator: u8,
    exponent: u8,
    raw: &mut RawScore,
    warnings: &mut Vec<String>,
) {
    if numerator == 0 || exponent > 7 {
        warnings.push(format!(
            "track {index}: an impossible time signature ({numerator} over 2^{exponent}) at tick {tick} ignored"
        ));
        return;
    }
    raw.signatures.push(TimeSignature {
        tick,
        numerator,
        denominator: 1 << exponent,
    });
}

fn be_u32(b: &[u8]) -> u32 {
    u32::from_be_bytes([b[0], b[1], b[2], b[3]])
}

fn le_u32(b: &[u8]) -> u32 {
    u32::from_le_bytes([b[0], b[1], b[2], b[3]])
}

impl Score {
    /// The header's layout.
    pub fn format(&self) -> Format {
        self.format
    }

    /// The header's time division.
    pub fn division(&self) -> Division {
        self.division
    }

    /// Ticks per quarter note: the header's value, or for SMPTE timecode half the ticks per second
    /// (a nominal 120 BPM quarter, see [`Division::ticks_per_quarter`]).
    pub fn ticks_per_beat(&self) -> f64 {
        self.division.ticks_per_quarter()
    }

    /// The tracks read, in file order.
    pub fn tracks(&self) -> &[TrackInfo] {
        &self.tracks
    }

    /// Ticks ↔ seconds.
    pub fn tempo_map(&self) -> &TempoMap {
        &self.tempo_map
    }

    /// The meter map: every track's time signatures merged by tick, 4/4 at tick 0 unless the file
    /// puts one there, repeats of the meter in force dropped.
    pub fn time_signatures(&self) -> &[TimeSignature] {
        &self.time_signatures
    }

    /// Seconds at which `signature` starts.
    pub fn signature_time_s(&self, signature: &TimeSignature) -> f64 {
        self.tempo_map.seconds_at(signature.tick as f64)
    }

    /// The beat grid (see [`tempo::beat_grid`]): every beat strictly before [`Score::end_time_s`].
    pub fn beats(&self) -> &[GridBeat] {
        &self.grid
    }

    /// Beat times, seconds: one denominator note apart (three in compound meters), restarting at
    /// each time signature change, strictly before the end.
    pub fn beats_s(&self) -> &[f64] {
        &self.beats_s
    }

    /// Downbeat times, seconds: every bar's first beat (a bar is `numerator` beats, `numerator / 3`
    /// in compound meters, counted from each signature's start), strictly before the end.
    pub fn downbeats_s(&self) -> &[f64] {
        &self.downbeats_s
    }

    /// Tick where the last note ends (0 without notes).
    pub fn end_ticks(&self) -> u64 {
        self.end_ticks
    }

    /// When the last note ends, seconds (0 without notes).
    pub fn end_time_s(&self) -> f64 {
        self.end_time_s
    }

    /// Every note, sorted by start (then track, channel, key).
    pub fn notes(&self) -> &[Note] {
        &self.notes
    }

    /// The notes on the General MIDI drum channel (channel 10).
    pub fn drum_notes(&self) -> impl Iterator<Item = &Note> {
        self.notes.iter().filter(|n| n.is_drum())
    }

    /// How many drum notes of each kind, in [`DrumKind::ALL`] order (kinds with none included).
    pub fn drum_kind_counts(&self) -> Vec<(DrumKind, usize)> {
        let mut counts: Vec<(DrumKind, usize)> = DrumKind::ALL.iter().map(|&k| (k, 0)).collect();
        for kind in self.drum_notes().filter_map(Note::drum_kind) {
            if let Some(c) = counts.iter_mut().find(|(k, _)| *k == kind) {
                c.1 += 1;
            }
        }
        counts
    }

    /// Sorted, distinct note-on times, seconds.
    pub fn onsets_s(&self) -> &[f64] {
        &self.onsets_s
    }

    /// What was read leniently (a cut-short track, a short time signature, notes never ended…), one
    /// line each, in reading order. Empty for a well-formed file.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// Length of one grid beat of `signature`, ticks.
    fn beat_ticks(&self, signature: &TimeSignature) -> f64 {
        signature.beat_quarters() * self.tempo_map.ticks_per_quarter()
    }

    /// The bars: one per downbeat, numbered from 1. A bar ends at the next downbeat; the last one
    /// lasts its full length (`beats_per_bar` beats), which may reach past [`Score::end_time_s`].
    pub fn bars(&self) -> Vec<Bar> {
        let downbeats: Vec<usize> = (0..self.grid.len())
            .filter(|&i| self.grid[i].is_downbeat())
            .collect();
        downbeats
            .iter()
            .enumerate()
            .map(|(n, &first)| {
                let beat = self.grid[first];
                let signature = self.time_signatures[beat.signature];
                let (end_ticks, next_beat) = match downbeats.get(n + 1) {
                    Some(&next) => (self.grid[next].ticks, next),
                    None => (
                        beat.ticks
                            + f64::from(signature.beats_per_bar()) * self.beat_ticks(&signature),
                        self.grid.len(),
                    ),
                };
                Bar {
                    number: n + 1,
                    first_beat: first,
                    beat_count: next_beat - first,
                    signature,
                    start_ticks: beat.ticks,
                    end_ticks,
                    start_s: beat.time_s,
                    end_s: self.tempo_map.seconds_at(end_ticks),
                }
            })
            .collect()
    }

    /// Per-beat energy, one value per grid beat: `Σ velocity / 127` over the notes whose note-on
    /// falls in `[this beat, next beat)` (the last beat spans one beat length). A beat with a full
    /// four-note chord at velocity 127 scores 4.0; silence scores 0.
    pub fn beat_energy(&self) -> Vec<f32> {
        let mut energy = vec![0.0f32; self.grid.len()];
        let mut note = 0;
        for (i, beat) in self.grid.iter().enumerate() {
            let stop = match self.grid.get(i + 1) {
                Some(next) => next.ticks,
                None => beat.ticks + self.beat_ticks(&self.time_signatures[beat.signature]),
            };
            while note < self.notes.len() && (self.notes[note].start_ticks as f64) < beat.ticks {
                note += 1;
            }
            while note < self.notes.len() && (self.notes[note].start_ticks as f64) < stop {
                energy[i] += self.notes[note].velocity.unit();
                note += 1;
            }
        }
        energy
    }

    /// For each bar of [`Score::bars`], the index (into that list) of the first earlier bar whose
    /// notes it repeats exactly, or `None`. A bar's notes are the set of `(key, channel, onset)`
    /// with the onset's offset from the downbeat quantized to 1/48 of the bar's full length;
    /// velocities and durations do not count. Bars without notes repeat nothing.
    pub fn repeated_bars(&self) -> Vec<Option<usize>> {
        let bars = self.bars();
        let mut seen: HashMap<Vec<(u8, u8, u32)>, usize> = HashMap::new();
        let mut note = 0;
        bars.iter()
            .enumerate()
            .map(|(b, bar)| {
                let length =
                    f64::from(bar.signature.beats_per_bar()) * self.beat_ticks(&bar.signature);
                while note < self.notes.len()
                    && (self.notes[note].start_ticks as f64) < bar.start_ticks
                {
                    note += 1;
                }
                let mut pattern = Vec::new();
                while note < self.notes.len()
                    && (self.notes[note].start_ticks as f64) < bar.end_ticks
                {
                    let n = &self.notes[note];
                    let offset = (n.start_ticks as f64 - bar.start_ticks) / length;
                    let slot = (offset * 48.0).round().max(0.0) as u32;
                    pattern.push((n.key.0, n.channel.0, slot));
                    note += 1;
                }
                if pattern.is_empty() {
                    return None;
                }
                pattern.sort_unstable();
                pattern.dedup();
                match seen.get(&pattern) {
                    Some(&first) => Some(first),
                    None => {
                        seen.insert(pattern, b);
                        None
                    }
                }
            })
            .collect()
    }

    /// The analysis in the reference format of DESIGN §4: `format, ticks_per_beat, end_time_s,
    /// tempo_changes[{time_s, bpm}], time_signatures[{time_s, numerator, denominator}], beats_s,
    /// downbeats_s, onsets_s, notes, drum_notes` (the last two are counts). `ticks_per_beat` is an
    /// integer, except for SMPTE files whose nominal quarter (see [`Score::ticks_per_beat`]) is
    /// fractional; SMPTE files list one 120 BPM tempo.
    pub fn analysis_json(&self) -> Value {
        let tpq = self.ticks_per_beat();
        let ticks_per_beat = if tpq.fract() == 0.0 {
            json!(tpq as u64)
        } else {
            json!(tpq)
        };
        let tempo_changes: Vec<Value> = self
            .tempo_map
            .changes()
            .iter()
            .map(|c| json!({ "time_s": c.time_s, "bpm": c.bpm() }))
            .collect();
        let time_signatures: Vec<Value> = self
            .time_signatures
            .iter()
            .map(|s| {
                json!({
                    "time_s": self.signature_time_s(s),
                    "numerator": s.numerator,
                    "denominator": s.denominator,
                })
            })
            .collect();
        json!({
            "format": self.format.number(),
            "ticks_per_beat": ticks_per_beat,
            "end_time_s": self.end_time_s,
            "tempo_changes": tempo_changes,
            "time_signatures": time_signatures,
            "beats_s": self.beats_s,
            "downbeats_s": self.downbeats_s,
            "onsets_s": self.onsets_s,
            "notes": self.notes.len(),
            "drum_notes": self.drum_notes().count(),
        })
    }
}
